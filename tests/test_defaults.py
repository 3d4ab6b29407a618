"""Every default a lab file did not state is listed with its source (issue 14, item 2)."""

import math

import pytest

from linhydro.analysis import DEFAULT_SOURCES, analyze, assumed_defaults, format_text
from linhydro.lab import lab_from_dict, load_lab
from reports.assumptions import defaults_table

# a lab with only what is required: every other value is a default
MINIMAL = {
    "fluid": {"density": "880 kg/m^3", "bulk_modulus": "1.5 GPa", "kinematic_viscosity": "46 cSt"},
    "hpu": {"node": "hpu", "set_pressure": "200 bar", "max_flow": "60 l/min", "kp": "1e-10 m^3/(s*Pa)",
            "ki": "1e-9 m^3/(s^2*Pa)"},
    "line": [{"name": "l1", "from": "hpu", "to": "a", "length": "4 m", "inner_diameter": "20 mm"}],
    "orifice": [{"name": "o1", "from": "a", "to": "b", "diameter": "3 mm"}],
    "accumulator": [{"name": "acc", "node": "b", "volume": "1 L", "precharge": "100 bar"}],
    "loadframe": [{"name": "lf", "node": "b", "piston_area": "20 cm^2", "rod_mass": "20 kg", "stroke": "100 mm",
                   "valve_rated_flow": "40 l/min", "valve_rated_pressure_drop": "70 bar", "kp": "50 1/m",
                   "command": {"kind": "sine", "amplitude": "2 mm", "frequency": "5 Hz"}}],
}


@pytest.fixture(scope="module")
def minimal():
    return lab_from_dict(MINIMAL)


def test_the_reported_defaults_are_the_values_the_models_take(minimal):
    lab = minimal
    d = {x["path"]: x for x in assumed_defaults(lab)}
    # the two the issue names, with their SI values
    assert d["analysis.node_volume"]["value_si"] == pytest.approx(0.05e-3, rel=1e-12)
    assert d["loadframe.lf.valve_null_opening"]["value_si"] == 0.005
    # every numeric default is what the component holds (the report tells what the model uses)
    comps = {c.name: c for c in (*lab.lines, *lab.orifices, *lab.accumulators, *lab.loadframes)}
    single = {"analysis": lab.analysis, "fluid": lab.fluid, "hpu": lab.pump}
    checked = 0
    for x in d.values():
        if x["value_si"] is None or x["role"] == "derived":
            continue
        owner = comps.get(x["component"]) if x["component"] else single.get(x["section"])
        if owner is None or not hasattr(owner, x["parameter"]):
            continue
        assert getattr(owner, x["parameter"]) == pytest.approx(x["value_si"], rel=1e-12), x["path"]
        checked += 1
    assert checked >= 25
    assert lab.tank_pressure == d["tank.pressure"]["value_si"] == 0.0
    assert math.isinf(lab.lines[0].wall_bulk_modulus) and d["line.l1.wall_bulk_modulus"]["value"] == "rigid"
    # derived ones: the orifice's linearisation flow, the frame's velocity, the ripple frequency
    assert d["orifice.o1.operating_flow"]["role"] == "derived"
    assert d["loadframe.lf.operating_velocity"]["role"] == "derived"
    assert d["analysis.ripple_frequency"]["value_si"] == pytest.approx(10.0)


def test_every_declared_default_has_a_recorded_source(minimal):
    # a parameter added to a component's PARAMS with a default but no source here fails this
    for lab in (minimal, load_lab("seed_baseline"), load_lab("zema_rig")):
        for x in assumed_defaults(lab):
            assert f"{x['section']}.{x['parameter']}" in DEFAULT_SOURCES, x["path"]
            assert x["source"] and x["role"] in ("assumed", "derived", "off")


def test_a_stated_value_is_not_a_default():
    doc = {**MINIMAL, "analysis": {"node_volume": "0.2 L"},
           "loadframe": [{**MINIMAL["loadframe"][0], "valve_null_opening": 0.001}]}
    paths = {x["path"] for x in assumed_defaults(lab_from_dict(doc))}
    assert "analysis.node_volume" not in paths and "loadframe.lf.valve_null_opening" not in paths
    assert "analysis.max_frequency" in paths


def test_analyze_text_json_and_report_list_them(minimal):
    res = analyze(minimal)
    assert any(x["path"] == "analysis.node_volume" for x in res["defaults"])
    text = format_text(res)
    assert "Defaults this lab file did not state" in text
    assert "analysis.node_volume = 0.05 L" in text
    assert "loadframe.valve_null_opening = 0.005 (lf)" in text
    rows = defaults_table(minimal).rows
    assert ("loadframe.valve_null_opening", "0.005", "lf", "assumed",
            DEFAULT_SOURCES["loadframe.valve_null_opening"][1]) in rows
