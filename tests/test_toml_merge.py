"""The design file is the user's own lab file with the design written in (designer.toml_merge)."""

import re
import tomllib
from pathlib import Path

import pytest

from designer.candidates import Design, Stage, apply_design
from designer.toml_merge import merge_into
from linhydro.lab import list_examples, load_lab

GAL = 3.785411784e-3


def _same(a, b):
    """Equal documents up to the order of the tables of an array of tables (a lab does not depend on it)."""
    def norm(x):
        if isinstance(x, dict):
            return {k: norm(v) for k, v in x.items()}
        if isinstance(x, list) and all(isinstance(t, dict) for t in x):
            return sorted((norm(t) for t in x), key=repr)
        return x
    return norm(a) == norm(b)


def _comments(text):
    return [ln.strip() for ln in text.splitlines() if ln.strip().startswith("#")]


@pytest.mark.parametrize("name", [n for n in list_examples() if n.startswith("seed_") and "simscape" not in n])
def test_a_design_written_into_each_seed_file_reads_back_as_the_design_and_keeps_its_comments(name):
    base = load_lab(name)
    lfs = [lf.name for lf in base.loadframes]
    design = Design("rc", {lfs[-1]: (Stage(0.005, 0.25 * GAL),), lfs[0]: (Stage(0.006, 0.5 * GAL),)})
    doc = apply_design(base, design)
    src = Path(base.source).read_text(encoding="utf-8")
    text = merge_into(src, doc, "# Written by `linhydro design`; edit freely.")
    assert _same(tomllib.loads(text), doc)
    assert [t["name"] for t in tomllib.loads(text)["loadframe"]] == lfs       # the frames' order, as written
    assert text.startswith("# Written by `linhydro design`")
    kept = _comments(text)
    assert all(c in kept for c in _comments(src))                     # every comment of the user's file
    # inline comments stay on their keys: e.g. the fluid's source
    for line in src.splitlines():
        m = re.match(r'^(\w+) = (".*?"|[\d.e+-]+)\s+(#.*)$', line)
        if m and m.group(1) in ("density", "bulk_modulus", "set_pressure", "max_flow"):
            assert line in text.splitlines()


@pytest.mark.parametrize("name", ["seed_baseline", "seed_close_coupled_1p5gal", "seed_tuning_rig"])
def test_unchanged_documents_come_back_byte_for_byte(name):
    # (files whose arrays of tables are interleaved are regrouped by tomlkit: toml_merge's docstring)
    src = Path(load_lab(name).source).read_text(encoding="utf-8")
    assert merge_into(src, tomllib.loads(src)) == src


def test_a_removed_table_goes_and_a_changed_value_changes_in_place():
    src = '[a]\nx = 1   # one\ny = "2 m"  # two\n\n[[t]]\nname = "p"  # keep me\nv = 1\n\n[[t]]\nname = "q"\nv = 2\n'
    new = {"a": {"x": 1, "y": "3 m"}, "t": [{"name": "q", "v": 5}]}
    text = merge_into(src, new)
    assert tomllib.loads(text) == new
    assert "x = 1   # one" in text and 'name = "p"' not in text
