"""The nonlinear lab equations as one loop-style kernel, compiled by numba when it is present.

The kernel is written once.  ``rhs`` runs compiled (``numba.njit``) or, with
``compiled=False``, as plain Python/NumPy -- the same source either way, so the speed benchmark
compares like with like.  The physics functions it calls are the components' own
(:func:`linhydro.components.orifice.orifice_flow`, :func:`linhydro.components.loadframe.valve_flows`,
:func:`linhydro.pipeline.darcy_drop`); numba compiles those same functions.

State layout (see :class:`nonlinear.model.Plant`)::

    y = [P_node (nn) | Q_branch (nb) | z_pump | per loadframe: x, v, p_A, p_B, z, u
         | per segment with unsteady friction: y_1, y_2, y_3 | w_delay | q_pump]

``q_pump`` is the delivered flow behind the compensator's lag (unused, held at 0, without one);
``w_delay`` the state of its dead time's Pade approximant (likewise).

The tank, where a branch ends at it, is a node held at the tank pressure (its rate is zero).

Equations (the seed's numbers):

* node:   (sum_k V_k/beta_k + C_acc(P)) dP/dt = sum of flows in  (Eq. 2.2.7 with the accumulators'
  gas law Eqs. 2.2.8-2.2.9 in differential form, C_acc = V_gas/(nP) + V_F/beta above precharge;
  below atmospheric pressure the oil's released air, linhydro.fluid.release_compliance; the oil's
  entrained air, if it carries any, adds V dkappa(P) at each node and chamber,
  linhydro.fluid.entrained_air_excess);
* branch (line segment): I dQ/dt = P_a - P_b - dp_friction(Q) - dp_unsteady(y)   (Eqs. 2.2.4-2.2.6;
  the unsteady, frequency-dependent part where the line has it: linhydro.pipeline.unsteady_friction_drop,
  its three states' rates unsteady_friction_rates);
* orifice: Q = a(t) K dp/(dp^2 + p_cr^2)^(1/4)                   (Eq. 2.2.1, laminar near 0; a(t) the
  opening schedule of a switching valve, 1 for a fixed orifice);
* relief valve: Q = G w [softplus((dp - p_set(t))/w) - softplus(-p_set/w)]
                                                                  (linhydro.components.relief);
* pump:   Q = clip(kp e + ki z, 0, Q_max), dz/dt = e + (clip(I) - I)/(ki T_t) with I = ki z:
  the integral term cannot wind up beyond the output range, and the RHS stays continuous
  (back-calculation; Astrom & Hagglund, *PID Controllers*, 1995, 3.5); T_t = inf (the lab's
  ``anti_windup_time = 0``) lets it wind up, as Simulink's PID block does by default;
  leakage G_leak P                                               (section 2.2.2.1, Table 2.2);
  optionally a dead time (first-order Pade) and a first-order compensator response with a
  stroking-rate limit, dq/dt = R tanh((Q - q)/(T_r R))            (linhydro.components.pump);
  a fixed-displacement pump has kp = ki = 0 and delivers Q_d - G_leak P
  (linhydro.components.fixed_pump); either delivery times 1 + a sin(2 pi f t + phi), the pistons'
  flow ripple (linhydro.components.ripple);
* loadframe: 4-way valve lands, two chambers, rod mass, seal friction (viscous, Coulomb,
  Stribeck: linhydro.components.loadframe.friction_force), a specimen's stiffness, end stops,
  position PI with anti-wind-up, optional first-order spool      (Eqs. 2.2.10-2.2.15); its
  return lands discharge into its return node (a return line to the tank) if it has one.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable

import numpy as np

from linhydro.components.fixed_pump import fixed_pump_flow
from linhydro.components.loadframe import friction_force, opening, valve_flows
from linhydro.components.orifice import orifice_flow
from linhydro.components.relief import relief_flow
from linhydro.components.ripple import ripple_factor
from linhydro.fluid import entrained_air_excess, release_compliance
from linhydro.pipeline import darcy_drop, unsteady_friction_drop, unsteady_friction_rates
from nonlinear.radau import make_advance

__all__ = ["LF_FIELDS", "N_LF_STATES", "make_kernel", "command_value", "ADVANCE"]

#: columns of the loadframe parameter table
LF_FIELDS = ("area", "mass", "stroke", "v_dead", "friction", "leak", "k_land", "p_cr", "kp", "ki",
             "w_valve", "k_stop", "c_stop", "cmd_kind", "c1", "c2", "c3", "c4", "null_opening", "t_track",
             "coulomb", "stribeck", "v_brk", "k_spec", "overlap")
N_LF_STATES = 6



def command_value(kind: float, c1: float, c2: float, c3: float, c4: float, t: float) -> float:
    """Position command r(t) [m] of a loadframe, as :mod:`linhydro.commands` defines it.

    kind 0 hold; 1 step (c1 amplitude, c2 time); 2 sine (c1 amplitude, c2 frequency, c3 offset,
    c4 start); 3 ramp (c1 rate, c2 start, c3 duration).  Kind 4 (a recorded profile) is
    interpolated in the kernel itself from the plant's profile arrays.
    """
    if kind == 1.0:
        return c1 if t >= c2 else 0.0
    if kind == 2.0:
        tt = t - c4
        if tt < 0.0:
            tt = 0.0
        return c3 + c1 * math.sin(2.0 * math.pi * c2 * tt)
    if kind == 3.0:
        tt = t - c2
        if tt < 0.0:
            tt = 0.0
        if tt > c3:
            tt = c3
        return c1 * tt
    return 0.0


def _rhs(t, y, dy, aux, c_oil, acc_node, acc_vt, acc_pre, acc_n, acc_vmin,
         br_a, br_b, br_inert, br_len, br_d, br_eps, or_a, or_b, or_k, or_pcr,
         pump_node, pump_p, lf_node, lf_p, fluid, prof_t, prof_x, or_sched, rv_a, rv_b, rv_p, sch_t, sch_v,
         tank_node, lf_ret, node_vol, br_uw, br_ui):
    nn = c_oil.shape[0]
    nb = br_a.shape[0]
    beta, rho, nu, p_tank = fluid[0], fluid[1], fluid[2], fluid[3]
    alpha, x_air, n_air = fluid[4], fluid[5], fluid[6]
    qin = np.zeros(nn)
    # line segments
    for k in range(nb):
        a = br_a[k]
        b = br_b[k]
        q = y[nn + k]
        dp_f = _darcy(q, br_len[k], br_d[k], rho, nu, br_eps[k])
        j0 = br_ui[k]
        if j0 >= 0:         # frequency-dependent friction: Zielke's weighting function, Trikha's form
            dp_f += _uf_drop(y[j0] + y[j0 + 1] + y[j0 + 2], br_uw[k], br_len[k], br_d[k], rho, nu)
        dq = (y[a] - y[b] - dp_f) / br_inert[k]
        dy[nn + k] = dq
        if j0 >= 0:
            r1, r2, r3 = _uf_rates(y[j0], y[j0 + 1], y[j0 + 2], dq, br_d[k], nu)
            dy[j0] = r1
            dy[j0 + 1] = r2
            dy[j0 + 2] = r3
        qin[a] -= q
        qin[b] += q
    # orifices
    iaux = 1 + 3 * lf_node.shape[0]
    for k in range(or_a.shape[0]):
        a = or_a[k]
        b = or_b[k]
        kk = or_k[k]
        if or_sched[k, 1] > 0:      # a switching valve: its opening schedule
            i0 = or_sched[k, 0]
            kk *= np.interp(t, sch_t[i0:i0 + or_sched[k, 1]], sch_v[i0:i0 + or_sched[k, 1]])
        q = _orifice(y[a] - y[b], kk, or_pcr[k])
        qin[a] -= q
        qin[b] += q
        aux[iaux + k] = q
    # relief valves
    iaux += or_a.shape[0]
    for k in range(rv_a.shape[0]):
        a = rv_a[k]
        b = rv_b[k]
        p_s = rv_p[k, 2]
        if rv_p[k, 4] > 0:
            i0 = int(rv_p[k, 3])
            p_s = np.interp(t, sch_t[i0:i0 + int(rv_p[k, 4])], sch_v[i0:i0 + int(rv_p[k, 4])])
        q = _relief(y[a] - y[b], p_s, rv_p[k, 0], rv_p[k, 1])
        qin[a] -= q
        qin[b] += q
        aux[iaux + k] = q
    # pump
    iz = nn + nb
    pn = pump_node
    e = pump_p[0] - y[pn]
    u = pump_p[3] * e + pump_p[4] * y[iz]
    qp = min(max(u, 0.0), pump_p[1])
    iq = dy.shape[0] - 1            # the compensator's response state, last
    iw = iq - 1                     # its dead time's Pade state, before it
    if pump_p[12] > 0.0:            # (T_d/2) dw/dt = q_c - w; the delayed command 2 w - q_c
        dy[iw] = (qp - y[iw]) * 2.0 / pump_p[12]
        qp = min(max(2.0 * y[iw] - qp, 0.0), pump_p[1])
    else:
        dy[iw] = -y[iw]             # unused: no dead time
    if pump_p[7] > 0.0:             # the swashplate's lag, its stroking rate limited smoothly
        dq = (qp - y[iq]) / pump_p[7]
        if pump_p[8] > 0.0:
            dq = pump_p[8] * math.tanh(dq / pump_p[8])
        dy[iq] = dq
        qp = y[iq]
    else:
        dy[iq] = -y[iq]             # unused: the flow follows the PID at once
    # anti-wind-up: the integral term I = ki z is pulled back into the output range [0, Q_max]
    # with time constant T_t -- continuous in the state, so the solver keeps its steps
    dz = e
    if pump_p[4] > 0.0:
        i_term = pump_p[4] * y[iz]
        dz += (min(max(i_term, 0.0), pump_p[1]) - i_term) / (pump_p[4] * pump_p[5])
    else:
        dz = -y[iz]     # no integral action (a fixed pump): keep the unused state at 0
    dy[iz] = dz
    # the compensator's output plus Q_d - G_leak P (a fixed pump's law; Q_d = 0 for the PID pump,
    # whose case leakage is the same G_leak P)
    # the pistons' flow ripple multiplies the delivery (not the leakage)
    rf = _ripple(t, pump_p[9], pump_p[10], pump_p[11])
    qp *= rf
    q_fixed = _fixed_pump(y[pn], pump_p[6] * rf, pump_p[2])
    qin[pn] += qp + q_fixed
    aux[0] = qp if pump_p[6] == 0.0 else q_fixed
    # loadframes
    nl = lf_node.shape[0]
    for j in range(nl):
        s = nn + nb + 1 + N_LF_STATES * j
        x = y[s]
        v = y[s + 1]
        pa = y[s + 2]
        pb = y[s + 3]
        zi = y[s + 4]
        p = lf_p[j]
        area = p[0]
        if p[13] == 4.0:    # a recorded profile: samples prof_*[c1 : c1 + c2], linear interpolation
            i0 = int(p[14])
            r = np.interp(t, prof_t[i0:i0 + int(p[15])], prof_x[i0:i0 + int(p[15])])
        else:
            r = _command(p[13], p[14], p[15], p[16], p[17], t)
        err = r - x
        u_raw = p[8] * err + p[9] * zi
        uc = min(max(u_raw, -1.0), 1.0)
        dzi = err
        if p[9] > 0.0:
            i_term = p[9] * zi
            dzi += (min(max(i_term, -1.0), 1.0) - i_term) / (p[9] * p[19])
        if p[10] > 0.0:
            us = y[s + 5]
            dy[s + 5] = p[10] * (uc - us)
        else:
            us = uc
            dy[s + 5] = -y[s + 5]   # unused state when the spool is static: keep it at 0
        ps = y[lf_node[j]]
        pt = p_tank if lf_ret[j] < 0 else y[lf_ret[j]]     # a return line's start, or the tank
        qa, qb, q_s, q_r = _valve(us, ps, pt, pa, pb, p[6], p[7], p[18], p[24])
        half = p[2] * 0.5
        v_min = 0.05 * area * half + p[3]
        va = p[3] + area * (half + x)
        vb = p[3] + area * (half - x)
        if va < v_min:
            va = v_min
        if vb < v_min:
            vb = v_min
        leak = p[5] * (pa - pb)
        # each chamber's compressibility: the oil's and its entrained air's at the chamber's pressure
        dy[s + 2] = (qa - area * v - leak) / (va * (1.0 / beta + _air(pa, beta, x_air, n_air)))
        dy[s + 3] = (qb + area * v + leak) / (vb * (1.0 / beta + _air(pb, beta, x_air, n_air)))
        f_stop = 0.0
        if x > half:
            f_stop = -p[11] * (x - half) - p[12] * v
        elif x < -half:
            f_stop = -p[11] * (x + half) - p[12] * v
        f_fr = _friction(v, p[4], p[20], p[21], p[22])
        dy[s + 1] = (area * (pa - pb) - f_fr - p[23] * x + f_stop) / p[1]
        dy[s] = v
        dy[s + 4] = dzi
        qin[lf_node[j]] -= q_s
        if lf_ret[j] >= 0:
            qin[lf_ret[j]] += q_r
        aux[1 + j] = q_s
        aux[1 + nl + j] = us
        aux[1 + 2 * nl + j] = r
    # nodes: oil compliance plus the accumulators' gas
    cap = c_oil.copy()
    for k in range(acc_node.shape[0]):
        n = acc_node[k]
        pk = y[n]
        if pk > acc_pre[k]:
            kap = 1.0 / beta + _air(pk, beta, x_air, n_air)      # of the oil the accumulator holds
            vg = acc_vt[k] * (acc_pre[k] / pk) ** (1.0 / acc_n[k])
            if vg > acc_vmin[k]:
                cap[n] += vg / (acc_n[k] * pk) + (acc_vt[k] - vg) * kap
            else:
                cap[n] += (acc_vt[k] - acc_vmin[k]) * kap
    for n in range(nn):
        if x_air > 0.0:         # entrained air: the oil's compressibility grows as pressure falls
            cap[n] += node_vol[n] * _air(y[n], beta, x_air, n_air)
        if y[n] < 0.0:          # below atmospheric: released air (gaseous cavitation)
            cap[n] += _release(y[n], node_vol[n], alpha)
        dy[n] = qin[n] / cap[n]
    if tank_node >= 0:
        dy[tank_node] = 0.0


# The physics functions the kernel calls, by global name: Python's own for the plain kernel, and
# their numba-compiled twins for the compiled one (the same source either way).
_orifice, _valve, _darcy, _command, _relief = orifice_flow, valve_flows, darcy_drop, command_value, relief_flow
_release, _fixed_pump, _friction = release_compliance, fixed_pump_flow, friction_force
_ripple, _air = ripple_factor, entrained_air_excess
_uf_drop, _uf_rates = unsteady_friction_drop, unsteady_friction_rates
_PLAIN = types.FunctionType(_rhs.__code__, dict(globals()), "_rhs_plain")


def _clear_stale_cache() -> None:
    """Drop numba's cached kernel when a physics function it inlines has changed.

    numba keys its on-disk cache on this file alone; the component laws it compiles in live in
    other modules, so a changed ``orifice_flow`` would otherwise run in a stale cached kernel.
    A fingerprint of their source sits beside the cache; when it differs the cache goes.
    """
    import hashlib
    import inspect
    from pathlib import Path

    from linhydro.components.relief import _softplus

    deps = (orifice_flow, valve_flows, opening, darcy_drop, relief_flow, _softplus, release_compliance,
            fixed_pump_flow, friction_force, ripple_factor, unsteady_friction_drop, unsteady_friction_rates,
            entrained_air_excess, _rhs)
    digest = hashlib.sha256("".join(inspect.getsource(f) for f in deps).encode()).hexdigest()
    cache = Path(__file__).resolve().parent / "__pycache__"
    stamp = cache / "kernel_physics.sha256"
    # the kernel, the twins compiled against other functions (valve_flows, relief_flow), and the
    # integrator compiled against the kernel (nonlinear.radau, whose cache numba keys on radau.py)
    comp = Path(inspect.getsourcefile(valve_flows)).resolve().parent / "__pycache__"
    stale = [*cache.glob("kernel.*.nb[ic]"), *comp.glob("loadframe.valve_flows-*.nb[ic]"),
             *comp.glob("relief.relief_flow-*.nb[ic]"), *cache.glob("radau.*.nb[ic]")]
    try:
        if stamp.is_file() and stamp.read_text() == digest:
            return
        for f in stale:
            f.unlink()
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:     # a read-only install: numba falls back to compiling in memory
        pass


try:
    import numba

    _clear_stale_cache()

    _JIT = numba.njit(cache=True)
    _orifice = _JIT(orifice_flow)
    _darcy, _command, _release = _JIT(darcy_drop), _JIT(command_value), _JIT(release_compliance)
    _fixed_pump, _friction = _JIT(fixed_pump_flow), _JIT(friction_force)
    _ripple, _air = _JIT(ripple_factor), _JIT(entrained_air_excess)
    _uf_drop, _uf_rates = _JIT(unsteady_friction_drop), _JIT(unsteady_friction_rates)
    _relief = _JIT(types.FunctionType(relief_flow.__code__, {**relief_flow.__globals__,
                                                             "_softplus": _JIT(relief_flow.__globals__["_softplus"])},
                                      "relief_flow"))
    # valve_flows calls opening() and orifice_flow() by global name: compile it against their
    # compiled twins, from the same source
    _valve = _JIT(types.FunctionType(valve_flows.__code__, {**valve_flows.__globals__, "opening": _JIT(opening),
                                                            "orifice_flow": _orifice}, "valve_flows"))
    _COMPILED = _JIT(_rhs)
    #: the Radau IIA integrator compiled against the kernel (nonlinear.radau), cached on disk
    ADVANCE = make_advance(_COMPILED, cache=True)
except ImportError:  # pragma: no cover - numba is a dependency
    _COMPILED = None
    ADVANCE = None


def make_kernel(compiled: bool = True) -> tuple[Callable[..., None], bool]:
    """The RHS kernel ``rhs(t, y, dy, aux, *plant_arrays)``: numba-compiled, or plain Python.

    Returns
    -------
    (callable, bool)
        The kernel and whether it is the compiled one.  Compilation happens on the first call
        and is cached on disk (``__pycache__``) for later runs.
    """
    if compiled and _COMPILED is not None:
        return _COMPILED, True
    return _PLAIN, False
