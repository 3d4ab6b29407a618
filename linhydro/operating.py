"""The steady operating point the linear models are taken at.

Mean flows follow the tree from the pump: each branch carries the mean supply flow of the
loadframes beyond it (``A |v0|`` each, see :meth:`Loadframe.mean_supply_flow`; ``v0`` the mean
speed of the motion the frame makes, a sine tracked as its position loop passes it:
:meth:`Loadframe.tracked_velocity`).  The pump's
integral action holds its outlet at the set pressure; each node downstream sits lower by the
friction drop of its line (Darcy, seed Eqs. 2.2.5-2.2.6) or the drop of its orifice (Eq. 2.2.1),
each at the mean flow it carries.  An orifice's stated ``operating_flow`` sets only the flow its
small-signal resistance is taken at (Eq. 3.2.3), not its drop: an idle frame's orifice passes
(almost) nothing and its accumulator sits at the line's pressure, as in the nonlinear run.

A lab with a fixed-displacement pump has no set pressure: what its relief valves, orifices and
loads pass decides it.  Its operating point is the root of the static network equations at
``analysis.time`` (:func:`static_operating_point`): flow balance at every node, each branch's
own steady law (line friction, orifice, relief valve at its scheduled setting), the pump's
``Q_d - G_leak P``, the loadframes' mean draw.  The nonlinear model's steady state solves the
same equations with the same functions (tested).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from linhydro import lines as pipeline
from linhydro.components import TANK, FixedPump, Line, LinearContext, Orifice, ReliefValve
from linhydro.components.orifice import orifice_flow, orifice_pressure_drop
from linhydro.errors import LabError
from linhydro.lab import Lab

__all__ = ["OperatingPoint", "operating_point", "operating_velocities", "static_operating_point", "tree",
           "return_tree"]


@dataclass(frozen=True)
class OperatingPoint:
    """Steady pressures [Pa] at nodes, mean flows [m^3/s] through branches and loadframes, and
    each loadframe's operating velocity [m/s] (the mean |v| of the motion it makes)."""

    pressure: dict[str, float]
    flow: dict[str, float]
    pressure_drop: dict[str, float]
    velocity: dict[str, float] = field(default_factory=dict)


def operating_velocities(lab: Lab) -> dict[str, float]:
    """Each loadframe's operating velocity at the pump's set pressure
    (:meth:`linhydro.components.Loadframe.tracked_velocity`)."""
    return {lf.name: lf.tracked_velocity(lab.fluid, lab.pump.set_pressure, lab.tank_pressure) for lf in lab.loadframes}


def tree(lab: Lab, root: str | None = None,
         branches: tuple | list | None = None) -> tuple[dict[str, tuple[Line | Orifice | ReliefValve, str]], list[str]]:
    """Parent branch of every node (``branch, node nearer the root``) and nodes in order from the root.

    The root is the pump's node over the supply tree by default; ``root = "tank"`` with the
    return side's branches walks a return tree from the tank out to the loadframes.
    """
    root = lab.pump.ports[0] if root is None else root
    branches = lab.tree_branches if branches is None else branches
    parent: dict[str, tuple[Line | Orifice | ReliefValve, str]] = {}
    order = [root]
    frontier = [root]
    while frontier:
        nxt = []
        for n in frontier:
            for b in branches:
                a, c = b.ports
                for here, there in ((a, c), (c, a)):
                    if here == n and there not in parent and there != root:
                        parent[there] = (b, n)
                        order.append(there)
                        nxt.append(there)
        frontier = nxt
    return parent, order


def return_tree(lab: Lab) -> tuple[dict[str, tuple[Line | Orifice | ReliefValve, str]], list[str]]:
    """:func:`tree` of the loadframes' return side, walked from the tank (empty without return lines)."""
    if not lab.return_nodes:
        return {}, [TANK]
    supply = set(tree(lab)[1])
    return tree(lab, TANK, [b for b in lab.two_ports if not set(b.ports) & supply])


def _drop(b: Line | Orifice, q: float, lab: Lab) -> float:
    """Steady drop [Pa] of a line (Darcy) or an orifice at the mean flow q it carries.

    An orifice's stated ``operating_flow`` is not used here: it sets only the flow its small-signal
    resistance is taken at (:meth:`Orifice.resistance`).  The node pressures are the steady state
    of the flows the loadframes actually draw; an idle frame's orifice passes nothing and drops
    nothing, whatever flow its resistance was linearised at.
    """
    f = lab.fluid
    if isinstance(b, Line):
        return float(pipeline.darcy_pressure_drop(q, b.length, b.inner_diameter, f.density, f.kinematic_viscosity,
                                                  b.roughness / b.inner_diameter))
    return orifice_pressure_drop(q, b.k(f.density), b.p_cr(f.density, f.kinematic_viscosity))


def operating_point(lab: Lab) -> OperatingPoint:
    """Mean flows and steady pressures of ``lab`` (see module docstring)."""
    if isinstance(lab.pump, FixedPump):
        return static_operating_point(lab)
    if lab.reliefs:
        raise LabError("relief_valve", "relief valves are modelled with a fixed-displacement pump ([hpu] kind = "
                       "\"fixed\"); a pressure-compensated pump's set pressure would fight them.")
    parent, order = tree(lab)
    node_flow = {n: 0.0 for n in order}
    p_set = lab.pump.set_pressure
    velocity = operating_velocities(lab)
    flow: dict[str, float] = {lf.name: lf.mean_supply_flow(p_set, lab.tank_pressure, velocity[lf.name])
                              for lf in lab.loadframes}
    for lf in lab.loadframes:
        node_flow[lf.ports[0]] += flow[lf.name]
    # accumulate from the leaves towards the pump
    for n in reversed(order[1:]):
        b, up = parent[n]
        sign = 1.0 if b.ports[0] == up else -1.0
        flow[b.name] = sign * node_flow[n]
        node_flow[up] += node_flow[n]
    pressure = {order[0]: lab.pump.set_pressure}
    drops: dict[str, float] = {}
    for n in order[1:]:
        b, up = parent[n]
        dp = _drop(b, node_flow[n], lab)
        drops[b.name] = dp
        pressure[n] = pressure[up] - dp
    # the return side: each loadframe's mean flow goes back to the tank through its return tree
    if lab.return_nodes:
        r_parent, r_order = return_tree(lab)
        r_flow = {n: 0.0 for n in r_order}
        for lf in lab.loadframes:
            if lf.return_node is not None:
                r_flow[lf.return_node] += flow[lf.name]
        for n in reversed(r_order[1:]):
            b, down = r_parent[n]
            flow[b.name] = r_flow[n] if b.ports[0] == n else -r_flow[n]
            r_flow[down] += r_flow[n]
        r_pressure = {TANK: lab.tank_pressure}
        for n in r_order[1:]:
            b, down = r_parent[n]
            drops[b.name] = _drop(b, r_flow[n], lab)
            r_pressure[n] = r_pressure[down] + drops[b.name]
        pressure.update({n: v for n, v in r_pressure.items() if n != TANK})
    return OperatingPoint(pressure, flow, drops, velocity)


def context(lab: Lab, op: OperatingPoint, seed_capacitance: bool = False,
            line_segments: dict[str, int] | None = None, supply_flow: str = "directional") -> LinearContext:
    """The :class:`LinearContext` for ``lab`` at ``op``."""
    return LinearContext(fluid=lab.fluid, pressure=op.pressure, flow=op.flow,
                         tank_pressure=lab.tank_pressure, seed_capacitance=seed_capacitance,
                         line_segments=line_segments or {}, supply_flow=supply_flow, time=lab.analysis.time,
                         velocity=op.velocity)


def _branch_flow(b: Line | Orifice | ReliefValve, dp: float, q_line: float, lab: Lab, t: float) -> float:
    f = lab.fluid
    if isinstance(b, Line):
        return q_line
    if isinstance(b, Orifice):
        return float(orifice_flow(dp, b.opening_at(t) * b.k(f.density), b.p_cr(f.density, f.kinematic_viscosity)))
    return b.flow(dp, t)


def static_operating_point(lab: Lab, t: float | None = None) -> OperatingPoint:
    """The steady state of a fixed-pump lab at time ``t`` (default ``analysis.time``).

    Unknowns: every node pressure and every line's flow; equations: the flow balance at each
    node and each line's friction law ``P_a - P_b = dp_friction(Q)``.  Solved by
    ``scipy.optimize.root`` from the pump's operating pressure, in scaled variables.

    Raises
    ------
    LabError
        No steady state found (a pump that nothing relieves, say).
    """
    from scipy.optimize import root

    t = lab.analysis.time if t is None else t
    nodes = lab.nodes()
    idx = {n: i for i, n in enumerate(nodes)}
    f = lab.fluid
    pump = lab.pump
    velocity = operating_velocities(lab)
    draw = {lf.name: lf.mean_supply_flow(pump.set_pressure, lab.tank_pressure, velocity[lf.name])
            for lf in lab.loadframes}
    p_scale, q_scale = pump.set_pressure, max(pump.max_flow, 1e-12)
    nn, lines = len(nodes), lab.lines

    def pressures(x: np.ndarray) -> dict[str, float]:
        p = {n: float(x[i]) * p_scale for i, n in enumerate(nodes)}
        p[TANK] = lab.tank_pressure
        return p

    def residual(x: np.ndarray) -> np.ndarray:
        p = pressures(x)
        q_lines = x[nn:] * q_scale
        r = np.zeros(nn + len(lines))
        r[idx[pump.ports[0]]] += pump.flow(p[pump.ports[0]])
        for lf in lab.loadframes:
            r[idx[lf.ports[0]]] -= draw[lf.name]
            if lf.return_node is not None:
                r[idx[lf.return_node]] += draw[lf.name]
        for k, b in enumerate(lab.two_ports):
            a, c = b.ports
            q = _branch_flow(b, p[a] - p[c], float(q_lines[k]) if k < len(lines) else 0.0, lab, t)
            if a in idx:
                r[idx[a]] -= q
            if c in idx:
                r[idx[c]] += q
        r[:nn] /= q_scale
        for k, ln in enumerate(lines):
            a, c = ln.ports
            dp = pipeline.darcy_drop(float(q_lines[k]), ln.length, ln.inner_diameter, f.density,
                                     f.kinematic_viscosity, ln.roughness / ln.inner_diameter)
            r[nn + k] = (p[a] - p[c] - dp) / p_scale
        return r

    x0 = np.concatenate([np.ones(nn), np.zeros(len(lines))])
    sol = root(residual, x0, method="hybr", tol=1e-13)
    if not sol.success or np.max(np.abs(residual(sol.x))) > 1e-9:
        # relief valves shut at the first guess leave the Jacobian singular: march the same
        # equations as a stable pseudo-transient (unit capacitances and inertances, Kelley &
        # Keyes, SIAM J. Numer. Anal. 35, 1998) towards the steady state, then polish
        from scipy.integrate import solve_ivp

        march = solve_ivp(lambda _t, x: residual(x), (0.0, 1e3), x0, method="BDF", rtol=1e-8, atol=1e-10)
        sol = root(residual, march.y[:, -1], method="hybr", tol=1e-13)
        if np.max(np.abs(residual(march.y[:, -1]))) < np.max(np.abs(residual(sol.x))):
            sol.x = march.y[:, -1]      # a trapped node (a shut valve) leaves the polish singular
    if np.max(np.abs(residual(sol.x))) > 1e-9:
        raise LabError("operating point", f"no steady state of the lab at t = {t:g} s ({sol.message.strip()}); "
                       "does a relief valve or an open path to the tank take the pump's flow?")
    p = pressures(sol.x)
    flow: dict[str, float] = dict(draw)
    drops: dict[str, float] = {}
    for k, b in enumerate(lab.two_ports):
        a, c = b.ports
        flow[b.name] = _branch_flow(b, p[a] - p[c], float(sol.x[nn + k]) * q_scale if k < len(lines) else 0.0, lab, t)
        drops[b.name] = p[a] - p[c]
    return OperatingPoint({n: p[n] for n in nodes}, flow, drops, velocity)
