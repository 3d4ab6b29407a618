"""Crosstalk measures (nonlinear.measures) against synthetic traces with closed-form answers.

Tolerances, argued once here and referred to below:

* Lock-in (``ripple_amplitude``): over whole periods the DFT bin is exact, so the only errors are
  (a) leakage of a component at f' that is not a harmonic of 1/T, bounded by
  A' (1/(pi |f - f'| T) + 1/(pi (f + f') T)) (computed in the test), (b) white noise of std s on N
  samples, std of the estimate ~ s sqrt(2/N), and (c) linear interpolation of samples dt apart,
  which attenuates the component by about (pi f dt)^2 / 3 -- 1.3e-5 for 20 Hz at 0.2 ms, 1e-3 for
  the non-uniform trace's longest steps.  The budgets are shown next to each assertion.
* Extremes are sample values, so their times are within one sampling step and their values within
  |p''| dt^2 / 2 of the analytic extremes.
* Crossings (settling, rise) are interpolated linearly; for a smooth signal the error is about
  dt^2 |x''| / (8 |x'|), far below a sampling step; the assertions use the sampling step (or less).
* Half peak-to-peak of a sine sampled dt apart is low by at most A (1 - cos(pi f dt)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from nonlinear.measures import (
    Traces,
    UnknownSignalError,
    crosstalk_measures,
    excursion,
    half_peak_to_peak,
    peak,
    ripple_amplitude,
    rise_time,
    settling_time,
    tracking_error_percent,
)

P_OP = 20.7e6  # operating pressure [Pa]
TWO_PI = 2.0 * math.pi


def _uniform(t_end: float, dt: float) -> np.ndarray:
    return np.arange(round(t_end / dt) + 1) * dt


def _nonuniform(t_end: float, dt_mean: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    steps = dt_mean * rng.uniform(0.2, 1.8, size=int(1.2 * t_end / dt_mean))
    t = np.concatenate(([0.0], np.cumsum(steps)))
    t = t[t < t_end - 0.1 * dt_mean]
    return np.append(t, t_end)


def _leak_bound(amp: float, f: float, f_other: float, length: float) -> float:
    return amp * (1.0 / (math.pi * abs(f - f_other) * length) + 1.0 / (math.pi * (f + f_other) * length))


# ------------------------------------------------------------------------------------------------
# Traces
# ------------------------------------------------------------------------------------------------


def test_traces_getitem_and_read_only():
    tr = Traces([0.0, 1.0, 2.0], {"hpu.pressure": [1.0, 2.0, 3.0], "lf2.position": [0, 0, 0]})
    assert tr["hpu.pressure"].dtype == float
    assert tr.names == ("hpu.pressure", "lf2.position")
    assert "lf2.position" in tr and "lf9.position" not in tr
    with pytest.raises(KeyError) as err:
        tr["lf3.pressure"]
    assert "lf3.pressure" in str(err.value) and "hpu.pressure, lf2.position" in str(err.value)
    assert not str(err.value).startswith('"')  # a plain sentence, not KeyError's repr
    with pytest.raises(ValueError):  # UnknownSignalError is a ValueError as well
        tr["lf3.pressure"]
    with pytest.raises(ValueError):
        tr.t[0] = 5.0
    with pytest.raises(TypeError):
        tr.signals["x"] = np.zeros(3)  # type: ignore[index]


@pytest.mark.parametrize(
    ("t", "signals", "words"),
    [
        ([0.0, 1.0, 1.0], {"p": [1, 2, 3]}, ["t", "strictly increasing"]),
        ([0.0, 2.0, 1.0], {"p": [1, 2, 3]}, ["t", "strictly increasing"]),
        ([0.0], {"p": [1]}, ["t", "at least 2"]),
        ([[0.0, 1.0]], {"p": [1, 2]}, ["t", "1-D"]),
        ([0.0, math.nan], {"p": [1, 2]}, ["t", "finite"]),
        ([0.0, 1.0, 2.0], {"p": [1, 2]}, ["'p'", "shape"]),
        ([0.0, 1.0], {"p": [1, math.inf]}, ["'p'", "finite"]),
    ],
)
def test_traces_rejects_bad_input(t, signals, words):
    with pytest.raises(ValueError) as err:
        Traces(t, signals)
    assert all(w in str(err.value) for w in words)


# ------------------------------------------------------------------------------------------------
# ripple
# ------------------------------------------------------------------------------------------------


def _ripple_trace(t: np.ndarray, a3: float, noise: float, seed: int = 1) -> Traces:
    rng = np.random.default_rng(seed)
    p = (
        P_OP
        + 0.3e6 * np.sin(TWO_PI * 20.0 * t + 0.4)
        + a3 * np.sin(TWO_PI * 3.0 * t + 1.1)
        + noise * rng.standard_normal(t.size)
    )
    return Traces(t, {"lf2.pressure": p})


def test_ripple_recovers_amplitude_with_slow_component_and_noise():
    t = _uniform(5.0, 2e-4)
    t0, t1 = 0.613, 4.97  # 87 whole 20 Hz periods (4.35 s), not a whole number of 3 Hz periods
    length = math.floor((t1 - t0) * 20.0) / 20.0
    tr = _ripple_trace(t, a3=0.1e6, noise=10e3)
    # budget: leakage of 0.1 MPa at 3 Hz <= 750 Pa (0.25 %), noise 4 * 10 kPa sqrt(2/21750) ~ 380 Pa
    # (0.13 %), interpolation 1.3e-5: < 0.5 % of 0.3 MPa
    assert _leak_bound(0.1e6, 20.0, 3.0, length) < 0.0026 * 0.3e6
    assert ripple_amplitude(tr, "lf2.pressure", t0, t1, 20.0) == pytest.approx(0.3e6, rel=5e-3)


@pytest.mark.parametrize("a3", [0.1e6, 1.0e6])
def test_ripple_insensitive_to_slow_component(a3):
    t = _uniform(5.0, 2e-4)
    t0, t1 = 0.613, 4.97
    length = math.floor((t1 - t0) * 20.0) / 20.0
    clean = ripple_amplitude(_ripple_trace(t, 0.0, 0.0), "lf2.pressure", t0, t1, 20.0)
    mixed = _ripple_trace(t, a3, 0.0)
    with_slow = ripple_amplitude(mixed, "lf2.pressure", t0, t1, 20.0)
    assert abs(with_slow - clean) <= _leak_bound(a3, 20.0, 3.0, length)
    # ... while half peak-to-peak, read as off a plot, takes the slow component in
    assert half_peak_to_peak(mixed, "lf2.pressure", t0, t1) > 0.3e6 + 0.9 * a3
    # a window that is also whole 3 Hz periods (3 s = 60 x 20 Hz = 9 x 3 Hz) and a grid on the samples:
    # the slow component is exactly orthogonal, only rounding remains
    assert ripple_amplitude(mixed, "lf2.pressure", 0.5, 3.5, 20.0) == pytest.approx(0.3e6, rel=1e-7)


def test_ripple_nonuniform_sampling():
    t = _nonuniform(3.0, 5e-4, seed=7)  # steps 0.1 ms .. 0.9 ms
    tr = _ripple_trace(t, a3=0.0, noise=0.0)
    # interpolation attenuation <= (pi 20 Hz 0.9 ms)^2 / 3 = 1.1e-3
    assert ripple_amplitude(tr, "lf2.pressure", 0.5, 2.9, 20.0) == pytest.approx(0.3e6, rel=1.2e-3)
    assert half_peak_to_peak(tr, "lf2.pressure", 0.5, 2.9) == pytest.approx(0.3e6, rel=1e-3)


def test_ripple_linear_detrend_removes_drift_leakage():
    t = _uniform(3.0, 2e-4)
    t0, f, amp, slope = 0.5, 20.0, 0.3e6, 1.0e6  # a 1 MPa/s drift
    tr = Traces(t, {"p": P_OP + amp * np.sin(TWO_PI * f * (t - t0)) + slope * t})
    # over whole periods a ramp b t projects to -b/(pi f) on sin(2 pi f (t - t0)), here 5.3 % of the ripple
    assert ripple_amplitude(tr, "p", t0, 2.5, f) == pytest.approx(amp - slope / (math.pi * f), rel=1e-4)
    assert ripple_amplitude(tr, "p", t0, 2.5, f, detrend="linear") == pytest.approx(amp, rel=1e-9)


def test_half_peak_to_peak_of_sampled_sine():
    dt, f, amp = 1e-3, 20.0, 0.3e6
    t = _uniform(1.0, dt)
    tr = Traces(t, {"p": P_OP + amp * np.sin(TWO_PI * f * t + 0.3)})
    hpp = half_peak_to_peak(tr, "p", 0.1, 0.9)
    assert amp * math.cos(math.pi * f * dt) - 1e-6 <= hpp <= amp + 1e-6


# ------------------------------------------------------------------------------------------------
# excursion
# ------------------------------------------------------------------------------------------------

A_EXC, TAU, OMEGA = 4.0e6, 0.4, TWO_PI * 2.5


def _damped(phi: float, dt: float = 1e-3, t_end: float = 8.0) -> tuple[Traces, float]:
    t = _uniform(t_end, dt)
    te = float(t[2000])  # the event on a sample: p(te) is the analytic value
    s = np.clip(t - te, 0.0, None)
    p = np.where(t >= te, P_OP - A_EXC * np.exp(-s / TAU) * np.cos(OMEGA * s + phi), P_OP)
    return Traces(t, {"lf1.pressure": p}), te


def _dev(s: float, phi: float) -> float:
    """p - P0 after the event."""
    return -A_EXC * math.exp(-s / TAU) * math.cos(OMEGA * s + phi)


def _extremum_times(phi: float, n: int = 12) -> list[float]:
    """s = 0 and the stationary points of the damped cosine: tan(w s + phi) = -1/(w tau)."""
    delta = math.atan(1.0 / (OMEGA * TAU))
    return [0.0] + [s for k in range(n) if (s := (k * math.pi - delta - phi) / OMEGA) > 0.0]


@pytest.mark.parametrize("phi", [0.0, -math.pi / 2])
def test_excursion_extremes_and_settling(phi):
    dt = 1e-3
    tr, te = _damped(phi, dt)
    res = excursion(tr, "lf1.pressure", te, 8.0, P_OP, 0.2e6)
    cands = _extremum_times(phi)
    s_min = min(cands, key=lambda s: _dev(s, phi))
    s_max = max(cands, key=lambda s: _dev(s, phi))
    curv = A_EXC * (OMEGA + 1.0 / TAU) ** 2 * dt**2 / 2  # |p''| dt^2 / 2
    assert res["min"] == pytest.approx(P_OP + _dev(s_min, phi), abs=curv)
    assert res["max"] == pytest.approx(P_OP + _dev(s_max, phi), abs=curv)
    assert abs(res["t_min"] - (te + s_min)) <= dt
    assert abs(res["t_max"] - (te + s_max)) <= dt
    assert res["drop"] == pytest.approx(P_OP - res["min"])
    assert res["overshoot"] == pytest.approx(res["max"] - P_OP)
    # analytic last crossing: the last stationary point outside the band, then |dev| falls to the band
    # before the next zero of the cosine (|dev| is monotonic there)
    band = 0.2e6
    s_k = max(s for s in cands[1:] if abs(_dev(s, phi)) > band)
    k = round((OMEGA * s_k + phi + math.atan(1.0 / (OMEGA * TAU))) / math.pi)
    s_zero = (k * math.pi + math.pi / 2 - phi) / OMEGA
    s_settle = brentq(lambda s: abs(_dev(s, phi)) - band, s_k, s_zero, xtol=1e-12)
    assert res["settling_time"] == pytest.approx(s_settle, abs=dt)
    assert res["settling_time"] == pytest.approx(s_settle, abs=1e-5)  # linear interpolation does better


def test_excursion_unsettled_and_never_out():
    tr, te = _damped(0.0)
    assert excursion(tr, "lf1.pressure", te, te + 0.35, P_OP, 0.2e6)["settling_time"] is None
    assert excursion(tr, "lf1.pressure", te, 8.0, P_OP, 5e6)["settling_time"] == 0.0


def test_excursion_nonuniform_sampling():
    t = _nonuniform(6.0, 1e-3, seed=3)
    te = 2.0
    s = np.clip(t - te, 0.0, None)
    p = np.where(t >= te, P_OP - A_EXC * np.exp(-s / TAU) * np.sin(OMEGA * s), P_OP)
    res = excursion(Traces(t, {"p": p}), "p", te, 6.0, P_OP, 0.2e6)
    s_min = math.atan(OMEGA * TAU) / OMEGA
    assert abs(res["t_min"] - (te + s_min)) <= 1.8e-3  # the longest step
    assert res["min"] == pytest.approx(P_OP + _dev(s_min, -math.pi / 2), rel=1e-5)


# ------------------------------------------------------------------------------------------------
# tracking error
# ------------------------------------------------------------------------------------------------

F_SINE, A_CMD, GAIN, LAG = 10.0, 3e-3, 0.8, math.radians(30.0)


def _tracking_trace(t: np.ndarray, dips: dict[int, float]) -> Traces:
    """Command A sin(w t); position 0.8 A sin(theta), theta = w t - 30 deg, whose amplitude changes by
    `dips[K]` (a share of the command amplitude) over its own cycle K (theta in [2 pi K, 2 pi (K+1)]).

    With a lag under 90 deg, position cycle K has both its crest and trough inside command cycle K
    ([K/f, (K+1)/f]), so half peak-to-peak over that command cycle reads exactly the changed amplitude.
    """
    w = TWO_PI * F_SINE
    theta = w * t - LAG
    amp = np.full(t.size, GAIN * A_CMD)
    cycle = np.floor(theta / TWO_PI)
    for k, d in dips.items():
        amp[cycle == k] += d * A_CMD
    return Traces(t, {"lf2.command": A_CMD * np.sin(w * t), "lf2.position": amp * np.sin(theta) + 1e-3})


def test_tracking_error_single_cycle_dip_and_bump():
    dt = 2e-4
    tr = _tracking_trace(_uniform(3.0, dt), {20: -0.045, 25: +0.045})
    res = tracking_error_percent(tr, "lf2", F_SINE, 0.5, 2.0, 2.0, 3.0)
    # sampling misses a crest by at most A (1 - cos(pi f dt)) = 5e-9 m = 2e-4 % of the command
    assert res["min_percent"] == pytest.approx(-4.5, abs=0.1)
    assert res["max_percent"] == pytest.approx(+4.5, abs=0.1)
    assert res["min_percent"] == pytest.approx(-4.5, abs=1e-3)
    assert res["t_min"] == pytest.approx(2.05, abs=1e-9)
    assert res["t_max"] == pytest.approx(2.55, abs=1e-9)
    assert res["reference_amplitude"] == pytest.approx(GAIN * A_CMD, rel=1e-5)
    assert res["command_amplitude"] == pytest.approx(A_CMD, rel=1e-5)
    assert res["tracking_ratio"] == pytest.approx(GAIN, rel=1e-5)  # 80 % tracked reads 0 % error
    assert res["n_reference_cycles"] == 15
    quiet = np.abs(res["t_mid"] - 2.05) > 0.01
    quiet &= np.abs(res["t_mid"] - 2.55) > 0.01
    assert np.max(np.abs(res["error_percent"][quiet])) < 1e-3
    assert res["t_mid"].shape == res["error_percent"].shape == res["amplitude"].shape


@pytest.mark.parametrize("method", ["half_peak_to_peak", "lock_in"])
def test_tracking_error_smooth_envelope(method):
    # envelope 0.8 A - 0.045 A exp(-(t - 3.05)^2 / (2 0.2^2)), centred on a command cycle's middle; the
    # reference window ends 5 sigma before it.  A cycle averages the envelope over +-0.05 s, which
    # shifts the reading by ~ 4.5 % * (0.05 s)^2 / (6 * 0.2^2 s^2) = 0.05 %: within 0.1 %.
    t = _nonuniform(4.0, 2e-4, seed=5)
    w = TWO_PI * F_SINE
    env = GAIN * A_CMD - 0.045 * A_CMD * np.exp(-((t - 3.05) ** 2) / (2 * 0.2**2))
    tr = Traces(t, {"lf2.command": A_CMD * np.sin(w * t + 0.7), "lf2.position": env * np.sin(w * t + 0.7 - LAG)})
    res = tracking_error_percent(tr, "lf2", F_SINE, 0.5, 2.0, 2.0, 4.0, method=method)
    assert res["min_percent"] == pytest.approx(-4.5, abs=0.1)
    assert res["max_percent"] == pytest.approx(0.0, abs=0.05)
    assert res["t_min"] == pytest.approx(3.05, abs=0.051)


# ------------------------------------------------------------------------------------------------
# step response, peak
# ------------------------------------------------------------------------------------------------

T_STEP = 0.05


@pytest.mark.parametrize(
    ("x0", "xf", "nonuniform"), [(0.0, 76.2e-3, False), (0.01, -0.02, False), (0.0, 76.2e-3, True)]
)
def test_first_order_rise_and_settling(x0, xf, nonuniform):
    t = _nonuniform(1.0, 1e-4, seed=11) if nonuniform else _uniform(1.0, 1e-4)
    te = 0.2
    s = np.clip(t - te, 0.0, None)
    tr = Traces(t, {"lf1.position": x0 + (xf - x0) * (1.0 - np.exp(-s / T_STEP))})
    # crossing interpolation error ~ dt^2 / (8 T) = 1e-8 s (4x that for the longest non-uniform step)
    tol = 2e-7
    assert rise_time(tr, "lf1.position", te, xf, x0) == pytest.approx(T_STEP * math.log(9.0), abs=tol)
    assert settling_time(tr, "lf1.position", te, xf, initial=x0) == pytest.approx(T_STEP * math.log(50.0), abs=tol)
    five_percent = settling_time(tr, "lf1.position", te, xf, 0.05, initial=x0)
    assert five_percent == pytest.approx(T_STEP * math.log(20.0), abs=tol)
    assert settling_time(tr, "lf1.position", te, xf, initial=x0, t_end=te + 0.1) is None
    assert rise_time(tr, "lf1.position", te, xf, x0, t_end=te + 0.05) is None


def test_peak():
    t = _uniform(1.0, 1e-3)
    tr = Traces(t, {"q": -3e-3 * np.sin(math.pi * t)})
    assert peak(tr, "q") == pytest.approx(3e-3)
    assert peak(tr, "q", 0.0, 0.25) == pytest.approx(3e-3 * math.sin(math.pi / 4))


# ------------------------------------------------------------------------------------------------
# the seed's crosstalk measures
# ------------------------------------------------------------------------------------------------


def _lab_trace(with_optional: bool = True) -> Traces:
    """Two loadframes and an HPU: known ripple per node, a damped dip after LF1's step at 2 s, LF2
    tracking 80 % of a 10 Hz sine with one -4.5 % and one +4.5 % cycle, first-order LF1 step."""
    t = _uniform(4.0, 2e-4)
    ts = 2.0
    s = np.clip(t - ts, 0.0, None)
    after = t >= ts
    rip = {"hpu": 0.31e6, "lf1": 0.31e6, "lf2": 0.69e6}
    drop = {"hpu": 4.0e6, "lf1": 4.8e6, "lf2": 4.5e6}
    sig: dict[str, np.ndarray] = {}
    for n in rip:
        dip = np.where(after, drop[n] * np.exp(-s / 0.3) * np.sin(TWO_PI * 2.0 * s), 0.0)
        sig[f"{n}.pressure"] = P_OP + rip[n] * np.sin(TWO_PI * 20.0 * t + 0.2) - dip
    lf2 = _tracking_trace(t, {21: -0.045, 24: +0.045})
    sig["lf2.command"] = lf2["lf2.command"]
    sig["lf2.position"] = lf2["lf2.position"]
    sig["lf1.command"] = np.where(after, 76.2e-3, 0.0)
    sig["lf1.position"] = 76.2e-3 * (1.0 - np.exp(-s / T_STEP))
    sig["lf1.flow"] = np.where(after, 4.8e-3 * np.exp(-s / T_STEP), 0.0)
    sig["lf2.flow"] = 7.57e-4 * np.abs(np.sin(TWO_PI * 10.0 * t))
    if with_optional:
        sig["hpu.flow"] = 5e-4 + 1.4e-3 * np.where(after, np.exp(-s / 0.2) * np.sin(TWO_PI * s) ** 2, 0.0)
        sig["orifice_lf2.dp"] = 0.4e6 + 0.05e6 * np.sin(TWO_PI * 20.0 * t)
        sig["orifice_lf2.flow"] = sig["lf2.flow"]
    return Traces(t, sig)


def test_crosstalk_measures_on_synthetic_lab():
    tr = _lab_trace()
    band = 0.5e6
    m = crosstalk_measures(
        tr, step_time=2.0, sine_frequency=10.0, operating_pressure=P_OP, pressure_band=band
    )
    assert m["ripple_frequency"] == 20.0
    assert m["reference_window"] == pytest.approx((0.5, 2.0))
    assert m["nodes"] == ["lf2", "lf1", "hpu"]
    # the trace is sampled on the lock-in grid and the window is whole periods: exact to rounding
    assert m["ripple_amplitude"] == pytest.approx(0.69e6, rel=1e-6)
    assert m["ripple"]["hpu"] == pytest.approx(0.31e6, rel=1e-6)
    assert m["ripple_half_peak_to_peak"]["lf1"] == pytest.approx(0.31e6, rel=1e-3)
    for n in m["nodes"]:
        e = excursion(tr, f"{n}.pressure", 2.0, 4.0, P_OP, band, hold=0.1)
        for key in ("min", "max", "t_min", "settling_time"):
            assert m["excursion"][n][key] == e[key]
        assert m["excursion"][n]["pre_step_max_deviation"] == pytest.approx(m["ripple"][n], rel=1e-3)
    assert m["peak_pressure"] == m["excursion"]["lf1"]["max"]
    assert m["min_pressure"] == min(m["excursion"][n]["min"] for n in m["nodes"])
    assert m["min_pressure"] < P_OP - 3e6
    # LF2's 0.69 MPa ripple never fits the 0.5 MPa band; the headline is LF1's and the HPU's (measure 2)
    assert m["excursion"]["lf2"]["settling_time"] is None
    assert m["settling_time"] == max(m["excursion"][n]["settling_time"] for n in ("lf1", "hpu"))
    assert 0.5 < m["settling_time"] < 1.9
    assert m["tracking_error_min_percent"] == pytest.approx(-4.5, abs=0.1)
    assert m["tracking_error_max_percent"] == pytest.approx(+4.5, abs=0.1)
    assert m["tracking"]["t_min"] == pytest.approx(2.15)
    assert m["peak_pump_flow"] > 5e-4
    assert m["peak_pump_flow"] == peak(tr, "hpu.flow", 0.5, 4.0)
    assert m["peak_flow"] == pytest.approx({"lf1": 4.8e-3, "lf2": 7.57e-4}, rel=1e-6)
    assert m["orifice_pressure_drop"] == pytest.approx({"orifice_lf2": 0.4e6}, rel=1e-9)
    step = m["step_response"]
    assert step["initial"] == 0.0 and step["final"] == 76.2e-3
    assert step["rise_time"] == pytest.approx(T_STEP * math.log(9.0), abs=1e-6)
    assert step["settling_time"] == pytest.approx(T_STEP * math.log(50.0), abs=1e-6)


def test_crosstalk_measures_band_below_ripple_and_missing_optional_signals():
    tr = _lab_trace(with_optional=False)
    m = crosstalk_measures(tr, step_time=2.0, sine_frequency=10.0, operating_pressure=P_OP, pressure_band=0.2e6)
    assert m["settling_time"] is None  # the 0.31 MPa ripple never fits a 0.2 MPa band
    assert all(e["settling_time"] is None for e in m["excursion"].values())
    assert m["peak_pump_flow"] is None
    assert m["orifice_pressure_drop"] == {}


# ------------------------------------------------------------------------------------------------
# argument errors
# ------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def lab() -> Traces:
    return _lab_trace()


@pytest.mark.parametrize(
    ("call", "words"),
    [
        (lambda tr: ripple_amplitude(tr, "lf2.pressure", 0.5, 4.5, 20.0), ["t1 = 4.5", "outside the trace"]),
        (lambda tr: ripple_amplitude(tr, "lf2.pressure", -1.0, 2.0, 20.0), ["t0 = -1", "outside the trace"]),
        (lambda tr: ripple_amplitude(tr, "lf2.pressure", 2.0, 1.0, 20.0), ["t1 = 1", "t0 < t1"]),
        (lambda tr: ripple_amplitude(tr, "lf2.pressure", 1.0, 1.08, 20.0), ["t0 = 1", "at least 2 whole periods"]),
        (lambda tr: ripple_amplitude(tr, "lf2.pressure", 1.0, 2.0, -20.0), ["frequency = -20", "> 0"]),
        (lambda tr: ripple_amplitude(tr, "lf2.pressure", 1.0, 2.0, 20.0, detrend="cubic"), ["detrend"]),
        (lambda tr: ripple_amplitude(tr, "lf3.pressure", 1.0, 2.0, 20.0), ["signal = 'lf3.pressure'", "lf2.pressure"]),
        (lambda tr: half_peak_to_peak(tr, 3, 1.0, 2.0), ["signal = 3"]),
        (lambda tr: excursion(tr, "lf1.pressure", 2.0, 4.0, P_OP, 0.0), ["band = 0"]),
        (lambda tr: excursion(tr, "lf1.pressure", 2.0, 4.0, math.nan, 1e5), ["nominal = nan"]),
        (lambda tr: excursion(tr, "lf1.pressure", 2.0, 9.0, P_OP, 1e5), ["t_end = 9"]),
        (lambda tr: tracking_error_percent(tr, "lf3", 10.0, 0.5, 2.0, 2.0, 4.0), ["lf = 'lf3'", "lf3.position"]),
        (lambda tr: tracking_error_percent(tr, "lf2", 10.0, 0.5, 0.65, 2.0, 4.0), ["t_ref0 = 0.5", "2 whole"]),
        (lambda tr: tracking_error_percent(tr, "lf2", 10.0, 0.5, 2.0, 3.0, 3.05), ["t_from = 3", "no whole"]),
        (lambda tr: tracking_error_percent(tr, "lf2", 10.0, 0.5, 2.0, 2.0, 4.0, method="rms"), ["method"]),
        (lambda tr: settling_time(tr, "lf1.position", 2.0, 0.0), ["final = 0", "initial"]),
        (lambda tr: settling_time(tr, "lf1.position", 2.0, 0.07, 1.5), ["band_fraction = 1.5"]),
        (lambda tr: rise_time(tr, "lf1.position", 2.0, 0.07, low=0.9, high=0.1), ["low = 0.9"]),
        (lambda tr: peak(tr, "hpu.flow", 3.0, 2.0), ["t1 = 2"]),
        (
            lambda tr: crosstalk_measures(
                tr, step_time=0.4, sine_frequency=10.0, operating_pressure=P_OP, pressure_band=1e5
            ),
            ["step_time = 0.4"],
        ),
        (
            lambda tr: crosstalk_measures(
                tr, "lf9", step_time=2.0, sine_frequency=10.0, operating_pressure=P_OP, pressure_band=1e5
            ),
            ["disturbed = 'lf9'"],
        ),
        (
            lambda tr: crosstalk_measures(
                tr, step_time=2.0, sine_frequency=10.0, operating_pressure=-1.0, pressure_band=1e5
            ),
            ["operating_pressure = -1"],
        ),
    ],
)
def test_bad_arguments_raise_value_error_naming_the_argument(lab, call, words):
    with pytest.raises(ValueError) as err:
        call(lab)
    msg = str(err.value)
    assert all(w in msg for w in words), msg
    assert msg.endswith(".")


def test_unknown_signal_is_key_and_value_error(lab):
    with pytest.raises(UnknownSignalError):
        peak(lab, "nope.flow")
    with pytest.raises(TypeError):
        peak({"t": [0, 1]}, "p")  # type: ignore[arg-type]
