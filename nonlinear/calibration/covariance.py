"""Intervals that hold when the residual is not white: a HAC (Newey-West) sandwich covariance.

A least-squares estimate ``x`` of residual ``r(x)`` (Jacobian ``J``) has, to first order, the
covariance ``(J^T J)^-1 Omega (J^T J)^-1`` with ``Omega = Var(J^T r) = sum_t sum_s Cov(g_t, g_s)``,
``g_t = J_t^T r_t`` the score of sample t.  For a white residual ``Omega`` is ``sum_t g_t g_t^T``
(White 1980); a model error that the fit does not model is not white -- on a rig recorded at
2 kHz its autocorrelation lasts hundreds of samples -- and that i.i.d. form then gives intervals
several times too narrow (issue 16: +-1.6 % intervals that held the truth on no cycle).

``Omega`` here is the long-run covariance of the score series (heteroskedasticity and
autocorrelation consistent, HAC):

* Newey & West (1987): ``Omega = Gamma_0 + sum_{j=1}^{L} w_j (Gamma_j + Gamma_j^T)``,
  ``Gamma_j = sum_t g_t g_{t-j}^T``, Bartlett weights ``w_j = 1 - j / (S + 1)``;
* the bandwidth ``S`` from the data by Andrews' (1991, eq. 6.2 and 6.4) automatic rule for the
  Bartlett kernel, an AR(1) plug-in fitted to each score column:
  ``S = 1.1447 (alpha T)^(1/3)``, ``alpha = sum_a 4 rho_a^2 s_a^4 / ((1 - rho_a)^6 (1 + rho_a)^2)
  / sum_a s_a^4 / (1 - rho_a)^4``;
* prewhitening (Andrews & Monahan 1992): a VAR(1) ``g_t = A g_{t-1} + u_t`` is fitted first, the
  kernel estimate taken of ``u`` and recoloured, ``Omega = (I - A)^-1 Omega_u (I - A)^-T`` -- a
  kernel alone under-covers badly when the correlation is strong (its bias is of order 1/S).
  The eigenvalues of ``A`` are held below :data:`MAX_ROOT` (their recipe), so a near-unit-root
  residual cannot make ``(I - A)`` singular.

Signals sampled on one time base enter as one score series (``g_t`` summed over them), so the
correlation between two pressures at the same instant -- one model error seen twice -- counts;
signals on different time bases are taken as independent of each other.

The same long-run variance gives the standard error of a residual's mean (:func:`mean_test`):
the t-test the loop's stop rule uses for a bias, and a sensor offset's interval.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.stats import norm

__all__ = ["andrews_bandwidth", "long_run_covariance", "sandwich_covariance", "mean_test", "MAX_ROOT"]

#: largest modulus allowed to an eigenvalue of the prewhitening VAR(1) (Andrews & Monahan 1992, 0.97)
MAX_ROOT = 0.97


def _columns(g: np.ndarray) -> np.ndarray:
    g = np.asarray(g, dtype=float)
    return g.reshape(g.shape[0], -1)


def andrews_bandwidth(g: np.ndarray) -> float:
    """Andrews' (1991) automatic Bartlett bandwidth of the series ``g`` (samples x columns).

    Parameters
    ----------
    g : ndarray, shape (T,) or (T, k)
        The series (the scores of a fit, or a residual).

    Returns
    -------
    float
        The bandwidth ``S`` in samples (module docstring), between 0 and ``T - 1``.
    """
    g = _columns(g)
    T = g.shape[0]
    num = den = 0.0
    for a in range(g.shape[1]):
        x = g[:, a]
        d = float(x[:-1] @ x[:-1])
        if d <= 0:
            continue
        rho = min(max(float(x[1:] @ x[:-1]) / d, -MAX_ROOT), MAX_ROOT)
        s2 = float(np.mean((x[1:] - rho * x[:-1]) ** 2))
        num += 4 * rho**2 * s2**2 / ((1 - rho) ** 6 * (1 + rho) ** 2)
        den += s2**2 / (1 - rho) ** 4
    if den <= 0:
        return 0.0
    return float(min(1.1447 * (num / den * T) ** (1 / 3), T - 1))


def _bartlett(g: np.ndarray, bandwidth: float) -> np.ndarray:
    """``Gamma_0 + sum_j w_j (Gamma_j + Gamma_j^T)`` with Bartlett weights, by FFT (sums, not means)."""
    T, k = g.shape
    L = min(int(math.floor(bandwidth)), T - 1)
    if L < 1:
        return g.T @ g
    nfft = 1 << int(math.ceil(math.log2(2 * T)))
    F = np.fft.rfft(g, nfft, axis=0)
    w = 1.0 - np.arange(1, L + 1) / (bandwidth + 1.0)
    out = np.empty((k, k))
    for a in range(k):
        for b in range(a, k):
            c = np.fft.irfft(F[:, a] * np.conj(F[:, b]), nfft)     # c[j] = sum_t g_a[t + j] g_b[t]
            val = c[0] + float(w @ (c[1:L + 1] + c[nfft - L:][::-1]))
            out[a, b] = out[b, a] = val
    return out


def long_run_covariance(g: np.ndarray, prewhiten: bool = True) -> tuple[np.ndarray, float]:
    """The long-run covariance ``sum_t sum_s Cov(g_t, g_s)`` of a mean-zero series, and the bandwidth.

    Parameters
    ----------
    g : ndarray, shape (T,) or (T, k)
        The series, of mean zero in expectation (a fit's scores; a residual less its mean).
    prewhiten : bool
        Fit a VAR(1) first and recolour (module docstring); ``False``: the plain Newey-West estimate.

    Returns
    -------
    (ndarray of shape (k, k), float)
        The long-run covariance (a sum over samples, not a mean: ``T`` times the spectral density
        at zero frequency) and the bandwidth used [samples].
    """
    g = _columns(g)
    T, k = g.shape
    if T < 3:
        return g.T @ g, 0.0
    if not prewhiten:
        S = andrews_bandwidth(g)
        return _bartlett(g, S), S
    X, Y = g[:-1], g[1:]
    try:
        A = np.linalg.lstsq(X, Y, rcond=None)[0].T           # Y ~ X A^T
    except np.linalg.LinAlgError:
        A = np.zeros((k, k))
    # hold the roots inside MAX_ROOT (Andrews & Monahan: shrink by singular values when too close to one)
    u_, s_, vt_ = np.linalg.svd(A)
    if s_.size and s_[0] > MAX_ROOT:
        A = u_ @ np.diag(np.minimum(s_, MAX_ROOT)) @ vt_
    u = Y - X @ A.T
    S = andrews_bandwidth(u)
    omega_u = _bartlett(u, S) * T / (T - 1)      # u has one sample fewer than g
    B = np.linalg.inv(np.eye(k) - A)
    return B @ omega_u @ B.T, S


def sandwich_covariance(J: np.ndarray, r: np.ndarray, groups: Sequence[Sequence[tuple[int, int]]],
                        n_params: int, prewhiten: bool = True) -> np.ndarray:
    """HAC covariance of a least-squares estimate: ``(J^T J)^-1 Omega (J^T J)^-1`` (module docstring).

    Parameters
    ----------
    J : ndarray, shape (m, k)
        Jacobian of the stacked residual at the optimum (in the fit's own coordinates).
    r : ndarray, shape (m,)
        The stacked residual at the optimum.
    groups : sequence of sequences of (start, size)
        The residual's blocks (one per signal) grouped by time base: blocks of one group have equal
        sizes and their samples are simultaneous, so their scores add sample by sample.
    n_params : int
        Fitted values in all (offsets projected out included), for the small-sample factor m/(m - n).
    prewhiten : bool
        See :func:`long_run_covariance`.

    Returns
    -------
    ndarray, shape (k, k)

    Raises
    ------
    numpy.linalg.LinAlgError
        When ``J^T J`` is singular.
    """
    m, k = J.shape
    bread = np.linalg.inv(J.T @ J)
    omega = np.zeros((k, k))
    for group in groups:
        sizes = {size for _, size in group}
        if len(sizes) != 1:
            raise ValueError(f"the blocks of one time base must have one size; got {sorted(sizes)}.")
        size = sizes.pop()
        g = np.zeros((size, k))
        for start, _ in group:
            g += J[start:start + size] * r[start:start + size, None]
        # not demeaned: the scores' sum over all samples is zero at the optimum, but one time base's
        # share of it is not, and that share is part of the variance
        omega += long_run_covariance(g, prewhiten)[0]
    return bread @ omega @ bread * (m / max(m - n_params, 1))


def mean_test(e: np.ndarray, level: float = 0.01) -> dict[str, float | bool]:
    """Whether a residual's mean differs from zero: a t-test with the HAC variance of the mean.

    Parameters
    ----------
    e : ndarray
        The residual (measured minus modelled), one signal.
    level : float
        The test's size (two-sided); 0.01, as the whiteness test's.

    Returns
    -------
    dict
        ``mean`` and its HAC standard error ``se`` (``sqrt(Omega) / N``), ``t = mean / se``, the
        two-sided normal ``p`` value, the ``bandwidth`` [samples], and ``biased`` (p < level).
    """
    e = np.asarray(e, dtype=float)
    n = e.size
    mu = float(e.mean()) if n else 0.0
    if n < 3:
        return {"mean": mu, "se": math.inf, "t": 0.0, "p": 1.0, "bandwidth": 0.0, "biased": False}
    omega, S = long_run_covariance(e - mu)
    se = math.sqrt(max(float(omega[0, 0]), 0.0)) / n
    t = mu / se if se > 0 else (math.inf if mu else 0.0)
    p = float(2 * norm.sf(abs(t))) if math.isfinite(t) else 0.0
    return {"mean": mu, "se": se, "t": t, "p": p, "bandwidth": S, "biased": bool(p < level)}
