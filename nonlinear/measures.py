"""Crosstalk measures read off simulated (or measured) time traces of a multi-loadframe lab.

The seed thesis (section 2.2.2.6, results in 2.3 and Table 3.1) judges crosstalk by three measures,
which this module computes from a :class:`Traces` object in SI units:

1. the steady **pressure ripple** at loadframe 2, the disturbed frame: LF2 follows a sine, its 4-way
   servovalve draws supply flow whichever way the piston moves, so the supply flow -- and the
   ripple -- is at *twice* the sine frequency (20 Hz for the seed's 10 Hz sine), measured before
   LF1's step (:func:`ripple_amplitude`, :func:`half_peak_to_peak`);
2. the **pressure excursion** after LF1's step, at the HPU and at LF1: minimum and peak pressure and
   the settling time back within a band around the operating pressure (:func:`excursion`);
3. LF2's **tracking error** in per cent: the deviation of each cycle's amplitude of the *actual*
   position from the undisturbed tracked amplitude, as a share of the *command* amplitude, so a loop
   that tracks only 80 % of the command without disturbance reads 0 %
   (:func:`tracking_error_percent`).

:func:`crosstalk_measures` gathers them, with the seed's other table entries (settling time, peak
pump flow, peak flow of each loadframe, steady pressure drop across each orifice) and the 10 %-90 %
rise time and 2 % settling time of the disturber's step (section 2.2.2.4.4), which
:func:`rise_time` and :func:`settling_time` compute.

Conventions shared by every function:

* times are absolute trace times in s unless a name says otherwise; settling and rise times are
  durations in s counted from the event;
* a window ``[t0, t1]`` must lie inside the trace (a tolerance of 1e-9 of the trace length absorbs
  rounding); samples inside the window are used together with the linearly interpolated values at
  ``t0`` and ``t1``, so a window need not start or end on a sample;
* samples need not be uniform; where a uniform grid is needed the trace is resampled with
  :func:`numpy.interp` (linear interpolation);
* bad arguments raise :class:`ValueError` with one sentence naming the argument, its value and what is
  expected; an unknown signal name raises :class:`UnknownSignalError`, which is both a ``KeyError``
  and a ``ValueError``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Traces",
    "UnknownSignalError",
    "ripple_amplitude",
    "half_peak_to_peak",
    "excursion",
    "tracking_error_percent",
    "settling_time",
    "rise_time",
    "peak",
    "crosstalk_measures",
]

FloatArray = NDArray[np.float64]

#: Relative slack (of the trace length) allowed when a window end lies just outside the trace.
_WINDOW_SLACK = 1e-9
#: Fewest uniform resampling points per period used by the lock-in.
_MIN_SAMPLES_PER_PERIOD = 32
#: Most resampling points used by one lock-in (memory guard).
_MAX_GRID_POINTS = 4_000_000


class UnknownSignalError(KeyError, ValueError):
    """A signal name that is not in the traces.

    It is a ``KeyError`` (``traces["name"]``) and a ``ValueError`` (a bad argument to a measure), and
    its text is the plain sentence, without the quotes ``KeyError`` normally adds.
    """

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


@dataclass(frozen=True, eq=False)
class Traces:
    """Time traces of one simulation or test: a time vector and named signals on it.

    Parameters
    ----------
    t : array_like
        Sample times in s, 1-D, finite, strictly increasing, at least 2 samples; need not be
        uniform.
    signals : mapping of str to array_like
        Signal name -> 1-D finite samples, the same length as `t`, in SI units.  Names are
        ``"<component>.<quantity>"``, e.g. ``"hpu.pressure"`` [Pa], ``"lf1.pressure"``,
        ``"lf2.position"`` [m], ``"lf2.command"`` [m], ``"hpu.flow"`` [m^3/s], ``"lf1.flow"``,
        ``"orifice_lf2.flow"``, ``"orifice_lf2.dp"`` [Pa].

    Notes
    -----
    The arrays are copied to float64 and made read-only, and `signals` is stored as a read-only
    mapping, so a ``Traces`` cannot change after construction.  Equality is identity (arrays do not
    compare to one truth value).  ``traces["lf2.position"]`` returns one signal; an unknown name
    raises :class:`UnknownSignalError` (a ``KeyError``) whose message lists the available names.

    Examples
    --------
    >>> tr = Traces(t=[0.0, 0.1, 0.2], signals={"hpu.pressure": [20.7e6, 20.6e6, 20.7e6]})
    >>> float(tr["hpu.pressure"][1])
    20600000.0
    """

    t: FloatArray
    signals: Mapping[str, FloatArray]

    def __post_init__(self) -> None:
        t = np.array(self.t, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise ValueError(f"Traces argument t has shape {t.shape}; expected a 1-D array of at least 2 times.")
        if not np.all(np.isfinite(t)):
            raise ValueError("Traces argument t contains NaN or infinite values; expected finite times in s.")
        steps = np.diff(t)
        if np.any(steps <= 0.0):
            i = int(np.argmax(steps <= 0.0))
            raise ValueError(
                f"Traces argument t is not strictly increasing (t[{i}] = {t[i]:g} s, t[{i + 1}] = {t[i + 1]:g} s); "
                "expected strictly increasing sample times."
            )
        if not isinstance(self.signals, Mapping):
            raise ValueError(
                f"Traces argument signals is a {type(self.signals).__name__}; expected a mapping of name to array."
            )
        t.setflags(write=False)
        sig: dict[str, FloatArray] = {}
        for name, values in self.signals.items():
            if not isinstance(name, str) or not name:
                raise ValueError(
                    f"Traces signal name {name!r} is not a non-empty string; expected a name like 'lf2.position'."
                )
            x = np.array(values, dtype=float)
            if x.shape != t.shape:
                raise ValueError(
                    f"Traces signal {name!r} has shape {x.shape}; expected shape {t.shape}, the same as t."
                )
            if not np.all(np.isfinite(x)):
                raise ValueError(f"Traces signal {name!r} contains NaN or infinite values; expected finite samples.")
            x.setflags(write=False)
            sig[name] = x
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "signals", MappingProxyType(sig))

    @property
    def names(self) -> tuple[str, ...]:
        """The signal names, sorted."""
        return tuple(sorted(self.signals))

    @property
    def start(self) -> float:
        """First sample time in s."""
        return float(self.t[0])

    @property
    def end(self) -> float:
        """Last sample time in s."""
        return float(self.t[-1])

    def __contains__(self, name: object) -> bool:
        return name in self.signals

    def __getitem__(self, name: str) -> FloatArray:
        try:
            return self.signals[name]
        except KeyError:
            raise UnknownSignalError(
                f"There is no signal named {name!r} in these traces; the available names are "
                f"{', '.join(self.names) or '(none)'}."
            ) from None


# ----------------------------------------------------------------------------------------------
# argument checks and small helpers
# ----------------------------------------------------------------------------------------------


def _check_traces(tr: object) -> Traces:
    if not isinstance(tr, Traces):
        raise TypeError(f"Argument tr is a {type(tr).__name__}; expected a nonlinear.measures.Traces.")
    return tr


def _check_finite(arg: str, value: object, unit: str = "") -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"Argument {arg} = {value!r} is not a number; expected a finite float{unit}.") from None
    if not math.isfinite(v):
        raise ValueError(f"Argument {arg} = {v!r} is not finite; expected a finite float{unit}.")
    return v


def _check_positive(arg: str, value: object, unit: str = "") -> float:
    v = _check_finite(arg, value, unit)
    if v <= 0.0:
        raise ValueError(f"Argument {arg} = {v:g} is not positive; expected a value > 0{unit}.")
    return v


def _check_component(tr: Traces, arg: str, component: str, quantity: str) -> FloatArray:
    name = f"{component}.{quantity}"
    if name not in tr.signals:
        raise UnknownSignalError(
            f"Argument {arg} = {component!r} needs the signal {name!r}, which is not in these traces; expected "
            f"a name whose signals are among {', '.join(tr.names) or '(none)'}."
        )
    return tr.signals[name]


def _check_nonnegative(arg: str, value: object, unit: str = "") -> float:
    v = _check_finite(arg, value, unit)
    if v < 0.0:
        raise ValueError(f"Argument {arg} = {v:g} is negative; expected a value >= 0{unit}.")
    return v


def _check_signal(tr: Traces, arg: str, name: object) -> FloatArray:
    if not isinstance(name, str):
        raise ValueError(f"Argument {arg} = {name!r} is not a string; expected a signal name like 'lf2.pressure'.")
    if name not in tr.signals:
        raise UnknownSignalError(
            f"Argument {arg} = {name!r} is not a signal in these traces; expected one of "
            f"{', '.join(tr.names) or '(none)'}."
        )
    return tr.signals[name]


def _slack(tr: Traces) -> float:
    return _WINDOW_SLACK * max(tr.end - tr.start, 1.0)


def _check_time(tr: Traces, arg: str, value: object) -> float:
    v = _check_finite(arg, value, " s")
    eps = _slack(tr)
    if v < tr.start - eps or v > tr.end + eps:
        raise ValueError(
            f"Argument {arg} = {v:g} s is outside the trace; expected a time between {tr.start:g} s and {tr.end:g} s."
        )
    return min(max(v, tr.start), tr.end)


def _check_window(tr: Traces, a0: str, t0: object, a1: str, t1: object) -> tuple[float, float]:
    lo = _check_time(tr, a0, t0)
    hi = _check_time(tr, a1, t1)
    if hi <= lo:
        raise ValueError(f"Argument {a1} = {hi:g} s is not after {a0} = {lo:g} s; expected {a0} < {a1}.")
    return lo, hi


def _segment(t: FloatArray, x: FloatArray, t0: float, t1: float) -> tuple[FloatArray, FloatArray]:
    """Samples with t0 < t < t1 plus the interpolated values at t0 and t1 (t0 < t1, both in range)."""
    i0 = int(np.searchsorted(t, t0, side="right"))
    i1 = int(np.searchsorted(t, t1, side="left"))
    ts = np.concatenate(([t0], t[i0:i1], [t1]))
    xs = np.concatenate(([np.interp(t0, t, x)], x[i0:i1], [np.interp(t1, t, x)]))
    return ts, xs


def _time_mean(t: FloatArray, x: FloatArray, t0: float, t1: float) -> float:
    ts, xs = _segment(t, x, t0, t1)
    return float(np.sum(0.5 * (xs[1:] + xs[:-1]) * np.diff(ts)) / (t1 - t0))


def _lock_in(
    t: FloatArray, x: FloatArray, t0: float, frequency: float, n_periods: int, detrend: str
) -> tuple[float, float]:
    """Amplitude and phase of the `frequency` component over `n_periods` whole periods from t0.

    Returns (amplitude, phase) with x ~ amplitude * sin(2 pi f (t - t0) + phase) + rest.
    """
    period = 1.0 / frequency
    t1 = t0 + n_periods * period
    i0 = int(np.searchsorted(t, t0, side="left"))
    i1 = int(np.searchsorted(t, t1, side="right"))
    inside = np.diff(t[max(i0 - 1, 0) : min(i1 + 1, t.size)])
    native_dt = float(np.median(inside)) if inside.size else period
    # the smallest grid no coarser than the samples; the 1e-9 keeps a sampling step that divides the period
    # exactly (a uniform trace) from rounding up, so such a grid falls on the samples themselves
    per_period = max(_MIN_SAMPLES_PER_PERIOD, math.ceil(period / native_dt * (1.0 - 1e-9)))
    per_period = min(per_period, max(_MIN_SAMPLES_PER_PERIOD, _MAX_GRID_POINTS // n_periods))
    n = n_periods * per_period
    tau = np.arange(n) * (period / per_period)  # time from t0, endpoint excluded (periodic grid)
    xg = np.interp(t0 + tau, t, x)
    wt = (2.0 * math.pi * frequency) * tau
    cos_wt, sin_wt = np.cos(wt), np.sin(wt)
    if detrend == "linear":
        # joint least squares of offset, slope, cos and sin: a line alone would also take the part of the
        # sine that correlates with time (a bias of 24 / (2 pi f T)^2) -- fitted together, neither leaks
        design = np.column_stack((np.ones(n), tau - tau.mean(), cos_wt, sin_wt))
        coef = np.linalg.lstsq(design, xg, rcond=None)[0]
        c, s = float(coef[2]), float(coef[3])
    else:
        # over whole periods of a uniform periodic grid, cos and sin are orthogonal to the mean and to
        # each other, so the projection is the least-squares fit
        xg = xg - xg.mean()
        c = 2.0 / n * float(np.dot(xg, cos_wt))
        s = 2.0 / n * float(np.dot(xg, sin_wt))
    # x ~ c cos(wt) + s sin(wt) = R sin(wt + phi) with R sin(phi) = c, R cos(phi) = s
    return math.hypot(c, s), math.atan2(c, s)


def _whole_periods(arg0: str, t0: float, arg1: str, t1: float, frequency: float) -> int:
    n = int(math.floor((t1 - t0) * frequency * (1.0 + 1e-12)))
    if n < 2:
        raise ValueError(
            f"Window {arg0} = {t0:g} s to {arg1} = {t1:g} s holds {(t1 - t0) * frequency:.3g} periods of "
            f"{frequency:g} Hz; expected at least 2 whole periods."
        )
    return n


def _last_exit(ts: FloatArray, dev: FloatArray, band: float, hold: float) -> float | None:
    """Time at which |dev| last comes back within `band` (linear interpolation), None if it never does.

    Returns ts[0] if |dev| <= band throughout, and None if the return is less than `hold` before ts[-1].
    """
    outside = np.abs(dev) > band
    if not np.any(outside):
        return float(ts[0])
    if outside[-1]:
        return None
    i = int(np.flatnonzero(outside)[-1])
    level = math.copysign(band, dev[i])
    frac = (level - dev[i]) / (dev[i + 1] - dev[i])
    back = float(ts[i] + frac * (ts[i + 1] - ts[i]))
    return None if ts[-1] - back < hold else back


def _first_reach(ts: FloatArray, xs: FloatArray, level: float, direction: float) -> float | None:
    """First time at which direction * (x - level) >= 0 (linear interpolation), None if never."""
    reached = direction * (xs - level) >= 0.0
    if not np.any(reached):
        return None
    i = int(np.argmax(reached))
    if i == 0:
        return float(ts[0])
    frac = (level - xs[i - 1]) / (xs[i] - xs[i - 1])
    return float(ts[i - 1] + frac * (ts[i] - ts[i - 1]))


# ----------------------------------------------------------------------------------------------
# public measures
# ----------------------------------------------------------------------------------------------


def ripple_amplitude(
    tr: Traces,
    signal: str,
    t0: float,
    t1: float,
    frequency: float,
    *,
    detrend: Literal["mean", "linear"] = "mean",
) -> float:
    """Amplitude of the component of `signal` at `frequency` in the window [t0, t1] (a lock-in).

    Parameters
    ----------
    tr : Traces
        The traces.
    signal : str
        Signal name, e.g. ``"lf2.pressure"``.
    t0, t1 : float
        Window in s; inside the trace, ``t0 < t1``.
    frequency : float
        Frequency in Hz of the component wanted, e.g. the ripple at twice a loadframe's sine
        frequency.  The window must hold at least 2 whole periods.
    detrend : {"mean", "linear"}, optional
        ``"mean"`` (default): remove the mean and project on cos and sin.  ``"linear"``: fit offset,
        slope, cos and sin together by least squares, which also removes the leakage of a slow drift
        (a drift of slope ``b`` leaks ``b / (pi f)`` into the mean-removed estimate).

    Returns
    -------
    float
        Single-sided spectral amplitude in the signal's unit: for ``x = m + A sin(2 pi f t + phi)`` it
        is ``A``, i.e. half the peak-to-peak of that component.

    Notes
    -----
    The window is cut to the largest whole number ``n`` of periods that fits from ``t0`` (to
    ``t0 + n / frequency``), resampled with :func:`numpy.interp` onto a uniform periodic grid of
    ``N = n * m`` points (``m`` the fewest points per period, at least 32, whose spacing is no
    coarser than the median sampling step in the window), the mean removed, and projected on cos
    and sin: ``A = (2/N) |sum x_k exp(-2 pi i f tau_k)|``.  No window function is used: over whole
    periods the DFT bin at `frequency` is exact, and components at other multiples of ``1 / L``
    (``L = n / frequency``, the window used) contribute nothing.  A component of amplitude ``A'`` at
    a frequency ``f'`` that is not such a multiple leaks at most
    ``A' (1/(pi |f - f'| L) + 1/(pi (f + f') L))`` -- make the window long compared with
    ``1 / |f - f'|``.  Linear interpolation between samples ``dt`` apart attenuates the component
    by about ``(pi f dt)^2 / 3`` (0.13 % for 20 Hz sampled at 1 kHz; for variable steps, the mean of
    that over the steps); a uniform trace whose step divides the period, with `t0` on a sample, is
    resampled onto its own samples and is exact.

    The seed reads its "ripple amplitude" off plots, i.e. as half peak-to-peak of the whole signal
    (:func:`half_peak_to_peak`); the two agree for a clean sine, while this one ignores noise, slow
    pump oscillations and other harmonics.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 2001)
    >>> tr = Traces(t, {"p": 20.7e6 + 0.3e6 * np.sin(2 * np.pi * 20 * t)})
    >>> round(ripple_amplitude(tr, "p", 0.0, 1.0, 20.0) / 1e6, 4)
    0.3
    """
    tr = _check_traces(tr)
    x = _check_signal(tr, "signal", signal)
    lo, hi = _check_window(tr, "t0", t0, "t1", t1)
    f = _check_positive("frequency", frequency, " Hz")
    if detrend not in ("mean", "linear"):
        raise ValueError(f"Argument detrend = {detrend!r} is not known; expected 'mean' or 'linear'.")
    n = _whole_periods("t0", lo, "t1", hi, f)
    return _lock_in(tr.t, x, lo, f, n, detrend)[0]


def half_peak_to_peak(tr: Traces, signal: str, t0: float, t1: float) -> float:
    """Half the peak-to-peak of `signal` in the window [t0, t1]: ``(max - min) / 2``.

    Parameters
    ----------
    tr : Traces
        The traces.
    signal : str
        Signal name.
    t0, t1 : float
        Window in s; inside the trace, ``t0 < t1``.

    Returns
    -------
    float
        Half peak-to-peak in the signal's unit.

    Notes
    -----
    This is what one reads off a plot, and what the seed calls the ripple amplitude.  It takes every
    component (noise, drift, a slow pump oscillation) and is low by ``A (1 - cos(pi f dt))`` at most
    for a sine sampled every ``dt`` (the samples may miss the crest).  Samples inside the window are
    used with the interpolated values at `t0` and `t1`.
    """
    tr = _check_traces(tr)
    x = _check_signal(tr, "signal", signal)
    lo, hi = _check_window(tr, "t0", t0, "t1", t1)
    _, xs = _segment(tr.t, x, lo, hi)
    return 0.5 * float(xs.max() - xs.min())


def excursion(
    tr: Traces, signal: str, t_event: float, t_end: float, nominal: float, band: float, *, hold: float = 0.0
) -> dict[str, float | None]:
    """Minimum, maximum and settling of `signal` after an event, against a nominal value and a band.

    Parameters
    ----------
    tr : Traces
        The traces.
    signal : str
        Signal name, e.g. ``"lf1.pressure"``.
    t_event : float
        Time of the event (e.g. the disturber's step) in s.
    t_end : float
        End of the window examined in s, after `t_event`.
    nominal : float
        The value the signal should return to, e.g. the operating pressure [Pa].
    band : float
        Half-width of the settling band around `nominal`, same unit, > 0.
    hold : float, optional
        How long in s the signal must have stayed within the band before `t_end` to count as settled
        (default 0).  With a steady ripple wider than the band the last exit is always within a ripple
        period of `t_end`; a `hold` of a period or more reports that as ``None`` instead.

    Returns
    -------
    dict
        ``"min"``, ``"max"``: extreme sample values in [t_event, t_end];
        ``"t_min"``, ``"t_max"``: their absolute times in s (the first, if repeated);
        ``"drop"``: ``nominal - min``; ``"overshoot"``: ``max - nominal``;
        ``"settling_time"``: time in s, counted from `t_event`, of the last return within the band,
        i.e. the end of the last stretch where ``|signal - nominal| > band`` (the crossing is
        interpolated linearly between samples); ``0.0`` if the signal never leaves the band; ``None``
        if it is still outside the band at `t_end`, or came back less than `hold` before it -- it has
        not settled within the window (pass the trace's end as `t_end` to ask about the whole trace).

    Notes
    -----
    The band must be wider than whatever persists in steady state -- e.g. a steady ripple of
    amplitude ``A`` never settles in a band ``< A`` -- or the settling time is ``None``.
    """
    tr = _check_traces(tr)
    x = _check_signal(tr, "signal", signal)
    lo, hi = _check_window(tr, "t_event", t_event, "t_end", t_end)
    p0 = _check_finite("nominal", nominal)
    b = _check_positive("band", band)
    hold_s = _check_nonnegative("hold", hold, " s")
    ts, xs = _segment(tr.t, x, lo, hi)
    i_min = int(np.argmin(xs))
    i_max = int(np.argmax(xs))
    back = _last_exit(ts, xs - p0, b, hold_s)
    return {
        "min": float(xs[i_min]),
        "max": float(xs[i_max]),
        "t_min": float(ts[i_min]),
        "t_max": float(ts[i_max]),
        "drop": p0 - float(xs[i_min]),
        "overshoot": float(xs[i_max]) - p0,
        "settling_time": None if back is None else back - lo,
    }


def _cycle_amplitudes(
    tr: Traces, x: FloatArray, starts: FloatArray, period: float, method: str
) -> FloatArray:
    out = np.empty(starts.size)
    for k, s in enumerate(starts):
        if method == "lock_in":
            out[k] = _lock_in(tr.t, x, float(s), 1.0 / period, 1, "mean")[0]
        else:
            _, xs = _segment(tr.t, x, float(s), float(s) + period)
            out[k] = 0.5 * float(xs.max() - xs.min())
    return out


def tracking_error_percent(
    tr: Traces,
    lf: str,
    frequency: float,
    t_ref0: float,
    t_ref1: float,
    t_from: float,
    t_to: float,
    *,
    method: Literal["half_peak_to_peak", "lock_in"] = "half_peak_to_peak",
) -> dict[str, Any]:
    """Per-cycle amplitude tracking error of a loadframe following a sine, in % of the command amplitude.

    Parameters
    ----------
    tr : Traces
        The traces; must hold ``"<lf>.position"`` and ``"<lf>.command"``.
    lf : str
        Loadframe name, e.g. ``"lf2"``.
    frequency : float
        Frequency of the sine command in Hz.
    t_ref0, t_ref1 : float
        Undisturbed reference window in s (at least 2 whole cycles of the command fit in it).
    t_from, t_to : float
        Window in s over which the extreme errors are reported (at least 1 whole cycle fits).
    method : {"half_peak_to_peak", "lock_in"}, optional
        How a cycle's amplitude is taken: half peak-to-peak of the samples in the cycle (default; what
        the seed's plots show), or the lock-in amplitude at `frequency` over the cycle (insensitive
        to noise and to harmonics, but it averages the envelope over the cycle).

    Returns
    -------
    dict
        ``"t_mid"``: mid-time in s of every whole command cycle in the trace (array);
        ``"amplitude"``: the actual position's amplitude in each cycle in m (array);
        ``"error_percent"``: ``(A_k - A_ref) / A_cmd * 100`` for each cycle (array);
        ``"reference_amplitude"``: ``A_ref``, mean of ``A_k`` over the cycles lying inside
        [t_ref0, t_ref1], in m; ``"command_amplitude"``: ``A_cmd`` in m, half peak-to-peak of the
        command over [t_ref0, t_ref1] (lock-in amplitude there if ``method="lock_in"``);
        ``"tracking_ratio"``: ``A_ref / A_cmd``; ``"n_reference_cycles"``: int;
        ``"min_percent"``, ``"max_percent"``: most negative and most positive error over the cycles
        lying inside [t_from, t_to]; ``"t_min"``, ``"t_max"``: mid-times of those cycles in s.

    Notes
    -----
    Cycles are consecutive periods ``1 / frequency`` aligned to the command: the command's phase is
    measured by a lock-in over the reference window and cycle ``k`` starts at an upward zero
    crossing ``t_k`` of the command's fundamental (about its mean), so a clean sine command's own
    half peak-to-peak is the same in every cycle and the cycles do not depend on the sampling.  A
    negative error is a cycle the actuator moved less than it does undisturbed, positive more
    (the seed's sign, section 3.3.1).  A loop that tracks only 80 % of the command undisturbed
    reads 0 % (the seed's Fig. 2.27/2.28: deviation from the *tracked* amplitude, scaled by the
    *command* amplitude).  Half peak-to-peak of a cycle in which the position also drifts includes
    the drift.
    """
    tr = _check_traces(tr)
    if not isinstance(lf, str) or not lf:
        raise ValueError(f"Argument lf = {lf!r} is not a loadframe name; expected a name like 'lf2'.")
    pos = _check_component(tr, "lf", lf, "position")
    cmd = _check_component(tr, "lf", lf, "command")
    f = _check_positive("frequency", frequency, " Hz")
    r0, r1 = _check_window(tr, "t_ref0", t_ref0, "t_ref1", t_ref1)
    w0, w1 = _check_window(tr, "t_from", t_from, "t_to", t_to)
    if method not in ("half_peak_to_peak", "lock_in"):
        raise ValueError(f"Argument method = {method!r} is not known; expected 'half_peak_to_peak' or 'lock_in'.")
    period = 1.0 / f
    n_ref = _whole_periods("t_ref0", r0, "t_ref1", r1, f)
    a_cmd_lock, phase = _lock_in(tr.t, cmd, r0, f, n_ref, "mean")
    if a_cmd_lock <= 0.0:
        raise ValueError(
            f"Signal '{lf}.command' has no component at frequency = {f:g} Hz in the reference window; "
            "expected a sine command at that frequency."
        )
    # upward zero crossings of sin(2 pi f (t - r0) + phase): t_k = r0 + (k - phase / 2 pi) / f
    offset = r0 - (phase / (2.0 * math.pi)) * period
    eps = _slack(tr)
    k0 = math.ceil((tr.start - eps - offset) / period)
    k1 = math.floor((tr.end + eps - offset) / period) - 1
    starts = offset + period * np.arange(k0, k1 + 1, dtype=float)
    starts = starts[(starts >= tr.start - eps) & (starts + period <= tr.end + eps)]
    starts = np.clip(starts, tr.start, tr.end - period)
    amps = _cycle_amplitudes(tr, pos, starts, period, method)
    in_ref = (starts >= r0 - eps) & (starts + period <= r1 + eps)
    n_in_ref = int(np.count_nonzero(in_ref))
    if n_in_ref < 2:  # can only happen through rounding; _whole_periods asked for 2
        raise ValueError(
            f"Window t_ref0 = {r0:g} s to t_ref1 = {r1:g} s holds {n_in_ref} whole command cycles; "
            "expected at least 2 whole cycles."
        )
    a_ref = float(np.mean(amps[in_ref]))
    if method == "lock_in":
        a_cmd = a_cmd_lock
    else:
        _, cs = _segment(tr.t, cmd, r0, r1)
        a_cmd = 0.5 * float(cs.max() - cs.min())
    err = (amps - a_ref) / a_cmd * 100.0
    t_mid = starts + 0.5 * period
    in_win = (starts >= w0 - eps) & (starts + period <= w1 + eps)
    if not np.any(in_win):
        raise ValueError(
            f"Window t_from = {w0:g} s to t_to = {w1:g} s holds no whole command cycle of {period:g} s; "
            "expected a window at least one cycle long."
        )
    idx = np.flatnonzero(in_win)
    i_lo = int(idx[np.argmin(err[idx])])
    i_hi = int(idx[np.argmax(err[idx])])
    return {
        "t_mid": t_mid,
        "amplitude": amps,
        "error_percent": err,
        "reference_amplitude": a_ref,
        "command_amplitude": a_cmd,
        "tracking_ratio": a_ref / a_cmd,
        "n_reference_cycles": n_in_ref,
        "min_percent": float(err[i_lo]),
        "max_percent": float(err[i_hi]),
        "t_min": float(t_mid[i_lo]),
        "t_max": float(t_mid[i_hi]),
    }


def settling_time(
    tr: Traces,
    signal: str,
    t_event: float,
    final: float,
    band_fraction: float = 0.02,
    *,
    initial: float = 0.0,
    t_end: float | None = None,
    hold: float = 0.0,
) -> float | None:
    """Settling time of a step response: reach and stay within ``band_fraction`` of the final value.

    Parameters
    ----------
    tr : Traces
        The traces.
    signal : str
        Signal name, e.g. ``"lf1.position"``.
    t_event : float
        Time of the step in s.
    final : float
        Final (commanded) value.
    band_fraction : float, optional
        Half-width of the band as a fraction of the step size ``|final - initial|``; 0.02 is the
        seed's 2 % criterion (section 2.2.2.4.4), in (0, 1).
    initial : float, optional
        Value before the step; 0.0 (default) makes the band ``band_fraction * |final|``, the seed's
        "within 2 % of its final value" for a step from mid-stroke zero.
    t_end : float, optional
        End of the window examined in s; default the end of the trace.
    hold : float, optional
        How long in s the signal must have stayed within the band before `t_end` to count as settled
        (default 0), as in :func:`excursion`.

    Returns
    -------
    float or None
        Time in s from `t_event` after which ``|signal - final| <= band`` for good (the last exit from
        the band is interpolated linearly); ``None`` if the signal is outside the band at `t_end` or
        came back less than `hold` before it.
    """
    tr = _check_traces(tr)
    x = _check_signal(tr, "signal", signal)
    lo, hi = _check_window(tr, "t_event", t_event, "t_end", tr.end if t_end is None else t_end)
    xf = _check_finite("final", final)
    x0 = _check_finite("initial", initial)
    frac = _check_finite("band_fraction", band_fraction)
    if not 0.0 < frac < 1.0:
        raise ValueError(f"Argument band_fraction = {frac:g} is out of range; expected a fraction between 0 and 1.")
    if xf == x0:
        raise ValueError(f"Argument final = {xf:g} equals initial; expected a step of non-zero size.")
    hold_s = _check_nonnegative("hold", hold, " s")
    ts, xs = _segment(tr.t, x, lo, hi)
    back = _last_exit(ts, xs - xf, frac * abs(xf - x0), hold_s)
    return None if back is None else back - lo


def rise_time(
    tr: Traces,
    signal: str,
    t_event: float,
    final: float,
    initial: float = 0.0,
    *,
    low: float = 0.1,
    high: float = 0.9,
    t_end: float | None = None,
) -> float | None:
    """Rise time of a step response: from 10 % to 90 % of the way from `initial` to `final`.

    Parameters
    ----------
    tr : Traces
        The traces.
    signal : str
        Signal name.
    t_event : float
        Time of the step in s; crossings are looked for from here on.
    final : float
        Final value.
    initial : float, optional
        Value before the step (default 0.0).
    low, high : float, optional
        The two fractions of the step, ``0 <= low < high <= 1``; the seed's definition (section
        2.2.2.4.4) is 10 %-90 %.
    t_end : float, optional
        End of the window examined in s; default the end of the trace.

    Returns
    -------
    float or None
        ``t_high - t_low`` in s, each the first time after `t_event` at which the signal reaches that
        level (interpolated linearly between samples); ``None`` if it never reaches the `high` level.
        Works for steps in either direction.
    """
    tr = _check_traces(tr)
    x = _check_signal(tr, "signal", signal)
    lo, hi = _check_window(tr, "t_event", t_event, "t_end", tr.end if t_end is None else t_end)
    xf = _check_finite("final", final)
    x0 = _check_finite("initial", initial)
    f_lo = _check_finite("low", low)
    f_hi = _check_finite("high", high)
    if not 0.0 <= f_lo < f_hi <= 1.0:
        raise ValueError(
            f"Arguments low = {f_lo:g} and high = {f_hi:g} are out of order; expected 0 <= low < high <= 1."
        )
    if xf == x0:
        raise ValueError(f"Argument final = {xf:g} equals initial; expected a step of non-zero size.")
    ts, xs = _segment(tr.t, x, lo, hi)
    direction = math.copysign(1.0, xf - x0)
    t_a = _first_reach(ts, xs, x0 + f_lo * (xf - x0), direction)
    t_b = _first_reach(ts, xs, x0 + f_hi * (xf - x0), direction)
    if t_a is None or t_b is None:
        return None
    return t_b - t_a


def peak(tr: Traces, signal: str, t0: float | None = None, t1: float | None = None) -> float:
    """Largest magnitude ``max |signal|`` in the window [t0, t1].

    Parameters
    ----------
    tr : Traces
        The traces.
    signal : str
        Signal name, e.g. ``"hpu.flow"``.
    t0, t1 : float, optional
        Window in s; default the whole trace.

    Returns
    -------
    float
        ``max |signal|`` over the samples in the window (and its interpolated end values), >= 0.
    """
    tr = _check_traces(tr)
    x = _check_signal(tr, "signal", signal)
    lo, hi = _check_window(tr, "t0", tr.start if t0 is None else t0, "t1", tr.end if t1 is None else t1)
    _, xs = _segment(tr.t, x, lo, hi)
    return float(np.max(np.abs(xs)))


def _prefixes(tr: Traces, quantity: str) -> list[str]:
    suffix = "." + quantity
    return sorted(n[: -len(suffix)] for n in tr.names if n.endswith(suffix) and len(n) > len(suffix))


def crosstalk_measures(
    tr: Traces,
    disturbed: str = "lf2",
    disturber: str = "lf1",
    hpu: str = "hpu",
    *,
    step_time: float,
    sine_frequency: float,
    operating_pressure: float,
    pressure_band: float,
    t_end: float | None = None,
) -> dict[str, Any]:
    """The seed's crosstalk measures (section 2.2.2.6, Table 3.1) from one run's traces, in SI units.

    Parameters
    ----------
    tr : Traces
        The traces.  Needs ``"<disturbed>.pressure"``, ``"<disturbed>.position"`` and
        ``"<disturbed>.command"``; uses, where present, ``"<disturber>.pressure"``,
        ``"<hpu>.pressure"``, ``"<hpu>.flow"``, ``"<disturber>.position"`` / ``".command"``, every
        ``"<name>.flow"`` of a loadframe (a name that also has a ``".position"`` signal) and every
        ``"<name>.dp"``.
    disturbed, disturber, hpu : str, optional
        Names of the loadframe following the sine (default ``"lf2"``), of the loadframe given the
        step (``"lf1"``) and of the pump (``"hpu"``).
    step_time : float
        Time of the disturber's step in s.
    sine_frequency : float
        Frequency of the disturbed loadframe's sine command in Hz (the seed: 10 Hz).
    operating_pressure : float
        The pump's set pressure in Pa (the seed: 20.67 MPa), the nominal of the excursions.
    pressure_band : float
        Half-width in Pa of the band the pressure must settle in; must exceed the steady ripple and
        any steady offset, or the settling time is ``None``.
    t_end : float, optional
        End of the window after the step in s; default the end of the trace.

    Returns
    -------
    dict
        Headline values (the rows of the seed's Table 3.1):

        ``"ripple_amplitude"``: lock-in amplitude [Pa] of the disturbed loadframe's pressure at the
        ripple frequency over the reference window (measure 1);
        ``"peak_pressure"``: highest pressure [Pa] at the disturber after the step (measure 2);
        ``"min_pressure"``: lowest pressure [Pa] after the step over all pressure nodes examined
        ("minimum pressure in the system");
        ``"settling_time"``: longest pressure settling time [s from the step] at the disturber and the
        HPU (the seed's measure 2 and its Fig. 2.23; the disturbed node alone if neither has a
        pressure signal), ``None`` if one has not settled by `t_end` -- the disturbed node's own
        settling is in ``"excursion"``;
        ``"tracking_error_min_percent"``, ``"tracking_error_max_percent"``: the disturbed loadframe's
        most negative and most positive tracking error [%] over the cycles after the step
        (measure 3);
        ``"peak_pump_flow"``: ``max |<hpu>.flow|`` [m^3/s] from the start of the reference window to
        `t_end` (``None`` without that signal).

        Details:

        ``"ripple_frequency"``: ``2 * sine_frequency`` [Hz];
        ``"reference_window"``: ``(t_ref0, t_ref1)`` [s], the pre-step window, from
        ``max(0.5 s, 5 sine periods)`` after the start of the trace to the largest whole number of
        ripple periods before `step_time`;
        ``"nodes"``: the nodes examined, in the order disturbed, disturber, hpu (those with a
        ``".pressure"`` signal);
        ``"ripple"``: node -> lock-in amplitude [Pa]; ``"ripple_half_peak_to_peak"``: node -> half
        peak-to-peak [Pa] over the same window (what a plot shows);
        ``"excursion"``: node -> :func:`excursion` dict over [step_time, t_end] against
        `operating_pressure` and `pressure_band`, with ``hold`` one sine period (two ripple periods:
        a pressure that has not stayed in the band that long before `t_end` counts as unsettled),
        plus ``"pre_step_max_deviation"`` (``max |p - operating_pressure|`` in the reference window,
        to compare with the band);
        ``"tracking"``: the full :func:`tracking_error_percent` dict (half peak-to-peak per cycle);
        ``"peak_flow"``: loadframe -> ``max |<lf>.flow|`` [m^3/s] from the reference window's start
        to `t_end`;
        ``"orifice_pressure_drop"``: name -> time mean [Pa] of ``"<name>.dp"`` over the reference
        window;
        ``"step_response"``: for the disturber's position (if its position and command are present),
        ``{"initial", "final", "rise_time", "settling_time"}`` -- command values just before the
        step and at `t_end` [m], 10 %-90 % rise time and 2 % settling time [s from the step].

    Notes
    -----
    The ripple is looked for at twice the sine frequency because a 4-way valve draws supply flow
    whichever way the piston moves (the seed's Fig. 2.26: LF2's flow at 20 Hz for a 10 Hz sine).
    The reference window skips ``max(0.5 s, 5 periods)`` of start-up so the accumulators' and the
    loop's start-up transients have died; the tracking error's undisturbed amplitude is taken over
    the same window.
    """
    tr = _check_traces(tr)
    for arg, name in (("disturbed", disturbed), ("disturber", disturber), ("hpu", hpu)):
        if not isinstance(name, str) or not name:
            raise ValueError(f"Argument {arg} = {name!r} is not a component name; expected a name like 'lf2'.")
    t_step = _check_time(tr, "step_time", step_time)
    f_sine = _check_positive("sine_frequency", sine_frequency, " Hz")
    p_op = _check_positive("operating_pressure", operating_pressure, " Pa")
    band = _check_positive("pressure_band", pressure_band, " Pa")
    t_stop = tr.end if t_end is None else _check_time(tr, "t_end", t_end)
    if t_stop <= t_step:
        raise ValueError(
            f"Argument t_end = {t_stop:g} s is not after step_time = {t_step:g} s; expected t_end > step_time."
        )
    for quantity in ("pressure", "position", "command"):
        _check_component(tr, "disturbed", disturbed, quantity)
    f_rip = 2.0 * f_sine
    r0 = tr.start + max(0.5, 5.0 / f_sine)
    if r0 >= t_step:
        raise ValueError(
            f"Argument step_time = {t_step:g} s leaves no pre-step reference window, which starts at {r0:g} s "
            "(max(0.5 s, 5 sine periods) after the start); expected a later step."
        )
    n_rip = _whole_periods("reference start", r0, "step_time", t_step, f_rip)
    r1 = r0 + n_rip / f_rip

    nodes = [n for n in dict.fromkeys((disturbed, disturber, hpu)) if f"{n}.pressure" in tr]
    ripple: dict[str, float] = {}
    ripple_pp: dict[str, float] = {}
    exc: dict[str, dict[str, float | None]] = {}
    for n in nodes:
        sig = f"{n}.pressure"
        ripple[n] = _lock_in(tr.t, tr[sig], r0, f_rip, n_rip, "mean")[0]
        _, xs = _segment(tr.t, tr[sig], r0, r1)
        ripple_pp[n] = 0.5 * float(xs.max() - xs.min())
        e = excursion(tr, sig, t_step, t_stop, p_op, band, hold=1.0 / f_sine)
        e["pre_step_max_deviation"] = float(np.max(np.abs(xs - p_op)))
        exc[n] = e

    tracking = tracking_error_percent(tr, disturbed, f_sine, r0, r1, t_step, t_stop)

    measure2 = [n for n in nodes if n in (disturber, hpu)] or [disturbed]
    settle = [exc[n]["settling_time"] for n in measure2]
    peak_lf1 = exc[disturber]["max"] if disturber in exc else None
    pump_flow = f"{hpu}.flow"
    loadframes = [n for n in _prefixes(tr, "position") if f"{n}.flow" in tr]
    step: dict[str, float | None] | None = None
    if f"{disturber}.position" in tr and f"{disturber}.command" in tr:
        cmd = tr[f"{disturber}.command"]
        i_before = max(int(np.searchsorted(tr.t, t_step, side="left")) - 1, 0)
        x0 = float(cmd[i_before])
        xf = float(np.interp(t_stop, tr.t, cmd))
        if xf != x0:
            step = {
                "initial": x0,
                "final": xf,
                "rise_time": rise_time(tr, f"{disturber}.position", t_step, xf, x0, t_end=t_stop),
                "settling_time": settling_time(tr, f"{disturber}.position", t_step, xf, 0.02, initial=x0, t_end=t_stop),
            }
    return {
        "ripple_amplitude": ripple[disturbed],
        "peak_pressure": peak_lf1,
        "min_pressure": min(float(exc[n]["min"]) for n in nodes),  # type: ignore[arg-type]
        "settling_time": None if any(s is None for s in settle) else max(settle),  # type: ignore[type-var]
        "tracking_error_min_percent": tracking["min_percent"],
        "tracking_error_max_percent": tracking["max_percent"],
        "peak_pump_flow": peak(tr, pump_flow, r0, t_stop) if pump_flow in tr else None,
        "ripple_frequency": f_rip,
        "reference_window": (r0, r1),
        "nodes": nodes,
        "ripple": ripple,
        "ripple_half_peak_to_peak": ripple_pp,
        "excursion": exc,
        "tracking": tracking,
        "peak_flow": {n: peak(tr, f"{n}.flow", r0, t_stop) for n in loadframes},
        "orifice_pressure_drop": {n: _time_mean(tr.t, tr[f"{n}.dp"], r0, r1) for n in _prefixes(tr, "dp")},
        "step_response": step,
    }
