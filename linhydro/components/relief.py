"""Pressure-relief valve (direct-operated or proportional): closed below its setting, then a
flow that rises with the pressure above it.

Static characteristic (the usual pressure-override model of a relief valve's data sheet curve;
Merritt, *Hydraulic Control Systems*, 1967, section 8.6; Hopsan's ``HydraulicPressureReliefValve``
uses the same opening ``(p - p_set)/p_override``)::

    Q = G w [softplus((dp - p_set(t)) / w) - softplus(-p_set(t) / w)],
    G = Q_rated / dp_override,   softplus(x) = ln(1 + e^x)

``dp`` is the drop across the valve (inlet less outlet: a valve whose spring chamber drains to
its outlet), ``p_set(t)`` its setting -- a constant, or a schedule for a proportional valve whose
command steps through plateaus (:mod:`linhydro.schedule`).  Far above the setting
``Q -> G (dp - p_set)``; far below, ``Q -> 0``; ``w`` (``transition``) is the width of the
smooth cracking region, which keeps the law differentiable for the integrator; the second
softplus makes ``Q(0) = 0`` exactly, so a valve set to zero (a proportional valve without
command, wide open) passes no flow without a drop.

Linear (small-signal) at a steady drop ``dp0``: a conductance
``dQ/d(dp) = G sigmoid((dp0 - p_set)/w)`` -- G when it passes flow, about zero when shut.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from linhydro.components.base import LinearContext, NonlinearContext, NonlinearForm, columns, two_ports
from linhydro.errors import LabError
from linhydro.fluid import Fluid
from linhydro.linear import LinearPort
from linhydro.params import Param, parse_params
from linhydro.schedule import Schedule, parse_schedule
from linhydro.units import dual

__all__ = ["ReliefValve", "relief_flow", "relief_conductance", "relief_rates"]

#: the nonlinear parameter row (:func:`relief_rates`): gain, transition, a constant setting or its schedule
COLUMNS = ("gain", "transition", "setting", "setting_start", "setting_count")
COL = columns("relief", COLUMNS)


def _softplus(x: float) -> float:
    """ln(1 + e^x), without overflow."""
    if x > 30.0:
        return x
    if x < -30.0:
        return math.exp(x)
    return math.log1p(math.exp(x))


def relief_flow(dp: float, setting: float, gain: float, width: float) -> float:
    """Flow [m^3/s] at drop dp [Pa]: G w [softplus((dp - p_set)/w) - softplus(-p_set/w)]."""
    return gain * width * (_softplus((dp - setting) / width) - _softplus(-setting / width))


def relief_conductance(dp: float, setting: float, gain: float, width: float) -> float:
    """dQ/d(dp) of :func:`relief_flow`: G sigmoid((dp - p_set)/w) [m^3/(s Pa)]."""
    x = (dp - setting) / width
    if x >= 0:
        return gain / (1.0 + math.exp(-x))
    e = math.exp(x)
    return gain * e / (1.0 + e)


def relief_rates(t, p, nodes, y, s, dy, qin, cap, aux, a, fluid, tab_t, tab_v):  # noqa: ARG001
    """Flow :func:`relief_flow` from its first node to its second at the setting at time t."""
    p_set = p[COL.setting]
    n = int(p[COL.setting_count])
    if n > 0:
        i0 = int(p[COL.setting_start])
        p_set = np.interp(t, tab_t[i0:i0 + n], tab_v[i0:i0 + n])
    q = relief_flow(y[nodes[0]] - y[nodes[1]], p_set, p[COL.gain], p[COL.transition])
    qin[nodes[0]] -= q
    qin[nodes[1]] += q
    aux[a] = q


@dataclass(frozen=True)
class ReliefValve:
    """A relief valve between two nodes (``[[relief_valve]]``; ``to = "tank"`` for the tank)."""

    name: str
    ports: tuple[str, str]
    setting: float | Schedule
    override: float
    rated_flow: float
    transition: float

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("override", "Pa", "pressure", "Pressure rise above the setting at the rated flow (data sheet)"),
        Param("rated_flow", "m^3/s", "flow", "Flow at which the override is stated"),
    )
    SETTING: ClassVar[Param] = Param("setting", "Pa", "pressure",
                                     "Cracking pressure (inlet less outlet); a value or a schedule of "
                                     "[time, pressure] pairs", inclusive=True)
    TRANSITION: ClassVar[Param] = Param("transition", "Pa", "pressure",
                                        "Width of the smooth cracking region (default: override / 20)")
    OPTIONAL: ClassVar[tuple[Param, ...]] = (SETTING, TRANSITION)

    @classmethod
    def from_table(cls, name: str, table: Mapping[str, object], path: str) -> ReliefValve:
        """Build from a lab file's ``[[relief_valve]]`` table."""
        core = {k: v for k, v in table.items() if k not in ("setting", "transition")}
        vals = parse_params(cls.PARAMS, core, path, extra_keys=("name", "from", "to"))
        if "setting" not in table:
            raise LabError(f"{path}.setting", "missing; the cracking pressure (a value or a schedule) is required.")
        raw = table["setting"]
        setting = (parse_schedule(raw, cls.SETTING, path) if isinstance(raw, list)
                   else cls.SETTING.parse(raw, path))
        width = (cls.TRANSITION.parse(table["transition"], path) if "transition" in table
                 else vals["override"] / 20.0)
        return cls(name=name, ports=two_ports(table, path), setting=setting, transition=width, **vals)

    @property
    def gain(self) -> float:
        """G = Q_rated / dp_override [m^3/(s Pa)]."""
        return self.rated_flow / self.override

    def setting_at(self, t: float) -> float:
        """The setting [Pa] at time t."""
        return float(self.setting(t)) if isinstance(self.setting, Schedule) else self.setting

    def flow(self, dp: float, t: float = 0.0) -> float:
        """Flow at drop dp [Pa] and time t [s]."""
        return relief_flow(dp, self.setting_at(t), self.gain, self.transition)

    def steady_flows(self, p_from: float, p_to: float, t: float, fluid: Fluid) -> tuple[float, float]:  # noqa: ARG002
        """Flow [m^3/s] in at its first port and out at its second (equal) at time t's setting."""
        q = self.flow(p_from - p_to, t)
        return q, q

    @staticmethod
    def derived_defaults(table: Mapping[str, object]) -> list[tuple[str, object, float | None, str]]:
        """Values taken when its table leaves them out that no ``Param`` default gives."""
        return [] if "transition" in table else [("transition", "override / 20", None, "Pa")]

    def analysis_row(self, net: Any) -> dict[str, Any]:
        """Its row of ``analyze``'s components: setting, drop, flow and small-signal conductance."""
        return {"name": self.name, "type": "relief_valve", "ports": list(self.ports),
                "setting": self.setting_at(net.lab.analysis.time), "override": self.override,
                "rated_flow": self.rated_flow, "pressure_drop": net.op.pressure_drop.get(self.name, 0.0),
                "flow": net.op.flow.get(self.name, 0.0), "conductance": self.linear(net.ctx).D[0, 0],
                "time_s": net.lab.analysis.time}

    @staticmethod
    def analysis_line(c: Mapping[str, Any]) -> str:
        """Its :meth:`analysis_row` as a line of ``analyze``'s text."""
        return (f"  relief {c['name']:<12} set {dual(c['setting'], 'pressure', 4)} "
                f"at t = {c['time_s']:g} s, drop {dual(c['pressure_drop'], 'pressure', 4)}, "
                f"flow {dual(c['flow'], 'flow', 3)}: G {c['conductance']:.3g} m^3/(s Pa)")

    def nonlinear(self, ctx: NonlinearContext) -> NonlinearForm:
        """Its row (gain, transition, setting or schedule) and flow output for :func:`relief_rates`."""
        if isinstance(self.setting, Schedule):
            const, (start, count) = 0.0, ctx.series(*self.setting.arrays())
        else:
            const, start, count = float(self.setting), 0, 0
        return NonlinearForm(self.ports, (self.gain, self.transition, const, float(start), float(count)),
                             outputs=("flow",))

    def linear(self, ctx: LinearContext) -> LinearPort:
        """Conductance dQ/d(dp) at the operating drop and ``ctx.time``."""
        dp0 = ctx.pressure.get(self.ports[0], ctx.tank_pressure) - ctx.pressure.get(self.ports[1], ctx.tank_pressure)
        g = relief_conductance(dp0, self.setting_at(ctx.time), self.gain, self.transition)
        D = np.array([[g, -g], [-g, g]])
        return LinearPort(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)), D, 2, np.zeros(2))
