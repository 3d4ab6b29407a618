"""Build the nonlinear model of a lab from the same component objects as the linear analysis.

:func:`build_plant` places every component of a :class:`linhydro.lab.Lab` in one state vector from
its own nonlinear form (``component.nonlinear(ctx)``: its parameter row, states, outputs and the
oil it holds), grouped by kind for the kernel in :mod:`nonlinear.kernel`; the plant reads states
and outputs back by component and name.  :func:`simulate` integrates it and returns the signals.

Where the nonlinear model needs what the linear one does not, it says so here:

* every node holds the lab's ``analysis.node_volume`` of oil (valve manifold, fittings) -- the
  linear model has the same volumes, as :class:`linhydro.components.Volume` components;
* line segments per line: the seed's rule (Eqs. 2.2.2-2.2.3, 15 % of the wavelength at the
  analysis frequency) unless given;
* a chamber never shrinks below 5 % of its half-stroke volume; the end stops are a stiff
  spring-damper (``linhydro.components.loadframe.K_STOP``, ``C_STOP``);
* a loadframe returns to the tank pressure, or, with a ``return_node``, into its return line
  (with the return accumulators on it); a branch to the node ``tank`` ends at the tank pressure;
* a fixed-pump lab starts from its static operating point at t = 0
  (:func:`linhydro.operating.static_operating_point`), the schedules at their first values;
* the valve lands' laminar transition is at ``linhydro.components.loadframe.VALVE_P_CR``.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.sparse import lil_matrix

from linhydro import lines as pipeline
from linhydro.components import TANK, FixedPump
from linhydro.components.base import NonlinearContext, NonlinearForm, fluid_row
from linhydro.components.registry import RATE_KINDS
from linhydro.errors import LabError
from linhydro.lab import Lab
from nonlinear import kernel as _kernel
from nonlinear.kernel import make_kernel
from nonlinear.radau import ADAPTIVE, RECORD, REPLAY, RadauWork

__all__ = ["Plant", "build_plant", "simulate", "SimResult", "ReplayError", "jacobian", "initial_state", "steady_state"]

#: the default integrator: Radau IIA compiled with the kernel (nonlinear.radau)
COMPILED_RADAU = "numba-Radau"

#: Absolute tolerance of each state as a fraction of ``rtol`` times its typical size
#: (:func:`state_scale`).  At the default rtol 1e-5 it is 21 Pa (0.003 psi) on a 3000 psi lab's
#: pressures and 0.15 um on a 150 mm stroke: two decades under a pressure transducer's or an LVDT's
#: resolution.  It was 1e-3 (0.2 Pa, 1.5 nm), which made the integrator follow sub-nanometre ringing
#: of a lightly damped actuator mode long after a step; on benchmarks/labs/datasheet_two_frames.toml
#: 0.1 takes 3.2x fewer steps with every check measure within 1e-4 of an LSODA rtol 1e-8 reference
#: (seed_baseline and tests/labs/three_frames.toml likewise; benchmarks/bench_any_lab.py prints it).
ATOL_SCALE = 0.1


@dataclass(frozen=True)
class Placed:
    """One component in the plant: its form, kind and where its states and outputs sit."""

    component: object
    form: NonlinearForm
    group: int              # its kind's index in RATE_KINDS (-1: no rates of its own)
    start: int              # its first state
    out: int                # its first output in the kernel's aux vector

    @property
    def states(self) -> slice:
        """Its states' slice of the state vector."""
        return slice(self.start, self.start + len(self.form.states))


@dataclass
class Plant:
    """The lab's components placed in one state vector, the kernel's arrays, and names to read by."""

    lab: Lab
    node_names: list[str]
    named_nodes: dict[str, int]
    arrays: tuple
    segments: dict[str, int]
    n_states: int
    placed: dict[str, Placed]
    n_aux: int
    tank_node: int = -1
    return_side: tuple[int, ...] = ()

    @property
    def nn(self) -> int:
        """Number of nodes (named and interior line nodes)."""
        return len(self.node_names)

    @property
    def lf_names(self) -> list[str]:
        """The loadframes' names, in the lab's order."""
        return [lf.name for lf in self.lab.loadframes]

    def states_of(self, name: str) -> slice:
        """Slice of component ``name``'s states (its ``nonlinear()`` form names them)."""
        return self.placed[name].states

    def state(self, name: str, state: str) -> int:
        """Index of state ``state`` (e.g. ``"pA"``) of component ``name``."""
        pl = self.placed[name]
        return pl.start + pl.form.states.index(state)

    def output(self, name: str, output: str) -> int:
        """Index in the kernel's aux vector of output ``output`` (e.g. ``"flow"``) of ``name``."""
        pl = self.placed[name]
        return pl.out + pl.form.outputs.index(output)

    def lf_slice(self, j: int) -> slice:
        """Slice of loadframe j's states [x, v, pA, pB, integral, derivative, spool]."""
        return self.states_of(self.lab.loadframes[j].name)


def build_plant(lab: Lab, segments: dict[str, int] | None = None, f_max: float | None = None) -> Plant:
    """The kernel's arrays of ``lab``: every component's nonlinear form, placed by its kind.

    Nodes first (the lab's, then each component's interior nodes), then each component's states
    in the lab's order.  The lines are segmented for ``f_max``: the analysis frequency, or a
    declared pump ripple's frequency where that is higher (the ripple must travel the lines as
    they carry it).
    """
    fl = lab.fluid
    f_max = f_max or max(lab.analysis.max_frequency, lab.pump.ripple_frequency)
    segs = {ln.name: (segments or {}).get(ln.name) or pipeline.segments_for_frequency(
        ln.length, ln.wave_speed(fl.bulk_modulus, fl.density), f_max) for ln in lab.lines}
    tab_t: list[float] = []
    tab_v: list[float] = []

    def series(times: np.ndarray, values: np.ndarray) -> tuple[int, int]:
        start = len(tab_t)
        tab_t.extend(np.asarray(times, dtype=float))
        tab_v.extend(np.asarray(values, dtype=float))
        return start, int(np.size(times))

    comps = list(lab.components())
    ctx = NonlinearContext(fl, lab.tank_pressure, lab.pump.set_pressure, lab.pump.max_flow, segs, series,
                           {c.name: c for c in comps})
    forms = [c.nonlinear(ctx) for c in comps]
    names = lab.nodes()
    if any(TANK in f.ports for f in forms):
        names.append(TANK)
    for f in forms:
        names.extend(f.interior)
    index = {n: i for i, n in enumerate(names)}
    c_oil = np.zeros(len(names))
    vol = np.zeros(len(names))           # oil volume at each node (its entrained and released air)
    for f in forms:
        for node, v, c in f.volumes:
            c_oil[index[node]] += c
            vol[index[node]] += v
    tank_node = index.get(TANK, -1)
    if tank_node >= 0:
        c_oil[tank_node], vol[tank_node] = 1.0, 0.0     # held at the tank pressure (its rate is 0)
    kind_index = {k.cls: i for i, k in enumerate(RATE_KINDS)}
    placed: dict[str, Placed] = {}
    n_states, n_aux = len(names), 0
    for c, f in zip(comps, forms, strict=True):
        placed[c.name] = Placed(c, f, kind_index.get(type(c), -1), n_states, n_aux)
        n_states += len(f.states)
        n_aux += len(f.outputs)
    groups: list[np.ndarray] = []
    for i, k in enumerate(RATE_KINDS):
        mine = [pl for pl in placed.values() if pl.group == i]
        width = max((len(pl.form.ports) for pl in mine), default=1)
        rows = np.array([pl.form.row for pl in mine], dtype=float).reshape(len(mine), len(k.columns))
        nodes = np.full((len(mine), width), -1, dtype=np.int64)
        for j, pl in enumerate(mine):
            nodes[j, :len(pl.form.ports)] = [index[n] if n else -1 for n in pl.form.ports]
        groups += [rows, nodes, np.array([pl.start for pl in mine], dtype=np.int64),
                   np.array([pl.out for pl in mine], dtype=np.int64)]
    arrays = (c_oil, vol, np.array(fluid_row(fl, lab.tank_pressure)), np.array(tab_t or [0.0]),
              np.array(tab_v or [0.0]), int(tank_node), *groups)
    ret = _return_side(lab)
    ret_lines = [ln.name for ln in lab.lines if set(ln.ports) <= ret | {TANK}]
    ret_idx = tuple(sorted({index[n] for n in ret} | {
        index[nm] for ln in ret_lines for nm in placed[ln].form.interior}))
    return Plant(lab, names, {n: index[n] for n in lab.nodes()}, arrays, segs, n_states, placed, n_aux,
                 tank_node, ret_idx)


def _return_side(lab: Lab) -> set[str]:
    """Nodes of the loadframes' return trees (not on the pump's supply tree)."""
    from linhydro.operating import return_tree

    return set(return_tree(lab)[1]) - {TANK}


def _component_initial(plant: Plant, y: np.ndarray, flows: Mapping[str, float]) -> None:
    """Each component's states at rest given the node pressures in ``y`` (its ``nonlinear_initial``)."""
    pressure = {n: float(y[i]) for i, n in enumerate(plant.node_names)}
    pressure.setdefault(TANK, plant.lab.tank_pressure)
    for name, pl in plant.placed.items():
        init = getattr(pl.component, "nonlinear_initial", None)
        if init is not None and pl.form.states:
            y[pl.states] = init(pl.form, pressure, flows.get(name, 0.0))


def initial_state(plant: Plant) -> np.ndarray:
    """Everything at rest at the set pressure: pump integral delivering the leakage flow.

    A fixed-pump lab starts instead from its static operating point at t = 0: node pressures and
    line flows (interior line nodes interpolated: the friction drop is uniform along a line).
    """
    lab = plant.lab
    if isinstance(lab.pump, FixedPump):
        return _static_initial_state(plant)
    y = np.zeros(plant.n_states)
    y[: plant.nn] = lab.pump.set_pressure
    y[list(plant.return_side)] = lab.tank_pressure      # return lines start at rest at the tank's pressure
    if plant.tank_node >= 0:
        y[plant.tank_node] = lab.tank_pressure
    _stations_at_rest(plant, y)
    _component_initial(plant, y, {})
    return y


def _stations_at_rest(plant: Plant, y: np.ndarray) -> None:
    """Start the nodes behind a component that sets its outlet at t = 0 there (a manifold off or
    in low mode: :meth:`linhydro.components.manifold.Manifold.initial_outlet_pressure`).

    The nodes behind are those the supply tree reaches through that component; the lines between
    them start level at that pressure.  Upstream components first, so a nested one has the last word.
    """
    from linhydro.operating import tree

    lab = plant.lab
    parent, order = tree(lab)
    index = {nm: i for i, nm in enumerate(plant.node_names)}
    for n in order:
        b, near = parent.get(n, (None, None))
        rest = getattr(b, "initial_outlet_pressure", None)
        if rest is None or n != b.ports[1]:
            continue
        p_out = rest(float(y[index[near]]), lab.tank_pressure)
        if p_out is None:
            continue
        behind = {n}
        for m in order[order.index(n) + 1:]:
            if parent[m][1] in behind:
                behind.add(m)
        for m in behind:
            y[index[m]] = p_out
        for ln in lab.lines:
            if set(ln.ports) <= behind:
                for j in range(1, plant.segments[ln.name]):
                    y[index[f"{ln.name}#{j}"]] = p_out


def _static_initial_state(plant: Plant) -> np.ndarray:
    from linhydro.operating import static_operating_point

    lab = plant.lab
    op = static_operating_point(lab, t=0.0)
    index = {nm: i for i, nm in enumerate(plant.node_names)}
    y = np.zeros(plant.n_states)
    for n, i in plant.named_nodes.items():
        y[i] = op.pressure[n]
    if plant.tank_node >= 0:
        y[plant.tank_node] = lab.tank_pressure
    for ln in lab.lines:
        n = plant.segments[ln.name]
        pa, pb = (op.pressure.get(p, lab.tank_pressure) for p in ln.ports)
        for j in range(1, n):
            y[index[f"{ln.name}#{j}"]] = pa + (pb - pa) * j / n
    _component_initial(plant, y, op.flow)
    return y


def state_scale(plant: Plant) -> np.ndarray:
    """Typical size of every state: the pressure scale at the nodes, each component's own beyond."""
    scale = np.empty(plant.n_states)
    scale[: plant.nn] = plant.lab.pump.set_pressure
    for pl in plant.placed.values():
        scale[pl.states] = pl.form.scale
    return scale


def jacobian_sparsity(plant: Plant) -> lil_matrix:
    """Which states each derivative depends on (for grouped finite differences).

    Every node on itself; within each component's blocks (:class:`NonlinearForm`), its states on
    its ports and states, its ports on its states (and on each other where the block says so).
    """
    n = plant.n_states
    S = lil_matrix((n, n), dtype=bool)
    for i in range(plant.nn):
        S[i, i] = True
    index = {nm: i for i, nm in enumerate(plant.node_names)}
    for pl in plant.placed.values():
        if pl.group < 0:
            continue
        f = pl.form
        everything = tuple(range(len(f.states)))
        for ports, states, feeds, coupled in f.blocks or ((tuple(range(len(f.ports))), everything, everything, True),):
            nodes = [index[f.ports[i]] for i in ports if f.ports[i]]
            own = [pl.start + i for i in states]
            for r in own:
                for c in nodes + own:
                    S[r, c] = True
            for r in nodes:
                for c in [pl.start + i for i in feeds] + (nodes if coupled else [r]):
                    S[r, c] = True
    return S


class ReplayError(LabError):
    """A replayed grid (``simulate(grid=...)``) did not carry the run: it ends before ``t_end``, or
    Newton does not converge on one of its steps (the lab's parameters moved too far from the run
    that chose it)."""


@dataclass
class SimResult:
    """Time traces and solver statistics of one run."""

    t: np.ndarray
    signals: dict[str, np.ndarray]
    nfev: int
    njev: int
    nsteps: int                     # accepted steps (0: unknown, SciPy's solve_ivp)
    wall_time: float
    compiled: bool
    success: bool
    message: str
    warnings: list[str]
    states: np.ndarray
    plant: Plant
    method: str = COMPILED_RADAU    # the integrator that ran (SciPy's name where SciPy's ran)
    #: each step's end (``simulate(record=True)``, or the grid replayed): what another run replays
    grid: np.ndarray | None = None


def simulate(lab: Lab, t_end: float, rtol: float = 1e-5, atol_scale: float = ATOL_SCALE,
             method: str = COMPILED_RADAU, compiled: bool = True, sample_rate: float = 2000.0,
             segments: dict[str, int] | None = None, max_wall: float = 600.0, record: bool = False,
             grid: np.ndarray | None = None) -> SimResult:
    """Integrate the lab's nonlinear model from rest for ``t_end`` seconds.

    Parameters
    ----------
    lab : Lab
        The lab (commands from its loadframes).
    t_end : float
        Simulated time [s], > 0.
    rtol : float
        Relative tolerance, in (0, 0.1].
    atol_scale : float
        Absolute tolerance per state as a fraction of rtol times its typical size
        (:data:`ATOL_SCALE` says why the default): pressures ``rtol*atol_scale*P_set``, flows
        ``... * Q_max``, positions ``... * stroke``.
    method : str
        ``"numba-Radau"`` (the default): Radau IIA compiled end to end with the kernel
        (:mod:`nonlinear.radau`, SciPy's algorithm step for step); or any
        ``scipy.integrate.solve_ivp`` method over the kernel (``benchmarks/bench_baseline.py``
        measures them).
    compiled : bool
        Use the numba-compiled kernel (False: the same kernel in plain Python/NumPy, integrated
        by SciPy; ``"numba-Radau"`` then means SciPy's own Radau).
    sample_rate : float
        Output sample rate [Hz].
    segments : dict, optional
        Segments per line (default: the seed's rule at the analysis frequency).
    max_wall : float
        Give up after this many seconds of wall time (a clear message, never a hang).
    record : bool
        Keep each step's end in ``SimResult.grid`` (the compiled Radau only).
    grid : ndarray, optional
        Take these steps (a recorded run's ``grid``, to ``t_end``) instead of choosing them:
        Newton iterated tighter, no error control (:data:`nonlinear.radau.REPLAY`), so two labs'
        runs on one grid differ smoothly in their parameters.  A grid that does not carry the run
        raises :class:`ReplayError`.
    """
    if not (t_end > 0 and math.isfinite(t_end)):
        raise LabError("t_end", f"got {t_end!r}; the simulated time must be a positive number of seconds.")
    if not (0 < rtol <= 0.1):
        raise LabError("rtol", f"got {rtol!r}; the relative tolerance must be in (0, 0.1].")
    plant = build_plant(lab, segments)
    rhs, is_compiled = make_kernel(compiled)
    arrays = plant.arrays
    n_aux = plant.n_aux
    aux = np.zeros(n_aux)
    t_start = _time.perf_counter()

    class _TooSlow(Exception):
        pass

    def f(t: float, y: np.ndarray) -> np.ndarray:
        dy = np.empty_like(y)
        rhs(t, y, dy, aux, *arrays)
        if _time.perf_counter() - t_start > max_wall:
            raise _TooSlow
        return dy

    y0 = initial_state(plant)
    scale = state_scale(plant)
    atol = rtol * atol_scale * scale
    t_eval = np.append(np.arange(0.0, t_end, 1.0 / sample_rate), t_end)
    t_eval = t_eval[np.concatenate([np.diff(t_eval) > 1e-12, [True]])]
    too_slow = LabError("simulation", f"stopped after {max_wall:.0f} s of wall time before reaching "
                        f"t = {t_end:g} s; loosen rtol or shorten the run.")
    if (record or grid is not None) and not (method == COMPILED_RADAU and is_compiled):
        raise LabError("simulation", "recording or replaying steps needs the compiled Radau (method "
                       f"{COMPILED_RADAU!r}, compiled=True).")
    if method == COMPILED_RADAU and is_compiled:
        sol = _radau(_kernel.advance(), rhs, arrays, aux, y0, t_end, t_eval, rtol, atol, scale, t_start, max_wall,
                     jacobian_sparsity(plant), grid, record)
        if sol is None:
            raise too_slow
        if grid is not None and not sol.success:
            raise ReplayError("simulation", sol.message)
    else:
        kw = {"jac_sparsity": jacobian_sparsity(plant)} if method in ("BDF", "Radau", COMPILED_RADAU) else {}
        try:
            sol = solve_ivp(f, (0.0, t_end), y0, method="Radau" if method == COMPILED_RADAU else method,
                            rtol=rtol, atol=atol, t_eval=t_eval, first_step=1e-6, **kw)
        except _TooSlow:
            raise too_slow from None
    wall = _time.perf_counter() - t_start
    signals = _record(plant, rhs, sol.t, sol.y, n_aux)
    warnings = []
    pmin, where = min((float(signals[f"{n}.pressure"].min()), n) for n in plant.named_nodes)
    if pmin < min(lab.tank_pressure, 0.0):
        warnings.append(f"the pressure at {where} fell to {pmin / 1e5:.3g} bar gauge, below atmospheric: the oil "
                        "released air there (gaseous cavitation, fluid.air_release_fraction); the model has no "
                        "vapour cavitation, so treat that node's transient with care.")
    for lf in lab.loadframes:
        if np.any(np.abs(signals[f"{lf.name}.spool"]) >= 1.0 - 1e-12):
            warnings.append(f"{lf.name}: the servovalve saturated (full opening) during the run.")
        if np.any(np.abs(signals[f"{lf.name}.position"]) > lf.stroke / 2):
            warnings.append(f"{lf.name}: the piston hit an end stop.")
    if not sol.success:
        raise LabError("simulation", f"the integrator failed at t = {sol.t[-1] if sol.t.size else 0:g} s: "
                       f"{sol.message}")
    ours = isinstance(sol, _Solution)
    nsteps = sol.nsteps if ours else 0      # 0: unknown (solve_ivp does not report its steps)
    used = COMPILED_RADAU if ours else ("Radau" if method == COMPILED_RADAU else method)
    return SimResult(sol.t, signals, sol.nfev, sol.njev, nsteps, wall, is_compiled,
                     bool(sol.success), str(sol.message), warnings, sol.y, plant, used,
                     sol.grid if ours else None)


@dataclass
class _Solution:
    """What :func:`simulate` reads of a solution (the fields of SciPy's OdeResult it uses)."""

    t: np.ndarray
    y: np.ndarray
    nfev: int
    njev: int
    nsteps: int
    success: bool
    message: str
    grid: np.ndarray | None = None      # each step's end, where recorded or replayed


def _radau(advance, rhs, arrays: tuple, aux: np.ndarray, y0: np.ndarray, t_end: float, t_eval: np.ndarray,
           rtol: float, atol: np.ndarray, typ: np.ndarray, t_start: float, max_wall: float,
           sparsity: lil_matrix, grid: np.ndarray | None = None, record: bool = False) -> _Solution | None:
    """Integrate with the compiled Radau (:mod:`nonlinear.radau`), in slices of 2000 steps so the
    wall-clock limit is checked; None when it is reached.  Slicing changes no step.

    ``record``: each step's end is kept (``_Solution.grid``); ``grid``: the steps are those
    (replay, :data:`nonlinear.radau.REPLAY`)."""
    slice_steps = 2000
    work = RadauWork.start(rhs, 0.0, y0, 1e-6, aux, arrays, sparsity)
    out = np.zeros((t_eval.size, y0.size))
    mode = REPLAY if grid is not None else (RECORD if record else ADAPTIVE)
    steps = np.asarray(grid, dtype=float) if grid is not None else np.empty(4 * slice_steps if record else 0)
    while True:
        if mode == RECORD and steps.size < work.nsteps + slice_steps:
            steps = np.concatenate([steps, np.empty(steps.size + slice_steps)])
        status = work.advance(advance, t_end, slice_steps, rtol, atol, typ, t_eval, out, aux, arrays, steps, mode)
        if status != 1:
            break
        if _time.perf_counter() - t_start > max_wall:
            return None
    n_done = work.n_out
    message = {0: "The solver successfully reached the end of the integration interval.",
               -1: "Required step size is less than spacing between numbers.",
               -2: f"the replayed grid did not carry the run (at step {work.nsteps} of {steps.size}: the grid ends "
                   "early, or Newton does not converge on its step)."}[status]
    return _Solution(t_eval[:n_done], out[:n_done].T, work.nfev, work.njev, work.nsteps, status == 0, message,
                     steps[:work.nsteps].copy() if mode == RECORD else (steps if mode == REPLAY else None))


def steady_state(plant: Plant, t: float = 0.0) -> np.ndarray:
    """The equilibrium at time t with the commands held at their values there (scipy root)."""
    from scipy.optimize import root

    rhs, _ = make_kernel(True)
    aux = np.zeros(plant.n_aux)
    y0 = initial_state(plant)
    scale = np.where(np.abs(y0) > 0, np.abs(y0), 1.0)
    scale[: plant.nn] = plant.lab.pump.set_pressure     # return-side nodes start at 0 Pa too

    def f(z: np.ndarray) -> np.ndarray:
        dy = np.empty_like(z)
        rhs(t, z * scale, dy, aux, *plant.arrays)
        r = dy * scale.max() / scale   # balance the units of the residuals
        if plant.tank_node >= 0:       # the tank is held at its pressure (its rate is 0 at any value)
            r[plant.tank_node] = (z[plant.tank_node] - y0[plant.tank_node] / scale[plant.tank_node]) * scale.max()
        return r

    sol = root(f, y0 / scale, method="hybr", tol=1e-12)
    # every state's rate below 1e-6 of its size per second
    if np.max(np.abs(f(sol.x)) / scale.max()) > 1e-6:
        raise LabError("steady state", f"no equilibrium found ({sol.message}).")
    return sol.x * scale


def jacobian(plant: Plant, y: np.ndarray, t: float = 0.0, eps: float = 1e-7) -> np.ndarray:
    """Forward-difference Jacobian of the kernel at (t, y), each state stepped by eps*max(|y|, scale).

    Forward (not central) differences: at a closed spool the valve law has a kink, and the linear
    model takes the u >= 0 side (:meth:`linhydro.components.Loadframe.linear`).
    """
    rhs, _ = make_kernel(True)
    n = y.size
    aux = np.zeros(plant.n_aux)
    f0 = np.empty(n)
    rhs(t, y, f0, aux, *plant.arrays)
    J = np.empty((n, n))
    f1 = np.empty(n)
    for k in range(n):
        h = eps * max(abs(y[k]), 1.0)
        yk = y.copy()
        yk[k] += h
        rhs(t, yk, f1, aux, *plant.arrays)
        J[:, k] = (f1 - f0) / h
    return J


def _record(plant: Plant, rhs, t: np.ndarray, y: np.ndarray, n_aux: int) -> dict[str, np.ndarray]:
    """The signals by name: node pressures, each component's states and outputs at the output samples.

    ``NAME.pressure`` at every named node; ``NAME.position``, ``.velocity``, ``.pressure_a``,
    ``.pressure_b``, ``.flow``, ``.spool``, ``.command``, ``.error`` of a loadframe; ``NAME.flow``
    (and ``.dp``) of a pump, orifice or relief valve; a line's flow at its ``from`` end.
    """
    loop = _kernel.outputs_loop() if rhs is _kernel.make_kernel(True)[0] else None
    if loop is not None:        # one compiled loop over the samples
        rows = np.zeros((t.size, n_aux))
        loop(np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(y.T, dtype=float), rows, *plant.arrays)
        aux_all = rows.T
    else:
        aux_all = np.zeros((n_aux, t.size))
        dy = np.empty(plant.n_states)
        aux = np.zeros(n_aux)
        for k in range(t.size):
            rhs(t[k], y[:, k], dy, aux, *plant.arrays)
            aux_all[:, k] = aux
    sig: dict[str, np.ndarray] = {}
    for name, i in plant.named_nodes.items():
        sig[f"{name}.pressure"] = y[i]
    loadframe_states = {"x": "position", "v": "velocity", "pA": "pressure_a", "pB": "pressure_b"}
    lab = plant.lab
    for name, pl in plant.placed.items():
        for k, out in enumerate(pl.form.outputs):
            sig[f"{name}.{out}"] = aux_all[pl.out + k]
        if pl.component in lab.loadframes:
            for st, sname in loadframe_states.items():
                sig[f"{name}.{sname}"] = y[plant.state(name, st)]
            sig[f"{name}.error"] = sig[f"{name}.command"] - sig[f"{name}.position"]
        elif pl.component in lab.lines:     # its flow at its `from` end, where a flow meter would sit
            sig[f"{name}.flow"] = y[pl.start]
        elif len(pl.component.ports) == 2 and pl.form.outputs:
            pa, pb = (y[plant.named_nodes[p]] if p != TANK else np.full(t.size, lab.tank_pressure)
                      for p in pl.component.ports)
            sig[f"{name}.dp"] = pa - pb
    return sig
