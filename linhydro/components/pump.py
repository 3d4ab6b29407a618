"""Pressure-compensated pump as a PID-controlled flow source (seed section 2.2.2.1, Table 2.2).

Nonlinear: ``Q_pump = clip(Kp e + Ki int(e) + Kd de/dt, 0, Q_max)`` with ``e = P_set - P_out``; a
laminar case leakage ``Q_leak = G_leak P_out`` with ``G_leak = Q_leak,rated / P_set`` (the seed's
0.5 gpm at the set pressure).

Anti-wind-up (back-calculation, Astrom & Hagglund, *PID Controllers*, 1995, section 3.5): while the
output is clipped the integral term ``I = Ki z`` is pulled back into ``[0, Q_max]`` with the
tracking time constant ``T_t`` (``anti_windup_time``), ``dz/dt = e + (clip(I) - I) / (Ki T_t)``.
``T_t = 0`` switches it off: the integrator then winds up while the pump runs at its limit, as a
Simulink/Simscape PID block does by default -- the seed's model (see ``seed_simscape_baseline``).

Compensator dynamics (optional): the delivered flow ``q`` follows the PID's clipped command ``q_c``
through the swashplate's first-order lag ``T_r`` (``response_time``), its stroking rate limited to
``R = Q_max / T_s`` (``stroke_time``, the time to swing from zero to full flow)::

    dq/dt = R tanh((q_c - q) / (T_r R))        (-> (q_c - q) / T_r for small steps)

the smooth rate limiter of a first-order lag.  A dead time ``T_d`` (``compensator_delay``: the
pilot stage, the sensing line) before it is the first-order Pade approximant in both models,
``e^(-s T_d) ~ (1 - s T_d/2) / (1 + s T_d/2)`` (one state ``w``: ``(T_d/2) dw/dt = q_c - w``,
delayed command ``2 w - q_c``, clipped to ``[0, Q_max]`` in the nonlinear model); its phase lag
is within 1 degree of the true delay's up to ``f T_d = 0.09`` (phase ``-2 atan(w T_d/2)`` against
``-w T_d``: the error is ``(w T_d)^3 / 12``).  It needs the lag: the approximant's gain is -1 at
high frequency, and in front of an instant proportional gain it would make the pump a negative
admittance for every line mode.  Pump catalogues quote such on-stroke times
(typically 30-100 ms; e.g. Manring, *Hydraulic Control Systems*, 2005, ch. 8 on the
pressure-compensated pump).  ``T_r = 0`` (the default, the seed's flow source) delivers ``q_c`` at once.

Linear (unsaturated, about P_out = P_set): the pump is an output admittance at its node,
``q_into_pump(s) = (PID(s) P(s) / (T_r s + 1) + G_leak) p(s)`` -- a rising pressure makes it deliver
less; ``P(s)`` the delay's Pade approximant (1 without one).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from linhydro.components.base import LinearContext, NonlinearContext, NonlinearForm, columns
from linhydro.components.control import pid_law
from linhydro.components.pump_ripple import RIPPLE_PARAMS, check_ripple, ripple_factor
from linhydro.errors import LabError
from linhydro.linear import LinearPort, pid_state_space
from linhydro.params import Param, parse_params

__all__ = ["Pump", "pump_rates"]

#: the nonlinear parameter row (:func:`pump_rates`)
COLUMNS = ("set_pressure", "max_flow", "leak_conductance", "kp", "ki", "kd", "tau_d", "tracking_time",
           "response_time", "max_flow_rate", "ripple", "ripple_frequency", "ripple_phase", "delay")
COL = columns("pump", COLUMNS)
#: its states: the PID's integral and derivative filter, the delay's Pade state, the delivered flow
STATES = ("integral", "derivative", "delay", "response")


def pump_rates(t, p, nodes, y, s, dy, qin, cap, aux, a, fluid, tab_t, tab_v):  # noqa: ARG001 - the kernel's signature
    """Nonlinear rates of the pressure-compensated pump (module docstring), compiled into the kernel.

    ``q_c = sat(PID(P_set - P))`` into ``[0, Q_max]`` (anti-wind-up on the whole output,
    :func:`linhydro.components.control.pid_law`); the delay's Pade state ``w``,
    ``(T_d/2) dw/dt = q_c - w`` and delayed command ``sat(2 w - q_c)``; the swashplate's lag
    ``dq/dt = R tanh((q_c - q)/(T_r R))``; delivery ``q (1 + a sin(2 pi f t + phi))`` less the case
    leakage ``G_leak P`` into the outlet node.  Unused states decay to 0.
    """
    pn = nodes[0]
    e = p[COL.set_pressure] - y[pn]
    qmax = p[COL.max_flow]
    qp, dz, dd = pid_law(e, y[s], y[s + 1], p[COL.kp], p[COL.ki], p[COL.kd], p[COL.tau_d], 0.0, qmax,
                         p[COL.tracking_time], False)
    dy[s] = dz
    dy[s + 1] = dd
    td = p[COL.delay]
    if td > 0.0:
        dy[s + 2] = (qp - y[s + 2]) * 2.0 / td
        qp = min(max(2.0 * y[s + 2] - qp, 0.0), qmax)
    else:
        dy[s + 2] = -y[s + 2]
    tr = p[COL.response_time]
    if tr > 0.0:
        dq = (qp - y[s + 3]) / tr
        rate = p[COL.max_flow_rate]
        if rate > 0.0:
            dq = rate * math.tanh(dq / rate)
        dy[s + 3] = dq
        qp = y[s + 3]
    else:
        dy[s + 3] = -y[s + 3]
    qp *= ripple_factor(t, p[COL.ripple], p[COL.ripple_frequency], p[COL.ripple_phase])
    qin[pn] += qp - p[COL.leak_conductance] * y[pn]
    aux[a] = qp


@dataclass(frozen=True)
class Pump:
    """The HPU: a PID-controlled, flow-limited source at its outlet node."""

    name: str
    ports: tuple[str]
    set_pressure: float
    max_flow: float
    leakage: float
    kp: float
    ki: float
    kd: float
    derivative_time_constant: float
    anti_windup_time: float = 0.01
    response_time: float = 0.0
    stroke_time: float = 0.0
    compensator_delay: float = 0.0
    flow_ripple: float = 0.0
    ripple_frequency: float = 0.0
    ripple_phase: float = 0.0

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("set_pressure", "Pa", "pressure", "Compensator set (operating) pressure"),
        Param("max_flow", "m^3/s", "flow", "Maximum pump flow"),
        Param("leakage", "m^3/s", "flow", "Case leakage at the set pressure (laminar, prop. to P)",
              default="0 m^3/s", inclusive=True),
        Param("kp", "m^3/(s*Pa)", "dimensionless", "Proportional gain, flow per pressure error; "
              "seed Table 2.2", inclusive=True),
        Param("ki", "m^3/(s^2*Pa)", "dimensionless", "Integral gain; seed Table 2.2", inclusive=True),
        Param("kd", "m^3/Pa", "dimensionless", "Derivative gain; seed Table 2.2",
              default="0 m^3/Pa", inclusive=True),
        Param("derivative_time_constant", "s", "time", "Filter time constant of the D term",
              default="1 ms"),
        Param("anti_windup_time", "s", "time", "Tracking time constant of the integrator's anti-wind-up "
              "(back-calculation); 0 s for none, the integrator winding up at the flow limit as in "
              "Simulink's PID block", default="10 ms", inclusive=True),
        Param("response_time", "s", "time", "Time constant of the compensator's first-order response (the "
              "swashplate's lag); 0 s: the flow follows the PID at once", default="0 s", inclusive=True),
        Param("stroke_time", "s", "time", "Fastest swing from zero to full flow (stroking-rate limit "
              "Q_max / stroke_time); 0 s: no limit", default="0 s", inclusive=True),
        Param("compensator_delay", "s", "time", "Dead time between the pressure error and the compensator's "
              "command (pilot stage, sensing line), as a first-order Pade approximant in both models; 0 s: none",
              default="0 s", inclusive=True, maximum=1.0),
        *RIPPLE_PARAMS,
    )

    @classmethod
    def from_table(cls, table: Mapping[str, object], path: str = "hpu") -> Pump:
        """Build from the lab file's ``[hpu]`` table (key ``node`` names the outlet node)."""
        vals = parse_params(cls.PARAMS, table, path, extra_keys=("node", "name"))
        node = table.get("node", "hpu")
        if not isinstance(node, str) or not node:
            raise LabError(f"{path}.node", f"got {node!r}; expected the name of the outlet node.")
        if vals["kp"] == 0 and vals["ki"] == 0:
            raise LabError(f"{path}.kp", "kp and ki are both zero; the pump would not regulate pressure.")
        if vals["stroke_time"] > 0 and vals["response_time"] == 0:
            raise LabError(f"{path}.stroke_time", "a stroking-rate limit acts on the compensator's response: give "
                           "hpu.response_time (> 0 s) too.")
        if vals["compensator_delay"] > 0 and vals["response_time"] == 0:
            # a dead time in front of an instant P-gain: its Pade approximant's gain is -1 at high
            # frequency, a negative admittance that drives every line mode unstable
            raise LabError(f"{path}.compensator_delay", "a dead time delays the compensator's response: give "
                           "hpu.response_time (> 0 s) too (no swashplate follows its command at once).")
        check_ripple(vals, path)
        return cls(name=str(table.get("name", "hpu")), ports=(node,), **vals)

    @property
    def leak_conductance(self) -> float:
        """G_leak = Q_leak / P_set [m^3/(s Pa)]."""
        return self.leakage / self.set_pressure

    def pid(self) -> tuple[np.ndarray, ...]:
        """(A, B, C, D) of the compensator from pressure error to flow."""
        return pid_state_space(self.kp, self.ki, self.kd, self.derivative_time_constant)

    @property
    def max_flow_rate(self) -> float:
        """Stroking-rate limit R = Q_max / stroke_time [m^3/s^2]; 0 for none."""
        return self.max_flow / self.stroke_time if self.stroke_time > 0 else 0.0

    def compensator(self) -> tuple[np.ndarray, ...]:
        """(A, B, C, D) from pressure error to commanded flow: the PID, then the delay's Pade approximant."""
        a, b, c, d = self.pid()
        if self.compensator_delay == 0:
            return a, b, c, d
        # w' = (q_c - w) / h with q_c = c x + d e, h = T_d/2; the delayed command 2 w - q_c
        h = self.compensator_delay / 2.0
        n = a.shape[0]
        A = np.zeros((n + 1, n + 1))
        A[:n, :n] = a
        A[n, :n] = c[0] / h
        A[n, n] = -1.0 / h
        B = np.vstack([b, [[d[0, 0] / h]]])
        C = np.hstack([-c, [[2.0]]])
        return A, B, C, -d

    def compensator_response(self, s: np.ndarray) -> np.ndarray:
        """Flow per pressure error PID(s) P(s) / (T_r s + 1) at each complex frequency ``s`` [m^3/(s Pa)]."""
        a, b, c, d = self.compensator()
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        eye = np.eye(a.shape[0])
        h = np.array([(c @ np.linalg.solve(sk * eye - a, b))[0, 0] + d[0, 0] if a.size else d[0, 0] for sk in s])
        return h / (self.response_time * s + 1.0)

    @property
    def tracking_time(self) -> float:
        """The anti-wind-up's tracking time constant [s]; ``math.inf`` (none) where it is set to 0."""
        return self.anti_windup_time if self.anti_windup_time > 0.0 else math.inf

    def nonlinear(self, ctx: NonlinearContext) -> NonlinearForm:
        """Its row, states and delivered-flow output for :func:`pump_rates`."""
        vals = {"set_pressure": self.set_pressure, "max_flow": self.max_flow,
                "leak_conductance": self.leak_conductance, "kp": self.kp, "ki": self.ki, "kd": self.kd,
                "tau_d": self.derivative_time_constant, "tracking_time": self.tracking_time,
                "response_time": self.response_time, "max_flow_rate": self.max_flow_rate,
                "ripple": self.flow_ripple, "ripple_frequency": self.ripple_frequency,
                "ripple_phase": self.ripple_phase, "delay": self.compensator_delay}
        q = self.max_flow
        return NonlinearForm(self.ports, tuple(vals[c] for c in COLUMNS), STATES,
                             (q / max(self.ki, 1e-30), q, q, q), ("flow",))

    def nonlinear_initial(self, form: NonlinearForm, pressure: Mapping[str, float], flow: float
                          ) -> tuple[float, ...]:
        """At rest at the set pressure: the integral, the delay and the lag delivering the leakage."""
        q = self.leakage
        return (q / self.ki if self.ki else 0.0, 0.0, q if self.compensator_delay > 0 else 0.0,
                q if self.response_time > 0 else 0.0)

    def linear(self, ctx: LinearContext) -> LinearPort:
        """Admittance PID(s)P(s)/(T_r s + 1) + G_leak at the outlet; exogenous output ``flow`` (delivery)."""
        a, b, c, d = self.compensator()
        n = a.shape[0]
        names = ("integral", "derivative")[:self.pid()[0].shape[0]] + (("delay",) if self.compensator_delay else ())
        g = self.leak_conductance
        if self.response_time == 0:
            C = np.vstack([c, -c])
            D = np.array([[d[0, 0] + g], [-d[0, 0]]])
            return LinearPort(a, b, C, D, 1, np.zeros(1), (), ("flow",), names)
        # the lag's state w: T_r dw/dt = (c x + d p) - w; flow into the pump w + G p, delivery -w
        tr = self.response_time
        A = np.zeros((n + 1, n + 1))
        A[:n, :n] = a
        A[n, :n] = c[0] / tr
        A[n, n] = -1.0 / tr
        B = np.vstack([b, [[d[0, 0] / tr]]])
        C = np.zeros((2, n + 1))
        C[0, n], C[1, n] = 1.0, -1.0
        D = np.array([[g], [0.0]])
        return LinearPort(A, B, C, D, 1, np.zeros(1), (), ("flow",), (*names, "response"))
