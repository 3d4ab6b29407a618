"""The loop's choice among fitted candidates (issue 16 item 2): physical priors name a finding the
data cannot tell apart, and an effect the data cannot size, or that is pinned at a bound, is a
warning, never the answer.  Fast: :func:`nonlinear.calibration.effects.choose` on fitted rows as the
loop's fits give them (the figures are those of ZeMA cycle 1921 and of a past session's overlap),
on the ZeMA rig's lab (its accumulator labelled 130 bar)."""

from __future__ import annotations

import numpy as np
import pytest

from linhydro.lab import load_lab
from nonlinear.calibration.data import Measurements
from nonlinear.calibration.effects import BIC_ALIKE, LIBRARY, Candidate, candidates, choose, implausible, unbounded
from nonlinear.calibration.findings import findings
from nonlinear.calibration.paths import with_params

PRE, EXP = "accumulator.acc.precharge", "accumulator.acc.polytropic_exponent"
TAU = "accumulator.acc.thermal_time_constant"


@pytest.fixture(scope="module")
def lab():
    return load_lab("zema_rig")


def _cand(lab, path):
    return next(c for c in candidates(lab) if c.path == path)


def _row(c: Candidate, value, ci, bic, at_bound=""):
    return c, {"effect": c.effect.name, "path": c.path, "value": value, "ci95": list(ci), "bic": bic,
               "at_bound": at_bound}


def test_unbounded_intervals():
    assert unbounded([4e-7, 7.8e4])                  # the overlap a past session accepted
    assert unbounded([0.0, 3.0]) and unbounded([1.0, float("inf")]) and unbounded([float("nan"), 1.0])
    assert not unbounded([114e5, 129e5]) and not unbounded([1.0, 9.9])
    assert unbounded([1.0, 10.1])


def test_priors(lab):
    pre, exp = _cand(lab, PRE), _cand(lab, EXP)
    assert implausible(exp, 1.49, lab).startswith("outside the 1-1.4")
    assert implausible(exp, 1.39, lab) == "" and implausible(exp, 1.0, lab) == ""
    # relative to the lab's label (130 bar): down is the usual drift, up to 1.1x by a warmer gas
    assert implausible(pre, 121e5, lab) == "" and implausible(pre, 60e5, lab) == ""
    assert implausible(pre, 1.12 * 130e5, lab).startswith("outside the 0-1.43e+07 Pa")
    beta = _cand(lab, "fluid.bulk_modulus")
    assert implausible(beta, 0.2e9, lab) and not implausible(beta, 1.5e9, lab)
    # no prior: never implausible
    assert implausible(_cand(lab, TAU), 80.0, lab) == ""


def test_a_near_tie_is_named_by_physics_not_by_a_few_bic_points(lab):
    pre, exp = _cand(lab, PRE), _cand(lab, EXP)
    bic_now = 0.0
    rows = [_row(exp, 1.49, (1.40, 1.58), -1000.0), _row(pre, 121e5, (114e5, 129e5), -997.0)]
    (c, t), readings, warnings = choose(rows, bic_now, lab)
    assert c.path == PRE and t["value"] == 121e5 and warnings == []
    assert [r["path"] for r in readings] == [EXP] and readings[0]["implausible"].startswith("outside the 1-1.4")
    # beyond the near tie the data decide between readings physics expects
    rows = [_row(exp, 1.35, (1.30, 1.40), -1000.0), _row(pre, 121e5, (114e5, 129e5), -1000.0 + BIC_ALIKE + 1)]
    (c, _), readings, warnings = choose(rows, bic_now, lab)
    assert c.path == EXP and readings == [] and warnings == []
    # both inside their priors: the lower BIC, the other a reading with no objection
    rows = [_row(exp, 1.35, (1.30, 1.40), -1000.0), _row(pre, 121e5, (114e5, 129e5), -997.0)]
    (c, _), readings, _ = choose(rows, bic_now, lab)
    assert c.path == EXP and readings[0]["path"] == PRE and readings[0]["implausible"] == ""


def test_a_reading_outside_its_prior_with_no_alternative_inside_is_a_warning_not_the_answer(lab):
    """Issue 16 item 2: the exponent 1.47-1.60 (an ideal gas reaches 1.4) and a precharge at 114 % of
    its label (a warmer gas reaches 110 %) the loop once accepted for want of anything else."""
    pre, exp, tau = _cand(lab, PRE), _cand(lab, EXP), _cand(lab, TAU)
    alone = [_row(exp, 1.52, (1.47, 1.60), -1000.0), _row(pre, 1.14 * 130e5, (140e5, 157e5), -997.0)]
    chosen, readings, warnings = choose(alone, 0.0, lab)
    assert chosen is None and readings == []
    (w_exp, w_pre) = warnings
    assert w_exp.startswith("gas thermal behaviour at accumulator.acc.polytropic_exponent fitted to 1.52: the data "
                            "point to it, outside the 1-1.4 physics expects (the model's gas is ideal nitrogen")
    assert w_exp.endswith("; not accepted: it stands in for something the model lacks.")
    assert w_pre.startswith("gas precharge at accumulator.acc.precharge fitted to 1.482e+07 Pa: the data point to "
                            "it, outside the 0-1.43e+07 Pa physics expects (a precharge falls over time")
    # a reading physics expects within BIC_ALIKE still names the finding, the other its reading
    tie = [*alone, _row(tau, 80.0, (30.0, 95.0), -1000.0 + BIC_ALIKE - 1)]
    (c, _), readings, warnings = choose(tie, 0.0, lab)
    assert c.path == TAU and warnings == []
    assert {r["path"]: bool(r["implausible"]) for r in readings} == {EXP: True, PRE: True}
    # one further off: the implausible best is a warning, and the candidates left compete as they do
    # beside a pinned one -- the data's next reading, inside its prior, is the answer
    beyond = [alone[0], _row(pre, 121e5, (114e5, 129e5), -1000.0 + BIC_ALIKE + 1)]
    (c, t), readings, warnings = choose(beyond, 0.0, lab)
    assert c.path == PRE and t["value"] == 121e5 and readings == []
    assert len(warnings) == 1 and warnings[0].startswith("gas thermal behaviour") and "not accepted" in warnings[0]


def test_an_effect_the_data_cannot_size_or_pinned_is_a_warning_never_the_answer(lab):
    pre, exp, beta = _cand(lab, PRE), _cand(lab, EXP), _cand(lab, "fluid.bulk_modulus")
    rows = [_row(beta, 0.8e9, (4e-7, 7.8e4), -2000.0),                 # the best BIC, but no size
            _row(exp, 1.7, (1.69, 1.7), -1900.0, at_bound="upper"),    # the next, pinned
            _row(pre, 121e5, (114e5, 129e5), -1500.0)]
    (c, _), readings, warnings = choose(rows, 0.0, lab)
    assert c.path == PRE and readings == []
    assert any(w.startswith("oil bulk modulus at fluid.bulk_modulus") and "cannot tell its size" in w
               for w in warnings), warnings
    assert any(w.startswith("gas thermal behaviour") and "upper end" in w for w in warnings), warnings
    # only those: nothing that earns its place -> nothing accepted
    assert choose(rows[:2], 0.0, lab)[0] is None
    # a candidate that does not earn its place is neither accepted nor warned about
    assert choose([_row(pre, 121e5, (114e5, 129e5), -5.0)], 0.0, lab) == (None, [], [])
    # one whose fit's profile found the data cannot size it (a narrow local interval that does not hold)
    c, t = _row(pre, 121e5, (114e5, 129e5), -1500.0)
    chosen, _, warnings = choose([(c, {**t, "determined": False})], 0.0, lab)
    assert chosen is None and len(warnings) == 1 and "cannot tell its size" in warnings[0]


def test_a_warning_says_where_its_value_was_fitted_alone(lab):
    # a screening fit's value is the candidate's alone, the accepted effects held: the warning says
    # so, where a joint (confirming) fit's is simply "fitted"
    exp, beta = _cand(lab, EXP), _cand(lab, "fluid.bulk_modulus")
    for screened in (True, False):
        rows = [(c, {**t, "screened": screened}) for c, t in
                (_row(beta, 0.8e9, (4e-7, 7.8e4), -2000.0), _row(exp, 1.7, (1.69, 1.7), -1900.0, at_bound="upper"))]
        _, _, warnings = choose(rows, 0.0, lab)
        how = "fitted alone (the effects accepted before it held) to" if screened else "fitted to"
        assert len(warnings) == 2 and all(f" {how} " in w for w in warnings), warnings


def test_gas_heat_transfer_is_sought_and_replaces_the_exponent(lab):
    # (the ZeMA lab has a second gas volume, acc_rig: its effects sit there too)
    paths = {(c.effect.name, c.path) for c in candidates(lab)}
    assert ("gas heat transfer", TAU) in paths and ("gas thermal behaviour", EXP) in paths
    heat = next(e for e in LIBRARY if e.name == "gas heat transfer")
    assert (heat.lower, heat.upper) == (0.5, 100.0)
    # with a thermal time constant the exponent is the gas's speed's outcome: not a knob of its own
    thermal = with_params(lab, {TAU: 5.0})
    assert EXP not in {c.path for c in candidates(thermal)}


def test_the_sentence_names_the_likely_reading_first(lab):
    meas = Measurements(np.arange(3.0), {"ps1.pressure": np.zeros(3)}, "test", units={"ps1.pressure": "bar"})
    accepted = [{"effect": "gas precharge", "path": PRE, "value": 121e5, "ci95": [114e5, 129e5], "at_bound": "",
                 "implausible": "", "alternatives": [{"effect": "gas thermal behaviour", "path": EXP, "value": 1.49,
                                                      "ci95": [1.40, 1.58], "bic": -1000.0,
                                                      "implausible": implausible(_cand(lab, EXP), 1.49, lab)}]}]
    (f,) = findings(lab, lab, accepted, meas)
    assert f.sentence.startswith("The gas precharge at accumulator acc has fallen to about 121 bar (95 %: 114-129)")
    assert "polytropic exponent" not in f.sentence.split(";")[0]
    assert "by the gas thermal behaviour at accumulator acc at 1.49 (95 %: 1.40-1.58), less likely: outside the " \
           "1-1.4 physics expects" in f.sentence
