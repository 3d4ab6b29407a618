"""Fixed orifice (restrictor): square-root law with a laminar region near zero flow.

Turbulent law (seed Eq. 2.2.1): ``Q = Cd A sqrt(2 dp / rho) = K sqrt(dp)``, ``K = Cd A sqrt(2/rho)``.
Near zero flow the law is blended into a laminar one (Simscape / Hopsan style)::

    Q = K dp / (dp^2 + p_cr^2)^(1/4)

which tends to ``K sign(dp) sqrt|dp|`` for ``|dp| >> p_cr`` and to ``(K / sqrt(p_cr)) dp`` near 0,
so the linear resistance stays finite at zero flow.  ``p_cr`` follows from a critical Reynolds
number ``Re_cr`` of the orifice jet: ``Q_cr = Re_cr nu pi d / 4``, ``p_cr = (Q_cr / K)^2``.

Linearised (seed Eq. 3.2.3): ``R = d(dp)/dQ = 2 Q0 / K^2`` in the turbulent limit.

A switching valve is an orifice with an ``opening`` schedule (fraction 0..1 of its area against
time, :mod:`linhydro.schedule`): ``K(t) = a(t) K``, the laminar transition ``p_cr`` kept at the
full opening's.  The linear model takes ``a`` at ``analysis.time``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from linhydro.components.base import LinearContext, NonlinearContext, NonlinearForm, columns, two_ports
from linhydro.fluid import Fluid
from linhydro.linear import LinearPort
from linhydro.params import Param, parse_params
from linhydro.schedule import Schedule, parse_schedule
from linhydro.units import dual

__all__ = [
    "Orifice",
    "flow_coefficient",
    "critical_pressure",
    "orifice_flow",
    "orifice_conductance",
    "orifice_pressure_drop",
    "orifice_resistance",
    "orifice_resistance_turbulent",
    "orifice_rates",
]

#: the nonlinear parameter row (:func:`orifice_rates`): K at full opening, p_cr, the opening schedule
COLUMNS = ("k", "p_cr", "opening_start", "opening_count")
COL = columns("orifice", COLUMNS)


def flow_coefficient(diameter: float, cd: float, density: float) -> float:
    """K = Cd A sqrt(2/rho) [m^3/s/Pa^0.5], A = pi d^2/4 (seed Eq. 2.2.1)."""
    return cd * math.pi * diameter**2 / 4.0 * math.sqrt(2.0 / density)


def critical_pressure(diameter: float, k: float, nu: float, re_cr: float) -> float:
    """Laminar-transition pressure p_cr = (Q_cr/K)^2 with Q_cr = Re_cr nu pi d / 4 [Pa]."""
    q_cr = re_cr * nu * math.pi * diameter / 4.0
    return (q_cr / k) ** 2


def orifice_flow(dp: np.ndarray | float, k: float, p_cr: float) -> np.ndarray | float:
    """Flow through the orifice for a pressure drop dp [Pa]: Q = K dp/(dp^2 + p_cr^2)^(1/4)."""
    return k * dp / (dp * dp + p_cr * p_cr) ** 0.25


def orifice_conductance(dp: float, k: float, p_cr: float) -> float:
    """dQ/d(dp) of :func:`orifice_flow`: K (dp^2/2 + p_cr^2) / (dp^2 + p_cr^2)^(5/4)."""
    return k * (0.5 * dp * dp + p_cr * p_cr) / (dp * dp + p_cr * p_cr) ** 1.25


def orifice_pressure_drop(q: float, k: float, p_cr: float) -> float:
    """Inverse of :func:`orifice_flow`: the drop dp that passes flow q (closed form).

    With y = dp^2 and a = (q/K)^4: y^2 = a (y + p_cr^2), so y = (a + sqrt(a^2 + 4 a p_cr^2))/2.
    """
    a = (q / k) ** 4
    y = 0.5 * (a + math.sqrt(a * a + 4.0 * a * p_cr * p_cr))
    return math.copysign(math.sqrt(y), q)


def orifice_resistance(q0: float, k: float, p_cr: float) -> float:
    """Small-signal resistance R = d(dp)/dQ at steady flow q0 [Pa s/m^3].

    dQ/d(dp) = K (dp^2/2 + p_cr^2) / (dp^2 + p_cr^2)^(5/4), evaluated at dp0 = dp(q0).
    At q0 = 0 this is sqrt(p_cr)/K (finite); for q0 >> Q_cr it tends to 2 q0 / K^2 (Eq. 3.2.3).
    """
    return 1.0 / orifice_conductance(orifice_pressure_drop(q0, k, p_cr), k, p_cr)


def orifice_resistance_turbulent(q0: float, k: float) -> float:
    """The seed's linearised resistance R = 2 Q0 / K^2 (Eq. 3.2.3), no laminar region."""
    return 2.0 * abs(q0) / k**2


def orifice_rates(t, p, nodes, y, s, dy, qin, cap, aux, a, fluid, tab_t, tab_v):  # noqa: ARG001
    """Flow ``a(t) K dp/(dp^2 + p_cr^2)^(1/4)`` from its first node to its second; ``a(t)`` the
    opening schedule (samples ``tab_*[start : start + count]``), 1 without one."""
    k = p[COL.k]
    n = int(p[COL.opening_count])
    if n > 0:
        i0 = int(p[COL.opening_start])
        k *= np.interp(t, tab_t[i0:i0 + n], tab_v[i0:i0 + n])
    q = orifice_flow(y[nodes[0]] - y[nodes[1]], k, p[COL.p_cr])
    qin[nodes[0]] -= q
    qin[nodes[1]] += q
    aux[a] = q


@dataclass(frozen=True)
class Orifice:
    """A fixed orifice between two nodes."""

    name: str
    ports: tuple[str, str]
    diameter: float
    cd: float
    re_critical: float
    operating_flow: float | None = None
    opening: Schedule | None = None

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("diameter", "m", "length", "Orifice diameter"),
        Param("cd", "", "dimensionless", "Discharge coefficient; 0.6 sharp-edged (seed Eq. 2.2.1)",
              default=0.6, maximum=1.0),
        Param("re_critical", "", "dimensionless",
              "Critical Reynolds number of the laminar transition", default=12.0),
    )
    OPTIONAL: ClassVar[tuple[Param, ...]] = (
        Param("operating_flow", "m^3/s", "flow",
              "Steady flow to linearise at (default: the mean flow of the loadframes it feeds)",
              minimum=0.0, inclusive=True),
        Param("opening", "", "dimensionless", "Opening fraction of a switching valve: a schedule of "
              "[time, fraction] pairs (default: always open)", minimum=0.0, inclusive=True, maximum=1.0),
    )

    @classmethod
    def from_table(cls, name: str, table: Mapping[str, object], path: str) -> Orifice:
        """Build from a lab file's ``[[orifice]]`` table (keys ``from``, ``to`` and PARAMS)."""
        vals = parse_params(cls.PARAMS, {k: v for k, v in table.items() if k not in ("operating_flow", "opening")},
                            path, extra_keys=("name", "from", "to"))
        op = None
        if "operating_flow" in table:
            op = cls.OPTIONAL[0].parse(table["operating_flow"], path)
        opening = parse_schedule(table["opening"], cls.OPTIONAL[1], path) if "opening" in table else None
        return cls(name=name, ports=two_ports(table, path), operating_flow=op, opening=opening, **vals)

    def opening_at(self, t: float) -> float:
        """Opening fraction at time t (1 without a schedule)."""
        return 1.0 if self.opening is None else float(self.opening(t))

    def k(self, density: float) -> float:
        """Flow coefficient K [m^3/s/Pa^0.5]."""
        return flow_coefficient(self.diameter, self.cd, density)

    def p_cr(self, density: float, nu: float) -> float:
        """Laminar-transition pressure [Pa]."""
        return critical_pressure(self.diameter, self.k(density), nu, self.re_critical)

    def resistance(self, ctx: LinearContext) -> float:
        """Linear resistance at the operating flow (the stated one, else the context's); inf if shut."""
        q0 = self.operating_flow if self.operating_flow is not None else ctx.flow.get(self.name, 0.0)
        f = ctx.fluid
        a = self.opening_at(ctx.time)
        if a <= 0.0:
            return math.inf
        return orifice_resistance(q0, a * self.k(f.density), self.p_cr(f.density, f.kinematic_viscosity))

    def pressure_drop(self, q: float, fluid: Fluid) -> float:
        """Steady drop [Pa] at flow q [m^3/s], fully open (:func:`orifice_pressure_drop`).

        Its stated ``operating_flow`` is not used here: that sets only the flow its small-signal
        resistance is taken at (:meth:`resistance`); an idle frame's orifice passes nothing and
        drops nothing, whatever flow its resistance was linearised at.
        """
        return orifice_pressure_drop(q, self.k(fluid.density), self.p_cr(fluid.density, fluid.kinematic_viscosity))

    def steady_flows(self, p_from: float, p_to: float, t: float, fluid: Fluid) -> tuple[float, float]:
        """Flow [m^3/s] in at its first port and out at its second (equal) at time t's opening."""
        q = float(orifice_flow(p_from - p_to, self.opening_at(t) * self.k(fluid.density),
                               self.p_cr(fluid.density, fluid.kinematic_viscosity)))
        return q, q

    @staticmethod
    def derived_defaults(table: Mapping[str, object]) -> list[tuple[str, object, float | None, str]]:
        """Values taken when its table leaves them out that no ``Param`` default gives."""
        if "operating_flow" not in table:
            return [("operating_flow", "mean flow at the operating point", None, "m^3/s")]
        return []

    def report_params(self) -> tuple[Param, ...]:
        """The parameters the report's table lists for it (the stated ones of OPTIONAL too)."""
        return self.PARAMS + self.OPTIONAL

    def analysis_row(self, net: Any) -> dict[str, Any]:
        """Its row of ``analyze``'s components: the flow it is linearised at and its resistance."""
        ctx = net.ctx
        q0 = self.operating_flow if self.operating_flow is not None else ctx.flow.get(self.name, 0.0)
        return {"name": self.name, "type": "orifice", "ports": list(self.ports),
                "diameter": self.diameter, "cd": self.cd, "operating_flow": q0,
                "operating_flow_stated": self.operating_flow is not None,
                "resistance": self.resistance(ctx),
                "pressure_drop": net.op.pressure_drop.get(self.name)}

    @staticmethod
    def analysis_line(c: Mapping[str, Any]) -> str:
        """Its :meth:`analysis_row` as a line of ``analyze``'s text."""
        return (f"  orifice {c['name']:<11} d {dual(c['diameter'], 'length', 4)}  Cd {c['cd']}  "
                f"at {dual(c['operating_flow'], 'flow', 3)}: R {dual(c['resistance'], 'resistance', 3)}")

    def nonlinear(self, ctx: NonlinearContext) -> NonlinearForm:
        """Its row (K, p_cr, opening schedule) and flow output for :func:`orifice_rates`."""
        f = ctx.fluid
        start, count = (0, 0) if self.opening is None else ctx.series(*self.opening.arrays())
        return NonlinearForm(self.ports, (self.k(f.density), self.p_cr(f.density, f.kinematic_viscosity),
                                          float(start), float(count)), outputs=("flow",))

    def linear(self, ctx: LinearContext) -> LinearPort:
        """Pure conductance G = 1/R between the two ports."""
        g = 1.0 / self.resistance(ctx)
        D = np.array([[g, -g], [-g, g]])
        return LinearPort(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), D, 2, np.zeros(2))
