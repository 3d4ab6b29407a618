"""Gas-charged (bladder) accumulator.

Nonlinear (seed Eqs. 2.2.8, 2.2.9, 3.2.1): polytropic gas ``P V_gas^n = P_pre V_T^n`` with the
bladder fully extended (no oil, ``V_gas = V_T``) at or below the precharge; oil volume
``V_F = V_T - V_gas``, ``dV_F/dt = Q_in``; a minimum gas volume keeps P finite.

Linear (small-signal) capacitance at a steady pressure P > P_pre::

    C = -dV_gas/dP + V_F/beta = V_gas / (n P) + (V_T - V_gas)/beta,   V_gas = V_T (P_pre / P)^(1/n)

Below the precharge the accumulator holds no oil and only the oil in its port is compliant:
``C = V_port / beta``.  The seed (Eq. 3.2.4) instead used ``C = V_T / beta`` -- the accumulator's
volume treated as oil -- which understates a gas-charged accumulator's compliance by a factor
``beta (P_pre/P)^(1/n) / (n P)`` (about 19 for the seed's 1000/3000 psi, n = 1.4, beta = 1.2 GPa).
It is kept as the named alternative :func:`capacitance_seed` so the seed's Table 3.3 can be
reproduced.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from linhydro.components.base import FLUID, LinearContext, NonlinearContext, NonlinearForm, columns
from linhydro.errors import LabError
from linhydro.fluid import entrained_air_excess
from linhydro.linear import LinearPort
from linhydro.params import Param, parse_params
from linhydro.units import dual

__all__ = [
    "Accumulator",
    "gas_volume",
    "capacitance_gas",
    "capacitance_seed",
    "initial_oil_volume",
    "gas_pressure",
    "gas_capacitance",
    "accumulator_rates",
]

#: the nonlinear parameter row (:func:`accumulator_rates`)
COLUMNS = ("volume", "precharge", "polytropic_exponent", "min_gas_volume")
COL = columns("accumulator", COLUMNS)


def gas_volume(p: float, v_total: float, p_pre: float, n: float) -> float:
    """Gas volume at pressure p: V_T (P_pre/p)^(1/n) above precharge, V_T below (Eq. 2.2.8)."""
    if p <= p_pre:
        return v_total
    return v_total * (p_pre / p) ** (1.0 / n)


def initial_oil_volume(p: float, v_total: float, p_pre: float, n: float) -> float:
    """Oil volume at pressure p, seed Eq. 3.2.1: V_T (p^(1/n) - P_pre^(1/n)) / p^(1/n)."""
    return v_total - gas_volume(p, v_total, p_pre, n)


def gas_pressure(v_oil: np.ndarray | float, v_total: float, p_pre: float, n: float,
                 v_gas_min: float) -> np.ndarray | float:
    """Gas (= oil) pressure for an oil volume: P_pre (V_T / max(V_T - V_F, V_min))^n.

    For ``v_oil <= 0`` the bladder rests on its seat and the gas is at precharge; the oil side
    pressure is then set by the rest of the circuit, not by the gas (the caller handles that).
    """
    v_gas = np.maximum(v_total - np.maximum(v_oil, 0.0), v_gas_min)
    return p_pre * (v_total / v_gas) ** n


def gas_capacitance(p: float, v_total: float, p_pre: float, n: float, v_gas_min: float,
                    kappa: float) -> float:
    """Capacitance [m^3/Pa] of the gas and the oil it holds, both models' law (Eqs. 2.2.8-2.2.9).

    ``-dV_gas/dP + V_F kappa = V_gas/(n P) + (V_T - V_gas) kappa`` above the precharge, with
    ``V_gas = V_T (P_pre/P)^(1/n)`` and ``kappa`` the oil's compressibility; 0 at or below it (the
    bladder rests on its seat, empty of oil).  Once the gas is compressed to its least volume
    ``v_gas_min`` (the bladder's dead volume) only the oil ``(V_T - V_min) kappa`` gives.
    """
    if p <= p_pre:
        return 0.0
    vg = v_total * (p_pre / p) ** (1.0 / n)
    if vg > v_gas_min:
        return vg / (n * p) + (v_total - vg) * kappa
    return (v_total - v_gas_min) * kappa


def accumulator_rates(t, p, nodes, y, s, dy, qin, cap, aux, a, fluid, tab_t, tab_v):  # noqa: ARG001
    """The accumulator's gas law as a compliance at its node (:func:`gas_capacitance`), the oil
    it holds at the node's pressure (with its entrained air, :func:`linhydro.fluid.entrained_air_excess`)."""
    n = nodes[0]
    pk = y[n]
    beta = fluid[FLUID.bulk_modulus]
    kappa = 1.0 / beta + entrained_air_excess(pk, beta, fluid[FLUID.entrained_air], fluid[FLUID.entrained_air_exponent])
    cap[n] += gas_capacitance(pk, p[COL.volume], p[COL.precharge], p[COL.polytropic_exponent],
                              p[COL.min_gas_volume], kappa)


def capacitance_gas(p: float, v_total: float, p_pre: float, n: float,
                    v_port: float, beta: float) -> float:
    """Small-signal capacitance [m^3/Pa] of a gas-charged accumulator at pressure p.

    ``V_gas/(n p) + (V_F + V_port)/beta`` above precharge (the gas, and the oil it holds,
    ``V_F = V_T - V_gas``: :func:`gas_capacitance`); ``V_port/beta`` at or below it.
    """
    return gas_capacitance(p, v_total, p_pre, n, 0.0, 1.0 / beta) + v_port / beta


def capacitance_seed(v_total: float, beta: float) -> float:
    """The seed's hydraulic capacitance C = V/beta (Eq. 3.2.4): the volume treated as oil."""
    return v_total / beta


@dataclass(frozen=True)
class Accumulator:
    """A gas-charged accumulator at one node."""

    name: str
    ports: tuple[str]
    volume: float
    precharge: float
    polytropic_exponent: float
    min_gas_fraction: float
    port_volume: float
    side: str = "pressure"

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("volume", "m^3", "volume", "Total (gas) volume V_T; seed Eq. 2.2.8"),
        Param("precharge", "Pa", "pressure", "Gas precharge pressure P_pre"),
        Param("polytropic_exponent", "", "dimensionless",
              "Polytropic exponent n (1 isothermal, 1.4 adiabatic nitrogen)", default=1.4,
              minimum=1.0, inclusive=True, maximum=1.7),
        Param("min_gas_fraction", "", "dimensionless",
              "Minimum gas volume as a fraction of V_T (bladder dead volume)", default=0.02,
              maximum=0.5),
        Param("port_volume", "m^3", "volume", "Oil volume in the accumulator's port and fitting",
              default="0 m^3", inclusive=True),
    )

    @classmethod
    def from_table(cls, name: str, table: Mapping[str, object], path: str) -> Accumulator:
        """Build from a lab file's ``[[accumulator]]`` table (keys ``node``, ``side``, PARAMS)."""
        vals = parse_params(cls.PARAMS, table, path, extra_keys=("name", "node", "side"))
        node = table.get("node")
        if not isinstance(node, str) or not node:
            raise LabError(f"{path}.node", f"got {node!r}; expected the name of the node it sits on.")
        side = table.get("side", "pressure")
        if side not in ("pressure", "return"):
            raise LabError(f"{path}.side", f"got {side!r}; expected \"pressure\" or \"return\".")
        return cls(name=name, ports=(node,), side=side, **vals)

    def capacitance(self, ctx: LinearContext) -> float:
        """Capacitance at the node's operating pressure (seed convention if ctx asks)."""
        if ctx.seed_capacitance:
            return capacitance_seed(self.volume, ctx.fluid.bulk_modulus)
        p = ctx.pressure.get(self.ports[0], ctx.tank_pressure)
        return capacitance_gas(p, self.volume, self.precharge, self.polytropic_exponent,
                               self.port_volume, ctx.fluid.bulk_modulus_at(p))

    #: every key of its table with a declared default (what ``analyze`` lists when left out)
    TABLE_PARAMS: ClassVar[tuple[Param, ...]] = (*PARAMS, Param("side", "", "", "", default="pressure"))

    def report_texts(self) -> list[tuple[str, str, str]]:
        """(parameter, description, text) rows of the report's table before its parameters."""
        return [("node", "Node it sits on, and which side", f"{self.ports[0]}, {self.side} side")]

    def analysis_row(self, net: Any) -> dict[str, Any] | None:
        """Its row of ``analyze``'s components (a return-side accumulator has none): its pressure
        and both capacitances, the gas law's and the seed's V/beta."""
        if self.side != "pressure":
            return None
        ctx = net.ctx
        return {"name": self.name, "type": "accumulator", "node": self.ports[0], "volume": self.volume,
                "precharge": self.precharge, "n": self.polytropic_exponent, "pressure": ctx.pressure[self.ports[0]],
                "capacitance": self.capacitance(ctx),
                "capacitance_seed": capacitance_seed(self.volume, ctx.fluid.bulk_modulus)}

    @staticmethod
    def analysis_line(c: Mapping[str, Any]) -> str:
        """Its :meth:`analysis_row` as a line of ``analyze``'s text."""
        return (f"  accumulator {c['name']:<7} {dual(c['volume'], 'volume', 3)} "
                f"pre {dual(c['precharge'], 'pressure', 4)} at {dual(c['pressure'], 'pressure', 4)}: "
                f"C {c['capacitance']:.3g} m^3/Pa (seed V/beta {c['capacitance_seed']:.3g})")

    def nonlinear(self, ctx: NonlinearContext) -> NonlinearForm:
        """Its row for :func:`accumulator_rates`; its port's oil a volume at its node."""
        row = (self.volume, self.precharge, self.polytropic_exponent, self.min_gas_fraction * self.volume)
        v = self.port_volume
        return NonlinearForm(self.ports, row, volumes=((self.ports[0], v, v / ctx.fluid.bulk_modulus),))

    def linear(self, ctx: LinearContext) -> LinearPort:
        """A pure capacitance at its port."""
        return LinearPort(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1)), 1,
                          np.array([self.capacitance(ctx)]))
