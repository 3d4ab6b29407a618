"""Fixed-displacement pump driven at constant speed: a flow source with internal leakage.

Nonlinear and linear alike (the law is linear in pressure)::

    Q_out = Q_d - G_leak P_out        [m^3/s]

``Q_d`` is the geometric delivery (displacement x shaft speed); ``G_leak`` is the laminar
internal leakage from the outlet back to the case (Merritt, *Hydraulic Control Systems*, 1967,
section 5.2: pump leakage flows are laminar, proportional to the pressure across them).  The
pressure is set by what the pump feeds: relief valves, orifices, loads.

Linear: an output admittance ``G_leak`` at the outlet; the exogenous output ``flow`` is the
delivered flow ``-G_leak p`` (its small-signal part).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from linhydro.components.base import LinearContext, NonlinearContext, NonlinearForm, columns
from linhydro.components.pump_ripple import RIPPLE_PARAMS, check_ripple, ripple_factor
from linhydro.errors import LabError
from linhydro.linear import LinearPort
from linhydro.params import Param, parse_params

__all__ = ["FixedPump", "fixed_pump_flow", "fixed_pump_rates"]

#: the nonlinear parameter row (:func:`fixed_pump_rates`)
COLUMNS = ("displacement_flow", "leak_coefficient", "ripple", "ripple_frequency", "ripple_phase")
COL = columns("fixed_pump", COLUMNS)


def fixed_pump_flow(p_out: float, q_d: float, g_leak: float) -> float:
    """Delivered flow Q_d - G_leak p_out [m^3/s] at outlet pressure p_out [Pa]."""
    return q_d - g_leak * p_out


def fixed_pump_rates(t, p, nodes, y, s, dy, qin, cap, aux, a, fluid, tab_t, tab_v):  # noqa: ARG001
    """The fixed pump's delivery ``Q_d (1 + a sin(2 pi f t + phi)) - G_leak P`` into its node (no states)."""
    rf = ripple_factor(t, p[COL.ripple], p[COL.ripple_frequency], p[COL.ripple_phase])
    q = fixed_pump_flow(y[nodes[0]], p[COL.displacement_flow] * rf, p[COL.leak_coefficient])
    qin[nodes[0]] += q
    aux[a] = q


@dataclass(frozen=True)
class FixedPump:
    """A fixed-displacement pump at its outlet node (``[hpu] kind = "fixed"``)."""

    name: str
    ports: tuple[str]
    displacement_flow: float
    leak_coefficient: float
    operating_pressure: float
    flow_ripple: float = 0.0
    ripple_frequency: float = 0.0
    ripple_phase: float = 0.0

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("displacement_flow", "m^3/s", "flow", "Geometric delivery: displacement times shaft speed"),
        Param("leak_coefficient", "m^3/(s*Pa)", "dimensionless",
              "Internal leakage per outlet pressure (laminar); e.g. '0.01 l/min/bar'",
              default="0 m^3/(s*Pa)", inclusive=True),
        Param("operating_pressure", "Pa", "pressure",
              "Typical outlet pressure: the pressure scale of the simulation and the first guess of "
              "the steady state (the pressure itself is set by the circuit)"),
        *RIPPLE_PARAMS,
    )

    # the interface the PID pump offers, for code that reads any pump
    kp: ClassVar[float] = 0.0
    ki: ClassVar[float] = 0.0
    kd: ClassVar[float] = 0.0
    leakage: ClassVar[float] = 0.0
    response_time: ClassVar[float] = 0.0
    compensator_delay: ClassVar[float] = 0.0
    max_flow_rate: ClassVar[float] = 0.0

    @classmethod
    def from_table(cls, table: Mapping[str, object], path: str = "hpu") -> FixedPump:
        """Build from the lab file's ``[hpu]`` table with ``kind = "fixed"``."""
        vals = parse_params(cls.PARAMS, table, path, extra_keys=("node", "name", "kind"))
        check_ripple(vals, path)
        node = table.get("node", "hpu")
        if not isinstance(node, str) or not node:
            raise LabError(f"{path}.node", f"got {node!r}; expected the name of the outlet node.")
        return cls(name=str(table.get("name", "hpu")), ports=(node,), **vals)

    @property
    def set_pressure(self) -> float:
        """The pressure scale (``operating_pressure``); a fixed pump has no set point."""
        return self.operating_pressure

    @property
    def max_flow(self) -> float:
        """The largest flow it delivers: Q_d."""
        return self.displacement_flow

    @property
    def leak_conductance(self) -> float:
        """G_leak [m^3/(s Pa)]."""
        return self.leak_coefficient

    def flow(self, p_out: float) -> float:
        """Delivered flow at outlet pressure ``p_out`` [m^3/s]."""
        return fixed_pump_flow(p_out, self.displacement_flow, self.leak_coefficient)

    def nonlinear(self, ctx: NonlinearContext) -> NonlinearForm:
        """Its row and delivered-flow output for :func:`fixed_pump_rates`."""
        row = (self.displacement_flow, self.leak_coefficient, self.flow_ripple, self.ripple_frequency,
               self.ripple_phase)
        return NonlinearForm(self.ports, row, outputs=("flow",))

    def linear(self, ctx: LinearContext) -> LinearPort:
        """Admittance G_leak at the outlet; exogenous output ``flow`` = -G_leak p."""
        g = self.leak_coefficient
        return LinearPort(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((2, 0)), np.array([[g], [-g]]), 1,
                          np.zeros(1), (), ("flow",))
