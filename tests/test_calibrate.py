"""Fitting a lab to data: a planted parameter is recovered, and the residual is judged."""

import numpy as np
import pytest

from linhydro.errors import LabError
from linhydro.lab import load_lab
from nonlinear.calibration.fit import fit, parse_fit_spec
from nonlinear.calibration.paths import get_param, with_params
from nonlinear.calibration.residuals import fit_metrics, spectrum_peaks, whiteness
from nonlinear.calibration.synth import synthesize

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


def test_planted_precharge_is_recovered():
    # LF2's accumulator is precharged to 1400 psi in the "measured" data, 1000 psi in the lab file.
    # The precharge sets the gas volume at 3000 psi and so the 20 Hz ripple at LF2: recovered
    # within 1 % (the noise floor of a 0.05 %-noise pressure sensor over 1000 samples), the truth
    # inside the 95 % interval, and the fitted model as close to the data as the true model is.
    from nonlinear.calibration.fit import simulate_like

    lab = load_lab("seed_baseline")
    path, true = "accumulator.acc_lf2.precharge", 1400 * 6894.757
    meas = synthesize(lab, {path: true}, SIGNALS, 2.0)
    res = fit(lab, meas, [parse_fit_spec(path, lab)])
    p = res.params[path]
    assert p["value"] == pytest.approx(true, rel=0.01)
    assert p["ci95"][0] < true < p["ci95"][1]
    truth = simulate_like(with_params(lab, {path: true}), meas)
    floor = fit_metrics(meas.signals["lf2.pressure"], truth["lf2.pressure"])["nrmse"]
    before, after = res.before["lf2.pressure"], res.after["lf2.pressure"]
    assert before["nrmse"] > 1.5 * after["nrmse"]
    assert after["nrmse"] < 1.02 * floor


def test_weakly_identifiable_friction_is_reported_as_such():
    # Friction barely shows in pressures and position here: the fit's interval is wide, and it
    # must still contain the truth (an honest interval, not a confident wrong answer).  The
    # synthetic sensors carry offsets (0.1 bar, 5 um), so they are fitted too: without them this
    # weak parameter soaks up the offsets' misfit (session 3: 11 kN s/m, 95 % 7.3-17.5).  With
    # them, at the fit's rtol 1e-6 and each signal's own residual variance: 8.2 k, 4.2-16.0.
    from nonlinear.calibration.synth import DEFAULT_SENSORS

    lab = load_lab("seed_baseline")
    path = "loadframe.lf2.viscous_friction"
    meas = synthesize(lab, {path: 6000.0}, SIGNALS, 2.0)
    offsets = [f"transducer.{s.replace('.', ':')}.offset" for s in SIGNALS[:3]]
    res = fit(lab, meas, [parse_fit_spec(q, lab) for q in [path, *offsets]])
    p = res.params[path]
    assert p["ci95"][0] < 6000.0 < p["ci95"][1]
    assert p["ci95"][1] / p["ci95"][0] > 2
    # the offsets, fitted in closed form, come back within their intervals
    for q in offsets:
        true = DEFAULT_SENSORS[q.split(".")[1].rpartition(":")[2]].offset
        assert res.params[q]["ci95"][0] < true < res.params[q]["ci95"][1], q


def test_fit_specs():
    lab = load_lab("seed_baseline")
    assert parse_fit_spec("loadframe.lf2.leakage_coefficient=1e-14..1e-10", lab)[1:] == (1e-14, 1e-10)
    with pytest.raises(LabError, match="give a range"):
        parse_fit_spec("loadframe.lf2.leakage_coefficient", lab)       # 0 in the file
    with pytest.raises(LabError, match="0 < lo < hi"):
        parse_fit_spec("loadframe.lf2.viscous_friction=5000 N*s/m..1000 N*s/m", lab)


def test_a_fit_that_ends_at_its_range_says_which_end():
    # the data's precharge (1400 psi = 9.65 MPa) lies above the range allowed (5-8 MPa): the fit
    # ends at the upper end, says so, and the warning asks for a wider range
    lab = load_lab("seed_baseline")
    path = "accumulator.acc_lf2.precharge"
    meas = synthesize(lab, {path: 1400 * 6894.757}, SIGNALS, 1.0)
    res = fit(lab, meas, [parse_fit_spec(f"{path}=5e6..8e6", lab)])
    assert res.params[path]["at_bound"] == "upper"
    # within the thousandth of the range that counts as at it (fit.AT_BOUND): the search stops once
    # its steps are below a hundredth of the parameter's standard error (fit.STOP_SHARE), here
    # 2e-5 of the value short of the bound
    assert res.params[path]["value"] == pytest.approx(8e6, rel=1e-3)
    assert any("edge of its range" in w for w in res.warnings)


def test_an_end_of_the_range_is_reached_within_a_thousandth_of_it():
    # the exponent at 1.69998 of a 1.0-1.7 range (a real ZeMA fit) is at the upper end; 1.69 is not
    from nonlinear.calibration.fit import bound_reached

    assert bound_reached(1.69998, 1.0, 1.7) == "upper"
    assert bound_reached(1.0003, 1.0, 1.7) == "lower"
    assert bound_reached(1.69, 1.0, 1.7) == ""
    assert bound_reached(6.0, 5.0, 8.0) == ""


def test_a_finding_is_given_in_the_data_units_beside_the_lab_and_calibrated_value():
    # a precharge found at 100 bar (95 %: 94-106) for data recorded in bar; the lab is a calibrated
    # one whose [[choice]] records the label (130 bar) and whose value is the calibrated 117 bar
    import numpy as np

    from nonlinear.calibration.data import Measurements
    from nonlinear.calibration.findings import findings

    lab = load_lab("zema_rig")
    path = "accumulator.acc.precharge"
    doc = dict(lab.raw)
    doc["choice"] = [*doc.get("choice", []), {"parameter": f"{path} (fitted)", "seed": "1.3e7 Pa",
                                              "chosen": "1.17e7 Pa", "reason": "fitted"}]
    from linhydro.lab import lab_from_dict

    calibrated = with_params(lab_from_dict(doc, source="calibrated"), {path: 117e5})
    t = np.arange(10) * 0.01
    meas = Measurements(t, {"acc.pressure": np.zeros(10)}, "test", units={"acc.pressure": "bar"})
    accepted = [{"effect": "gas precharge", "path": path, "value": 100e5, "ci95": [94e5, 106e5], "at_bound": "",
                 "alternatives": [{"effect": "gas thermal behaviour", "path": "accumulator.acc.polytropic_exponent",
                                   "value": 1.5, "ci95": [1.4, 1.6], "bic": -3.0}]}]
    (f,) = findings(calibrated, calibrated, accepted, meas)
    assert (f.unit, f.scale) == ("bar", 1e5)
    assert f.lab_value == pytest.approx(130e5) and f.calibrated_value == pytest.approx(117e5)
    assert f.ratio == pytest.approx(100 / 117) and f.ratio_ci95 == pytest.approx((94 / 117, 106 / 117))
    assert f.sentence.startswith("The gas precharge at accumulator acc has fallen to about 100 bar (95 %: 94.0-106)")
    assert "0.85 (0.80-0.91) of its calibrated 117 bar; the lab file says 130 bar" in f.sentence
    assert "as well by the gas thermal behaviour at accumulator acc at 1.50 (95 %: 1.40-1.60)" in f.sentence
    # under --no-fit on the lab file itself the two references are one, said once
    (g,) = findings(lab, lab, accepted, meas)
    assert "of the lab file's" in g.sentence and "the lab file says" not in g.sentence
