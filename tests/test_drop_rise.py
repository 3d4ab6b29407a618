"""The loop's prediction of what dropping an accepted effect costs, against the exact refit of a
linear least-squares problem (where the quadratic model of the cost is exact)."""

import math

import numpy as np
import pytest

from nonlinear.calibration.effects import drop_rise
from nonlinear.calibration.fit import FitResult


def _fit_result(A: np.ndarray, b: np.ndarray, logs: list[bool]) -> tuple[FitResult, np.ndarray, float]:
    x, *_ = np.linalg.lstsq(A, b, rcond=None)
    r = A @ x - b
    curvature = {"paths": ["a.x", "b.y", "c.z"], "x": x, "logs": np.array(logs), "jtj": A.T @ A,
                 "rss": float(r @ r)}
    return FitResult({}, None, {}, {}, 0, curvature=curvature), x, float(r @ r)


def _refit_without(A: np.ndarray, b: np.ndarray, j: int, xj: float) -> float:
    """RSS with parameter ``j`` held at ``xj`` and the others refitted (the exact drop)."""
    keep = [i for i in range(A.shape[1]) if i != j]
    y, *_ = np.linalg.lstsq(A[:, keep], b - A[:, j] * xj, rcond=None)
    r = A[:, keep] @ y + A[:, j] * xj - b
    return float(r @ r)


@pytest.mark.parametrize("logs", [[False] * 3, [True] * 3])
def test_a_drop_costs_what_the_exact_refit_of_a_linear_problem_does(logs):
    rng = np.random.default_rng(7)
    n = 400
    A = rng.normal(size=(n, 3))
    A[:, 1] += 0.8 * A[:, 0]                  # correlated columns: the refit moves the others
    b = A @ np.array([0.7, -0.2, 0.4]) + 0.3 * rng.normal(size=n)
    res, x, rss = _fit_result(A, b, logs)
    for j, path in enumerate(res.curvature["paths"]):
        x0 = x[j] - 0.05                      # where the lab has it, in the fit's coordinate
        value = 10.0 ** x0 if logs[j] else x0
        exact = n * math.log(_refit_without(A, b, j, x0) / rss) - math.log(n)
        assert drop_rise(res, path, value, n) == pytest.approx(exact, rel=1e-9)


def test_an_absent_effect_is_dropped_to_zero_as_its_outputs_are_linear_in_its_value():
    """The fit searches log10 of a positive parameter; an effect the lab has at zero is dropped to
    zero: exact where the outputs are linear in the value (the refit with its column held at 0)."""
    rng = np.random.default_rng(11)
    n = 300
    A = rng.normal(size=(n, 3))
    A[:, 2] += 0.5 * A[:, 1]
    v_true = np.array([2.0, 0.5, 1.5])
    b = A @ v_true + 0.2 * rng.normal(size=n)
    v, *_ = np.linalg.lstsq(A, b, rcond=None)
    assert np.all(v > 0)
    r = A @ v - b
    Jx = A * (v * math.log(10.0))           # d r / d log10 v
    res = FitResult({}, None, {}, {}, 0, curvature={"paths": ["a.x", "b.y", "c.z"], "x": np.log10(v),
                                                     "logs": np.array([True] * 3), "jtj": Jx.T @ Jx,
                                                     "rss": float(r @ r)})
    for j, path in enumerate(res.curvature["paths"]):
        exact = n * math.log(_refit_without(A, b, j, 0.0) / float(r @ r)) - math.log(n)
        assert drop_rise(res, path, 0.0, n) == pytest.approx(exact, rel=1e-9)


def test_no_prediction_where_it_cannot_be_made():
    A = np.eye(3)
    res, _, _ = _fit_result(np.vstack([A, A]), np.array([1.0, 2.0, 3.0, 1.5, 2.5, 3.5]), [True, False, False])
    assert drop_rise(res, "b.y", 1.0, 6) is not None
    assert drop_rise(res, "a.x", math.inf, 6) is None     # a rigid wall's infinite modulus
    assert drop_rise(res, "a.x", -1.0, 6) is None         # no log of a negative value
    assert drop_rise(res, "d.w", 1.0, 6) is None          # not searched
    assert drop_rise(FitResult({}, None, {}, {}, 0), "a.x", 1.0, 6) is None
