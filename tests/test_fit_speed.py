"""The calibration loop's savings change nothing they should not (issue 16 item 4).

The fit keeps the outputs of the points its search evaluated instead of simulating them again,
steers its search with Broyden updates of the Jacobian instead of new differences at every step,
and the lab is re-read with its unit strings remembered.  Each is checked against the work it
replaces.
"""

import numpy as np
import pytest

import nonlinear.calibration.fit as fitmod
from linhydro.errors import LabError
from linhydro.lab import load_lab
from linhydro.units import to_si
from nonlinear.calibration.fit import fit, parse_fit_spec, simulate_like
from nonlinear.calibration.synth import synthesize

SIGNALS = ["hpu.pressure", "lf2.pressure", "lf2.position", "lf2.command"]
PATH, TRUE = "accumulator.acc_lf2.precharge", 1400 * 6894.757


@pytest.fixture(scope="module")
def case():
    lab = load_lab("seed_baseline")
    return lab, synthesize(lab, {PATH: TRUE}, SIGNALS, 1.0)


def test_a_broyden_steered_fit_lands_where_differences_at_every_step_do(case, monkeypatch):
    # both searches end at the same optimum up to the simulations' own noise (rtol 1e-6 moves the
    # cost's minimum by some 1e-4 of the value: 1.2e-4 measured after a change of the kernel's state
    # vector), and the intervals come from differences at it in both.  What matters is that the
    # two answers are the same answer: they differ by a small part of the interval's half-width
    # (0.6 % of the value; measured 2 %, held to 10 %).  On this one-parameter fit Broyden's secant
    # takes a step or two more than exact differences (measured 15 against 13 simulations, each new
    # Jacobian costing 2): the saving, k simulations per step, is in the joint fits of several
    lab, meas = case
    spec = [parse_fit_spec(PATH, lab)]
    fast = fit(lab, meas, spec)
    monkeypatch.setattr(fitmod, "BROYDEN", False)
    slow = fit(lab, meas, spec)
    a, b = fast.params[PATH], slow.params[PATH]
    half = (b["ci95"][1] - b["ci95"][0]) / 2
    assert abs(a["value"] - b["value"]) < 0.1 * half
    assert np.allclose(a["ci95"], b["ci95"], rtol=0, atol=0.1 * half)
    assert a["ci95"][0] < TRUE < a["ci95"][1] and b["ci95"][0] < TRUE < b["ci95"][1]
    assert fast.evaluations <= slow.evaluations + 2


def _bic_term(meas, res):
    """N ln RSS of a fit's own weighted residual at its optimum (the BIC's fit term)."""
    names = [n for n in meas.signals if not n.endswith(".command")]
    w = fitmod.residual_weights(meas, names)
    r = np.concatenate([(res.model[n] - meas.signals[n]) * w[n] for n in names])
    return r.size * np.log(float(r @ r))


@pytest.mark.parametrize("tol", [2.0, 20.0])
def test_a_screening_fit_stops_within_its_bic_tolerance_of_the_optimum(case, tol):
    # bic_tol stops the search where its Newton step would lower N ln RSS by less than tol: near
    # the optimum the cost is quadratic, so what is left is below tol (measured 0.50 for 2, 3.4 for
    # 20), and never below the full search's optimum by more than that search's own stop (a
    # hundredth of a standard error: far under one BIC point)
    lab, meas = case
    spec = [parse_fit_spec(PATH, lab)]
    full = fit(lab, meas, spec, intervals=False)
    short = fit(lab, meas, spec, intervals=False, bic_tol=tol)
    left = _bic_term(meas, short) - _bic_term(meas, full)
    assert -0.5 < left < tol
    assert short.evaluations < full.evaluations


@pytest.mark.parametrize("path, bounds, start", [("hpu.response_time", (1e-4, 0.5), 0.3),
                                                ("loadframe.lf2.valve_bandwidth", (5.0, 1000.0), 6.0)])
def test_a_screening_fit_that_cannot_beat_the_lab_gives_up_early(case, monkeypatch, path, bounds, start):
    # The data differ from the lab only by a precharge, and the lab has neither a compensator lag
    # nor a slow spool: each candidate's family reaches the lab's outputs only in its limit (a lag
    # of zero, an infinite bandwidth), so no value in its range beats the lab.  Started far from
    # that limit (a 0.3 s lag, a 6 Hz spool), the screening fit gives up once even GIVE_UP times the
    # fall its model promises leaves it above the lab's RSS; the full search, run on, spends more
    # simulations and still ends above the lab's RSS: giving up lost nothing
    lab, meas = case
    base = simulate_like(lab, meas)
    names = [n for n in meas.signals if not n.endswith(".command")]
    w = fitmod.residual_weights(meas, names)

    def rss(model):
        r = np.concatenate([(model[n] - meas.signals[n]) * w[n] for n in names])
        return float(r @ r)

    spec = [(path, *bounds)]
    short = fit(lab, meas, spec, start={path: start}, lab_model=base, intervals=False, bic_tol=2.0)
    monkeypatch.setattr(fitmod, "GIVE_UP", np.inf)
    full = fit(lab, meas, spec, start={path: start}, lab_model=base, intervals=False, bic_tol=2.0)
    assert short.evaluations < full.evaluations
    assert rss(short.model) > rss(full.model) > rss(base)


def test_a_fit_warm_started_at_another_fits_optimum_takes_its_jacobian(case):
    # warm= is the loop's final fit: it starts where a joint fit ended and takes that fit's Jacobian
    # as its first.  At the same tolerance the first fit's optimum is this one's, so the search ends
    # at its start after one simulation, with the same value and interval; a cold start at the same
    # point spends the differences again and lands on the same answer.  A warm Jacobian of other
    # parameters is not taken
    lab, meas = case
    spec = [parse_fit_spec(PATH, lab)]
    first = fit(lab, meas, spec)
    base = first.model
    start = {PATH: first.params[PATH]["value"]}
    warm = fit(first.lab, meas, spec, start=start, lab_model=base, profile=False, warm=first.curvature)
    cold = fit(first.lab, meas, spec, start=start, lab_model=base, profile=False)
    assert warm.evaluations == 1 < cold.evaluations
    for res in (warm, cold):
        assert res.params[PATH]["value"] == pytest.approx(start[PATH], rel=1e-9)
    half = (cold.params[PATH]["ci95"][1] - cold.params[PATH]["ci95"][0]) / 2
    assert np.allclose(warm.params[PATH]["ci95"], cold.params[PATH]["ci95"], rtol=0, atol=0.01 * half)
    other = {**first.curvature, "paths": ["hpu.kp"]}
    assert fit(first.lab, meas, spec, start=start, lab_model=base, profile=False,
               warm=other).evaluations == cold.evaluations


def test_the_outputs_a_fit_keeps_are_its_fitted_labs(case):
    # FitResult.model stands in for a simulation of the fitted lab (the loop's BIC and next round
    # use it): the same outputs, to rounding (a sensor offset's shift is added, not simulated)
    lab, meas = case
    res = fit(lab, meas, [parse_fit_spec(PATH, lab), ("transducer.lf2:pressure.offset", -np.inf, np.inf)])
    again = simulate_like(res.lab, meas)
    for name, y in again.items():
        assert res.model[name] == pytest.approx(y, rel=1e-12, abs=1e-9 * float(np.ptp(y)))


def test_a_remembered_unit_string_converts_and_fails_as_a_new_one_does():
    assert to_si("3000 psi", "Pa", "hpu.pressure") == pytest.approx(3000 * 6894.757, rel=1e-6)
    assert to_si("3000 psi", "Pa", "hpu.pressure") == to_si(" 3000 psi ", "Pa", "other")
    for field in ("a.first", "a.second"):       # the second time from the memo: its own field named
        with pytest.raises(LabError, match=f"{field}.*'3000 bananas'"):
            to_si("3000 bananas", "Pa", field)
        with pytest.raises(LabError, match=f"{field}.*'2 m' has the dimension"):
            to_si("2 m", "Pa", field)
