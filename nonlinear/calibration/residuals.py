"""How wrong a model is, and how: fit metrics and the residual's signature.

For each measured signal y and model output yhat (e = y - yhat, N samples):

* NRMSE = rms(e) / (max(y) - min(y)); fit % = 100 (1 - ||e|| / ||y - mean(y)||) (the System
  Identification Toolbox's definition); maximum |e|;
* whiteness: the share of autocorrelation lags 1..h outside the 99 % band +-2.58/sqrt(N), and the
  Ljung-Box statistic Q = N (N + 2) sum_k r_k^2 / (N - k) with its chi-square p-value (h lags);
* cross-correlation with each input (command) at its largest lag -- an input sampled on another
  time base is interpolated onto the signal's times where the two overlap (``inputs_t``), and
  one that cannot be placed is skipped with a note in ``notes``;
* the residual spectrum's significant peaks (amplitude above 5x the median of the spectrum);
* where in time its energy sits (share in each tenth of the record);
* whether its mean is zero: a t-test with the HAC variance of the mean
  (:func:`nonlinear.calibration.covariance.mean_test`) -- the whiteness test removes the mean, so a
  constant bias passes it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.signal import correlate
from scipy.stats import chi2

__all__ = ["fit_metrics", "whiteness", "spectrum_peaks", "residual_report"]


def fit_metrics(y: np.ndarray, yhat: np.ndarray) -> dict[str, float]:
    """NRMSE, fit %, max |error| (module docstring)."""
    e = y - yhat
    span = float(np.ptp(y)) or 1.0
    den = float(np.linalg.norm(y - y.mean())) or 1.0
    return {"nrmse": float(np.sqrt(np.mean(e**2)) / span), "fit_percent": 100.0 * (1 - float(np.linalg.norm(e)) / den),
            "max_error": float(np.abs(e).max())}


def _acf(e: np.ndarray, h: int) -> np.ndarray:
    e = e - e.mean()
    n = e.size
    f = np.fft.rfft(e, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[: h + 1]
    return ac / ac[0] if ac[0] > 0 else np.zeros(h + 1)


def whiteness(e: np.ndarray, lags: int | None = None) -> dict[str, float | bool]:
    """Autocorrelation band test and Ljung-Box test of a residual."""
    n = e.size
    h = lags or min(40, n // 5)
    r = _acf(e, h)[1:]
    band = 2.58 / math.sqrt(n)
    q = n * (n + 2) * float(np.sum(r**2 / (n - np.arange(1, h + 1))))
    p = float(chi2.sf(q, h))
    outside = float(np.mean(np.abs(r) > band))
    return {"lags": h, "band": band, "fraction_outside_band": outside, "ljung_box_q": q, "ljung_box_p": p,
            "white": bool(p > 0.01 and outside <= 0.05)}


def spectrum_peaks(e: np.ndarray, rate: float, count: int = 3) -> list[dict[str, float]]:
    """Frequencies where the residual's amplitude spectrum stands above 5x its median."""
    spec = np.abs(np.fft.rfft((e - e.mean()) * np.hanning(e.size))) * 2 / e.size * 2
    f = np.fft.rfftfreq(e.size, 1.0 / rate)
    med = float(np.median(spec[1:])) or 1e-300
    idx = [i for i in range(1, spec.size - 1) if spec[i] >= spec[i - 1] and spec[i] >= spec[i + 1]
           and spec[i] > 5 * med]
    idx = sorted(idx, key=lambda i: -spec[i])[:count]
    return [{"frequency_hz": float(f[i]), "amplitude": float(spec[i]), "over_median": float(spec[i] / med)}
            for i in idx]


def _input_on(t: np.ndarray, u: np.ndarray, inputs_t: np.ndarray | None
              ) -> tuple[np.ndarray | None, np.ndarray | None, str]:
    """(mask of the signal's times ``t`` the input covers, the input at those times), or Nones and why."""
    if inputs_t is None or (inputs_t.size == t.size and np.array_equal(inputs_t, t)):
        if u.size == t.size:
            return np.ones(t.size, dtype=bool), u, ""
        return None, None, (f"{u.size} samples against the signal's {t.size} and no time base given for it; "
                            f"cross-correlation skipped.")
    if inputs_t.size != u.size:
        raise ValueError(f"an input has {u.size} samples but its time base has {inputs_t.size}.")
    inside = (t >= inputs_t[0]) & (t <= inputs_t[-1])
    if inside.sum() < 3:
        return None, None, (f"its time base ({inputs_t[0]:g} .. {inputs_t[-1]:g} s) does not overlap the "
                            f"signal's ({t[0]:g} .. {t[-1]:g} s); cross-correlation skipped.")
    return inside, np.interp(t[inside], inputs_t, u), ""


def residual_report(t: np.ndarray, y: np.ndarray, yhat: np.ndarray,
                    inputs: dict[str, np.ndarray] | None = None,
                    inputs_t: np.ndarray | None = None) -> dict[str, Any]:
    """Everything above for one signal sampled at ``t``.

    ``inputs`` are sampled at ``inputs_t`` (default: at ``t``); on another time base they are
    interpolated onto ``t`` for the cross-correlation (module docstring).
    """
    e = y - yhat
    rate = 1.0 / float(np.median(np.diff(t)))
    blocks = np.array_split(e**2, 10)
    total = float(np.sum(e**2)) or 1.0
    from nonlinear.calibration.covariance import mean_test

    out: dict[str, Any] = {**fit_metrics(y, yhat), "whiteness": whiteness(e), "mean_test": mean_test(e),
                           "peaks": spectrum_peaks(e, rate),
                           "energy_by_tenth": [float(b.sum() / total) for b in blocks]}
    xc = {}
    notes = []
    for name, u in (inputs or {}).items():
        inside, ui, why = _input_on(t, u, inputs_t)
        if inside is None or ui is None:
            notes.append(f"input {name}: {why}")
            continue
        ei = e[inside]
        a, b = ei - ei.mean(), ui - ui.mean()
        if np.std(a) > 0 and np.std(b) > 0:
            # (by FFT: np.correlate's direct sum is N^2, 0.06 s for 20,000 samples, per input)
            c = correlate(a, b, mode="full", method="fft") / (np.linalg.norm(a) * np.linalg.norm(b))
            k = int(np.argmax(np.abs(c)))
            xc[name] = {"max_abs_correlation": float(abs(c[k])), "lag_s": float((k - (ei.size - 1)) / rate)}
    out["cross_correlation"] = xc
    if notes:
        out["notes"] = notes
    return out
