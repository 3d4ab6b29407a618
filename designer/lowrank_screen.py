"""Screening many candidate filters at once: low-rank updates of one factorised base network.

:func:`designer.search.screen` builds each candidate's lab and assembles and solves its whole
nodal system (about 60 ms a candidate).  A filter, though, changes the network only at the node
of the loadframe it sits in front of; this module factorises the lab as it stands once per
frequency and gets every candidate's figures from that factorisation and a small dense system
per candidate and frequency, solved for all of them at once with numpy (:func:`screen_designs`).

Derivation
----------
The base lab's nodal equations at one frequency are ``Y p = b`` (:mod:`linhydro.network`: ``Y``
the sum of the components' port admittances, ``b = q_inj - B_w w`` the injected flows and the
exogenous inputs).  Write ``G = Y^-1`` (not formed: the base is solved once for the few columns
needed).

A candidate touches a set ``T`` of base nodes -- the node ``N`` of each loadframe that gets a
filter (and the loadframe's return node, if it has one) -- and, for an RC filter, adds new nodes
``F``: :func:`designer.candidates.apply_design` renames the old node ``N`` the hardline tap (its
lines stay on it), puts the orifice of each stage from the tap (or the previous stage's node) to
a new node ``N_fk`` with that stage's accumulator, and the loadframe on the last one, called
``N``.  Let ``Lambda`` be the change of the local admittance over ``T u F``: the candidate's
filter components (orifice conductances ``1/R``, accumulators ``s C``, node oil ``s C``, the
loadframe's port admittance at its new supply pressure) less the base components the candidate
removes from ``T`` (the loadframe, the accumulators at ``N``, the oil of ``N``).  ``Lambda`` is
zero outside ``T u F``, and ``F`` is coupled to the rest only through ``T``.  With ``E`` the
columns of the identity at ``T``, the candidate's equations are::

    (Y + E Lambda_TT E^T) p + E Lambda_TF p_F = b_ref + E beta_T        (base nodes)
    Lambda_FT p_T + Lambda_FF p_F = beta_F                               (new nodes)

``b_ref`` is the part of the right-hand side the candidate does not change; ``beta`` the part
it does (the command input of a loadframe that moved, ``-B_w w`` of its new port model; a flow
demand at the moved loadframe's node).  The first row gives ``p = x + G E u`` with ``x = G b_ref``
and the correction flow ``u = beta_T - Lambda_TT p_T - Lambda_TF p_F``; taking its rows at ``T``
(``G_TT = E^T G E``)::

    [ I + G_TT Lambda_TT   G_TT Lambda_TF ] [p_T]   [ x_T + G_TT beta_T ]
    [ Lambda_FT            Lambda_FF      ] [p_F] = [ beta_F            ]

a system of size ``|T| + |F|`` (2 to 8 for the seed's two frames) per candidate and frequency,
solved batched (:meth:`LowRankScreen._solve_group`); for frames without a return node the
ladder is condensed in closed form instead (:meth:`LowRankScreen._solve_ladder`).
Eliminating ``p_F`` from it is the Schur complement of the filter: the RC chain condenses to a
``|T|``-port admittance ``Lambda_TT - Lambda_TF Lambda_FF^-1 Lambda_FT`` at the frame's node
(a 1-port shunt for a frame without a return node), and what remains is the Sherman-Morrison-
Woodbury update of the base by that rank-``|T|`` change.  Any base node's pressure is then
``x + G_{.,T} u``; a moved loadframe's position is read from its own port model.  Only ``x``,
``G_{.,T}`` and the rows of them the figures read are taken from the base solve.

Operating point: a pressure-compensated pump holds its set pressure and each loadframe draws its
mean flow at that pressure whatever is in front of it (:func:`linhydro.operating.operating_point`),
so the flows, and every pressure but those of the new nodes, are the base lab's; the new nodes
sit lower by each orifice's steady drop at the frame's flow
(:meth:`linhydro.components.orifice.Orifice.pressure_drop`).  The accumulators' capacitances
(:meth:`~linhydro.components.accumulator.Accumulator.capacitance`, the gas law at that
pressure), the orifices' resistances (:meth:`~linhydro.components.orifice.Orifice.resistance`
at that flow), the oil volumes' and the loadframe's port model (:meth:`Loadframe.linear` at its
new supply pressure) are the components' own, on components read from the same lab-file tables
:func:`~designer.candidates.apply_design` writes.

Where the lab already has an orifice in front of the frame, the design's first orifice takes its
place (:func:`~designer.candidates.apply_design`; the lab's own, kept, when it is the same size):
the frame's node ``N`` then stays a base node, the chain runs from the orifice's upstream node
``U``, and ``T = {U, N}`` with the old orifice's conductance taken out of ``Lambda``; only the
stages' intermediate nodes are new.

What it cannot represent -- a fixed-displacement pump or a relief valve (the pressures move with
every branch), a branch without a closed-form drop, two designed frames on one node, anything
else on an RC-designed frame's node than its loadframe, pressure-side accumulators, its oil and
lines (or, in place of an orifice, anything but that orifice), a stage without an orifice in an
RC filter, names the filter would take already taken -- is returned as ``None`` for the caller to
screen with the full solve.  A frame starved behind its filter (its loadframe has no operating
state at the pressure left to it) is returned as the LabError the full screen stops at.

The figures are those of :func:`designer.search.screen` -- the tracked sine's first supply-flow
harmonic at the frame's node (:func:`linhydro.ripple_prediction.ripple_prediction`), the
crosstalk proxy over :data:`designer.search.PROXY_FREQS`, the attenuation, each new orifice's
mean and peak drops and the cost (:func:`designer.catalogue.design_cost`) -- in the same dict
layout; the candidate's lab is built only when something reads it (:class:`DeferredEvaluation`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from types import SimpleNamespace
from typing import Any

import numpy as np

from designer.candidates import Design, _fmt, build
from designer.catalogue import Catalogue, design_cost
from designer.search import PROXY_FREQS, Evaluation, _roles, peak_flow
from designer.targets import Target
from linhydro.commands import Sine
from linhydro.components import TANK, FixedPump, Line
from linhydro.components.accumulator import Accumulator
from linhydro.components.orifice import Orifice, orifice_pressure_drop
from linhydro.components.volume import Volume
from linhydro.errors import LabError
from linhydro.lab import Lab, Scenario
from linhydro.linear import LinearPort
from linhydro.network import Network

__all__ = ["DeferredEvaluation", "LowRankScreen", "lowrank_supported", "port_response", "screen_designs"]


#: candidates solved together (memory: a few arrays of candidates x frequencies x the small system)
_CHUNK = 2048


class DeferredEvaluation(Evaluation):
    """An :class:`~designer.search.Evaluation` whose lab is built (:func:`designer.candidates.build`)
    the first time it is read: screening needs only the figures, confirmation the lab."""

    def __init__(self, design: Design, base: Lab, cost: float, linear: dict[str, Any],
                 parts: dict[str, Any]) -> None:
        self._base = base
        self._lab: Lab | None = None
        super().__init__(design, None, cost, linear, parts=parts)     # type: ignore[arg-type]

    @property  # type: ignore[override]
    def lab(self) -> Lab:
        """The candidate's lab (built on first use)."""
        if self._lab is None:
            self._lab = build(self._base, self.design)
        return self._lab

    @lab.setter
    def lab(self, value: Lab | None) -> None:
        self._lab = value


@dataclass
class _Frame:
    """One designed frame of one candidate: its local stamps (scalars and a port-model index)."""

    rc: bool
    c_delta: float = 0.0          # close-coupled: added minus removed capacitance at N [m^3/Pa]
    g: tuple[float, ...] = ()     # RC: orifice conductances, tap -> ... -> N [m^3/(s Pa)]
    c: tuple[float, ...] = ()     # RC: capacitance at each new node (accumulator + oil) [m^3/Pa]
    c_tap: float = 0.0            # RC: the tap's oil [m^3/Pa]
    lf_key: float = 0.0           # RC: the loadframe's supply pressure (its port-model cache key)
    inplace: bool = False         # RC: the filter takes the place of the lab's orifice in front of the frame


class _Unrepresentable(Exception):
    """The candidate needs the full solve."""


class _Starved(Exception):
    """The loadframe has no linearisation at the pressure the filter leaves it (``error``)."""

    def __init__(self, error: LabError) -> None:
        super().__init__(str(error))
        self.error = error


class LowRankScreen:
    """The base lab factorised once per frequency, and :meth:`screen` for many candidates.

    Parameters
    ----------
    base : Lab
        The lab as it stands (designs are applied to it).
    target : Target
        The design target (it names the disturbed frame).
    catalogue : Catalogue
        Prices of the parts.
    segments : dict
        Segments per line (:func:`linhydro.network.choose_segments`), as the full screen takes.
    base_ripple : float, optional
        The ripple amplitude [Pa] of the lab as it stands (the attenuation's reference).
    scenarios : sequence of Scenario or None
        The test program; the first sets the commands, every one the orifices' peak flows.
    """

    def __init__(self, base: Lab, target: Target, catalogue: Catalogue, segments: dict[str, int],
                 base_ripple: float | None = None, scenarios: Sequence[Scenario | None] = (None,)) -> None:
        from nonlinear.check import apply_scenario

        scenarios = list(scenarios) or [None]
        self.base, self.catalogue, self.base_ripple = base, catalogue, base_ripple
        self.lab = apply_scenario(base, scenarios[0])
        self.peak_labs = [self.lab, *(apply_scenario(base, sc) for sc in scenarios[1:])]
        self.supported = self._supported_lab()
        self.dist, self.dstb = _roles(self.lab, target, scenarios[0])
        if not self.supported:
            return
        self.net = Network(self.lab, segments=segments)
        self.op, self.ctx, fl = self.net.op, self.net.ctx, self.lab.fluid
        self.frames = {lf.name: lf for lf in self.lab.loadframes}
        self.parts = {c.name: (c, lp) for c, lp in self.net.parts}
        raw_accs = list(base.raw.get("accumulator", []))
        if [a.get("name") for a in raw_accs] != [a.name for a in base.accumulators]:
            self.supported = False
            return
        self.raw_accs = list(zip(raw_accs, base.accumulators, strict=True))
        self.base_or_names = {o.name for o in base.orifices}
        self.acc_order = {a.name: i for i, a in enumerate(base.accumulators)}
        self.or_order = {o.name: i for i, o in enumerate(base.orifices)}
        self._cache: dict[Any, Any] = {}
        self._gathered: tuple[Any, dict[int, np.ndarray]] = (None, {})
        self.ladder = True            # the elementwise ladder for frames without a return node
        # the figures: (name, input, output, frequencies [Hz])
        lf = self.frames[self.dstb]
        self.problems: list[tuple[str, str, str, np.ndarray]] = []
        self.sine = isinstance(lf.command, Sine)
        if self.sine:
            f = lf.command.frequency
            fh, self.q_harmonic = lf.command.flow_harmonics(lf.piston_area, 1)[0]
            self.problems.append(("track", f"{lf.name}.command", f"{lf.name}.position", np.array([f])))
            self.problems.append(("ripple", f"{lf.name}.demand", f"{lf.ports[0]}.pressure", np.array([fh])))
        if self.dist != self.dstb:
            self.problems.append(("proxy", f"{self.dist}.command", f"{lf.ports[0]}.pressure", PROXY_FREQS))
        self.freqs = np.concatenate([p[3] for p in self.problems]) if self.problems else np.zeros(0)
        self.s = 2j * np.pi * self.freqs
        self.slices: dict[str, slice] = {}
        i = 0
        for name, *_, fr in self.problems:
            self.slices[name] = slice(i, i + fr.size)
            i += fr.size
        # base nodes any candidate may touch: every frame's supply node and return node
        self.T_all: list[int] = []
        for x in self.lab.loadframes:
            ups = [b.ports[0] for b in self.lab.orifices if b.ports[1] == x.ports[0] and b.ports[0] != TANK]
            for n in (*x.ports, *ups):
                if n != TANK and self.net._index[n] not in self.T_all:
                    self.T_all.append(self.net._index[n])
        self._factorise()
        self.q_frame = {x.name: self.op.flow[x.name] for x in self.lab.loadframes}
        self._dens, self._nu = fl.density, fl.kinematic_viscosity

    # ---- what the fast path can represent ---------------------------------------------------
    def _supported_lab(self) -> bool:
        return lowrank_supported(self.lab)

    def _check_frame(self, name: str, stages: tuple) -> None:
        """Raise :class:`_Unrepresentable` unless the fast path represents ``stages`` at ``name``."""
        key = ("check", name, len(stages), stages[0].diameter is None)
        hit = self._cache.get(key)
        if hit is None:
            hit = self._frame_reason(name, stages)
            self._cache[key] = hit
        if hit:
            raise _Unrepresentable(hit)

    def _frame_reason(self, name: str, stages: tuple) -> str:
        lab = self.lab
        if name not in self.frames:
            return "no such frame"
        lf = self.frames[name]
        node = lf.ports[0]
        rc = any(st.diameter for st in stages)
        if rc and node == lab.pump.ports[0]:
            return "frame on the pump's node"
        if rc and not all(st.diameter for st in stages):
            return "a stage without an orifice in an RC filter"
        if not rc and len(stages) != 1:
            return "more than one close-coupled stage"
        feeding = [b for b in lab.two_ports if b.ports[1] == node]
        inplace = feeding[0] if rc and len(feeding) == 1 and isinstance(feeding[0], Orifice) else None
        for c in lab.components() if rc else ():    # close-coupled: only the node's accumulators change
            if node not in c.ports or c is lf or c is inplace:
                continue
            if isinstance(c, Line) and inplace is None:
                continue
            if isinstance(c, Accumulator) and c.side == "pressure":
                continue
            if isinstance(c, Volume) and c.name == f"{node}_oil":
                continue
            return f"{c.name} on the frame's node"
        if rc:
            if len(feeding) != 1 or not isinstance(feeding[0], Line | Orifice):
                return "the frame's node is not fed by exactly one line or orifice"
            if inplace is not None and (TANK in inplace.ports or inplace.opening is not None):
                return "the orifice in front of the frame is a switching valve or drains to the tank"
            names = set(lab.nodes())
            new = [f"{node}_f{k + 1}" for k in range(len(stages) - 1)] + ([] if inplace else [f"{node}_tap"])
            if names & set(new):
                return "the filter's node names are taken"
            others = self.base_or_names - ({inplace.name} if inplace else set())
            if {f"orifice_{name}_{k + 1}" for k in range(len(stages))} & others:
                return "the filter's orifice names are taken"
        stay = {a.name for a in lab.accumulators if not (a.side == "pressure" and a.ports[0] == node)}
        if {f"acc_{name}_{k + 1}" for k in range(len(stages))} & stay:
            return "the filter's accumulator names are taken"
        return ""

    # ---- the base, once per frequency -------------------------------------------------------
    def _factorise(self) -> None:
        """Per frequency: ``G_{.,T}`` and ``x = G b_ref`` of each problem's input, and the rows read."""
        net = self.net
        if not self.s.size:
            return
        Y, Bw, Cz, Dz = net._assemble(self.s)
        nn, t = len(net.nodes), len(self.T_all)
        self.Bw, self.Cz, self.Dz = Bw, Cz, Dz
        rhs = np.zeros((self.s.size, nn, t + 1), complex)
        rhs[:, self.T_all, np.arange(t)] = 1.0
        self.G_T = np.zeros((self.s.size, nn, t), complex)
        self.x_ref: dict[str, dict[str, np.ndarray]] = {}
        for name, inp, _out, _f in self.problems:
            sl = self.slices[name]
            q, w = net._input_vector(inp)
            rhs[sl, :, t] = q[None, :] - (Bw[sl] @ w)
            try:
                sol = np.linalg.solve(Y[sl], rhs[sl])
            except np.linalg.LinAlgError:
                raise LabError("network", "the network equations are singular (a node with neither "
                               "compliance nor a path to the pump?).") from None
            self.G_T[sl] = sol[:, :, :t]
            self.x_ref[name] = {"full": sol[:, :, t], "w": w}
        self.Y = Y

    # ---- per-candidate local data (cached per distinct value) -------------------------------
    def _ctx(self, pressure: dict[str, float], flow: dict[str, float] | None = None) -> Any:
        return replace(self.ctx, pressure=pressure, flow=flow or {})

    def _orifice(self, lf_name: str, k: int, prev: str, here: str, d: float) -> Orifice:
        """The orifice :func:`apply_design` writes for stage ``k``, read from its table (the table is
        parsed once per diameter; name and nodes, which are not parsed quantities, set after)."""
        key = ("or", lf_name, k, prev, here, d)
        o = self._cache.get(key)
        if o is None:
            name = f"orifice_{lf_name}_{k + 1}"
            o = replace(self._parsed("or", _fmt(d, "m"), 0.6, lambda: Orifice.from_table(
                name, {"name": name, "from": prev, "to": here, "diameter": _fmt(d, "m"), "cd": 0.6},
                f"orifice.{name}")), name=name, ports=(prev, here))
            self._cache[key] = o
        return o

    def _new_acc(self, lf_name: str, k: int, here: str, v: float, pre: Any, n: Any) -> Accumulator:
        """The accumulator :func:`apply_design` writes for stage ``k`` (parsed once per volume, precharge
        and exponent; name and node set after)."""
        key = ("acc", lf_name, k, here, v, str(pre), str(n))
        a = self._cache.get(key)
        if a is None:
            name = f"acc_{lf_name}_{k + 1}"
            a = replace(self._parsed("acc", _fmt(v, "m^3"), (str(pre), str(n)), lambda: Accumulator.from_table(
                name, {"name": name, "node": here, "volume": _fmt(v, "m^3"), "precharge": pre,
                       "polytropic_exponent": n}, f"accumulator.{name}")), name=name, ports=(here,))
            self._cache[key] = a
        return a

    def _parsed(self, kind: str, size: str, rest: Any, parse: Any) -> Any:
        key = ("parsed", kind, size, rest)
        x = self._cache.get(key)
        if x is None:
            x = parse()
            self._cache[key] = x
        return x

    def _cap(self, comp: Accumulator | Volume, p: float) -> float:
        key = ("cap", id(comp), p)
        c = self._cache.get(key)
        if c is None:
            c = comp.capacitance(self._ctx({comp.ports[0]: p}))
            self._cache[key] = c
        return c

    def _conductance(self, o: Orifice, q: float) -> float:
        key = ("g", id(o), q)
        g = self._cache.get(key)
        if g is None:
            g = 1.0 / o.resistance(self._ctx({}, {o.name: q}))
            self._cache[key] = g
        return g

    def _lf_model(self, name: str, ps: float) -> np.ndarray:
        """The loadframe's port model M(s) at supply pressure ``ps``, at every frequency."""
        key = ("lf", name, ps)
        m = self._cache.get(key)
        if m is None:
            lf = self.frames[name]
            pressure = dict(self.op.pressure)
            pressure[lf.ports[0]] = ps
            try:
                lp = lf.linear(self._ctx(pressure, dict(self.op.flow)))
            except LabError as exc:
                self._cache[key] = exc
                raise
            m = (port_response(lp, self.s), lp.nports)
            self._cache[key] = m
        if isinstance(m, LabError):
            raise m
        return m

    def _base_lf_model(self, name: str) -> tuple[np.ndarray, int]:
        key = ("lfb", name)
        m = self._cache.get(key)
        if m is None:
            lf, lp = self.parts[name]
            m = (self.net._port_response(lf, lp, self.s), lp.nports)
            self._cache[key] = m
        return m

    def _removed_c(self, node: str, with_oil: bool) -> float:
        """Capacitance the design takes off the base node: its pressure-side accumulators (and its oil)."""
        key = ("removed", node, with_oil)
        c = self._cache.get(key)
        if c is None:
            c = 0.0
            for comp, lp in self.net.parts:
                if comp.ports == (node,) and ((isinstance(comp, Accumulator) and comp.side == "pressure")
                                              or (with_oil and isinstance(comp, Volume))):
                    c += float(lp.port_capacitance[0])
            self._cache[key] = c
        return c

    def _frame_static(self, name: str) -> tuple:
        """(node, precharge and exponent new accumulators get, the pressure-side accumulators on the
        node, its pressure, the frame's mean flow, the lab's orifice in front of it (or None), the node
        an RC filter starts from and its pressure), as :func:`apply_design` reads them."""
        key = ("frame", name)
        hit = self._cache.get(key)
        if hit is None:
            node = self.frames[name].ports[0]
            old = [(t, a) for t, a in self.raw_accs if a.side == "pressure" and a.ports[0] == node]
            pre = old[0][0]["precharge"] if old else "1000 psi"
            n = old[0][0].get("polytropic_exponent", 1.4) if old else 1.4
            feeding = [b for b in self.lab.two_ports if b.ports[1] == node]
            inplace = feeding[0] if len(feeding) == 1 and isinstance(feeding[0], Orifice) else None
            start = inplace.ports[0] if inplace is not None else f"{node}_tap"
            p_start = self.op.pressure[start] if inplace is not None else self.op.pressure[node]
            hit = (node, pre, n, tuple(a for _, a in old), self.op.pressure[node], self.q_frame[name], inplace,
                   start, p_start)
            self._cache[key] = hit
        return hit

    def _stage(self, name: str, k: int, m: int, p_prev: float, st: Any) -> tuple:
        """One stage of a frame's filter: (orifice or None, its node's pressure, conductance,
        accumulator, capacitance at the node (accumulator and oil, RC only), its part entries)."""
        key = ("stage", name, k, m, p_prev, st)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        node, pre, n, owned, p_n, q, inplace, start, _ = self._frame_static(name)
        here = node if k == m - 1 else f"{node}_f{k + 1}"
        prev = start if k == 0 else f"{node}_f{k}"
        o, g, p_here = None, 0.0, p_n
        own_or = inplace if k == 0 and st.diameter is not None else None
        if own_or is not None and abs(own_or.diameter - st.diameter) <= 1e-9 * st.diameter:
            o = self._cache.setdefault(("own_or", name, here), replace(own_or, ports=(prev, here)))
            p_here = p_prev - self._drop(o, q)
            g = self._conductance(o, q)
        elif st.diameter is not None:
            o = self._orifice(name, k, prev, here, st.diameter)
            p_here = p_prev - self._drop(o, q)
            g = self._conductance(o, q)
        same = [a for a in owned if here == node and abs(a.volume - st.volume) <= 1e-9 * st.volume]
        acc = same[0] if same else self._new_acc(name, k, here, st.volume, pre, n)
        c = 0.0
        if st.diameter is not None:
            oil = (self.parts[f"{node}_oil"][0] if here == node
                   else self._volume(here, self.lab.analysis.node_volume))
            c = self._cap(acc, p_here) + self._cap(oil, p_here)
        parts = self._stage_parts(acc, o, owned if here == node else (), () if own_or is None else (own_or,))
        hit = (o, p_here, g, acc, c, parts)
        self._cache[key] = hit
        return hit

    def _stage_parts(self, acc: Accumulator, o: Orifice | None, owned: tuple, owned_or: tuple) -> tuple:
        """What design_cost makes of one stage's accumulator and orifice against what the lab owns on
        its node (and the orifice it replaces): lists of accumulators bought, orifices bought,
        accumulators kept, orifices kept, accumulators removed, orifices removed."""
        key = ("parts", id(acc), id(o), tuple(map(id, owned)), tuple(map(id, owned_or)))
        hit = self._cache.get(key)
        if hit is None:
            local = design_cost(SimpleNamespace(accumulators=(acc,), orifices=() if o is None else (o,), loadframes=()),
                                SimpleNamespace(accumulators=owned, orifices=owned_or, loadframes=()), self.catalogue)
            hit = tuple([x for x in local[part] if x["kind"] == kind] for part in ("parts", "kept", "removed")
                        for kind in ("accumulator", "orifice"))
            self._cache[key] = hit
        return hit

    def _drop(self, o: Orifice, q: float) -> float:
        key = ("drop", id(o), q)
        dp = self._cache.get(key)
        if dp is None:
            dp = o.pressure_drop(q, self.lab.fluid)
            self._cache[key] = dp
        return dp

    def _frame_data(self, name: str, stages: tuple) -> tuple[_Frame, list[tuple], list[Orifice]]:
        """The local stamps of ``stages`` at frame ``name``, its stages' part entries and its new orifices."""
        node, _pre, _n, _owned, p_n, _q, inplace, _start, p_start = self._frame_static(name)
        m = len(stages)
        rc = stages[0].diameter is not None
        p_prev = p_start if rc else p_n
        g, c, parts, ors, accs = [], [], [], [], []
        for k, st in enumerate(stages):
            o, p_prev, gk, acc, ck, pk = self._stage(name, k, m, p_prev, st)
            g.append(gk)
            c.append(ck)
            parts.append(pk)
            accs.append(acc)
            if o is not None:
                ors.append(o)
        if rc and inplace is not None:
            fr = _Frame(True, g=tuple(g), c=tuple(c), lf_key=p_prev, inplace=True)
        if rc and inplace is None:
            tap = self._volume(f"{node}_tap", self.lab.analysis.node_volume)
            fr = _Frame(True, g=tuple(g), c=tuple(c), c_tap=self._cap(tap, p_n), lf_key=p_prev)
        if rc:
            try:
                self._lf_model(name, p_prev)
            except LabError as exc:            # starved behind the filter: the full solve stops there too
                raise _Starved(exc) from None
        else:
            fr = _Frame(False, c_delta=self._cap(accs[0], p_n) - self._removed_c(node, False))
        return fr, parts, ors

    def _volume(self, node: str, v: float) -> Volume:
        key = ("vol", node, v)
        x = self._cache.get(key)
        if x is None:
            x = Volume(f"{node}_oil", (node,), v)
            self._cache[key] = x
        return x

    def _drops(self, o: Orifice) -> dict[str, float] | None:
        key = ("drops", id(o))
        if key in self._cache:
            return self._cache[key]
        downstream = [x for x in self.lab.loadframes if x.ports[0] == o.ports[1]
                      or o.ports[1].startswith(x.ports[0] + "_f") or o.ports[1] == x.ports[0]]
        lfo = downstream[0] if downstream else self.frames[self.dstb]
        q_mean = self.op.flow[lfo.name]
        k, pcr = o.k(self._dens), o.p_cr(self._dens, self._nu)
        q_peak = max(peak_flow(x, x.loadframe(lfo.name), k, pcr) for x in self.peak_labs)
        d = {"mean_flow": q_mean, "mean_drop": orifice_pressure_drop(q_mean, k, pcr),
             "peak_flow": q_peak, "peak_drop": orifice_pressure_drop(q_peak, k, pcr)}
        self._cache[key] = d
        return d

    # ---- many candidates ----------------------------------------------------------------------
    def screen(self, designs: Sequence[Design]) -> list[Evaluation | LabError | None]:
        """Figures of every design (see module docstring); None where the full solve is needed.

        Parameters
        ----------
        designs : sequence of Design
            Candidates built on the base lab.

        Returns
        -------
        list of Evaluation, LabError or None
            One entry per design, in order: its evaluation; the LabError its full screen stops at
            (a loadframe with no operating state at the pressure the filter leaves it: the search
            counts it infeasible); None for the full solve.
        """
        out: list[Evaluation | LabError | None] = [None] * len(designs)
        if not self.supported:
            return out
        groups: dict[tuple, list[tuple[int, list[_Frame], list, list]]] = {}
        for i, d in enumerate(designs):
            starved: LabError | None = None
            try:
                frames, parts, ors = [], [], []
                if getattr(d, "compensation", None):
                    # a controller change moves the frame's own linear port: the full solve's
                    raise _Unrepresentable("a compensating controller")
                if getattr(d, "ahead", ()):
                    # a stage added in front of the lab's own filter moves its orifice to the last stage
                    raise _Unrepresentable("a stage in front of the lab's own filter")
                if len({self.frames[n].ports[0] if n in self.frames else n for n in d.stages}) < len(d.stages):
                    raise _Unrepresentable("two designed frames on one node")
                for name, stages in d.stages.items():
                    if not stages:
                        raise _Unrepresentable("a frame without stages")
                    self._check_frame(name, stages)
                    try:
                        fr, pk, o = self._frame_data(name, stages)
                    except _Starved as exc:
                        starved = starved or exc.error
                        continue
                    frames.append(fr)
                    parts += pk
                    ors += o
            except (_Unrepresentable, LabError):
                continue
            if starved is not None:
                out[i] = starved
                continue
            shape = tuple((name, len(st) if fr.rc else 0) for (name, st), fr in zip(d.stages.items(), frames,
                                                                                    strict=True))
            groups.setdefault(shape, []).append((i, frames, parts, ors))
        chunks = [(shape, members[i:i + _CHUNK]) for shape, members in groups.items()
                  for i in range(0, len(members), _CHUNK)]
        for shape, members in chunks:
            mm = [m[1] for m in members]
            ladder = self.ladder and all(self._one_port(nm) and not (m and self._frame_static(nm)[6] is not None)
                                         for nm, m in shape)
            figs = self._solve_ladder(shape, mm) if ladder else self._solve_group(shape, mm)
            fixed = self._untouched_parts(shape)
            for (i, _fr, parts, ors), fig in zip(members, figs, strict=True):
                out[i] = self._evaluation(designs[i], fig, parts, ors, fixed)
        return out

    def _untouched_parts(self, shape: tuple) -> tuple[list, list]:
        """design_cost's kept entries of the parts no designed frame touches: (accumulators, orifices)."""
        key = ("untouched", shape)
        hit = self._cache.get(key)
        if hit is None:
            nodes = {self.frames[n].ports[0] for n, _ in shape}
            gone = {id(self._frame_static(n)[6]) for n, m in shape if m and self._frame_static(n)[6] is not None}
            accs = tuple(a for _, a in self.raw_accs if not (a.side == "pressure" and a.ports[0] in nodes))
            ors = tuple(o for o in self.base.orifices if id(o) not in gone)
            kept = design_cost(SimpleNamespace(accumulators=accs, orifices=ors, loadframes=()),
                               SimpleNamespace(accumulators=accs, orifices=ors, loadframes=()), self.catalogue)["kept"]
            hit = ([x for x in kept if x["kind"] == "accumulator"], [x for x in kept if x["kind"] == "orifice"])
            self._cache[key] = hit
        return hit

    def _evaluation(self, design: Design, fig: dict[str, float], stage_parts: list, ors: list,
                    fixed: tuple[list, list]) -> Evaluation:
        ripple = 0.0
        if self.sine:      # the harmonic of the tracked sine: linear in the tracked amplitude
            ripple = float(fig["ripple"] * (self.q_harmonic * fig["track"]))
        lin: dict[str, Any] = {"ripple_amplitude": ripple, "crosstalk_proxy": fig.get("proxy", 0.0)}
        if self.base_ripple:
            lin["attenuation_db"] = -20 * math.log10(ripple / self.base_ripple) if ripple > 0 else math.inf
        lin["orifice_drops"] = {o.name: dict(self._drops(o)) for o in ors if o.name not in self.base_or_names}
        # design_cost of the designed lab, from its stages' entries: the parts on the designed nodes can
        # only match what the lab owns on those nodes (a part matches by its node), the rest is kept
        bought = [x for pk in stage_parts for x in pk[0]] + [x for pk in stage_parts for x in pk[1]]
        kept = (fixed[0] + [x for pk in stage_parts for x in pk[2]] + fixed[1]
                + [x for pk in stage_parts for x in pk[3]])
        removed = [x for pk in stage_parts for x in pk[4]]
        if len(removed) > 1:
            removed.sort(key=lambda x: self.acc_order[x["name"]])
        removed_or = [x for pk in stage_parts for x in pk[5]]
        if len(removed_or) > 1:
            removed_or.sort(key=lambda x: self.or_order[x["name"]])
        removed += removed_or
        parts = {"total": float(sum(i["cost"] for i in bought)), "parts": [dict(x) for x in bought],
                 "kept": [dict(x) for x in kept], "removed": [dict(x) for x in removed]}
        return DeferredEvaluation(design, self.base, parts["total"], lin, parts)

    def _solve_group(self, shape: tuple, members: list[list[_Frame]]) -> list[dict[str, float]]:
        """The figures of candidates of one shape: the bordered system of the module docstring."""
        net = self.net
        nc, nf = len(members), self.s.size
        if not nf:
            return [{} for _ in range(nc)]
        # unknowns: T (base nodes touched), then each RC frame's new nodes (N_f1 .. N)
        T: list[int] = []
        F: dict[str, list[int]] = {}
        inplace = {name: self._frame_static(name)[6] for name, m in shape if m}
        for name, m in shape:
            lf = self.frames[name]
            ports = [n for n in lf.ports if n != TANK] if m else [lf.ports[0]]
            if m and inplace[name] is not None:
                ports.append(inplace[name].ports[0])
            for n in ports:
                i = net._index[n]
                if i not in T:
                    T.append(i)
        t = len(T)
        nF = t
        for name, m in shape:
            if m:
                # new nodes: N_f1 .. and the frame's (N, moved off the tap); in place of the lab's
                # orifice the frame's node stays where it was (a base node), only N_f1 .. are new
                k_new = m - 1 if inplace[name] is not None else m
                F[name] = list(range(nF, nF + k_new))
                nF += k_new
        n = nF
        tpos = {net.nodes[i]: k for k, i in enumerate(T)}
        fnode = {name: (tpos[self.frames[name].ports[0]] if inplace[name] is not None else F[name][-1])
                 for name in inplace}
        cols = [self.T_all.index(i) for i in T]
        G_T = self.G_T[:, :, cols]                         # (nf, nn, t)
        G_TT = G_T[:, T, :]                                # (nf, t, t)
        s = self.s
        Lam = np.zeros((nc, nf, n, n), complex)
        for j, (name, m) in enumerate(shape):
            lf = self.frames[name]
            iN = tpos[lf.ports[0]]
            if not m:
                cd = np.array([mm[j].c_delta for mm in members])
                Lam[:, :, iN, iN] += cd[:, None] * s[None, :]
                continue
            # base components off the node: the loadframe, the accumulators, the oil; the tap's oil on
            Mb, k = self._base_lf_model(name)
            keep = [p for p in lf.ports if p != TANK]
            bi = [tpos[p] for p in keep]
            ib = np.ix_(bi, bi)
            Lam[:, :, ib[0], ib[1]] -= Mb[None, :, :k, :k]
            c_tap = np.array([mm[j].c_tap for mm in members]) - self._removed_c(lf.ports[0], True)
            Lam[:, :, iN, iN] += c_tap[:, None] * s[None, :]
            g = np.array([mm[j].g for mm in members])         # (nc, m)
            c = np.array([mm[j].c for mm in members])         # (nc, m)
            chain = [iN] + F[name]
            own = inplace[name]
            if own is not None:          # the lab's orifice comes out; the chain runs from its upstream node
                iU = tpos[own.ports[0]]
                g_old = float(self.parts[own.name][1].D[0, 0])
                Lam[:, :, iU, iU] -= g_old
                Lam[:, :, iN, iN] -= g_old
                Lam[:, :, iU, iN] += g_old
                Lam[:, :, iN, iU] += g_old
                chain = [iU] + F[name] + [iN]
            for kk in range(m):
                a, b = chain[kk], chain[kk + 1]
                gk = g[:, kk][:, None]
                Lam[:, :, a, a] += gk
                Lam[:, :, b, b] += gk
                Lam[:, :, a, b] -= gk
                Lam[:, :, b, a] -= gk
                Lam[:, :, b, b] += c[:, kk][:, None] * s[None, :]
            # the loadframe at its new supply pressure, on the last new node (and its return node)
            Mc = self._gather(name, members, j)               # (nc, nf, rows, cols)
            ci = [fnode[name]] + [tpos[p] for p in keep[1:]]
            ic = np.ix_(ci, ci)
            Lam[:, :, ic[0], ic[1]] += Mc[:, :, :k, :k]
        # P Lambda + J
        Mtx = np.empty_like(Lam)
        Mtx[:, :, :t, :] = G_TT[None] @ Lam[:, :, :t, :]
        Mtx[:, :, t:, :] = Lam[:, :, t:, :]
        Mtx[:, :, np.arange(t), np.arange(t)] += 1.0
        figs: list[dict[str, float]] = [{} for _ in range(nc)]
        for pname, inp, outp, _fr in self.problems:
            sl = self.slices[pname]
            val = self._problem(shape, members, fnode, tpos, T, G_T[sl], G_TT[sl], Lam[:, sl], Mtx[:, sl], pname,
                                inp, outp, sl)
            res = np.abs(val)
            for ci_, row in enumerate(res):
                figs[ci_][pname] = float(row.max()) if pname == "proxy" else float(row[0])
        return figs

    def _one_port(self, name: str) -> bool:
        """Whether the frame's port model has one hydraulic port (no return node)."""
        return sum(p != TANK for p in self.frames[name].ports) == 1

    def _solve_ladder(self, shape: tuple, members: list[list[_Frame]]) -> list[dict[str, float]]:
        """:meth:`_solve_group` for frames without a return node, elementwise over candidates x frequencies.

        Each RC filter is a ladder (series ``g_k``, shunt ``s c_k``, the loadframe's port admittance
        ``Y_L`` at the end) condensed node by node from the loadframe to the tap: a shunt ``Y`` behind
        ``g`` is ``rho Y`` at the node before it, ``rho = g / (g + Y)``, and a flow ``J`` injected at
        its far end arrives as ``rho J`` (Norton).  The tap then carries a 1-port shunt ``d`` (the
        condensed ladder less what the design takes off the node) and a source ``J_eq``, so
        ``Lambda_TT`` is diagonal and ``Lambda_TF`` is gone: ``(I + G_TT D) p_T = x_T + G_TT J_eq``,
        solved in closed form for one or two touched nodes.  The ladder's node pressures follow back
        from the tap's: ``p_k = J_k / (g_k + Y_k) + rho_k p_(k-1)``.
        """
        nc, nf = len(members), self.s.size
        if not nf:
            return [{} for _ in range(nc)]
        net = self.net
        names = [nm for nm, _ in shape]
        T = [net._index[self.frames[nm].ports[0]] for nm in names]
        t = len(T)
        cols = [self.T_all.index(i) for i in T]
        G_T = self.G_T[:, :, cols]                         # (nf, nn, t)
        G_TT = G_T[:, T, :]                                # (nf, t, t)
        s = self.s[None, :]
        d = np.zeros((t, nc, nf), complex)
        ladders: dict[str, tuple] = {}
        for j, (nm, m) in enumerate(shape):
            if not m:
                d[j] = np.array([mm[j].c_delta for mm in members])[:, None] * s
                continue
            Mc = self._gather(nm, members, j)            # (nc, nf, rows, cols)
            Mb, _k = self._base_lf_model(nm)
            g = np.array([mm[j].g for mm in members])        # (nc, m)
            c = np.array([mm[j].c for mm in members])
            y = Mc[:, :, 0, 0]
            rho, den = [None] * m, [None] * m
            for k in range(m - 1, -1, -1):
                y_in = c[:, k][:, None] * s + y
                den[k] = g[:, k][:, None] + y_in
                rho[k] = g[:, k][:, None] / den[k]
                y = rho[k] * y_in
            ctap = np.array([mm[j].c_tap for mm in members]) - self._removed_c(self.frames[nm].ports[0], True)
            d[j] = y + ctap[:, None] * s - Mb[None, :, 0, 0]
            ladders[nm] = (rho, den, Mc)
        # I + G_TT D, for every candidate and frequency
        A = [[(1.0 if a == b else 0.0) + G_TT[None, :, a, b] * d[b] for b in range(t)] for a in range(t)]
        rc = set(ladders)
        figs: list[dict[str, float]] = [{} for _ in range(nc)]
        for pname, inp, outp, _fr in self.problems:
            sl = self.slices[pname]
            obj, _, qty = inp.rpartition(".")
            moved = obj in rc and qty in ("command", "demand")
            x_full = self.x_ref[pname]["full"]              # (nf_p, nn)
            if moved:
                x_full = np.zeros_like(x_full)
            src = None
            J_eq: list[Any] = [None] * t
            if moved:
                rho, den, Mc = ladders[obj]
                src = -Mc[:, sl, 0, 1] if qty == "command" else -np.ones((nc, sl.stop - sl.start))
                tau = src
                for r_ in rho:
                    tau = tau * r_[:, sl]
                J_eq[names.index(obj)] = tau
            Gs = G_TT[sl]
            x_T = x_full[:, T]                              # (nf_p, t)
            As = [[x[:, sl] if isinstance(x, np.ndarray) else x for x in row] for row in A]
            r = [x_T[None, :, a] + sum(Gs[None, :, a, b] * J_eq[b] for b in range(t) if J_eq[b] is not None)
                 for a in range(t)]
            p_T = _small_solve(As, r)
            u = [(0.0 if J_eq[a] is None else J_eq[a]) - d[a][:, sl] * p_T[a] for a in range(t)]

            def node_p(nm: str, _p_T: list = p_T, _sl: slice = sl, _src: Any = src, _obj: str = obj) -> np.ndarray:
                rho, den, _ = ladders[nm]
                p = _p_T[names.index(nm)]
                m = len(rho)
                for k in range(m):
                    p = rho[k][:, _sl] * p
                    if _src is not None and _obj == nm:
                        Jk = _src
                        for r_ in rho[k + 1:]:
                            Jk = Jk * r_[:, _sl]
                        p = p + Jk / den[k][:, _sl]
                return p

            oobj, _, oqty = outp.rpartition(".")
            if oqty == "pressure":
                node = net.node_of(oobj)
                here = next((nm for nm in rc if self.frames[nm].ports[0] == node), None)
                if here is not None:
                    val = node_p(here)
                elif net._index[node] in T:
                    val = p_T[T.index(net._index[node])]
                else:
                    rr = net._index[node]
                    val = x_full[None, :, rr] + sum(G_T[None, sl, rr, a] * u[a] for a in range(t))
            elif oobj in rc:
                _, lp = self.parts[oobj]
                Mc = ladders[oobj][2]
                row = 1 + list(lp.outputs).index(oqty)
                val = Mc[:, sl, row, 0] * node_p(oobj)
                if moved and obj == oobj and qty == "command":
                    val = val + Mc[:, sl, row, 1]
            else:
                iz = net.ext_outputs.index(outp)
                Cz, Dz = self.Cz[sl, iz, :], self.Dz[sl, iz, :]
                CG = np.einsum("fa,fab->fb", Cz, G_T[sl])          # (nf, t)
                val = np.einsum("fa,fa->f", Cz, x_full)[None] + sum(CG[None, :, a] * u[a] for a in range(t))
                if not moved:
                    val = val + (Dz @ self.x_ref[pname]["w"])[None]
            res = np.abs(val)
            best = res.max(axis=1) if pname == "proxy" else res[:, 0]
            for ci_, v in enumerate(best.tolist()):
                figs[ci_][pname] = v
        return figs

    def _gather(self, name: str, members: list[list[_Frame]], j: int) -> np.ndarray:
        """The port models of frame ``name`` (``j``-th of the shape) of every member, (nc, nf, rows, cols)."""
        if self._gathered[0] is members and j in self._gathered[1]:
            return self._gathered[1][j]
        if self._gathered[0] is not members:
            self._gathered = (members, {})
        keys = [mm[j].lf_key for mm in members]
        uniq = {kk: i for i, kk in enumerate(dict.fromkeys(keys))}
        stack = np.stack([self._lf_model(name, kk)[0] for kk in uniq])
        out = stack[[uniq[kk] for kk in keys]]
        self._gathered[1][j] = out
        return out

    def _problem(self, shape: tuple, members: list, fnode: dict[str, int], tpos: dict[str, int], T: list[int],
                 G_T: np.ndarray, G_TT: np.ndarray, Lam: np.ndarray, Mtx: np.ndarray, pname: str, inp: str,
                 outp: str, sl: slice) -> np.ndarray:
        """One transfer (input -> output) of every candidate at the problem's frequencies."""
        net = self.net
        nc, nf, n = Lam.shape[0], Lam.shape[1], Lam.shape[2]
        t = len(T)
        rc = {name for name, m in shape if m}
        obj, _, qty = inp.rpartition(".")
        beta = np.zeros((nc, nf, n), complex)
        x_full = self.x_ref[pname]["full"]                  # (nf, nn)
        w = self.x_ref[pname]["w"]
        moved_input = obj in rc and qty in ("command", "demand")
        if moved_input:
            # the base's own rhs for this input is the moved frame's: take it out, put the candidate's in
            x_full = np.zeros_like(x_full)
            lf = self.frames[obj]
            if qty == "demand":
                beta[:, :, fnode[obj]] = -1.0
            else:
                j = [nm for nm, _ in shape].index(obj)
                Mc = self._gather(obj, members, j)[:, sl]
                keep = [p for p in lf.ports if p != TANK]
                ci = [fnode[obj]] + [tpos[p] for p in keep[1:]]
                k = len(keep)
                for r, c_ in enumerate(ci):
                    beta[:, :, c_] -= Mc[:, :, r, k]
        x_T = x_full[:, T]                                  # (nf, t)
        rhs = beta.copy()
        rhs[:, :, :t] = x_T[None] + np.einsum("fab,cfb->cfa", G_TT, beta[:, :, :t])
        p = np.linalg.solve(Mtx, rhs[..., None])[..., 0]   # (nc, nf, n)
        u = beta[:, :, :t] - np.einsum("cfab,cfb->cfa", Lam[:, :, :t, :], p)
        oobj, _, oqty = outp.rpartition(".")
        if oqty == "pressure":
            node = net.node_of(oobj)
            lf_here = next((nm for nm in rc if self.frames[nm].ports[0] == node), None)
            if lf_here is not None:
                return p[:, :, fnode[lf_here]]
            if node in tpos:
                return p[:, :, tpos[node]]
            r = net._index[node]
            return x_full[None, :, r] + np.einsum("fa,cfa->cf", G_T[:, r, :], u)
        # an exogenous output of a loadframe
        if oobj in rc:
            lf = self.frames[oobj]
            j = [nm for nm, _ in shape].index(oobj)
            Mc = self._gather(oobj, members, j)[:, sl]
            _, lp = self.parts[oobj]
            keep = [pp for pp in lf.ports if pp != TANK]
            k = len(keep)
            row = k + list(lp.outputs).index(oqty)
            ci = [fnode[oobj]] + [tpos[pp] for pp in keep[1:]]
            z = sum(Mc[:, :, row, r] * p[:, :, c_] for r, c_ in enumerate(ci))
            if moved_input and obj == oobj and qty == "command":
                z = z + Mc[:, :, row, k]
            return z
        iz = net.ext_outputs.index(outp)
        Cz, Dz = self.Cz[sl, iz, :], self.Dz[sl, iz, :]    # (nf, nn), (nf, nw)
        p_full_x = np.einsum("fa,fa->f", Cz, x_full)
        zz = p_full_x[None] + np.einsum("fa,fab,cfb->cf", Cz, G_T, u)
        if not moved_input:
            zz = zz + (Dz @ w)[None]
        return zz


def lowrank_supported(lab: Lab) -> bool:
    """Whether :class:`LowRankScreen` represents candidates on ``lab`` at all: a pressure-compensated
    pump and branches with closed-form drops (so a filter moves no pressure but its own nodes')."""
    if isinstance(lab.pump, FixedPump) or lab.reliefs:
        return False
    return all(hasattr(b, "pressure_drop") for b in lab.two_ports)


def _small_solve(A: list[list[np.ndarray]], r: list[np.ndarray]) -> list[np.ndarray]:
    """Solve ``A x = r`` elementwise for arrays of small systems given as nested lists of
    equal-shaped arrays: Cramer's rule for one or two unknowns, else numpy's batched LU."""
    t = len(r)
    if t == 1:
        return [r[0] / A[0][0]]
    if t == 2:
        det = A[0][0] * A[1][1] - A[0][1] * A[1][0]
        return [(r[0] * A[1][1] - A[0][1] * r[1]) / det, (A[0][0] * r[1] - A[1][0] * r[0]) / det]
    M = np.stack([np.stack(np.broadcast_arrays(*row), axis=-1) for row in A], axis=-2)
    x = np.linalg.solve(M, np.stack(np.broadcast_arrays(*r), axis=-1)[..., None])[..., 0]
    return [x[..., a] for a in range(t)]


def port_response(lp: LinearPort, s: np.ndarray) -> np.ndarray:
    """:meth:`linhydro.linear.LinearPort.response` at every ``s`` in one batched solve:
    ``M(s) = C (sI - A)^-1 B + D`` plus ``s C_i`` on the port diagonal, shape ``(len(s), rows, cols)``."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    n = lp.A.shape[0]
    if n:
        X = np.linalg.solve(s[:, None, None] * np.eye(n) - lp.A[None], np.broadcast_to(lp.B, (s.size, *lp.B.shape)))
        out = lp.C[None] @ X + lp.D[None]
    else:
        out = np.repeat(lp.D[None].astype(complex), s.size, axis=0)
    idx = np.arange(lp.nports)
    out[:, idx, idx] += s[:, None] * lp.port_capacitance[None, :]
    return out


def screen_designs(base: Lab, designs: Sequence[Design], target: Target, catalogue: Catalogue,
                   segments: dict[str, int], base_ripple: float | None = None,
                   scenarios: Sequence[Scenario | None] = (None,)) -> list[Evaluation | LabError | None]:
    """:func:`designer.search.screen`'s figures of many designs by low-rank updates of the base.

    Parameters
    ----------
    base : Lab
        The lab as it stands.
    designs : sequence of Design
        The candidates.
    target : Target
        The design target.
    catalogue : Catalogue
        Prices.
    segments : dict
        Segments per line, as :func:`designer.search.screen` takes them.
    base_ripple : float, optional
        The attenuation's reference [Pa].
    scenarios : sequence of Scenario or None
        The test program (the first sets the commands).

    Returns
    -------
    list of Evaluation, LabError or None
        One per design, in order; a LabError where the design's full screen raises it (a frame
        starved behind its filter: infeasible); None for a design the fast path does not
        represent (screen it with :func:`designer.search.screen`).
    """
    return LowRankScreen(base, target, catalogue, segments, base_ripple, scenarios).screen(designs)
