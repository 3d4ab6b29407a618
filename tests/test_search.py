"""The fits' least-squares search (nonlinear.calibration.search) against closed forms.

Dennis & Schnabel's large-residual example (1983, example 10.2.5): ``r(x) = (x + 1, lam x^2 + x - 1)``
has its minimum at ``x = 0`` for every ``lam < 1``; there ``J = (1, 1)``, ``J^T J = 2`` and the
residual's curvature term is ``r . r'' = -2 lam``, so Gauss-Newton converges linearly at the rate
``|lam|`` and the full Newton iteration quadratically.
"""

import math

import numpy as np
import pytest

import nonlinear.calibration.search as search
from nonlinear.calibration.search import hybrid_least_squares


def _dennis_schnabel(lam):
    calls = []

    def fun(x):
        calls.append(float(x[0]))
        return np.array([x[0] + 1.0, lam * x[0] ** 2 + x[0] - 1.0])

    def jac(x, exact=True):
        return np.array([[1.0], [2.0 * lam * x[0] + 1.0]])

    return fun, jac, calls


def test_the_large_residual_minimum_is_reached_superlinearly_where_gauss_newton_creeps(monkeypatch):
    # lam = 0.7: GN's error shrinks by 0.7 per step, so 1e-6 from x0 = 1 takes ln(1e-6)/ln(0.7) = 39
    # steps; the hybrid learns the curvature term by BFGS and gets there in a handful
    fun, jac, calls = _dennis_schnabel(0.7)
    res = hybrid_least_squares(fun, np.array([1.0]), jac, (np.array([-10.0]), np.array([10.0])), max_nfev=200,
                               xtol=1e-12, ftol=1e-15)
    assert abs(res.x[0]) < 1e-8
    # (then trials below the cost's rounding, 1e-20 of it, are rejected until xtol ends it)
    first = next(i for i, x in enumerate(calls) if abs(x) < 1e-6) + 1
    assert first <= 10
    # the same search held to Gauss-Newton (the BFGS branch never taken) creeps at the rate lam
    monkeypatch.setattr(search, "GN_SHARE", 0.0)
    fun, jac, calls = _dennis_schnabel(0.7)
    gn = hybrid_least_squares(fun, np.array([1.0]), jac, (np.array([-10.0]), np.array([10.0])), max_nfev=200,
                              xtol=1e-12, ftol=1e-15)
    assert abs(gn.x[0]) < 1e-6
    assert next(i for i, x in enumerate(calls) if abs(x) < 1e-6) + 1 > 30
    # its late steps shrink by lam each (linear convergence at the rate the curvature term sets)
    late = np.abs(np.array(calls[5:12]))
    assert np.allclose(late[1:] / late[:-1], 0.7, rtol=0.05)


def test_a_zero_residual_problem_converges_as_gauss_newton_does():
    # Rosenbrock's function as least squares, r = (10 (y - x^2), 1 - x), from (-1.2, 1): minimum (1, 1)
    def fun(z):
        return np.array([10.0 * (z[1] - z[0] ** 2), 1.0 - z[0]])

    def jac(z, exact=True):
        return np.array([[-20.0 * z[0], 10.0], [-1.0, 0.0]])

    res = hybrid_least_squares(fun, np.array([-1.2, 1.0]), jac, (np.full(2, -5.0), np.full(2, 5.0)), max_nfev=100,
                               xtol=1e-12, ftol=1e-15)
    assert res.x == pytest.approx([1.0, 1.0], abs=1e-8)
    assert res.nfev < 40


def test_a_minimum_outside_the_box_ends_on_its_bound():
    # r = (x - 2, y + 3) on [0, 1] x [-1, 1]: the box's nearest corner (1, -1)
    def fun(z):
        return np.array([z[0] - 2.0, z[1] + 3.0])

    def jac(z, exact=True):
        return np.eye(2)

    res = hybrid_least_squares(fun, np.array([0.5, 0.0]), jac, (np.array([0.0, -1.0]), np.array([1.0, 1.0])))
    assert res.x == pytest.approx([1.0, -1.0], abs=1e-12)
    assert res.status in (2, 3)


def test_an_updated_jacobian_that_points_the_wrong_way_is_taken_afresh():
    # r = exp(x) - e, minimum at x = 1, from x = 0; the caller's "updated" Jacobian (exact False)
    # has the wrong sign.  The first accepted step falls fast (a Gauss-Newton step, which may take
    # the updated one); the step that follows goes away from the minimum and is rejected, so the
    # search asks for the exact Jacobian at that same point and goes on to 1.  Without that, every
    # later trial would be rejected and the search would end where the bad Jacobian was taken.
    calls = []

    def jac(x, exact=True):
        calls.append((float(x[0]), exact))
        return np.array([[math.exp(x[0]) * (1.0 if exact else -1.0)]])

    res = hybrid_least_squares(lambda x: np.array([math.exp(x[0]) - math.e]), np.array([0.0]), jac,
                               (np.array([-5.0]), np.array([5.0])), max_nfev=60, xtol=1e-12, ftol=1e-15)
    assert res.x[0] == pytest.approx(1.0, abs=1e-8)
    assert calls[0][1] is True          # the start's is always exact
    refreshed = [i for i in range(1, len(calls)) if calls[i][1] and not calls[i - 1][1]
                 and calls[i][0] == calls[i - 1][0]]
    assert refreshed, calls


def test_a_callback_can_end_the_search_at_its_start():
    # a warm start at the optimum: the callback sees the start (with the Newton model's Hessian
    # and gradient) and ends the search there, one evaluation in all
    seen = []

    def stop(state):
        seen.append((state.x.copy(), state.hess, state.grad))
        raise StopIteration

    res = hybrid_least_squares(lambda x: np.array([x[0] - 1.0, 2.0 * x[0] - 2.0]), np.array([1.0]),
                               lambda x, exact=True: np.array([[1.0], [2.0]]), (np.array([0.0]), np.array([2.0])),
                               callback=stop)
    assert res.status == 1 and res.nfev == 1 and res.x[0] == 1.0
    assert seen[0][1] == pytest.approx(np.array([[5.0]])) and seen[0][2] == pytest.approx([0.0])
    assert math.isfinite(float(res.fun @ res.fun))


def test_a_rejected_step_is_followed_by_one_at_most_half_as_long():
    # r = atan(x - 1), zero at x = 1, from x = 4: there J = 1/10 and r = atan 3, so the Gauss-Newton
    # step is -10 atan 3 = -12.5, to -8.5, where the cost (atan 9.5)^2 / 2 = 1.07 exceeds the start's
    # (atan 3)^2 / 2 = 0.78: rejected.  The parabola through the start's cost, its slope g s = -1.56
    # and 1.07 has its minimum at 0.42 of the step; the next trial goes no farther than that (within
    # SHRINK), and the search reaches the root.  A damping grown by a fixed factor from 1e-2 (one
    # parameter: diag(D^2) is the model's own curvature, the step shortened by 1 / (1 + lambda))
    # retried steps nearly as long as the first, each a rejected evaluation
    calls = []

    def fun(x):
        calls.append(float(x[0]))
        return np.array([math.atan(x[0] - 1.0)])

    def jac(x, exact=True):
        return np.array([[1.0 / (1.0 + (x[0] - 1.0) ** 2)]])

    res = hybrid_least_squares(fun, np.array([4.0]), jac, (np.array([-20.0]), np.array([20.0])), max_nfev=60,
                               xtol=1e-12, ftol=1e-15)
    assert res.x[0] == pytest.approx(1.0, abs=1e-8)
    assert calls[1] == pytest.approx(4.0 - 10.0 * math.atan(3.0))
    lo, hi = search.SHRINK
    # the next trial's length: the parabola's minimiser, -slope / (2 curvature), within SHRINK
    slope = -math.atan(3.0) ** 2        # g s = (J r)(-r / J) = -r^2
    c0, c1 = 0.5 * math.atan(3.0) ** 2, 0.5 * math.atan(calls[1] - 1.0) ** 2
    share = min(max(-slope / (2.0 * (c1 - c0 - slope)), lo), hi)
    assert abs(calls[2] - 4.0) <= share * abs(calls[1] - 4.0) * (1 + 1e-9)
    assert abs(calls[2] - 4.0) >= 0.1 * share * abs(calls[1] - 4.0)     # the damping found to a tenth
    # every rejected trial (a cost not below the last accepted one's) is followed by one at most
    # SHRINK[1] as far from the point it started from
    cost = [0.5 * math.atan(x - 1.0) ** 2 for x in calls]
    best = 0
    for i in range(1, len(calls) - 1):
        if cost[i] >= cost[best]:
            assert abs(calls[i + 1] - calls[best]) <= hi * abs(calls[i] - calls[best]) * (1 + 1e-9), (i, calls)
        else:
            best = i
