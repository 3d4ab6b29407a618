"""The compensated crosstalk of the linear model against the nonlinear run, at the seed's ripple frequency.

On the seed baseline, LF1 (the disturber) moves at a steady 15 mm/s with a small 20 Hz sine on
top (0.1 mm: its valve never reverses, so its supply flow carries the sine at 20 Hz); LF2 (the
disturbed frame, compensated) moves at the same 15 mm/s.  Both cross mid-stroke in the middle of
the measuring window: the linear model is taken at mid-stroke, and away from it a chamber's share
of the valve's common-mode flow changes the crosstalk by V_B/(V_A + V_B) against 1/2 (3 dB at
30 % of the half stroke, measured while writing this test).  The 20 Hz component of LF2's error
(the difference of a run with the sine and one without, so the start's transients cancel,
Hann-windowed over ten periods) must be the linear ``|e_2 / r_1|(20 Hz) X`` within 1 dB.

The linear network is the lumped one with the nonlinear plant's segments: the distributed line
model's friction differs from the lumped lines' at 20 Hz on this lab by about 3 dB in the
pressure at LF2, with or without the compensation -- the open line-friction question of the README,
not the compensation's.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from linhydro.commands import Profile
from linhydro.lab import Lab, load_lab
from linhydro.network import Network
from nonlinear.model import build_plant, simulate

V, X, F, D = 0.015, 1e-4, 20.0, 0.015      # ramp speed, sine amplitude, its frequency, the start's offset
T_RAMP = 0.8
T_CROSS = T_RAMP + 0.025 + D / V            # when both frames pass mid-stroke
T = np.arange(0.0, T_CROSS + 0.5, 1e-4)


def _path(t: np.ndarray) -> np.ndarray:
    """At rest, a smooth move to -D by 0.75 s, then +V from 0.8 s (eased in over 50 ms)."""
    s = np.clip((t - 0.05) / 0.7, 0.0, 1.0)
    u = np.clip((t - T_RAMP) / 0.05, 0.0, 1.0)
    ramp = np.where(u < 1.0, V * 0.05 * (u**3 - u**4 / 2), V * (t - T_RAMP - 0.025))
    return np.where(t > T_RAMP, -D + ramp, -D * (3 * s**2 - 2 * s**3))


def _lab(tau: float | None, amplitude: float) -> Lab:
    base = load_lab("seed_baseline")
    sine = amplitude * np.sin(2 * math.pi * F * T) * (T > T_RAMP + 0.05)
    lf1, lf2 = base.loadframe("lf1"), base.loadframe("lf2")
    lf1 = replace(lf1, command=Profile(T, _path(T) + sine, "ramp + sine"), operating_velocity=V)
    lf2 = replace(lf2, command=Profile(T, _path(T), "ramp"), operating_velocity=V)
    if tau is not None:
        lf2 = replace(lf2, supply_compensation_limit=2.0, supply_compensation_drop=base.pump.set_pressure,
                      supply_transducer_time_constant=tau)
    return base.replace(loadframes=(lf1, lf2))


def _crosstalk(tau: float | None) -> tuple[float, float]:
    """(linear, nonlinear) amplitude [m] of LF2's error at F."""
    lab = _lab(tau, X)
    net = Network(lab, "lumped", segments=dict(build_plant(lab).segments))
    lin = abs(net.response(np.array([F]), ["lf1.command"], ["lf2.error"])[0, 0][0]) * X
    t_end = float(T[-1])
    run, still = simulate(lab, t_end, rtol=1e-7, sample_rate=4000.0), simulate(_lab(tau, 0.0), t_end, rtol=1e-7,
                                                                                sample_rate=4000.0)
    assert run.success and still.success
    assert np.array_equal(run.t, still.t)
    m = (run.t >= T_CROSS - 0.25) & (run.t < T_CROSS + 0.25)
    e = (run.signals["lf2.error"] - still.signals["lf2.error"])[m]
    x = run.signals["lf2.position"][m]
    assert abs(x).max() < 0.1 * lab.loadframe("lf2").stroke / 2      # near mid-stroke throughout
    assert run.signals["lf2.spool"][m].min() > 0                     # moving one way: u0 > 0
    w = np.hanning(e.size)
    nl = abs(2 / w.sum() * np.sum(w * e * np.exp(-2j * math.pi * F * run.t[m])))
    return lin, nl


@pytest.mark.parametrize("tau", [2e-3, 10e-3], ids=["2ms", "10ms"])
def test_compensated_crosstalk_linear_and_nonlinear_within_1_db(tau):
    lin, nl = _crosstalk(tau)
    assert abs(20 * math.log10(nl / lin)) < 1.0, (lin, nl)
    # and the compensation acts: against the plain frame's crosstalk (the same within 1 dB in both)
    lin0, nl0 = _crosstalk(None)
    assert abs(20 * math.log10(nl0 / lin0)) < 1.0, (lin0, nl0)
    # what is left is the transducer's lag: the cancelled term delayed, |1 - 1/(1 + j w tau)| of the
    # plain crosstalk (the load pressure's remainder is friction's 6 kPa against 20 MPa: negligible)
    w_tau = 2 * math.pi * F * tau
    assert abs(20 * math.log10(nl / nl0 / (w_tau / math.hypot(1, w_tau)))) < 1.0
