"""Fitting a lab to data: a planted parameter is recovered, and the residual is judged."""

import numpy as np
import pytest

from linhydro.errors import LabError
from linhydro.lab import load_lab
from nonlinear.calibrate import fit, parse_fit_spec
from nonlinear.params import get_param, with_params
from nonlinear.residuals import fit_metrics, spectrum_peaks, whiteness
from nonlinear.synth import synthesize

SIGNALS = ["hpu.pressure", "lf2.pressure", "lf2.position", "lf2.command"]


def test_params_by_path_round_trip():
    lab = load_lab("seed_baseline")
    assert get_param(lab, "loadframe.lf2.viscous_friction") == 2000.0
    new = with_params(lab, {"loadframe.lf2.viscous_friction": 5000.0, "hpu.ki": 2e-8})
    assert get_param(new, "loadframe.lf2.viscous_friction") == 5000.0 and new.pump.ki == 2e-8
    with pytest.raises(LabError, match="no parameter 'frictoin'"):
        get_param(lab, "loadframe.lf2.frictoin")
    with pytest.raises(LabError, match="not allowed"):
        with_params(lab, {"loadframe.lf2.rod_mass": -1.0})       # the declaration's bound still holds


def test_residual_statistics_on_known_signals():
    rng = np.random.default_rng(1)
    n, rate = 4000, 1000.0
    white = rng.standard_normal(n)
    assert whiteness(white)["white"]
    t = np.arange(n) / rate
    tone = white + 3 * np.sin(2 * np.pi * 37.0 * t)
    assert not whiteness(tone)["white"]
    assert spectrum_peaks(tone, rate)[0]["frequency_hz"] == pytest.approx(37.0, abs=rate / n)
    y = np.sin(t)
    assert fit_metrics(y, y)["fit_percent"] == pytest.approx(100.0)
    assert fit_metrics(y, np.full(n, y.mean()))["fit_percent"] == pytest.approx(0.0, abs=1e-9)


def test_planted_friction_is_recovered():
    # LF2's viscous friction is 6000 N s/m in the "measured" data, 2000 in the lab file.  The
    # sine's velocity amplitude and the actuator's pressure difference carry it: recovered within
    # 5 %, the true value inside the 95 % interval, and the fitted model as close to the data as
    # the true model is (the sensors' noise, quantisation and offset are all that remain).
    lab = load_lab("seed_baseline")
    meas = synthesize(lab, {"loadframe.lf2.viscous_friction": 6000.0}, SIGNALS, 2.0)
    res = fit(lab, meas, [parse_fit_spec("loadframe.lf2.viscous_friction", lab)])
    p = res.params["loadframe.lf2.viscous_friction"]
    assert p["value"] == pytest.approx(6000.0, rel=0.05)
    assert p["ci95"][0] < 6000.0 < p["ci95"][1]
    from nonlinear.calibrate import simulate_like
    from nonlinear.residuals import fit_metrics

    truth = simulate_like(with_params(lab, {"loadframe.lf2.viscous_friction": 6000.0}), meas)
    floor = fit_metrics(meas.signals["lf2.position"], truth["lf2.position"])["nrmse"]
    before, after = res.before["lf2.position"], res.after["lf2.position"]
    assert after["nrmse"] < before["nrmse"]
    assert after["nrmse"] < 1.05 * floor


def test_fit_specs():
    lab = load_lab("seed_baseline")
    assert parse_fit_spec("loadframe.lf2.leakage_coefficient=1e-14..1e-10", lab)[1:] == (1e-14, 1e-10)
    with pytest.raises(LabError, match="give a range"):
        parse_fit_spec("loadframe.lf2.leakage_coefficient", lab)       # 0 in the file
    with pytest.raises(LabError, match="0 < lo < hi"):
        parse_fit_spec("loadframe.lf2.viscous_friction=5000 N*s/m..1000 N*s/m", lab)
