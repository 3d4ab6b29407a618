"""Radau IIA (order 5) integrator, compiled end to end with numba: no Python call per step.

The algorithm is SciPy's ``solve_ivp(method="Radau")`` (``scipy/integrate/_ivp/radau.py``, BSD-3;
E. Hairer & G. Wanner, *Solving Ordinary Differential Equations II*, 2nd ed., 1996, section IV.8),
step for step: the three-stage collocation system solved by simplified Newton in the
eigenbasis of the method's matrix (one real and one complex LU of ``mu/h I - J``), the same
Newton stopping rule, error estimate, step-size predictor (Gustafsson's), Jacobian reuse and
dense output.  Two things differ, both outside the method: the Jacobian is a plain forward
difference, each state stepped by ``sqrt(eps) max(|y_j|, typ_j)`` (SciPy adapts its increments),
and the LU factorisations are a small dense partial-pivoting routine (the lab's systems have a
few dozen states).

Why not the library: SciPy's Radau runs its step logic in Python (about 150 us per step on the
seed baseline, where the compiled kernel costs about 1 us per RHS); numbalsoda (a compiled
LSODA for numba) has no wheel for this Python and needs a Fortran compiler to build.

The integrator state lives in arrays owned by the caller (:class:`RadauWork`), so a run can be
advanced in slices (for a wall-clock limit and a progress bar) and resumes exactly where it
stopped: slicing does not change a single step.

A run can record its steps and another replay them (:data:`RECORD`, :data:`REPLAY`): the replay
takes the same steps with Newton iterated tighter and no error control, so its result is the
collocation solution on that grid, a smooth function of the model's parameters.  Finite
differences between replays on one grid are then the derivative of one discrete map, free of the
step-size controller's jumps (internal numerical differentiation: H. G. Bock, *Numerical treatment
of inverse problems in chemical reaction kinetics*, Springer Ser. Chem. Phys. 18, 1981; J.
Albersmeyer & H. G. Bock, *Sensitivity generation in an adaptive BDF-method*, 2008): a fit's
Jacobian by differences between adaptive runs carries the change in their step sequences, 11-65 %
of the difference on a two-frame lab at atol_scale 1 (:mod:`nonlinear.calibration.fit`).

The right-hand side is called by global name, ``_fun(t, y, dy, aux, *args)``.
:func:`make_advance` binds it: the lab kernel's binding is compiled once and cached on disk
(:func:`nonlinear.kernel.advance`); any other RHS (tests on closed forms) is compiled in memory.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["RadauWork", "make_advance", "column_groups", "band_order", "ADAPTIVE", "RECORD", "REPLAY"]

S6 = 6.0 ** 0.5
C = np.array([(4.0 - S6) / 10.0, (4.0 + S6) / 10.0, 1.0])
E = np.array([-13.0 - 7.0 * S6, -13.0 + 7.0 * S6, -1.0]) / 3.0
MU_REAL = 3.0 + 3.0 ** (2.0 / 3.0) - 3.0 ** (1.0 / 3.0)
MU_COMPLEX = complex(3.0 + 0.5 * (3.0 ** (1.0 / 3.0) - 3.0 ** (2.0 / 3.0)),
                     -0.5 * (3.0 ** (5.0 / 6.0) + 3.0 ** (7.0 / 6.0)))
T = np.array([
    [0.09443876248897524, -0.14125529502095421, 0.03002919410514742],
    [0.25021312296533332, 0.20412935229379994, -0.38294211275726192],
    [1.0, 1.0, 0.0]])
TI = np.array([
    [4.17871859155190428, 0.32768282076106237, 0.52337644549944951],
    [-4.17871859155190428, -0.32768282076106237, 0.47662355450055044],
    [0.50287263494578682, -2.57192694985560522, 0.59603920482822492]])
P = np.array([
    [13.0 / 3.0 + 7.0 * S6 / 3.0, -23.0 / 3.0 - 22.0 * S6 / 3.0, 10.0 / 3.0 + 5.0 * S6],
    [13.0 / 3.0 - 7.0 * S6 / 3.0, -23.0 / 3.0 + 22.0 * S6 / 3.0, 10.0 / 3.0 - 5.0 * S6],
    [1.0 / 3.0, -8.0 / 3.0, 10.0 / 3.0]])
NEWTON_MAXITER = 6
#: a replayed step's Newton tolerance, as a share of the usual one (``max(10 eps / rtol,
#: min(0.03, sqrt(rtol)))`` of the error scale ``atol + rtol |y|``), and its iterations at most: the
#: result is then the collocation solution to 1e-4 of the error scale or better, so two runs on one
#: grid differ by what their parameters change, not by where their Newton iterations stopped
REPLAY_NEWTON = 1e-1
REPLAY_MAXITER = 12
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EPS = float(np.finfo(float).eps)


#: how :func:`_advance` chooses its steps: by the error estimate; the same, writing each step's end to
#: a grid; on a grid given (replay)
ADAPTIVE, RECORD, REPLAY = 0, 1, 2

# indices into the scalar state vector ``RadauWork.st``
_T = 0  # current time
_H_ABS = 1  # next step size to try
_H_ABS_OLD = 2  # previous proposed step (-1: none)
_ERR_OLD = 3  # previous error norm (-1: none)
_CURRENT_JAC = 4  # 1 if J was evaluated at the current point
_HAVE_LU = 5  # 1 if the LU factors belong to the current step size
_HAVE_SOL = 6  # 1 once a step is taken (its collocation polynomial predicts Newton's start)
_T_OLD = 7  # start of the last step
_H_LAST = 8  # length of the last step
_NFEV = 9
_NJEV = 10
_NLU = 11
_NSTEPS = 12
_I_EVAL = 13  # next output sample to fill
_H_LU = 14  # the step the LU factors were made for
_NLOOSE = 15  # replayed steps whose Newton met only the usual tolerance, not the replay's
_K_GRID = 16  # replay: the grid point the run is heading for
_H_SUB = 17  # replay: the halved step a point that Newton could not reach in one is taken in (-1: none)
_NSUB = 18  # replay: halvings
_SIZE = 19


def _fun(t, y, dy, aux, *args):
    """The right-hand side: a placeholder that :func:`make_advance` replaces by the real one."""
    raise NotImplementedError("nonlinear.radau: compile the integrator with make_advance(fun)")


def _abs1(x):
    """``|Re x| + |Im x|``: the pivot's size, as LAPACK's complex routines measure it (``CABS1``;
    ``|x|`` for a real ``x``), without the square root of ``abs`` of a complex number."""
    return abs(x.real) + abs(x.imag)


def _lu_factor(a, piv, kl, ku):
    """In-place LU with partial pivoting of a square band matrix (real or complex).

    ``kl`` and ``ku`` are its lower and upper bandwidths (``n - 1`` each for a dense matrix).  As
    LAPACK's ``xGBTF2``: row interchanges stay within the ``kl`` rows below the diagonal, so U's
    upper bandwidth is at most ``kl + ku`` and each column's multipliers are the ``kl`` entries
    under it, left in place (not permuted by later interchanges: :func:`_lu_solve` applies the
    interchanges and multipliers step by step).  Cost ``n kl (kl + ku)`` instead of ``n^3 / 3``.
    The pivot is the entry largest in ``|Re| + |Im|`` (LAPACK's ``IxAMAX``), and each column's
    multipliers are its entries times the pivot's reciprocal (``xGBTF2``'s ``xSCAL``).  Only the
    band ``i - kl <= j <= i + kl + ku`` of ``a`` is read or written.
    """
    n = a.shape[0]
    for k in range(n):
        last_row = min(n - 1, k + kl)
        last_col = min(n - 1, k + kl + ku)
        p = k
        best = _abs1(a[k, k])
        for i in range(k + 1, last_row + 1):
            size = _abs1(a[i, k])
            if size > best:
                best = size
                p = i
        piv[k] = p
        if p != k:
            for j in range(k, last_col + 1):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        d = a[k, k]
        if d == 0:
            continue
        inv = 1.0 / d
        for i in range(k + 1, last_row + 1):
            m = a[i, k] * inv
            a[i, k] = m
            if m != 0:
                for j in range(k + 1, last_col + 1):
                    a[i, j] -= m * a[k, j]


def _lu_solve(lu, piv, b, kl, ku):
    """Solve in place with the factors of :func:`_lu_factor` (same bandwidths)."""
    n = lu.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
        bk = b[k]
        if bk != 0:
            for i in range(k + 1, min(n - 1, k + kl) + 1):
                b[i] -= lu[i, k] * bk
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, min(n - 1, i + kl + ku) + 1):
            s -= lu[i, j] * b[j]
        b[i] = s / lu[i, i]


def _solve(lu, piv, perm, kl, ku, b, tmp):
    """Solve ``M x = b`` in place, ``lu`` the factors of the permuted ``M[perm][:, perm]`` (:func:`_factor`)."""
    n = b.shape[0]
    for i in range(n):
        tmp[i] = b[perm[i]]
    _lu_solve(lu, piv, tmp, kl, ku)
    for i in range(n):
        b[perm[i]] = tmp[i]


def _rms(x, scale):
    s = 0.0
    for i in range(x.shape[0]):
        r = x[i] / scale[i]
        s += r * r
    return math.sqrt(s / x.shape[0])


def _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old):
    """Gustafsson's step-size predictor (Hairer & Wanner IV.8, eq. 8.25), as SciPy's."""
    if error_norm_old < 0.0 or h_abs_old < 0.0 or error_norm == 0.0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    if error_norm == 0.0:
        return math.inf
    return min(1.0, multiplier) * error_norm ** -0.25


def _jacobian(t, y, f, typ, J, ytmp, ftmp, d, aux, args, groups, n_groups, indptr, indices):
    """Forward differences, one RHS per group of structurally independent columns (Curtis,
    Powell & Reid 1974): column j's rows are ``indices[indptr[j]:indptr[j + 1]]``."""
    n = y.shape[0]
    for g in range(n_groups):
        ytmp[:] = y
        for j in range(n):
            if groups[j] == g:
                ytmp[j] = y[j] + math.sqrt(EPS) * max(abs(y[j]), typ[j])
                d[j] = ytmp[j] - y[j]
        _fun(t, ytmp, ftmp, aux, *args)
        for j in range(n):
            if groups[j] == g:
                for k in range(indptr[j], indptr[j + 1]):
                    i = indices[k]
                    J[i, j] = (ftmp[i] - f[i]) / d[j]


def _factor(h, J, lur, pr, luc, pc, perm, kl, ku):
    """LU factors of the Newton matrices ``mu/h I - J``, real and complex, with rows and columns
    in the band-narrowing order ``perm`` (:func:`band_order`)."""
    n = J.shape[0]
    mr = MU_REAL / h
    mc = MU_COMPLEX / h
    for i in range(n):       # the band the LU reads and writes (:func:`_lu_factor`), fill-in room included
        pi = perm[i]
        for j in range(max(0, i - kl), min(n, i + kl + ku + 1)):
            lur[i, j] = -J[pi, perm[j]]
            luc[i, j] = -J[pi, perm[j]]
        lur[i, i] += mr
        luc[i, i] += mc
    _lu_factor(lur, pr, kl, ku)
    _lu_factor(luc, pc, kl, ku)


def _collocation(t, y, h, z0, scale, tol, maxiter, lur, pr, luc, pc, perm, kl, ku, Z, W, F, ytmp, fr, fc, tr, tc,
                 aux, args, st):
    """Simplified Newton on the collocation system, at most ``maxiter`` iterations; returns
    (converged, iterations, rate)."""
    n = y.shape[0]
    mr = MU_REAL / h
    mc = MU_COMPLEX / h
    for i in range(3):
        for j in range(n):
            W[i, j] = TI[i, 0] * z0[0, j] + TI[i, 1] * z0[1, j] + TI[i, 2] * z0[2, j]
            Z[i, j] = z0[i, j]
    dw_norm_old = -1.0
    rate = -1.0
    converged = False
    k = 0
    for k in range(maxiter):
        finite = True
        for i in range(3):
            for j in range(n):
                ytmp[j] = y[j] + Z[i, j]
            _fun(t + h * C[i], ytmp, F[i], aux, *args)
            st[_NFEV] += 1
            for j in range(n):
                if not math.isfinite(F[i, j]):
                    finite = False
        if not finite:
            break
        s = 0.0
        for j in range(n):
            fr[j] = TI[0, 0] * F[0, j] + TI[0, 1] * F[1, j] + TI[0, 2] * F[2, j] - mr * W[0, j]
            fc[j] = (complex(TI[1, 0], TI[2, 0]) * F[0, j] + complex(TI[1, 1], TI[2, 1]) * F[1, j]
                     + complex(TI[1, 2], TI[2, 2]) * F[2, j] - mc * complex(W[1, j], W[2, j]))
        _solve(lur, pr, perm, kl, ku, fr, tr)
        _solve(luc, pc, perm, kl, ku, fc, tc)
        for j in range(n):
            a = fr[j] / scale[j]
            b = fc[j].real / scale[j]
            c = fc[j].imag / scale[j]
            s += a * a + b * b + c * c
        dw_norm = math.sqrt(s / (3 * n))
        if dw_norm_old >= 0.0:
            rate = dw_norm / dw_norm_old
        if rate >= 0.0 and (rate >= 1.0 or rate ** (maxiter - k) / (1.0 - rate) * dw_norm > tol):
            break
        for j in range(n):
            W[0, j] += fr[j]
            W[1, j] += fc[j].real
            W[2, j] += fc[j].imag
        for i in range(3):
            for j in range(n):
                Z[i, j] = T[i, 0] * W[0, j] + T[i, 1] * W[1, j] + T[i, 2] * W[2, j]
        if dw_norm == 0.0 or (rate >= 0.0 and rate / (1.0 - rate) * dw_norm < tol):
            converged = True
            break
        dw_norm_old = dw_norm
    return converged, k + 1, rate


def _newton_start(t, h, y, y_old, Q, st, z0, scale, atol, rtol):
    """Newton's start for a step of ``h`` from ``t``: the last step's collocation polynomial
    extrapolated to the stages (zero before the first step), and the error scale at ``y``."""
    n = y.shape[0]
    if st[_HAVE_SOL] > 0.0:
        for i in range(3):
            x = (t + h * C[i] - st[_T_OLD]) / st[_H_LAST]
            for j in range(n):
                z0[i, j] = y_old[j] + x * (Q[j, 0] + x * (Q[j, 1] + x * Q[j, 2])) - y[j]
    else:
        z0[:, :] = 0.0
    for j in range(n):
        scale[j] = atol[j] + abs(y[j]) * rtol


def _advance(t_bound, max_steps, rtol, atol, typ, y, f, J, lur, pr, luc, pc, perm, kl, ku, Z, Q, y_old, st,
             t_eval, out, aux, args, groups, n_groups, indptr, indices, grid, mode):
    """Take up to max_steps steps towards t_bound, filling out[i] at t_eval[i] on the way.

    ``mode`` 0: steps chosen by the error estimate; 1: the same, each accepted step's end written to
    ``grid[k]`` (k the step's number; the caller keeps ``grid`` long enough); 2 (replay): step k ends
    at ``grid[k]``, no error estimate, Newton iterated to :data:`REPLAY_NEWTON` of its usual
    tolerance (:data:`REPLAY_MAXITER` iterations), so that the result is the collocation solution on
    that grid, a smooth function of the RHS's parameters (module docstring).

    Returns 0 at t_bound, 1 after max_steps steps (call again), -1 if the step became too small
    (a singularity, or an RHS that is not finite however small the step), -2 in replay where the
    grid ends before t_bound or Newton does not converge on a step of it.
    """
    n = y.shape[0]
    newton_tol = max(10.0 * EPS / rtol, min(0.03, rtol ** 0.5))
    replay_tol = newton_tol * REPLAY_NEWTON
    z0 = np.empty((3, n))
    W = np.empty((3, n))
    F = np.empty((3, n))
    ytmp = np.empty(n)
    ftmp = np.empty(n)
    fr = np.empty(n)
    fc = np.empty(n, dtype=np.complex128)
    tr = np.empty(n)
    tc = np.empty(n, dtype=np.complex128)
    err = np.empty(n)
    ze = np.empty(n)
    scale = np.empty(n)
    y_new = np.empty(n)
    dj = np.empty(n)
    if st[_NJEV] == 0.0:        # the first call: the Jacobian at the start
        _jacobian(st[_T], y, f, typ, J, ytmp, ftmp, dj, aux, args, groups, n_groups, indptr, indices)
        st[_NFEV] += n_groups
        st[_NJEV] = 1.0
    i_eval = int(st[_I_EVAL])
    # an output sample at the current time (the start)
    while i_eval < t_eval.shape[0] and t_eval[i_eval] <= st[_T]:
        out[i_eval, :] = y
        i_eval += 1
    steps = 0
    while st[_T] < t_bound:
        if steps >= max_steps:
            st[_I_EVAL] = i_eval
            return 1
        t = st[_T]
        min_step = 10.0 * abs(np.nextafter(t, math.inf) - t)
        h_abs = st[_H_ABS]
        h_abs_old = st[_H_ABS_OLD]
        error_norm_old = st[_ERR_OLD]
        if h_abs < min_step:
            h_abs = min_step
            h_abs_old = -1.0
            error_norm_old = -1.0
        current_jac = st[_CURRENT_JAC] > 0.0
        have_lu = st[_HAVE_LU] > 0.0
        rejected = False
        accepted = False
        n_iter = 0
        rate = -1.0
        error_norm = 0.0
        safety = 0.9
        t_new = t
        h = h_abs
        if mode == 2:
            # the grid's next point; a step Newton cannot carry is taken in halves (the same halves
            # in every run that meets the same failure), so one stubborn step does not end the replay
            k_grid = int(st[_K_GRID])
            if k_grid >= grid.shape[0] or not grid[k_grid] > t:
                st[_I_EVAL] = i_eval
                return -2
            t_target = grid[k_grid]
            h = t_target - t
            if 0.0 < st[_H_SUB] < h:
                h = st[_H_SUB]
            while not accepted:
                if h < min_step:
                    st[_I_EVAL] = i_eval
                    return -2
                # (a remainder of rounding error is no step of its own)
                t_new = t_target if h >= (t_target - t) * (1.0 - 1e-9) else t + h
                h = t_new - t
                h_abs = h
                if h != st[_H_LU]:
                    have_lu = False
                _newton_start(t, h, y, y_old, Q, st, z0, scale, atol, rtol)
                converged = False
                tight = True        # the replay's tolerance first; where it stalls, the usual one
                while not converged:
                    if not have_lu:
                        _factor(h, J, lur, pr, luc, pc, perm, kl, ku)
                        st[_NLU] += 2
                        st[_H_LU] = h
                        have_lu = True
                    converged, n_iter, rate = _collocation(t, y, h, z0, scale, replay_tol if tight else newton_tol,
                                                           REPLAY_MAXITER if tight else NEWTON_MAXITER, lur, pr, luc,
                                                           pc, perm, kl, ku, Z, W, F, ytmp, fr, fc, tr, tc, aux, args,
                                                           st)
                    if not converged:
                        if current_jac:
                            if not tight:
                                break
                            tight = False
                            st[_NLOOSE] += 1
                            continue
                        _jacobian(t, y, f, typ, J, ytmp, ftmp, dj, aux, args, groups, n_groups, indptr, indices)
                        st[_NFEV] += n_groups
                        st[_NJEV] += 1
                        current_jac = True
                        have_lu = False
                if converged:
                    accepted = True
                else:
                    h *= 0.5
                    st[_H_SUB] = h
                    st[_NSUB] += 1
            for j in range(n):
                y_new[j] = y[j] + Z[2, j]
            if t_new == t_target:
                st[_K_GRID] += 1
                st[_H_SUB] = -1.0
        while not accepted:
            if h_abs < min_step:
                st[_I_EVAL] = i_eval
                return -1
            h = h_abs
            t_new = t + h
            if t_new > t_bound:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            _newton_start(t, h, y, y_old, Q, st, z0, scale, atol, rtol)
            converged = False
            while not converged:
                if not have_lu:
                    _factor(h, J, lur, pr, luc, pc, perm, kl, ku)
                    st[_NLU] += 2
                    st[_H_LU] = h
                    have_lu = True
                converged, n_iter, rate = _collocation(t, y, h, z0, scale, newton_tol, NEWTON_MAXITER, lur, pr, luc,
                                                       pc, perm, kl, ku, Z, W, F, ytmp, fr, fc, tr, tc, aux, args, st)
                if not converged:
                    if current_jac:
                        break
                    _jacobian(t, y, f, typ, J, ytmp, ftmp, dj, aux, args, groups, n_groups, indptr, indices)
                    st[_NFEV] += n_groups
                    st[_NJEV] += 1
                    current_jac = True
                    have_lu = False
            if not converged:
                h_abs *= 0.5
                have_lu = False
                continue
            for j in range(n):
                y_new[j] = y[j] + Z[2, j]
                ze[j] = (Z[0, j] * E[0] + Z[1, j] * E[1] + Z[2, j] * E[2]) / h
                err[j] = f[j] + ze[j]
            _solve(lur, pr, perm, kl, ku, err, tr)
            for j in range(n):
                scale[j] = atol[j] + max(abs(y[j]), abs(y_new[j])) * rtol
            error_norm = _rms(err, scale)
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            if rejected and error_norm > 1.0:
                for j in range(n):
                    ytmp[j] = y[j] + err[j]
                _fun(t, ytmp, ftmp, aux, *args)
                st[_NFEV] += 1
                for j in range(n):
                    err[j] = ftmp[j] + ze[j]
                _solve(lur, pr, perm, kl, ku, err, tr)
                error_norm = _rms(err, scale)
            if error_norm > 1.0:
                factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
                h_abs *= max(MIN_FACTOR, safety * factor)
                have_lu = False
                rejected = True
            else:
                accepted = True
        recompute_jac = n_iter > 2 and rate > 1e-3
        if mode == 2:       # the grid sets the next step; the LU is kept while the step stays the same
            factor = 1.0
            if recompute_jac:
                have_lu = False
        else:
            factor = min(MAX_FACTOR, safety * _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old))
            if not recompute_jac and factor < 1.2:
                factor = 1.0
            else:
                have_lu = False
            if mode == 1:
                grid[int(st[_NSTEPS])] = t_new
        y_old[:] = y
        y[:] = y_new
        _fun(t_new, y, f, aux, *args)
        st[_NFEV] += 1
        if recompute_jac:
            _jacobian(t_new, y, f, typ, J, ytmp, ftmp, dj, aux, args, groups, n_groups, indptr, indices)
            st[_NFEV] += n_groups
            st[_NJEV] += 1
            current_jac = True
        else:
            current_jac = False
        st[_H_ABS_OLD] = st[_H_ABS]
        st[_ERR_OLD] = error_norm
        st[_H_ABS] = h_abs * factor
        st[_T_OLD] = t
        st[_H_LAST] = h
        st[_T] = t_new
        st[_CURRENT_JAC] = 1.0 if current_jac else 0.0
        st[_HAVE_LU] = 1.0 if have_lu else 0.0
        st[_HAVE_SOL] = 1.0
        st[_NSTEPS] += 1
        for j in range(n):
            for m in range(3):
                Q[j, m] = Z[0, j] * P[0, m] + Z[1, j] * P[1, m] + Z[2, j] * P[2, m]
        # the collocation polynomial y_old + Q [x, x^2, x^3] at the samples in (t, t_new]
        while i_eval < t_eval.shape[0] and t_eval[i_eval] <= t_new:
            x = (t_eval[i_eval] - t) / h
            for j in range(n):
                out[i_eval, j] = y_old[j] + x * (Q[j, 0] + x * (Q[j, 1] + x * Q[j, 2]))
            i_eval += 1
        steps += 1
    st[_I_EVAL] = i_eval
    return 0


_HELPERS = ("_abs1", "_lu_factor", "_lu_solve", "_solve", "_rms", "_predict_factor", "_jacobian", "_factor",
            "_collocation", "_newton_start")


def make_advance(fun: Callable[..., None], cache: bool = False) -> Callable[..., int]:
    """Compile :func:`_advance` against the RHS ``fun(t, y, dy, aux, *args)`` (a numba function).

    Parameters
    ----------
    fun : numba dispatcher
        The right-hand side, writing dy/dt into ``dy``.
    cache : bool
        Cache the compiled integrator on disk.  Only for the lab kernel's binding
        (:func:`nonlinear.kernel.advance`): numba keys its cache on this file and the function's name, so
        two cached bindings would share one cache entry.
    """
    import numba

    jit = numba.njit(cache=cache)
    g = dict(globals())
    g["_fun"] = fun
    for name in _HELPERS:
        g[name] = jit(types.FunctionType(globals()[name].__code__, g, name))
    return jit(types.FunctionType(_advance.__code__, g, "_advance"))


@dataclass
class RadauWork:
    """The integrator's state between calls: the current point, its Jacobian and LU factors,
    the last step's collocation polynomial and counters (``st``, indexed by the module's ``_T`` ... ``_I_EVAL``)."""

    y: np.ndarray
    f: np.ndarray
    J: np.ndarray
    lur: np.ndarray
    pr: np.ndarray
    luc: np.ndarray
    pc: np.ndarray
    perm: np.ndarray
    kl: int
    ku: int
    Z: np.ndarray
    Q: np.ndarray
    y_old: np.ndarray
    st: np.ndarray

    groups: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray

    @classmethod
    def start(cls, fun: Callable[..., None], t0: float, y0: np.ndarray, first_step: float,
              aux: np.ndarray, args: tuple, sparsity: np.ndarray | None = None) -> RadauWork:
        """Set up at (t0, y0): f evaluated; the Jacobian follows on the first ``advance``.

        ``sparsity`` is the Jacobian's structure (n x n, True where dy_i/dt may depend on y_j;
        any matrix scipy.sparse can read); without it the Jacobian is dense.
        """
        n = y0.size
        y = np.array(y0, dtype=float)
        f = np.empty(n)
        fun(t0, y, f, aux, *args)
        structure = np.ones((n, n), dtype=bool) if sparsity is None else sparsity
        indptr, indices, groups = column_groups(structure)
        perm, kl, ku = band_order(structure)
        st = np.zeros(_SIZE)
        st[_T] = t0
        st[_H_ABS] = first_step
        st[_H_ABS_OLD] = -1.0
        st[_ERR_OLD] = -1.0
        st[_CURRENT_JAC] = 1.0
        st[_NFEV] = 1
        st[_H_SUB] = -1.0
        return cls(y, f, np.zeros((n, n)), np.empty((n, n)), np.zeros(n, dtype=np.int64),
                   np.empty((n, n), dtype=np.complex128), np.zeros(n, dtype=np.int64), perm, kl, ku, np.zeros((3, n)),
                   np.zeros((n, 3)), y.copy(), st, groups, indptr, indices)

    @property
    def n_groups(self) -> int:
        """Column groups of the Jacobian: RHS evaluations per Jacobian."""
        return int(self.groups.max()) + 1

    @property
    def nfev(self) -> int:
        """RHS evaluations so far (the Jacobians' included)."""
        return int(self.st[_NFEV])

    @property
    def njev(self) -> int:
        """Jacobian evaluations so far."""
        return int(self.st[_NJEV])

    @property
    def nsteps(self) -> int:
        """Accepted steps so far."""
        return int(self.st[_NSTEPS])

    @property
    def n_loose(self) -> int:
        """Replayed steps whose Newton met only the usual tolerance, not :data:`REPLAY_NEWTON`'s."""
        return int(self.st[_NLOOSE])

    @property
    def n_halved(self) -> int:
        """Replayed grid steps halved because Newton could not carry them whole."""
        return int(self.st[_NSUB])

    @property
    def n_out(self) -> int:
        """Output samples filled so far."""
        return int(self.st[_I_EVAL])

    def advance(self, advance: Callable[..., int], t_bound: float, max_steps: int, rtol: float,
                atol: np.ndarray, typ: np.ndarray, t_eval: np.ndarray, out: np.ndarray, aux: np.ndarray,
                args: tuple, grid: np.ndarray | None = None, mode: int = ADAPTIVE) -> int:
        """Run the compiled ``advance`` (from :func:`make_advance`) on this state.

        Parameters
        ----------
        advance : callable
            From :func:`make_advance`, for the same RHS as :meth:`start`.
        t_bound : float
            Where to stop.
        max_steps : int
            Return after this many steps (to check a wall-clock limit); call again to go on.
        rtol, atol : float, ndarray
            Tolerances; atol per state.
        typ : ndarray
            Typical size of each state: the Jacobian's increments are sqrt(eps) max(|y_j|, typ_j).
        t_eval, out : ndarray
            Output times (increasing) and the array (len(t_eval), n) their states are written to.
        aux, args : ndarray, tuple
            The RHS's scratch array and its further arguments.
        grid : ndarray, optional
            Step ends: written with :data:`RECORD` (at least ``nsteps + max_steps`` long), read
            with :data:`REPLAY`.
        mode : int
            :data:`ADAPTIVE` (the default), :data:`RECORD` or :data:`REPLAY` (module docstring).

        Returns
        -------
        int
            0 at t_bound, 1 after max_steps steps, -1 if the step became too small, -2 in replay
            where the grid ends early or a step of it does not converge.
        """
        if grid is None:
            if mode != ADAPTIVE:
                raise ValueError("recording or replaying steps needs a grid array")
            grid = np.empty(0)
        elif mode == RECORD and grid.size < self.nsteps + max_steps:
            raise ValueError(f"the grid holds {grid.size} steps; recording up to {self.nsteps + max_steps} needs more")
        return advance(t_bound, max_steps, rtol, atol, typ, self.y, self.f, self.J, self.lur, self.pr,
                       self.luc, self.pc, self.perm, self.kl, self.ku, self.Z, self.Q, self.y_old, self.st,
                       t_eval, out, aux, args,
                       self.groups, self.n_groups, self.indptr, self.indices, grid, mode)


def column_groups(structure) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CSC pattern (indptr, indices) of a Jacobian structure and a greedy grouping of its columns:
    no two columns of a group share a row, so one RHS evaluation differences them all
    (Curtis, Powell & Reid, *J. Inst. Maths Applics* 13, 1974)."""
    from scipy.sparse import csc_matrix

    S = csc_matrix(structure, dtype=bool)
    S.sum_duplicates()
    S.sort_indices()
    n = S.shape[1]
    groups = np.full(n, -1, dtype=np.int64)
    rows_of_group: list[set[int]] = []
    for j in range(n):
        rows = set(S.indices[S.indptr[j]:S.indptr[j + 1]].tolist())
        for g, used in enumerate(rows_of_group):
            if not used & rows:
                groups[j] = g
                used |= rows
                break
        else:
            groups[j] = len(rows_of_group)
            rows_of_group.append(rows)
    return S.indptr.astype(np.int64), S.indices.astype(np.int64), groups


def band_order(structure) -> tuple[np.ndarray, int, int]:
    """An order of the states that narrows the Newton matrix's band, and the band's widths.

    The reverse Cuthill-McKee order (Cuthill & McKee 1969; George & Liu, *Computer Solution of
    Large Sparse Positive Definite Systems*, 1981, section 4.3) of the symmetrised structure of
    ``mu/h I - J``.  A lab is a few chains (line segments, a frame's states) joined at nodes, so
    the band is narrow: 8 of 35 states on the seed baseline, 14 of 79 on a two-frame lab with
    unsteady line friction, where a dense LU would span all of them.

    Returns
    -------
    (ndarray, int, int)
        ``perm`` (row/column i of the permuted matrix is state ``perm[i]``), the lower and the
        upper bandwidth in that order.
    """
    from scipy.sparse import csr_matrix, identity
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    S = csr_matrix(structure, dtype=bool).astype(np.int8)
    n = S.shape[0]
    S = ((S + S.T + identity(n, dtype=np.int8, format="csr")) != 0).astype(np.int8).tocsr()
    perm = np.asarray(reverse_cuthill_mckee(S, symmetric_mode=True), dtype=np.int64)
    rows, cols = S[perm][:, perm].nonzero()
    kl = int((rows - cols).max()) if rows.size else 0
    ku = int((cols - rows).max()) if rows.size else 0
    return perm, kl, ku
