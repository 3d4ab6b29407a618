"""Robust design (designer.robust): spreads read from [[uncertain]], Latin-hypercube draws, the
probability of meeting a target and its interval, and `design --spread` end to end."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from designer import robust
from designer.search import Evaluation
from designer.targets import parse_target
from linhydro.errors import LabError
from linhydro.lab import load_lab

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "labs"


def _doc(*tables: dict) -> dict:
    return {"uncertain": list(tables)}


def test_spreads_are_read_with_units_wildcards_and_relative_ranges():
    lab = load_lab("seed_baseline")
    sp = robust.parse_spread(lab, _doc({"parameter": "fluid.bulk_modulus", "range": "1.0 GPa .. 1.4 GPa"},
                                       {"parameter": "accumulator.*.precharge", "relative": "-20 % .. 0 %"}))
    assert (sp[0].low, sp[0].high, sp[0].relative) == (1.0e9, 1.4e9, False)
    assert sp[1].relative and sp[1].low == pytest.approx(-0.2) and sp[1].high == 0.0
    # the * stands for every accumulator of the lab, each moved by the same fraction of its own value
    names = sorted(a.name for a in lab.accumulators)
    vals = sp[1].values(lab, 0.5)
    assert sorted(p.split(".")[1] for p in vals) == names
    for a in lab.accumulators:
        assert vals[f"accumulator.{a.name}.precharge"] == pytest.approx(0.9 * a.precharge)
    assert sp[0].values(lab, 0.25) == {"fluid.bulk_modulus": pytest.approx(1.1e9)}


@pytest.mark.parametrize("table, words", [
    ({"range": "1 .. 2"}, "needs a parameter"),
    ({"parameter": "fluid.bulk_modulus"}, "either range"),
    ({"parameter": "fluid.bulk_modulus", "range": "1 GPa .. 2 GPa", "relative": "-1 % .. 1 %"}, "not both"),
    ({"parameter": "fluid.bulk_modulus", "range": "1.4 GPa .. 1.0 GPa"}, "low end must be below"),
    ({"parameter": "fluid.bulk_modulus", "range": "1.2 GPa"}, "lo .. hi"),
    ({"parameter": "fluid.bulk_modulus", "range": "1 psi .. 2 gpm"}, "range"),
    ({"parameter": "accumulator.nope.precharge", "relative": "-5 % .. 0 %"}, "no accumulator called"),
    ({"parameter": "accumulator.*.colour", "relative": "-5 % .. 0 %"}, "no parameter 'colour'"),
    ({"parameter": "accumulator.*.precharge", "relative": "-150 % .. 0 %"}, "-100 %"),
])
def test_bad_spreads_name_the_table_and_what_is_expected(table, words):
    with pytest.raises(LabError) as e:
        robust.parse_spread(load_lab("seed_baseline"), _doc(table))
    assert words in str(e.value)
    assert "uncertain[0]" in str(e.value)


def test_draws_are_a_latin_hypercube():
    u = robust.draw([robust.Spread("fluid.bulk_modulus", 1.0, 2.0)] * 3, 10, seed=3)
    assert u.shape == (10, 3)
    for k in range(3):          # one draw in each tenth of every axis
        assert sorted(np.floor(u[:, k] * 10).astype(int).tolist()) == list(range(10))


def test_probability_counts_the_draws_that_meet_the_target(monkeypatch):
    """With a measure that falls monotonically with the spread parameter, the draws that meet a
    threshold at the range's midpoint are exactly those of the lower half of the strata."""
    lab = load_lab("seed_baseline")
    target = parse_target("lf2 error < 1 %", lab)
    spread = robust.Spread("fluid.bulk_modulus", 1.0e9, 1.4e9)

    def fake_confirm(ev, target, ref, scenarios):
        err = 2.0 - ev.lab.fluid.bulk_modulus / 1.2e9        # 1 % exactly at the range's midpoint
        ev.nonlinear = {"max_abs_error_percent": err}
        ev.meets = target.met(err)
        return ev

    monkeypatch.setattr(robust, "confirm", fake_confirm)
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as here:           # in this process, where the fake stands in
        (r,) = robust.robust_check([Evaluation(None, lab, 0.0, {})], target, [spread], 8, executor=here)
    assert (r.passed, r.samples) == (4, 8)
    assert r.ci95[0] < 0.5 < r.ci95[1]
    assert r.ci95 == pytest.approx((0.2152, 0.7848), abs=1e-3)     # Wilson 95 % for 4 of 8
    assert max(r.measures) == pytest.approx(r.worst["measure"])
    assert 1.0e9 <= r.worst["fluid.bulk_modulus"] < 1.05e9           # the worst is the softest oil


@pytest.mark.slow
def test_design_spread_on_the_seed_over_two_scenarios_reports_the_probability(tmp_path):
    run = subprocess.run([sys.executable, "-m", "linhydro.cli", "design", "seed_baseline",
                          "--target", "lf2 error < 1 %", "--scenario", "baseline",
                          "--scenario", str(BENCH / "seed_lf1_ramp.toml"), "--spread",
                          "--uncertain", str(BENCH / "seed_spread.toml"), "--samples", "3", "--confirm", "2",
                          "--json"], capture_output=True, text=True, timeout=1800)
    assert run.returncode in (0, 1), run.stderr
    doc = json.loads(run.stdout)
    rb = doc["robust"]
    assert [s["parameter"] for s in rb["spreads"]] == ["fluid.bulk_modulus", "accumulator.*.precharge"]
    assert rb["candidates"]
    for c in rb["candidates"]:
        assert c["samples"] == 3 and 0 <= c["passed"] <= 3
        assert c["probability"] == pytest.approx(c["passed"] / 3)
        assert c["ci95"][0] <= c["probability"] <= c["ci95"][1]
        assert 1.0e9 <= c["worst"]["fluid.bulk_modulus"] <= 1.4e9
    best = rb["best"]
    assert (run.returncode == 0) == (best is not None)
    if best is not None:
        assert best["probability"] >= 0.9


@pytest.mark.parametrize("args, words", [
    (["--uncertain", "x.toml"], "pass --spread too"),
    (["--spread"], "no [[uncertain]] tables"),
    (["--spread", "--samples", "1", "--uncertain", str(BENCH / "seed_spread.toml")], "at least 2 samples"),
    (["--spread", "--probability", "1.5", "--uncertain", str(BENCH / "seed_spread.toml")], "--probability"),
    (["--spread", "--uncertain", "missing.toml"], "does not exist"),
])
def test_design_spread_refuses_bad_options_before_simulating(args, words):
    run = subprocess.run([sys.executable, "-m", "linhydro.cli", "design", "seed_baseline",
                          "--target", "lf2 error < 1 %", *args], capture_output=True, text=True, timeout=300)
    assert run.returncode == 2
    assert words in run.stderr
    assert "Traceback" not in run.stderr


@pytest.mark.parametrize("text, words", [
    ('[lab]\nname = "x"\n', "holds [lab]; a spread file holds [[uncertain]] tables only"),
    ("", "holds no tables"),
    ("[[uncertain]\n", "is not a valid TOML file"),
])
def test_a_spread_file_holds_uncertain_tables_only(tmp_path, text, words):
    f = tmp_path / "spread.toml"
    f.write_text(text)
    with pytest.raises(LabError, match=re.escape(words)):
        robust.read_spread_file(f)


def test_with_no_nominally_passing_candidate_the_spread_says_there_is_nothing_to_spread():
    lab = load_lab("seed_baseline")
    text = robust.robust_text([], parse_target("lf2 error < 1 %", lab), [robust.Spread("fluid.bulk_modulus", 1e9, 2e9)],
                              0.9)
    assert "nothing to spread" in text
    assert robust.robust_best([], 0.9) is None
