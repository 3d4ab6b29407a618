"""Build the nonlinear model of a lab from the same component objects as the linear analysis.

:func:`build_plant` turns a :class:`linhydro.lab.Lab` into flat arrays (nodes, line segments,
orifices, accumulators, pump, loadframes) for the kernel in :mod:`nonlinear.kernel`;
:func:`simulate` integrates it and returns :class:`nonlinear.measures.Traces`.

Where the nonlinear model needs what the linear one does not, it says so here:

* every node holds the lab's ``analysis.node_volume`` of oil (valve manifold, fittings) -- the
  linear model has the same volumes, as :class:`linhydro.components.Volume` components;
* line segments per line: the seed's rule (Eqs. 2.2.2-2.2.3, 15 % of the wavelength at the
  analysis frequency) unless given;
* a chamber never shrinks below 5 % of its half-stroke volume; the end stops are a stiff
  spring-damper (``K_STOP``, ``C_STOP``);
* a loadframe returns to the tank pressure, or, with a ``return_node``, into its return line
  (with the return accumulators on it); a branch to the node ``tank`` ends at the tank pressure;
* a fixed-pump lab starts from its static operating point at t = 0
  (:func:`linhydro.operating.static_operating_point`), the schedules at their first values;
* the valve lands' laminar transition is at ``linhydro.components.loadframe.VALVE_P_CR``.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.sparse import lil_matrix

from linhydro import pipeline
from linhydro.commands import Hold, Profile, Ramp, Sine, Step
from linhydro.components import TANK, FixedPump, Pump
from linhydro.components.loadframe import VALVE_P_CR
from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.schedule import Schedule
from nonlinear import kernel as _kernel
from nonlinear.kernel import LF_FIELDS, N_LF_STATES, make_kernel
from nonlinear.radau import RadauWork

__all__ = ["Plant", "build_plant", "simulate", "SimResult", "jacobian", "initial_state", "steady_state"]

#: the default integrator: Radau IIA compiled with the kernel (nonlinear.radau)
COMPILED_RADAU = "numba-Radau"
K_STOP = 1e8                # N/m
C_STOP = 1e5                # N s/m


@dataclass
class Plant:
    """Flat arrays of the lab for the kernel, plus the names to read the state by."""

    lab: Lab
    node_names: list[str]
    named_nodes: dict[str, int]
    arrays: tuple
    segments: dict[str, int]
    n_states: int
    lf_names: list[str]
    orifice_names: list[str]
    relief_names: list[str]
    tank_node: int = -1
    return_side: tuple[int, ...] = ()

    @property
    def n_aux(self) -> int:
        """Length of the kernel's algebraic-output vector (pump, loadframes, orifices, reliefs)."""
        return 1 + 3 * len(self.lf_names) + len(self.orifice_names) + len(self.relief_names)

    @property
    def nn(self) -> int:
        """Number of nodes (named and interior line nodes)."""
        return len(self.node_names)

    @property
    def nb(self) -> int:
        """Number of line segments."""
        return len(self.arrays[6])

    def lf_slice(self, j: int) -> slice:
        """Slice of loadframe j's states [x, v, pA, pB, z, u]."""
        s = self.nn + self.nb + 1 + N_LF_STATES * j
        return slice(s, s + N_LF_STATES)


def _command_row(cmd: object, path: str, profiles: list[np.ndarray] | None = None) -> list[float]:
    """The kernel's command columns; a profile's samples are appended to ``profiles``."""
    if isinstance(cmd, Profile):
        if profiles is None:
            raise LabError(path, "a profile command needs the plant's profile arrays.")
        start = sum(p.shape[1] for p in profiles)
        profiles.append(np.vstack([cmd.time, cmd.values]))
        return [4.0, float(start), float(cmd.time.size), 0, 0]
    if isinstance(cmd, Hold):
        return [0.0, 0, 0, 0, 0]
    if isinstance(cmd, Step):
        return [1.0, cmd.amplitude, cmd.time, 0, 0]
    if isinstance(cmd, Sine):
        return [2.0, cmd.amplitude, cmd.frequency, cmd.offset, cmd.start]
    if isinstance(cmd, Ramp):
        return [3.0, cmd.rate, cmd.start, cmd.duration, 0]
    raise LabError(path, f"the nonlinear checker does not know the command {cmd!r}.")


def _profile_arrays(profiles: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """All loadframes' recorded profiles end to end: (times, positions)."""
    if not profiles:
        return np.zeros(1), np.zeros(1)
    both = np.hstack(profiles)
    return np.ascontiguousarray(both[0]), np.ascontiguousarray(both[1])


def _tracking_time(kp: float, ki: float) -> float:
    """Anti-wind-up time constant of a loadframe's position loop: 10 ms, fast against every loop here."""
    return 0.01


def _pump_tracking_time(pump: Pump | FixedPump) -> float:
    """The pump compensator's anti-wind-up time constant; infinite (no anti-wind-up) when it is 0."""
    t_t = getattr(pump, "anti_windup_time", 0.01)
    return t_t if t_t > 0.0 else math.inf


def build_plant(lab: Lab, segments: dict[str, int] | None = None, f_max: float | None = None) -> Plant:
    """Arrays of ``lab`` for the kernel (see module docstring for the modelling choices).

    The lines are segmented for ``f_max``: the analysis frequency, or a declared pump ripple's
    frequency where that is higher (the ripple must travel the lines as they carry it).
    """
    fl = lab.fluid
    f_max = f_max or max(lab.analysis.max_frequency, lab.pump.ripple_frequency)
    if lab.pump.kd != 0.0:
        raise LabError("hpu.kd", "a derivative gain is not simulated by the nonlinear checker yet; set kd = 0.")
    names = lab.nodes()
    if any(TANK in c.ports for c in lab.components()):
        names.append(TANK)
    index = {n: i for i, n in enumerate(names)}
    vol_over_beta = {n: 0.0 for n in names}
    vol = {n: 0.0 for n in names}          # oil volume at each node (entrained and released air)
    br_a, br_b, br_inert, br_len, br_d, br_eps, br_uw = [], [], [], [], [], [], []
    segs: dict[str, int] = {}
    for ln in lab.lines:
        be = ln.beta_e(fl.bulk_modulus)
        n = (segments or {}).get(ln.name) or pipeline.segments_for_frequency(
            ln.length, ln.wave_speed(fl.bulk_modulus, fl.density), f_max)
        segs[ln.name] = n
        seg_len = ln.length / n
        a_pipe = pipeline.area(ln.inner_diameter)
        chain = [index[ln.ports[0]]]
        for k in range(1, n):
            nm = f"{ln.name}#{k}"
            index[nm] = len(names)
            names.append(nm)
            vol_over_beta[nm] = 0.0
            vol[nm] = 0.0
            chain.append(index[nm])
        chain.append(index[ln.ports[1]])
        for k in range(n):
            a, b = chain[k], chain[k + 1]
            br_a.append(a)
            br_b.append(b)
            br_inert.append(fl.density * seg_len / a_pipe)
            br_len.append(seg_len)
            br_d.append(ln.inner_diameter)
            br_eps.append(ln.roughness / ln.inner_diameter)
            br_uw.append(ln.unsteady_friction)
            for node, share in ((a, 0.5), (b, 0.5)):
                vol_over_beta[names[node]] += share * a_pipe * seg_len / be
                vol[names[node]] += share * a_pipe * seg_len
    for v in lab.volumes:
        vol_over_beta[v.ports[0]] += v.volume / fl.bulk_modulus
        vol[v.ports[0]] += v.volume
    accs = list(lab.circuit_accumulators)
    for a in accs:
        vol_over_beta[a.ports[0]] += a.port_volume / fl.bulk_modulus
        vol[a.ports[0]] += a.port_volume
    tank_node = index.get(TANK, -1)
    if tank_node >= 0:
        vol_over_beta[TANK] = 1.0      # held at the tank pressure (the kernel zeroes its rate)
    c_oil = np.array([vol_over_beta[n] for n in names])
    sch_t: list[float] = []
    sch_v: list[float] = []

    def schedule(sc: Schedule | None) -> tuple[int, int]:
        if sc is None:
            return 0, 0
        st, sv = sc.arrays()
        start = len(sch_t)
        sch_t.extend(st)
        sch_v.extend(sv)
        return start, st.size
    acc_arrays = (np.array([index[a.ports[0]] for a in accs], dtype=np.int64),
                  np.array([a.volume for a in accs]), np.array([a.precharge for a in accs]),
                  np.array([a.polytropic_exponent for a in accs]),
                  np.array([a.min_gas_fraction * a.volume for a in accs]))
    ors = list(lab.orifices)
    or_arrays = (np.array([index[o.ports[0]] for o in ors], dtype=np.int64),
                 np.array([index[o.ports[1]] for o in ors], dtype=np.int64),
                 np.array([o.k(fl.density) for o in ors]),
                 np.array([o.p_cr(fl.density, fl.kinematic_viscosity) for o in ors]))
    or_sched = np.array([schedule(o.opening) for o in ors], dtype=np.int64).reshape(len(ors), 2)
    rvs = list(lab.reliefs)
    rv_rows = []
    for r in rvs:
        sc = r.setting if isinstance(r.setting, Schedule) else None
        const = 0.0 if sc is not None else float(r.setting)
        rv_rows.append([r.gain, r.transition, const, *schedule(sc)])
    rv_arrays = (np.array([index[r.ports[0]] for r in rvs], dtype=np.int64),
                 np.array([index[r.ports[1]] for r in rvs], dtype=np.int64),
                 np.array(rv_rows, dtype=float).reshape(len(rvs), 5))
    pump = lab.pump
    fixed = isinstance(pump, FixedPump)
    pump_p = np.array([pump.set_pressure, pump.max_flow, pump.leak_conductance, pump.kp, pump.ki,
                       _pump_tracking_time(pump), pump.displacement_flow if fixed else 0.0,
                       pump.response_time, pump.max_flow_rate, pump.flow_ripple, pump.ripple_frequency,
                       pump.ripple_phase, pump.compensator_delay])
    rows = []
    profiles: list[np.ndarray] = []
    for lf in lab.loadframes:
        rows.append([lf.piston_area, lf.rod_mass, lf.stroke, lf.dead_volume, lf.viscous_friction,
                     lf.leakage_coefficient, lf.k_land, VALVE_P_CR, lf.kp, lf.ki,
                     2 * math.pi * lf.valve_bandwidth, K_STOP, C_STOP]
                    + _command_row(lf.command, f"loadframe.{lf.name}.command", profiles)
                    + [lf.valve_null_opening, _tracking_time(lf.kp, lf.ki), lf.coulomb_friction,
                       lf.stribeck_friction, lf.breakaway_velocity, lf.specimen_stiffness, lf.valve_overlap])
    lf_p = np.array(rows, dtype=float).reshape(len(rows), len(LF_FIELDS))
    arrays = (c_oil, *acc_arrays, np.array(br_a, dtype=np.int64), np.array(br_b, dtype=np.int64),
              np.array(br_inert), np.array(br_len), np.array(br_d), np.array(br_eps), *or_arrays,
              int(index[pump.ports[0]]), pump_p,
              np.array([index[lf.ports[0]] for lf in lab.loadframes], dtype=np.int64), lf_p,
              np.array([fl.bulk_modulus, fl.density, fl.kinematic_viscosity, lab.tank_pressure,
                        fl.air_release_fraction, fl.entrained_air, fl.entrained_air_exponent]),
              *_profile_arrays(profiles), or_sched, *rv_arrays,
              np.array(sch_t if sch_t else [0.0]), np.array(sch_v if sch_v else [0.0]), int(tank_node),
              np.array([index[lf.return_node] if lf.return_node else -1 for lf in lab.loadframes], dtype=np.int64),
              np.array([0.0 if n == TANK else vol[n] for n in names]))
    # three unsteady-friction states per segment of a line that has them, after the loadframes
    uf_base = len(names) + len(br_a) + 1 + N_LF_STATES * len(rows)
    br_ui = np.full(len(br_a), -1, dtype=np.int64)
    k_uf = 0
    for k, w in enumerate(br_uw):
        if w > 0:
            br_ui[k] = uf_base + 3 * k_uf
            k_uf += 1
    arrays = (*arrays, np.array(br_uw, dtype=float), br_ui)
    n_states = uf_base + 3 * k_uf + 2     # ... | unsteady friction | w_delay | q_pump
    ret = _return_side(lab)
    ret_lines = [ln.name for ln in lab.lines if set(ln.ports) <= ret | {TANK}]
    ret_idx = tuple(sorted({index[n] for n in ret} | {
        index[nm] for ln in ret_lines for nm in names if nm.startswith(f"{ln}#")}))
    return Plant(lab, names, {n: index[n] for n in lab.nodes()}, arrays, segs, n_states,
                 [lf.name for lf in lab.loadframes], [o.name for o in ors], [r.name for r in rvs], tank_node, ret_idx)


def _return_side(lab: Lab) -> set[str]:
    """Nodes of the loadframes' return trees (not on the pump's supply tree)."""
    from linhydro.operating import return_tree

    return set(return_tree(lab)[1]) - {TANK}


def initial_state(plant: Plant) -> np.ndarray:
    """Everything at rest at the set pressure: pump integral delivering the leakage flow.

    A fixed-pump lab starts instead from its static operating point at t = 0: node pressures and
    line flows (interior line nodes interpolated: the friction drop is uniform along a line).
    """
    lab = plant.lab
    if isinstance(lab.pump, FixedPump):
        return _static_initial_state(plant)
    y = np.zeros(plant.n_states)
    p_set = lab.pump.set_pressure
    y[: plant.nn] = p_set
    y[list(plant.return_side)] = lab.tank_pressure      # return lines start at rest at the tank's pressure
    if plant.tank_node >= 0:
        y[plant.tank_node] = lab.tank_pressure
    y[plant.nn + plant.nb] = lab.pump.leakage / lab.pump.ki if lab.pump.ki else 0.0
    if lab.pump.response_time > 0:
        y[-1] = lab.pump.leakage          # the compensator delivering the leakage flow
    if lab.pump.compensator_delay > 0:
        y[-2] = lab.pump.leakage          # its delay holding the same command
    for j in range(len(lab.loadframes)):
        s = plant.lf_slice(j)
        y[s.start + 2] = y[s.start + 3] = 0.5 * (p_set + lab.tank_pressure)
    return y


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
    k = 0
    for ln in lab.lines:
        n = plant.segments[ln.name]
        pa, pb = (op.pressure.get(p, lab.tank_pressure) for p in ln.ports)
        for j in range(1, n):
            y[index[f"{ln.name}#{j}"]] = pa + (pb - pa) * j / n
        y[plant.nn + k: plant.nn + k + n] = op.flow[ln.name]
        k += n
    for j in range(len(lab.loadframes)):
        s = plant.lf_slice(j)
        y[s.start + 2] = y[s.start + 3] = 0.5 * (y[int(plant.arrays[18][j])] + lab.tank_pressure)
    return y


def jacobian_sparsity(plant: Plant) -> lil_matrix:
    """Which states each derivative depends on (for grouped finite differences)."""
    n = plant.n_states
    nn, nb = plant.nn, plant.nb
    c_oil, *_ = plant.arrays
    br_a, br_b = plant.arrays[6], plant.arrays[7]
    or_a, or_b = plant.arrays[12], plant.arrays[13]
    pump_node, lf_node = plant.arrays[16], plant.arrays[18]
    S = lil_matrix((n, n), dtype=bool)
    for i in range(nn):
        S[i, i] = True
    br_ui = plant.arrays[-1]
    for k in range(nb):
        a, b, q = br_a[k], br_b[k], nn + k
        S[q, a] = S[q, b] = S[q, q] = True
        S[a, q] = S[b, q] = True
        if br_ui[k] >= 0:          # unsteady friction: the three states and the segment's dQ/dt
            uf = list(range(br_ui[k], br_ui[k] + 3))
            for r in (q, *uf):
                for c in (a, b, q, *uf):
                    S[r, c] = True
    rv_a, rv_b = plant.arrays[24], plant.arrays[25]
    for a, b in list(zip(or_a, or_b, strict=True)) + list(zip(rv_a, rv_b, strict=True)):
        S[a, a] = S[a, b] = S[b, a] = S[b, b] = True
    iz = nn + nb
    S[iz, pump_node] = S[iz, iz] = S[pump_node, iz] = True
    iq, iw = n - 1, n - 2          # the compensator's response, its delay
    S[iq, iq] = S[iq, pump_node] = S[iq, iz] = S[pump_node, iq] = True
    S[iw, iw] = S[iw, pump_node] = S[iw, iz] = S[iq, iw] = S[pump_node, iw] = True
    for j in range(len(lf_node)):
        s = plant.lf_slice(j)
        idx = list(range(s.start, s.stop)) + [int(lf_node[j])]
        if plant.arrays[30][j] >= 0:
            idx.append(int(plant.arrays[30][j]))
        for r in idx:
            for c in idx:
                S[r, c] = True
    return S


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


def simulate(lab: Lab, t_end: float, rtol: float = 1e-5, atol_scale: float = 1e-3,
             method: str = COMPILED_RADAU, compiled: bool = True, sample_rate: float = 2000.0,
             segments: dict[str, int] | None = None, max_wall: float = 600.0) -> SimResult:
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
        Absolute tolerance per state as a fraction of rtol times its typical size (as the seed's
        ode23t: 1 psi... scaled): pressures ``rtol*atol_scale*P_set``, flows ``... * Q_max``,
        positions ``... * stroke``.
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
    scale = np.empty(plant.n_states)
    scale[: plant.nn] = lab.pump.set_pressure
    scale[plant.nn: plant.nn + plant.nb] = lab.pump.max_flow
    scale[plant.nn + plant.nb] = lab.pump.max_flow / max(lab.pump.ki, 1e-30)
    scale[-1] = lab.pump.max_flow
    scale[plant.nn + plant.nb + 1 + N_LF_STATES * len(lab.loadframes): -1] = lab.pump.max_flow  # unsteady friction
    for j, lf in enumerate(lab.loadframes):
        s = plant.lf_slice(j)
        scale[s] = [lf.stroke, lf.stroke * 10, lab.pump.set_pressure, lab.pump.set_pressure,
                    lf.stroke / max(lf.ki, 1e-12) if lf.ki else 1.0, 1.0]
    atol = rtol * atol_scale * scale
    t_eval = np.append(np.arange(0.0, t_end, 1.0 / sample_rate), t_end)
    t_eval = t_eval[np.concatenate([np.diff(t_eval) > 1e-12, [True]])]
    too_slow = LabError("simulation", f"stopped after {max_wall:.0f} s of wall time before reaching "
                        f"t = {t_end:g} s; loosen rtol or shorten the run.")
    if method == COMPILED_RADAU and is_compiled:
        sol = _radau(_kernel.ADVANCE, rhs, arrays, aux, y0, t_end, t_eval, rtol, atol, scale, t_start, max_wall,
                     jacobian_sparsity(plant))
        if sol is None:
            raise too_slow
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
                     bool(sol.success), str(sol.message), warnings, sol.y, plant, used)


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


def _radau(advance, rhs, arrays: tuple, aux: np.ndarray, y0: np.ndarray, t_end: float, t_eval: np.ndarray,
           rtol: float, atol: np.ndarray, typ: np.ndarray, t_start: float, max_wall: float,
           sparsity: lil_matrix) -> _Solution | None:
    """Integrate with the compiled Radau (:mod:`nonlinear.radau`), in slices of 2000 steps so the
    wall-clock limit is checked; None when it is reached.  Slicing changes no step."""
    work = RadauWork.start(rhs, 0.0, y0, 1e-6, aux, arrays, sparsity)
    out = np.zeros((t_eval.size, y0.size))
    while True:
        status = work.advance(advance, t_end, 2000, rtol, atol, typ, t_eval, out, aux, arrays)
        if status != 1:
            break
        if _time.perf_counter() - t_start > max_wall:
            return None
    n_done = work.n_out
    message = {0: "The solver successfully reached the end of the integration interval.",
               -1: "Required step size is less than spacing between numbers."}[status]
    return _Solution(t_eval[:n_done], out[:n_done].T, work.nfev, work.njev, work.nsteps, status == 0, message)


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
    """Evaluate the algebraic outputs (flows, spool, command) at the output samples."""
    nl = len(plant.lf_names)
    aux_all = np.zeros((n_aux, t.size))
    dy = np.empty(plant.n_states)
    aux = np.zeros(n_aux)
    for k in range(t.size):
        rhs(t[k], y[:, k], dy, aux, *plant.arrays)
        aux_all[:, k] = aux
    sig: dict[str, np.ndarray] = {}
    for name, i in plant.named_nodes.items():
        sig[f"{name}.pressure"] = y[i]
    sig[f"{plant.lab.pump.name}.flow"] = aux_all[0]
    for j, name in enumerate(plant.lf_names):
        s = plant.lf_slice(j)
        sig[f"{name}.position"] = y[s.start]
        sig[f"{name}.velocity"] = y[s.start + 1]
        sig[f"{name}.pressure_a"] = y[s.start + 2]
        sig[f"{name}.pressure_b"] = y[s.start + 3]
        sig[f"{name}.flow"] = aux_all[1 + j]
        sig[f"{name}.spool"] = aux_all[1 + nl + j]
        sig[f"{name}.command"] = aux_all[1 + 2 * nl + j]
        sig[f"{name}.error"] = sig[f"{name}.command"] - sig[f"{name}.position"]
    for k, name in enumerate(plant.orifice_names + plant.relief_names):
        o = plant.lab.component(name)
        sig[f"{name}.flow"] = aux_all[1 + 3 * nl + k]
        pa, pb = (y[plant.named_nodes[p]] if p != TANK else np.full(t.size, plant.lab.tank_pressure)
                  for p in o.ports)
        sig[f"{name}.dp"] = pa - pb
    k = plant.nn
    for ln in plant.lab.lines:          # a line's flow at its `from` end, where a flow meter would sit
        sig[f"{ln.name}.flow"] = y[k]
        k += plant.segments[ln.name]
    return sig
