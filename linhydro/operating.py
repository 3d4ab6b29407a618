"""The steady operating point the linear models are taken at.

Mean flows follow the tree from the pump: each branch carries the mean supply flow of the
loadframes beyond it (``A |v0|`` each, see :meth:`Loadframe.mean_supply_flow`).  The pump's
integral action holds its outlet at the set pressure; each node downstream sits lower by the
friction drop of its line (Darcy, seed Eqs. 2.2.5-2.2.6) or the drop of its orifice (Eq. 2.2.1).
"""

from __future__ import annotations

from dataclasses import dataclass

from linhydro import pipeline
from linhydro.components import Line, LinearContext, Orifice
from linhydro.components.orifice import orifice_pressure_drop
from linhydro.lab import Lab

__all__ = ["OperatingPoint", "operating_point", "tree"]


@dataclass(frozen=True)
class OperatingPoint:
    """Steady pressures [Pa] at nodes and mean flows [m^3/s] through branches and loadframes."""

    pressure: dict[str, float]
    flow: dict[str, float]
    pressure_drop: dict[str, float]


def tree(lab: Lab) -> tuple[dict[str, tuple[Line | Orifice, str]], list[str]]:
    """Parent branch of every node (``branch, upstream node``) and nodes in order from the pump."""
    root = lab.pump.ports[0]
    parent: dict[str, tuple[Line | Orifice, str]] = {}
    order = [root]
    frontier = [root]
    while frontier:
        nxt = []
        for n in frontier:
            for b in lab.two_ports:
                a, c = b.ports
                for here, there in ((a, c), (c, a)):
                    if here == n and there not in parent and there != root:
                        parent[there] = (b, n)
                        order.append(there)
                        nxt.append(there)
        frontier = nxt
    return parent, order


def operating_point(lab: Lab) -> OperatingPoint:
    """Mean flows and steady pressures of ``lab`` (see module docstring)."""
    parent, order = tree(lab)
    node_flow = {n: 0.0 for n in order}
    p_set = lab.pump.set_pressure
    flow: dict[str, float] = {lf.name: lf.mean_supply_flow(p_set, lab.tank_pressure) for lf in lab.loadframes}
    for lf in lab.loadframes:
        node_flow[lf.ports[0]] += flow[lf.name]
    # accumulate from the leaves towards the pump
    for n in reversed(order[1:]):
        b, up = parent[n]
        sign = 1.0 if b.ports[0] == up else -1.0
        flow[b.name] = sign * node_flow[n]
        node_flow[up] += node_flow[n]
    f = lab.fluid
    pressure = {order[0]: lab.pump.set_pressure}
    drops: dict[str, float] = {}
    for n in order[1:]:
        b, up = parent[n]
        q = node_flow[n]
        if isinstance(b, Line):
            dp = float(pipeline.darcy_pressure_drop(q, b.length, b.inner_diameter, f.density,
                                                    f.kinematic_viscosity,
                                                    b.roughness / b.inner_diameter))
        else:
            q0 = b.operating_flow if b.operating_flow is not None else q
            dp = orifice_pressure_drop(q0, b.k(f.density), b.p_cr(f.density, f.kinematic_viscosity))
        drops[b.name] = dp
        pressure[n] = pressure[up] - dp
    return OperatingPoint(pressure, flow, drops)


def context(lab: Lab, op: OperatingPoint, seed_capacitance: bool = False,
            line_segments: dict[str, int] | None = None, supply_flow: str = "directional") -> LinearContext:
    """The :class:`LinearContext` for ``lab`` at ``op``."""
    return LinearContext(fluid=lab.fluid, pressure=op.pressure, flow=op.flow,
                         tank_pressure=lab.tank_pressure, seed_capacitance=seed_capacitance,
                         line_segments=line_segments or {}, supply_flow=supply_flow)
