"""Loadframe: servovalve, double-ended actuator and position PID (seed section 2.2.2.4).

Valve (seed Eqs. 2.2.10-2.2.11, critically lapped 4-way, orifice area proportional to spool):
with spool fraction ``u`` in [-1, 1] and rated flow ``Q_r`` at the rated *total* valve drop
``dP_r`` (both lands, the servovalve convention), the load flow is
``Q_L = Q_r u sqrt((P_s - P_t - sign(u) P_L) / dP_r)``.  Each land is an orifice
``Cd A_max u sqrt(2 dp / rho)`` with ``A_max = Q_r / Cd sqrt(rho / dP_r)`` (dp = dP_r/2 per land).

Linearised at the operating spool u0 >= 0 (flow ``Q_L0 = A v0``, load pressure ``P_L0 ~ 0``)::

    Kq  = dQ_L/du   = Q_r sqrt((P_s - P_t - P_L0)/dP_r)
    Kc  = -dQ_L/dP_L = Q_L0 / (2 (P_s - P_t - P_L0))      (flow-pressure coefficient)
    Kps = dQ_L/dP_s  = Q_L0 / (2 (P_s - P_t - P_L0))      (supply-pressure sensitivity)

A critically lapped valve at null (u0 = 0) has Kc = Kps = 0: no damping, and the supply
pressure does not reach the piston -- the coupling grows with the valve's working flow.

Actuator (seed Eqs. 2.2.12-2.2.15), two chambers, each with its own compliance::

    (V_A / beta) dP_A/dt = Q_PA - Q_AT - A v - C_l (P_A - P_B),   V_A = V_dead + A (stroke/2 + x)
    (V_B / beta) dP_B/dt = Q_PB - Q_BT + A v + C_l (P_A - P_B),   V_B = V_dead + A (stroke/2 - x)
    m dv/dt = A (P_A - P_B) - b v,   dx/dt = v

Each land is ``Q = Q_r |u| sqrt(dp / (dP_r/2))`` (laminar-blended near dp = 0 in the
nonlinear model, :func:`land_flows`); the linear model is the exact linearisation of these same
equations at mid-stroke and the operating spool u0 >= 0 (:meth:`Loadframe.linear`), with
``dQ/du = kq = Q_r sqrt(dp0/(dP_r/2))`` and ``dQ/d(dp) = kl = Q0/(2 dp0)`` per land.
(:func:`valve_coefficients` gives the same valve in the textbook load-pressure summary.)

Position loop: ``u = PID(r - x)`` (seed Table 2.4), optionally through first-order spool
dynamics of bandwidth ``f_v``.  The supply flow drawn from the node equals Q_L for the symmetric
valve (P_A = (P_s + P_L)/2 in steady flow).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from linhydro.commands import Command, command_from_table
from linhydro.components.base import LinearContext
from linhydro.errors import LabError
from linhydro.linear import LinearPort, pid_state_space
from linhydro.params import Param, parse_params

__all__ = ["Loadframe", "valve_max_area", "valve_coefficients"]


def valve_max_area(rated_flow: float, rated_drop: float, cd: float, density: float) -> float:
    """Full-open area of one land, seed Eq. 2.2.11 with dp = dP_r / 2 per land [m^2]."""
    return rated_flow / cd * math.sqrt(density / rated_drop)


def valve_coefficients(rated_flow: float, rated_drop: float, supply_drop: float,
                       load_flow: float) -> tuple[float, float, float]:
    """(Kq, Kc, Kps) of the critically lapped valve (module docstring).

    Parameters
    ----------
    rated_flow, rated_drop : float
        Q_r [m^3/s] at the total valve drop dP_r [Pa].
    supply_drop : float
        P_s - P_t - P_L0 [Pa], the drop across both lands at the operating point.
    load_flow : float
        Q_L0 = A v0 [m^3/s].
    """
    if supply_drop <= 0:
        raise ValueError("require supply pressure above tank + load pressure")
    kq = rated_flow * math.sqrt(supply_drop / rated_drop)
    kc = abs(load_flow) / (2.0 * supply_drop)
    return kq, kc, kc


def land_flow(u_abs: float, dp: float, k_land: float, p_cr: float) -> float:
    """Flow through one valve land open to ``u_abs`` in [0, 1] under a drop ``dp`` [Pa].

    ``Q = k u dp / (dp^2 + p_cr^2)^(1/4)``: ``k u sqrt|dp|`` for ``|dp| >> p_cr`` (Eq. 2.2.1 with the
    area of Eq. 2.2.10), laminar near zero drop (as :func:`linhydro.components.orifice.orifice_flow`).
    ``k_land = Q_r / sqrt(dP_r/2)``.
    """
    return k_land * u_abs * dp / (dp * dp + p_cr * p_cr) ** 0.25


def land_flows(u: float, ps: float, pt: float, pa: float, pb: float, k_land: float,
               p_cr: float) -> tuple[float, float]:
    """Net flows into chambers A and B of the critically lapped 4-way valve (Eqs. 2.2.10-2.2.11).

    For u > 0 the lands P->A and B->T are open, for u < 0 P->B and A->T.  Returns
    ``(q_a, q_b, q_supply, q_return)`` where q_supply is drawn from the supply node.
    """
    if u >= 0.0:
        q_pa = land_flow(u, ps - pa, k_land, p_cr)
        q_bt = land_flow(u, pb - pt, k_land, p_cr)
        return q_pa, -q_bt, q_pa, q_bt
    q_pb = land_flow(-u, ps - pb, k_land, p_cr)
    q_at = land_flow(-u, pa - pt, k_land, p_cr)
    return -q_at, q_pb, q_pb, q_at


@dataclass(frozen=True)
class Loadframe:
    """A servo-hydraulic loadframe drawing from one supply node."""

    name: str
    ports: tuple[str]
    piston_area: float
    rod_mass: float
    stroke: float
    dead_volume: float
    viscous_friction: float
    leakage_coefficient: float
    valve_rated_flow: float
    valve_rated_pressure_drop: float
    valve_cd: float
    valve_bandwidth: float
    kp: float
    ki: float
    kd: float
    derivative_time_constant: float
    command: Command
    operating_velocity: float | None = None

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("piston_area", "m^2", "area", "Piston (annulus) area of the double-ended actuator"),
        Param("rod_mass", "kg", "mass", "Moving mass of piston and rod; seed Table 2.1"),
        Param("stroke", "m", "length", "Total stroke; seed Table 2.1 (167.6 mm)"),
        Param("dead_volume", "m^3", "volume", "Oil volume per chamber beyond the swept volume "
              "(ports, manifold, hose to the valve)", default="0 m^3", inclusive=True),
        Param("viscous_friction", "N*s/m", "dimensionless", "Viscous friction coefficient b",
              default="0 N*s/m", inclusive=True),
        Param("leakage_coefficient", "m^3/(s*Pa)", "dimensionless",
              "Internal leakage across the piston C_l", default="0 m^3/(s*Pa)", inclusive=True),
        Param("valve_rated_flow", "m^3/s", "flow", "Servovalve rated flow Q_r; seed Table 2.1"),
        Param("valve_rated_pressure_drop", "Pa", "pressure",
              "Total valve drop at rated flow dP_r (both lands)"),
        Param("valve_cd", "", "dimensionless", "Discharge coefficient of the valve lands",
              default=0.6, maximum=1.0),
        Param("valve_bandwidth", "Hz", "frequency",
              "First-order spool bandwidth (0: static valve, as in the seed)", default="0 Hz",
              inclusive=True),
        Param("kp", "1/m", "dimensionless", "Position P gain: spool fraction per metre of error"),
        Param("ki", "1/(m*s)", "dimensionless", "Position I gain", default="0 1/(m*s)",
              inclusive=True),
        Param("kd", "s/m", "dimensionless", "Position D gain", default="0 s/m", inclusive=True),
        Param("derivative_time_constant", "s", "time", "Filter time constant of the D term",
              default="1 ms"),
    )
    OPV: ClassVar[Param] = Param("operating_velocity", "m/s", "dimensionless",
                                 "Velocity to linearise the valve at (default: mean |v| of the "
                                 "command)", inclusive=True)

    @classmethod
    def from_table(cls, name: str, table: Mapping[str, object], path: str,
                   base_dir: Path | None = None) -> Loadframe:
        """Build from a lab file's ``[[loadframe]]`` table (keys ``node``, ``command``, PARAMS)."""
        core = {k: v for k, v in table.items() if k not in ("command", "operating_velocity")}
        vals = parse_params(cls.PARAMS, core, path, extra_keys=("name", "node"))
        node = table.get("node")
        if not isinstance(node, str) or not node:
            raise LabError(f"{path}.node", f"got {node!r}; expected the supply node it draws from.")
        command = command_from_table(table.get("command"), f"{path}.command", base_dir)
        opv = cls.OPV.parse(table["operating_velocity"], path) if "operating_velocity" in table else None
        lf = cls(name=name, ports=(node,), command=command, operating_velocity=opv, **vals)
        lf.check_command(path)
        return lf

    def check_command(self, path: str) -> None:
        """Refuse a command the actuator cannot make (beyond half the stroke from mid-stroke)."""
        reach = self.command.reach()
        if reach > self.stroke / 2 * (1 + 1e-9):
            raise LabError(f"{path}.command", f"it reaches {reach * 1e3:.4g} mm from mid-stroke, beyond "
                           f"half the stroke ({self.stroke / 2 * 1e3:.4g} mm).")

    @property
    def total_volume(self) -> float:
        """V_t = A stroke + 2 V_dead [m^3] (both chambers at mid-stroke)."""
        return self.piston_area * self.stroke + 2.0 * self.dead_volume

    def hydraulic_frequency(self, beta: float) -> float:
        """Undamped hydraulic natural frequency sqrt(4 beta A^2 / (V_t m)) / 2 pi [Hz]."""
        a = self.piston_area
        return math.sqrt(4 * beta * a * a / (self.total_volume * self.rod_mass)) / (2 * math.pi)

    def v0(self) -> float:
        """Operating velocity for the valve linearisation [m/s]."""
        return self.operating_velocity if self.operating_velocity is not None else self.command.mean_abs_velocity()

    def mean_supply_flow(self) -> float:
        """Mean flow drawn from the supply, A |v0| [m^3/s] (operating point of upstream parts)."""
        return self.piston_area * abs(self.v0())

    def coefficients(self, ctx: LinearContext) -> tuple[float, float, float]:
        """(Kq, Kc, Kps) at the supply node's operating pressure."""
        ps = ctx.pressure.get(self.ports[0])
        if ps is None:
            raise LabError(f"loadframe.{self.name}.node", "has no operating pressure.")
        return valve_coefficients(self.valve_rated_flow, self.valve_rated_pressure_drop,
                                  ps - ctx.tank_pressure, self.mean_supply_flow())

    @property
    def k_land(self) -> float:
        """Land coefficient Q_r / sqrt(dP_r/2) [m^3/s/Pa^0.5]."""
        return self.valve_rated_flow / math.sqrt(self.valve_rated_pressure_drop / 2.0)

    def operating_state(self, ps: float, pt: float) -> dict[str, float]:
        """Steady state of the moving actuator at v0: chamber pressures, spool, land coefficients.

        Friction needs ``P_L0 = b v0 / A``; equal land drops give ``P_A0 = (ps + pt + P_L0)/2``.
        """
        v0 = abs(self.v0())
        a = self.piston_area
        pl0 = self.viscous_friction * v0 / a
        pa0 = 0.5 * (ps + pt + pl0)
        pb0 = 0.5 * (ps + pt - pl0)
        dp0 = ps - pa0
        if dp0 <= 0:
            raise LabError(f"loadframe.{self.name}", "the supply pressure cannot move the piston "
                           "at its operating velocity (friction exceeds the supply).")
        kq = self.k_land * math.sqrt(dp0)
        q0 = a * v0
        return {"pa": pa0, "pb": pb0, "u": q0 / kq, "kq": kq, "kl": q0 / (2.0 * dp0), "q0": q0}

    def _plant(self, ctx: LinearContext) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Linearised valve + actuator, states [x, v, pA, pB(, spool)].

        Returns (A, B_u, B_ps): spool-fraction and supply-pressure input columns.
        """
        ps = ctx.pressure[self.ports[0]]
        op = self.operating_state(ps, ctx.tank_pressure)
        kq, kl = op["kq"], op["kl"]
        a, m, b = self.piston_area, self.rod_mass, self.viscous_friction
        beta = ctx.fluid.bulk_modulus
        v_half = self.dead_volume + a * self.stroke / 2.0
        c = v_half / beta
        cl = self.leakage_coefficient
        static = self.valve_bandwidth == 0
        n = 4 if static else 5
        A = np.zeros((n, n))
        A[0, 1] = 1.0
        A[1, 1] = -b / m
        A[1, 2] = a / m
        A[1, 3] = -a / m
        # c dpA = kq u + kl (ps - pA) - a v - cl (pA - pB)
        A[2, 1] = -a / c
        A[2, 2] = -(kl + cl) / c
        A[2, 3] = cl / c
        # c dpB = a v - (kq u + kl pB) + cl (pA - pB)
        A[3, 1] = a / c
        A[3, 2] = cl / c
        A[3, 3] = -(kl + cl) / c
        bu = np.zeros(n)
        bps = np.zeros(n)
        bps[2] = kl / c
        if static:
            bu[2] = kq / c
            bu[3] = -kq / c
        else:
            wv = 2 * math.pi * self.valve_bandwidth
            A[2, 4] = kq / c
            A[3, 4] = -kq / c
            A[4, 4] = -wv
            bu[4] = wv
        return A, bu, bps

    def plant_state_space(self, ctx: LinearContext) -> tuple[np.ndarray, ...]:
        """Open position loop plant: spool command u -> position x, supply pressure held.

        Returns (A, B, C, D) with one input (u) and one output (x).
        """
        A, bu, _ = self._plant(ctx)
        C = np.zeros((1, A.shape[0]))
        C[0, 0] = 1.0
        return A, bu[:, None], C, np.zeros((1, 1))

    def pid(self) -> tuple[np.ndarray, ...]:
        """(A, B, C, D) of the position controller from error [m] to spool fraction."""
        return pid_state_space(self.kp, self.ki, self.kd, self.derivative_time_constant)

    def linear(self, ctx: LinearContext) -> LinearPort:
        """Closed position loop; inputs [p_s, command], outputs [q_s, flow, position, error, spool].

        The supply flow is the P->A land's: ``q_s = kq u + kl (p_s - p_A)``.
        """
        Ap, bu, bps = self._plant(ctx)
        op = self.operating_state(ctx.pressure[self.ports[0]], ctx.tank_pressure)
        kq, kl = op["kq"], op["kl"]
        ac, bc, cc, dc = self.pid()
        npl, nc = Ap.shape[0], ac.shape[0]
        n = npl + nc
        static = self.valve_bandwidth == 0
        A = np.zeros((n, n))
        A[:npl, :npl] = Ap
        A[npl:, npl:] = ac
        A[npl:, 0] = -bc[:, 0]            # controller integrates e = r - x
        B = np.zeros((n, 2))
        B[:npl, 0] = bps
        B[npl:, 1] = bc[:, 0]
        # spool command u_c = cc z + dc (r - x) enters the plant through bu
        A[:npl, npl:] += np.outer(bu, cc[0])
        A[:npl, 0] += -bu * dc[0, 0]
        B[:npl, 1] += bu * dc[0, 0]
        spool_c = np.zeros(n)
        spool_d = np.zeros(2)
        if static:
            spool_c[npl:] = cc[0]
            spool_c[0] = -dc[0, 0]
            spool_d[1] = dc[0, 0]
        else:
            spool_c[4] = 1.0
        C = np.zeros((5, n))
        D = np.zeros((5, 2))
        C[0] = kq * spool_c
        C[0, 2] += -kl
        D[0] = kq * spool_d
        D[0, 0] += kl
        C[1], D[1] = C[0], D[0]
        C[2, 0] = 1.0                     # position
        C[3, 0] = -1.0                    # error = r - x
        D[3, 1] = 1.0
        C[4] = spool_c
        D[4] = spool_d
        states = ("x", "v", "pA", "pB") + (() if static else ("spool",)) + ("integral", "derivative")[:nc]
        return LinearPort(A, B, C, D, 1, np.zeros(1), ("command",),
                          ("flow", "position", "error", "spool"), states)
