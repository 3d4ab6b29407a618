"""The fit's 95 % intervals hold the truth in 95 % of records whose model error is coloured.

A model error the fit does not model is never white (on the ZeMA rig every pressure residual
fails Ljung-Box at p = 0), so the intervals must hold without whiteness (issue 16, item 1).  The
check is by simulation: many synthetic records of a small closed-form model -- a first-order step
response ``K (1 - exp(-t/tau))`` recorded as two simultaneous signals (a level and its scaled
rate, with one shared model error, as two pressures of one rig share theirs) and a third at half
the rate -- each with AR(1) model error of correlation 0.9 per sample, fitted as
:func:`nonlinear.calibration.fit.fit` fits (log10 coordinates, ``scipy.optimize.least_squares``,
the same difference step), its covariance from the same
:func:`nonlinear.calibration.covariance.sandwich_covariance` and the same grouping of signals by
time base (:func:`nonlinear.calibration.fit.time_groups`).  The full loop's fits are seconds each,
so a lab's simulation stands in for nothing here: the covariance is what is under test.

The i.i.d. form the fit used before (each signal's own residual variance, White's sandwich without
lags) holds the truth in about a third of these records; it is computed here beside the new one.
"""

import numpy as np
import pytest
from scipy.optimize import least_squares

from nonlinear.calibration.covariance import andrews_bandwidth, long_run_covariance, mean_test, sandwich_covariance
from nonlinear.calibration.data import Measurements
from nonlinear.calibration.fit import time_groups

RECORDS = 300           # binomial sd of a 95 % coverage over 300 records: 1.3 %; the 90-98 % band is +-3.8 sd
N = 2000                # samples of each full-rate signal
RHO = 0.9               # lag-1 correlation of the model error: about 19 samples' memory
TRUE = np.log10([2.0, 0.3])     # log10 of the gain K and the time constant tau [s]
T = np.linspace(0.0, 2.0, N)
T2 = T[::2]
MEAS = Measurements(T, {"a.pressure": T, "b.pressure": T, "c.pressure": T2}, "coverage", {"c.pressure": T2})


def _model(x: np.ndarray) -> list[np.ndarray]:
    k, tau = 10.0 ** x
    return [k * (1 - np.exp(-T / tau)), 0.3 * k / tau * np.exp(-T / tau), k * (1 - np.exp(-T2 / tau))]


def _ar1(rng: np.random.Generator, n: int, sd: float) -> np.ndarray:
    w = rng.standard_normal(n) * sd * np.sqrt(1 - RHO**2)
    e = np.empty(n)
    e[0] = rng.standard_normal() * sd
    for i in range(1, n):
        e[i] = RHO * e[i - 1] + w[i]
    return e


def _iid_covariance(J: np.ndarray, r: np.ndarray, blocks: list[tuple[int, int]]) -> np.ndarray:
    """The fit's former covariance: (J^T J)^-1 (sum_n s_n^2 J_n^T J_n) (J^T J)^-1, no lags."""
    bread = np.linalg.inv(J.T @ J)
    meat = sum(float(r[a:a + n] @ r[a:a + n]) / n * (J[a:a + n].T @ J[a:a + n]) for a, n in blocks)
    return bread @ meat @ bread


def test_hac_intervals_hold_the_truth_on_coloured_model_error():
    rng = np.random.default_rng(20261217)
    groups = time_groups(MEAS, list(MEAS.signals))
    assert groups == [[(0, N), (N, N)], [(2 * N, N // 2)]]
    hits, hits_iid = np.zeros(2), np.zeros(2)
    for _ in range(RECORDS):
        shared = _ar1(rng, N, 0.05)
        truth = _model(TRUE)
        data = [truth[0] + shared, truth[1] + 0.5 * shared + _ar1(rng, N, 0.03), truth[2] + _ar1(rng, N // 2, 0.05)]
        sol = least_squares(lambda x, data=data: np.concatenate([m - d for m, d in zip(_model(x), data, strict=True)]),
                            TRUE + 0.1, method="trf", diff_step=1e-3, xtol=1e-10)
        cov = sandwich_covariance(sol.jac, sol.fun, groups, 2)
        hits += np.abs(sol.x - TRUE) < 1.96 * np.sqrt(np.diag(cov))
        cov_iid = _iid_covariance(sol.jac, sol.fun, [b for g in groups for b in g])
        hits_iid += np.abs(sol.x - TRUE) < 1.96 * np.sqrt(np.diag(cov_iid))
    coverage, coverage_iid = hits / RECORDS, hits_iid / RECORDS
    # measured (seed 20261217): HAC 95.7 % and 94.3 % (gain, time constant); i.i.d. 36.3 % and 34.0 %
    assert np.all((coverage >= 0.90) & (coverage <= 0.98)), coverage
    # the i.i.d. intervals are too narrow by about sqrt((1 + rho) / (1 - rho)) = 4.4: they fail
    assert np.all(coverage_iid < 0.6), coverage_iid


def test_long_run_variance_of_an_ar1_matches_its_closed_form():
    # for AR(1) of innovation variance s^2 the long-run variance (per sample) is s^2 / (1 - rho)^2
    rng = np.random.default_rng(3)
    n, rho = 200_000, 0.8
    e = np.empty(n)
    w = rng.standard_normal(n)
    e[0] = w[0]
    for i in range(1, n):
        e[i] = rho * e[i - 1] + w[i]
    omega, _ = long_run_covariance(e - e.mean())
    assert omega[0, 0] / n == pytest.approx(1 / (1 - rho) ** 2, rel=0.05)
    # white noise: the plain variance, and a bandwidth of a few samples at most
    white = rng.standard_normal(n)
    assert long_run_covariance(white, prewhiten=False)[0][0, 0] / n == pytest.approx(1.0, rel=0.02)
    assert andrews_bandwidth(white) < 5


def test_mean_test_names_a_bias_that_whiteness_cannot_see():
    from nonlinear.calibration.residuals import whiteness

    # (seed 5's draw is one of the whiteness test's 1 % false alarms: its Ljung-Box p is 0.0095)
    rng = np.random.default_rng(1)
    e = rng.standard_normal(5000) + 0.1      # white, 0.1 sigma off: t = 0.1 sqrt(5000) = 7
    assert whiteness(e)["white"]
    test = mean_test(e)
    assert test["biased"] and test["mean"] == pytest.approx(0.1, abs=3 / np.sqrt(5000))
    assert test["se"] == pytest.approx(1 / np.sqrt(5000), rel=0.1)
    assert not mean_test(rng.standard_normal(5000))["biased"]
