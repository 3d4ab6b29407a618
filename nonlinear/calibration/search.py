"""A bounded least-squares search that does not creep where the residual stays large.

Gauss-Newton models the cost ``C(x) = 1/2 ||r(x)||^2`` by ``J^T J``, dropping the residual's
curvature term ``sum_i r_i grad^2 r_i``.  Where the residual stays large at the optimum -- a model
error the fit does not model, as on every record the team did not make -- that term is not small,
and Gauss-Newton converges only linearly, at a rate the term sets (Dennis & Schnabel 1983,
s. 10.2).  Measured on ``benchmarks/labs/outside_two_frames.toml``'s recording: a precharge fit
(SciPy's trust-region reflective search, exact Jacobians) moved about 0.7 of the remaining way at
each step and had not converged after 40 simulations.

:func:`hybrid_least_squares` is Fletcher & Xu's hybrid (R. Fletcher, C. Xu, *Hybrid methods for
nonlinear least squares*, IMA J. Numer. Anal. 7 (1987) 371-389): after each accepted step, where
the cost fell by at least :data:`GN_SHARE` of itself the next model Hessian is ``J^T J``
(Gauss-Newton: fast where the residual falls fast); where it fell by less, it is the last one
updated by BFGS along the step ``s`` with the gradient's change ``y = J_+^T r_+ - J^T r``, which
learns the curvature term (superlinear convergence on large-residual problems).  That update
needs the gradient at both ends, so the Jacobian there is exact (``jac(x, True)``); a
Gauss-Newton step may take an updated one (``jac(x, False)``: Broyden's, where the caller keeps
one), and a step rejected after such a one takes the exact Jacobian before it tries again -- an
updated Jacobian far from where it was differenced can point the model the wrong way (measured: a
search that stalled 6 % off the optimum, each trial rejected).  Each step
minimises the quadratic model with Levenberg-Marquardt damping ``lambda diag(D^2)`` (Moré's
scaling: ``D^2`` the largest ``diag(J^T J)`` seen) inside the box ``lo <= x + s <= hi``, a bounded
linear least-squares problem (``scipy.optimize.lsq_linear``); the damping falls by 3 after a step
the model predicted well (``rho > 0.75``).  After a rejected step the damping grows until the next
step is no longer than the minimiser of the parabola through the cost, its slope along the
rejected step and the cost the step found, kept within :data:`SHRINK` of the rejected step's
length (Dennis & Schnabel 1983, s. 6.3.2; Moré 1978 shrinks his trust radius by the same rule).
Growing it by a fixed factor instead left the step almost as long where ``diag(D^2)`` is the
model's own curvature -- a one-parameter fit's, always: damping 1e-2 shortens the step by 1 %,
4e-2 by 4 % -- so a Gauss-Newton step that overshot by a decade was retried three or four times,
one simulation each, before one was short enough (measured on the outside two-frame recording:
33 of the loop's 141 search trials, in a run of 335 simulations, were such rejections; 11 after).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import OptimizeResult, lsq_linear

__all__ = ["SearchResult", "hybrid_least_squares", "GN_SHARE"]

#: the cost's fall, as a share of itself, above which the next step is Gauss-Newton's (Fletcher &
#: Xu 1987 use 0.2: a residual that falls by a fifth or more per step is one GN handles well)
GN_SHARE = 0.2
#: damping after the first rejected step, in units of ``diag(D^2)``, at least
LAMBDA_START = 1e-2
#: after a rejected step the next one's length (scaled by ``D``) is this share of the rejected one's,
#: at least and at most: the parabola's minimiser, safeguarded (Dennis & Schnabel 1983, A6.3.1)
SHRINK = (0.1, 0.5)


@dataclass
class SearchResult:
    """Where the search ended: the point, its residual and Jacobian, evaluations, and why it stopped
    (``status``: 0 evaluations used up, 1 the callback stopped it, 2 the cost's fall under ``ftol``
    of itself, 3 a step under ``xtol``; the same codes as ``scipy.optimize.least_squares``'s but 1)."""

    x: np.ndarray
    fun: np.ndarray
    jac: np.ndarray
    nfev: int
    status: int


def _bounded_step(H: np.ndarray, g: np.ndarray, damping: np.ndarray, lo: np.ndarray, hi: np.ndarray
                  ) -> np.ndarray:
    """The step minimising ``g^T s + 1/2 s^T (H + diag(damping)) s`` with ``lo <= s <= hi``."""
    M = H + np.diag(damping)
    extra = 0.0
    for _ in range(60):
        try:
            L = np.linalg.cholesky(M + extra * np.eye(M.shape[0]))
            break
        except np.linalg.LinAlgError:       # not positive definite: damp it until it is
            extra = max(2.0 * extra, 1e-12 * max(float(np.max(np.abs(np.diag(M)))), 1e-300))
    else:
        return np.zeros_like(g)
    # g^T s + 1/2 s^T L L^T s = 1/2 ||L^T s + L^-1 g||^2 - const
    b = -np.linalg.solve(L, g)
    s = np.linalg.solve(L.T, b)
    if np.all(s >= lo) and np.all(s <= hi):
        return s
    return np.asarray(lsq_linear(L.T, b, bounds=(lo, np.maximum(hi, lo + 1e-300))).x, dtype=float)


def _shrink(cost: float, slope: float, cost1: float) -> float:
    """The share of a rejected step to try next: the minimiser of the parabola through ``cost`` and
    its ``slope`` at the step's start and ``cost1`` at its end, within :data:`SHRINK`."""
    if not np.isfinite(cost1):        # a trial the model could not run: the shortest share
        return SHRINK[0]
    curvature = cost1 - cost - slope
    if curvature <= 0.0:              # the cost rose less than its slope says: no parabola's minimum
        return SHRINK[1]
    return min(max(-slope / (2.0 * curvature), SHRINK[0]), SHRINK[1])


def _damping_for(H: np.ndarray, g: np.ndarray, D2: np.ndarray, lo: np.ndarray, hi: np.ndarray, lam: float,
                 length: float) -> float:
    """The least damping, from ``max(lam, LAMBDA_START)`` up, whose step's scaled length ``||D s||``
    is at most ``length`` (the damping to within 10 % by bisection: the step's length falls as the
    damping grows)."""
    D = np.sqrt(D2)

    def size(mu: float) -> float:
        return float(np.linalg.norm(D * _bounded_step(H, g, mu * D2, lo, hi)))

    a = max(lam, LAMBDA_START)
    if size(a) <= length:
        return a
    b = a
    for _ in range(40):
        b *= 10.0
        if size(b) <= length:
            break
    else:
        return b
    while b > 1.1 * a:        # bisection in log: a too long, b short enough
        m = math.sqrt(a * b)
        a, b = (a, m) if size(m) <= length else (m, b)
    return b


def hybrid_least_squares(fun: Callable[[np.ndarray], np.ndarray], x0: np.ndarray,
                         jac: Callable[[np.ndarray], np.ndarray], bounds: tuple[np.ndarray, np.ndarray],
                         max_nfev: int = 40, xtol: float = 1e-6, ftol: float = 1e-6,
                         callback: Callable[[OptimizeResult], None] | None = None) -> SearchResult:
    """Minimise ``1/2 ||fun(x)||^2`` over ``bounds`` (module docstring).

    Parameters
    ----------
    fun : callable
        The residual vector at ``x``.
    x0 : ndarray
        The start, inside ``bounds``.
    jac : callable
        ``jac(x, exact)``: the residual's Jacobian at ``x``, by differences where ``exact``, else as
        the caller may update it; called at the start and at every accepted point, always after
        ``fun`` at that point, and again with ``exact`` where a step from an updated one failed.
    bounds : (ndarray, ndarray)
        Lower and upper bounds of ``x``.
    max_nfev : int
        Evaluations of ``fun`` at most (the start's included).
    xtol, ftol : float
        Stop at a step under ``xtol (xtol + ||x||)``, or an accepted one that lowered the cost by
        under ``ftol`` of itself.
    callback : callable, optional
        Called at the start and after each accepted step with an ``OptimizeResult`` holding ``x``, ``fun``, ``jac``,
        ``hess`` (the model Hessian the next step uses) and ``grad`` (``J^T r``); raising
        ``StopIteration`` ends the search there.

    Returns
    -------
    SearchResult
    """
    lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    x = np.clip(np.asarray(x0, dtype=float), lo, hi)
    r = np.asarray(fun(x), dtype=float)
    nfev = 1
    J = np.asarray(jac(x, True), dtype=float)
    exact = True
    cost = 0.5 * float(r @ r)
    g = J.T @ r
    H = J.T @ J
    D2 = np.maximum(np.diag(H), 1e-300)
    lam = 0.0
    if callback is not None:        # a start at the optimum already (a warm start) ends there
        try:
            callback(OptimizeResult(x=x.copy(), fun=r, jac=J, hess=H, grad=g))
        except StopIteration:
            return SearchResult(x, r, J, nfev, 1)
    while nfev < max_nfev:
        s = _bounded_step(H, g, lam * D2, lo - x, hi - x)
        pred = -(float(g @ s) + 0.5 * float(s @ H @ s))
        if not pred > 0 or float(np.linalg.norm(s)) <= xtol * (xtol + float(np.linalg.norm(x))):
            return SearchResult(x, r, J, nfev, 3)
        x1 = np.clip(x + s, lo, hi)
        r1 = np.asarray(fun(x1), dtype=float)
        nfev += 1
        cost1 = 0.5 * float(r1 @ r1)
        rho = (cost - cost1) / pred
        if not (np.isfinite(cost1) and cost1 < cost and rho > 1e-4):
            if not exact:       # the model may be wrong, not just too long: the Jacobian afresh
                J = np.asarray(jac(x, True), dtype=float)
                exact = True
                g = J.T @ r
                H = J.T @ J
                D2 = np.maximum(D2, np.diag(H))
                continue
            share = _shrink(cost, float(g @ s), cost1)
            lam = _damping_for(H, g, D2, lo - x, hi - x, 4.0 * lam,
                               share * float(np.linalg.norm(np.sqrt(D2) * s)))
            continue
        fell = cost - cost1
        exact = fell < GN_SHARE * cost     # a BFGS update needs the true gradient at both ends
        J1 = np.asarray(jac(x1, exact), dtype=float)
        g1 = J1.T @ r1
        y = g1 - g
        sy = float(s @ y)
        Hs = H @ s
        sHs = float(s @ Hs)
        if fell >= GN_SHARE * cost or not (sy > 0 and sHs > 0):
            H = J1.T @ J1       # Gauss-Newton (or a step along which the cost is not convex)
        else:                   # BFGS: the curvature the residual's own term adds
            H = H - np.outer(Hs, Hs) / sHs + np.outer(y, y) / sy
        lam = lam / 3.0 if rho > 0.75 else (max(lam, LAMBDA_START) * 2.0 if rho < 0.25 else lam)
        if lam < 1e-8:
            lam = 0.0
        x, r, J, g, cost = x1, r1, J1, g1, cost1
        D2 = np.maximum(D2, np.diag(J.T @ J))
        if callback is not None:
            try:
                callback(OptimizeResult(x=x.copy(), fun=r, jac=J, hess=H, grad=g))
            except StopIteration:
                return SearchResult(x, r, J, nfev, 1)
        if fell < ftol * cost:
            return SearchResult(x, r, J, nfev, 2)
    return SearchResult(x, r, J, nfev, 0)
