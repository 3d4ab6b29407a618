"""Check (non-return) valve: shut below its cracking pressure, opening smoothly to full flow.

A spring-loaded poppet or ball lifts off its seat when the drop across it exceeds the cracking
pressure ``p_c`` and reaches full lift a stated rise ``dp_x`` above it -- the data sheet's "full
flow at cracking + X" (e.g. Parker's C-series inline check valves: cracking 5, 25 or 65 psi, their
drop-flow curves flatten into the square-root law of the open seat some tens of psi above
cracking; Sun Hydraulics' CXxA cartridges likewise state cracking 4-100 psi).  The static
characteristic (the orifice law of the open seat, scaled by the poppet's lift; Merritt,
*Hydraulic Control Systems*, 1967, section 3.9; Hopsan's ``HydraulicCheckValve`` family uses
the same opening ``(dp - p_c)/dp_x``, clipped)::

    Q = x(dp) K dp / (dp^2 + p_cr^2)^(1/4) + G_leak dp,
    x = S((dp - p_c) / dp_x),   S(u) = u^3 (10 - 15 u + 6 u^2) on [0, 1], 0 below, 1 above

``K = Cd A sqrt(2/rho)`` the open seat's flow coefficient (seed Eq. 2.2.1) and ``p_cr`` its
laminar transition, both exactly as a fixed orifice's (:mod:`linhydro.components.orifice`).
``S`` is the quintic smoothstep (twice continuously differentiable, so the integrator's Newton
iteration sees no kink where the poppet lifts or seats).  Reverse flow is blocked: ``x = 0`` for
``dp < p_c``; the seat's leakage ``G_leak`` (a tiny conductance, both ways) keeps the law
strictly monotone, so the operating point has one root and the linear model a finite
resistance even when the valve is shut.  Fully open (``dp >= p_c + dp_x``) the valve is the
orifice of its seat: ``Q = K sqrt(dp) (1 + (p_cr/dp)^2)^(-1/4) + G_leak dp``.

Linear (small-signal) at the operating drop ``dp0``: the exact derivative, a conductance
``G = x' K dp0/(dp0^2 + p_cr^2)^(1/4) + x K (dp0^2/2 + p_cr^2)/(dp0^2 + p_cr^2)^(5/4) + G_leak``
(``x' = S'(u)/dp_x``): the leakage alone when shut, the open seat's orifice conductance when full.

Assumptions: the poppet is taken quasi-static (its lift follows the drop; a poppet's own
dynamics are some kHz, above the lab's analysis range); its flow force is in the stated
cracking-to-full-open rise, as a data sheet's measured curve has it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from linhydro.components.base import LinearContext, NonlinearContext, NonlinearForm, columns, two_ports
from linhydro.components.orifice import critical_pressure, orifice_conductance, orifice_flow
from linhydro.errors import LabError
from linhydro.fluid import Fluid
from linhydro.linear import LinearPort
from linhydro.params import Param, parse_params

__all__ = ["CheckValve", "check_valve_conductance", "check_valve_flow", "check_valve_rates", "lift",
           "lift_slope"]

#: the nonlinear parameter row (:func:`check_valve_rates`)
COLUMNS = ("k", "p_cr", "cracking", "full_open_rise", "leakage")
COL = columns("check_valve", COLUMNS)


def lift(u: float) -> float:
    """The quintic smoothstep S(u) = u^3 (10 - 15 u + 6 u^2) on [0, 1]; 0 below, 1 above."""
    if u <= 0.0:
        return 0.0
    if u >= 1.0:
        return 1.0
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def lift_slope(u: float) -> float:
    """dS/du = 30 u^2 (1 - u)^2 on [0, 1]; 0 outside."""
    if u <= 0.0 or u >= 1.0:
        return 0.0
    return 30.0 * u * u * (1.0 - u) * (1.0 - u)


def check_valve_flow(dp: float, k: float, p_cr: float, cracking: float, rise: float, leakage: float) -> float:
    """Flow [m^3/s] at drop dp [Pa] (module docstring): ``S((dp - p_c)/dp_x) Q_orifice(dp) + G dp``."""
    return lift((dp - cracking) / rise) * orifice_flow(dp, k, p_cr) + leakage * dp


def check_valve_conductance(dp: float, k: float, p_cr: float, cracking: float, rise: float, leakage: float) -> float:
    """dQ/d(dp) of :func:`check_valve_flow` [m^3/(s Pa)], exact."""
    u = (dp - cracking) / rise
    return (lift_slope(u) / rise * orifice_flow(dp, k, p_cr) + lift(u) * orifice_conductance(dp, k, p_cr)
            + leakage)


def check_valve_rates(t, p, nodes, y, s, dy, qin, cap, aux, a, fluid, tab_t, tab_v):  # noqa: ARG001
    """Flow :func:`check_valve_flow` from its first node (inlet) to its second (outlet)."""
    q = check_valve_flow(y[nodes[0]] - y[nodes[1]], p[COL.k], p[COL.p_cr], p[COL.cracking],
                         p[COL.full_open_rise], p[COL.leakage])
    qin[nodes[0]] -= q
    qin[nodes[1]] += q
    aux[a] = q


@dataclass(frozen=True)
class CheckValve:
    """A check valve between two nodes (``[[check_valve]]``): flow passes from ``from`` to ``to`` only."""

    name: str
    ports: tuple[str, str]
    cracking_pressure: float
    full_open_rise: float
    diameter: float
    cd: float
    re_critical: float
    leakage: float

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("cracking_pressure", "Pa", "pressure", "Drop at which the poppet lifts (data sheet: cracking "
              "pressure, typically 5-65 psi)", inclusive=True),
        Param("full_open_rise", "Pa", "pressure", "Rise above cracking at which it is fully open (data sheet: "
              "full flow at cracking + X)"),
        Param("diameter", "m", "length", "Diameter of the open seat's flow area (or give area)"),
        Param("cd", "", "dimensionless", "Discharge coefficient of the open seat; 0.6 as a sharp-edged orifice "
              "(seed Eq. 2.2.1)", default=0.6, maximum=1.0),
        Param("re_critical", "", "dimensionless", "Critical Reynolds number of the laminar transition",
              default=12.0),
        Param("leakage", "m^3/(s*Pa)", "dimensionless", "Seat leakage conductance, both ways (keeps the shut "
              "valve's law smooth; 1e-15 is ~1 cm^3/min at 3000 psi, a poppet seat's data sheet figure)",
              default="1e-15 m^3/(s*Pa)", inclusive=True),
    )
    AREA: ClassVar[Param] = Param("area", "m^2", "area", "Flow area of the open seat (instead of diameter)")

    @classmethod
    def from_table(cls, name: str, table: Mapping[str, object], path: str) -> CheckValve:
        """Build from a lab file's ``[[check_valve]]`` table: ``from``, ``to``, PARAMS, and either
        ``diameter`` or ``area`` of the open seat."""
        if ("diameter" in table) == ("area" in table):
            raise LabError(f"{path}.diameter", "give either the open seat's diameter or its area (one of them).")
        by_area = "area" in table
        params = tuple(p for p in cls.PARAMS if not (by_area and p.name == "diameter"))
        vals = parse_params(params, {k: v for k, v in table.items() if k != "area"}, path,
                            extra_keys=("name", "from", "to"))
        if by_area:
            vals["diameter"] = math.sqrt(4.0 * cls.AREA.parse(table["area"], path) / math.pi)
        return cls(name=name, ports=two_ports(table, path), **vals)

    @property
    def area(self) -> float:
        """Flow area of the open seat [m^2]."""
        return math.pi * self.diameter ** 2 / 4.0

    def k(self, density: float) -> float:
        """Open seat's flow coefficient K = Cd A sqrt(2/rho) [m^3/s/Pa^0.5] (seed Eq. 2.2.1)."""
        return self.cd * self.area * math.sqrt(2.0 / density)

    def p_cr(self, density: float, nu: float) -> float:
        """Laminar-transition pressure of the open seat [Pa] (as an orifice's)."""
        return critical_pressure(self.diameter, self.k(density), nu, self.re_critical)

    def _law(self, fluid: Fluid) -> tuple[float, float, float, float, float]:
        return (self.k(fluid.density), self.p_cr(fluid.density, fluid.kinematic_viscosity), self.cracking_pressure,
                self.full_open_rise, self.leakage)

    def flow(self, dp: float, fluid: Fluid) -> float:
        """Flow [m^3/s] from ``from`` to ``to`` at drop dp [Pa] (:func:`check_valve_flow`)."""
        return check_valve_flow(dp, *self._law(fluid))

    def steady_flows(self, p_from: float, p_to: float, t: float, fluid: Fluid) -> tuple[float, float]:  # noqa: ARG002
        """Flow [m^3/s] in at its inlet and out at its outlet (equal): the operating point's law."""
        q = self.flow(p_from - p_to, fluid)
        return q, q

    def summary(self, t: float) -> str:  # noqa: ARG002
        """Its setting in words, for the analysis table."""
        from linhydro.units import dual

        return (f"cracking {dual(self.cracking_pressure, 'pressure', 3)}, "
                f"full open +{dual(self.full_open_rise, 'pressure', 3)}")

    def nonlinear(self, ctx: NonlinearContext) -> NonlinearForm:
        """Its row and flow output for :func:`check_valve_rates`."""
        return NonlinearForm(self.ports, self._law(ctx.fluid), outputs=("flow",))

    def linear(self, ctx: LinearContext) -> LinearPort:
        """Conductance dQ/d(dp) at the operating drop (exact: :func:`check_valve_conductance`)."""
        dp0 = ctx.pressure.get(self.ports[0], ctx.tank_pressure) - ctx.pressure.get(self.ports[1], ctx.tank_pressure)
        g = check_valve_conductance(dp0, *self._law(ctx.fluid))
        D = np.array([[g, -g], [-g, g]])
        return LinearPort(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), D, 2, np.zeros(2))
