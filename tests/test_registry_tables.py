"""The kinds are listed once, in the registry; every table and report row is read from it (issue 13).

``analyze``'s defaults and components and the report's parameter table walk
:data:`linhydro.components.registry.KINDS`, each kind giving its own rows
(``TABLE_PARAMS``, ``derived_defaults``, ``analysis_row``/``analysis_line``, ``report_*``) or the
registry's generic ones.  These tests check that every component of a lab reaches them, and that
no module outside the registry lists the kinds by their sections.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from linhydro.analysis import analyze, assumed_defaults
from linhydro.components.registry import KINDS, components_of, report_label, table_params
from linhydro.lab import load_lab
from linhydro.params import REQUIRED
from reports.parameters import entries

ROOT = Path(__file__).resolve().parents[1]
LABS = ["seed_rc_filter", "two_stations_hsm", "seed_baseline_return_lines",
        str(ROOT / "benchmarks" / "labs" / "datasheet_two_frames.toml")]

# modules that name particular kinds for what they do with them, not as a list of the kinds:
# the designer writes the filter parts it builds (lines, orifices, accumulators)
ALLOWED = {"linhydro/components/registry.py", "designer/candidates.py"}


def test_no_module_outside_the_registry_lists_the_kinds():
    sections = sorted({k.section for k in KINDS})
    pattern = [re.compile(rf"[\"']{re.escape(s)}[\"']") for s in sections]
    offenders = []
    for pkg in ("linhydro", "designer", "nonlinear", "reports"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel in ALLOWED or "__pycache__" in rel:
                continue
            lines = path.read_text().split("\n")
            for i in range(len(lines)):
                window = " ".join(lines[i:i + 3])          # a list split over a few lines
                named = {s for s, p in zip(sections, pattern, strict=True) if p.search(window)}
                if len(named) >= 3:
                    offenders.append(f"{rel}:{i + 1} names {sorted(named)}")
                    break
    assert not offenders, offenders


@pytest.mark.parametrize("name", LABS)
def test_every_component_reaches_the_report_and_analyze(name):
    lab = load_lab(name)
    comps = [c for k in KINDS if k.section != "hpu" for c in components_of(lab, k)]
    assert comps
    labels = {e.component for e in entries(lab)}
    assert {report_label(c) for c in comps} <= labels
    rows = {r["name"] for r in analyze(lab)["components"]}
    for k in KINDS:
        for c in components_of(lab, k):
            if k.branch or getattr(c, "analysis_row", None) is not None:
                # a return-side accumulator has no small-signal row of its own
                assert c.name in rows or getattr(c, "side", "pressure") != "pressure", c.name


@pytest.mark.parametrize("name", LABS)
def test_every_left_out_default_is_listed(name):
    lab = load_lab(name)
    listed = {d["path"] for d in assumed_defaults(lab)}
    for k in KINDS:
        if k.section == "hpu":
            continue
        tables = lab.raw.get(k.section, [])
        for t in [tables] if isinstance(tables, dict) else tables:
            for p in table_params(k):
                if p.default is not REQUIRED and p.name not in t:
                    assert f"{k.section}.{t.get('name', '')}.{p.name}" in listed, (k.section, p.name)
