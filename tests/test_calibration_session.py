"""The calibration API the command line is a thin layer over (issue 13 item 5)."""

from __future__ import annotations

import tomllib
from types import SimpleNamespace

import pytest

from linhydro.errors import LabError
from linhydro.lab import example_path, lab_from_dict
from nonlinear.calibration.session import CalibrationRun, fit_specs, fitted_lab_document


def _lab(uncertain):
    doc = tomllib.loads(example_path("seed_baseline").read_text())
    doc["uncertain"] = uncertain
    return lab_from_dict(doc, source="seed_baseline with uncertain")


def test_the_parameters_to_fit_come_from_the_option_or_the_lab_file():
    lab = _lab([{"parameter": "accumulator.acc_lf2.precharge", "range": "800 psi .. 1400 psi"}])
    (path, lo, hi), = fit_specs(lab, (), no_fit=False)
    assert path == "accumulator.acc_lf2.precharge"
    assert lo == pytest.approx(800 * 6894.757) and hi == pytest.approx(1400 * 6894.757)
    assert [s[0] for s in fit_specs(lab, ("hpu.kp",), no_fit=False)] == ["hpu.kp"]
    assert fit_specs(lab, (), no_fit=True) == []
    with pytest.raises(LabError, match="contradict"):
        fit_specs(lab, ("hpu.kp",), no_fit=True)
    with pytest.raises(LabError, match="name the parameters to fit"):
        fit_specs(_lab([]), (), no_fit=False)


def test_the_fitted_lab_records_what_was_fitted_and_found_and_leaves_the_lab_alone():
    lab = _lab([{"parameter": "accumulator.acc_lf2.precharge", "range": "800 psi .. 1400 psi"},
                {"parameter": "hpu.kp"}])
    choices_before = list(lab.raw.get("choice", []))
    fit = SimpleNamespace(params={"accumulator.acc_lf2.precharge": {
        "initial": 6.895e6, "value": 9.1e6, "unit": "Pa", "ci95": (9.0e6, 9.2e6)}})
    found = {"path": "loadframe.lf2.valve_bandwidth", "effect": "spool dynamics", "value": 25.0, "bic": -40.0,
             "ci95": (24.0, 26.0)}
    run = CalibrationRun(lab=lab, data="rec.csv", fit=fit, trace=None, states=None,
                         report={"effects": {"accepted": [found]}}, final_lab=lab)
    doc = fitted_lab_document(run)
    assert [u["parameter"] for u in doc["uncertain"]] == ["hpu.kp"]      # the fitted one is no longer uncertain
    new = doc["choice"][len(choices_before):]
    assert [c["parameter"] for c in new] == ["loadframe.lf2.valve_bandwidth (effect found: spool dynamics)",
                                             "accumulator.acc_lf2.precharge (fitted)"]
    assert "9.1e+06 Pa" in new[1]["chosen"] and "rec.csv" in new[1]["reason"]
    assert list(lab.raw.get("choice", [])) == choices_before and len(lab.raw["uncertain"]) == 2


def test_the_reports_final_model_is_the_loops_own_outputs(monkeypatch):
    # the report's last model (every accepted effect at its final value) is the loop's own final
    # outputs, not simulated again: they are those of a simulation of the loop's final lab (the same
    # lab at the fit's own tolerance, to rounding), and the report simulates only the models before it
    import reports.calibration as rc
    from linhydro.lab import load_lab
    from nonlinear.calibration.effects import trace
    from nonlinear.calibration.fit import fit, simulate_like
    from nonlinear.calibration.synth import synthesize

    lab = load_lab("seed_baseline")
    path = "accumulator.acc_lf2.precharge"
    meas = synthesize(lab, {path: 800 * 6894.757}, ["hpu.pressure", "lf2.pressure", "lf2.position",
                                                    "lf2.command"], 1.0)
    res = fit(lab, meas, [])
    tr = trace(res.lab, meas, max_rounds=1)
    assert any(not a["path"].endswith(".offset") for a in tr.accepted)     # a model of its own to reuse
    again = simulate_like(tr.lab, meas)
    for name, y in again.items():
        assert tr.model[name] == pytest.approx(y, rel=1e-9, abs=1e-9 * float(abs(y).max()))
    calls = []
    real = rc.simulate_like
    monkeypatch.setattr(rc, "simulate_like", lambda *a, **k: calls.append(1) or real(*a, **k))
    states = rc.model_states(lab, meas, res, tr)
    assert states[-1].effect is not None and states[-1].lab is not None
    last = len(tr.accepted) - 1
    physical_before_last = sum(not a["path"].endswith(".offset") for a in tr.accepted[:last])
    assert len(calls) == physical_before_last
