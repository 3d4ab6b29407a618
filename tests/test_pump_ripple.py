"""The pump's flow ripple (linhydro.components.pump_ripple): the kinematic closed forms against the
sum of the pistons' strokes, the nonlinear kernel against the linear network's prediction, and a
ripple without its frequency refused by name."""

from __future__ import annotations

import tomllib
from dataclasses import replace

import numpy as np
import pytest

from linhydro.commands import Hold
from linhydro.components.pump_ripple import kinematic_ripple
from linhydro.errors import LabError
from linhydro.lab import example_path, lab_from_dict, load_lab
from linhydro.network import Network
from linhydro.ripple_prediction import pump_ripple_prediction
from nonlinear.measures import Traces, ripple_amplitude
from nonlinear.model import simulate


@pytest.mark.parametrize("pistons", [2, 3, 5, 7, 8, 9, 10, 11])
def test_kinematic_ripple_is_the_sum_of_the_pistons(pistons):
    # each piston delivers on its half turn, max(0, sin(theta + 2 pi i / z)); the closed form is
    # that sum's (max - min) / mean and its strongest harmonic
    theta = np.linspace(0.0, 2 * np.pi, 720_001)[:-1]
    q = sum(np.maximum(0.0, np.sin(theta + 2 * np.pi * i / pistons)) for i in range(pistons))
    delta, order = kinematic_ripple(pistons)
    assert delta == pytest.approx((q.max() - q.min()) / q.mean(), rel=1e-6)
    assert order == int(np.argmax(np.abs(np.fft.rfft(q))[1:])) + 1
    with pytest.raises(ValueError, match="at least two pistons"):
        kinematic_ripple(1)


def test_kernel_ripple_matches_the_linear_prediction():
    # loadframes holding still: the pump's 2 % ripple at 73 Hz is the only 73 Hz source.  The
    # linear network's transfer from a flow at the pump's node to each node's pressure, times
    # a q_0, against the nonlinear run's spectral amplitude.  With the nonlinear run's own lines
    # (the lumped model, its segments) the two solve the same equations for a small ripple:
    # within 0.2 dB (0.016 measured).  Against the default distributed lines, within 1 dB down
    # the hardlines; at the pump's node within 2 dB: the seed's segment rule (15 % of the
    # wavelength at 100 Hz) gives the 1.5 m pump hose one pi section, k l = 0.59 rad at 73 Hz
    # (-1.5 dB measured with steady friction, -1.2 dB with the laminar theory's; four sections
    # give -0.22 dB)
    base = load_lab("seed_baseline")
    lab = base.replace(loadframes=tuple(replace(lf, command=Hold()) for lf in base.loadframes),
                       pump=replace(base.pump, flow_ripple=0.02, ripple_frequency=73.0))
    pred = pump_ripple_prediction(Network(lab))[0]
    assert pred["frequency_hz"] == 73.0 and "note" not in pred
    run = simulate(lab, 2.0, sample_rate=4000.0)
    same = pump_ripple_prediction(Network(lab, "lumped", False, dict(run.plant.segments)))[0]
    tr = Traces(run.t, run.signals)
    for node in ("hpu", "wall", "lf1"):
        got = ripple_amplitude(tr, f"{node}.pressure", 1.0, 2.0, 73.0)
        assert 20 * np.log10(got / same["pressure_amplitude"][node]) == pytest.approx(0.0, abs=0.2), node
        bound = 2.0 if node == "hpu" else 1.0
        assert 20 * np.log10(got / pred["pressure_amplitude"][node]) == pytest.approx(0.0, abs=bound), node
    # without a ripple the 73 Hz line is gone (40 dB down: what is left is the start's settling)
    calm = simulate(lab.replace(pump=replace(lab.pump, flow_ripple=0.0)), 2.0, sample_rate=4000.0)
    assert ripple_amplitude(Traces(calm.t, calm.signals), "hpu.pressure", 1.0, 2.0, 73.0) < 1e-2 * pred[
        "pressure_amplitude"]["hpu"]


def test_a_ripple_without_its_frequency_is_refused_by_name():
    doc = tomllib.loads(example_path("seed_baseline").read_text())
    doc["hpu"]["flow_ripple"] = 0.02
    with pytest.raises(LabError, match=r"hpu\.ripple_frequency.*flow_ripple is 0\.02"):
        lab_from_dict(doc, source="a ripple with no frequency")
    doc["hpu"]["flow_ripple"] = 0.7
    doc["hpu"]["ripple_frequency"] = "270 Hz"
    with pytest.raises(LabError, match=r"hpu\.flow_ripple"):
        lab_from_dict(doc, source="a 70 % ripple")


def test_analyze_reports_the_pump_ripple_on_a_rig_without_loadframes():
    # the ZeMA rig has no sine loadframe (no crosstalk section): the pump's ripple is still
    # reported, node by node, and a frequency above the lines' analysis range is flagged
    from linhydro.analysis import analyze, format_text

    rig = load_lab("zema_rig")
    lab = rig.replace(pump=replace(rig.pump, flow_ripple=0.02, ripple_frequency=30.0))
    res = analyze(lab)
    assert res["crosstalk"] is None and len(res["pump_ripple"]) == 1
    r = res["pump_ripple"][0]
    assert r["flow_amplitude"] == pytest.approx(0.02 * rig.pump.displacement_flow, rel=1e-12)
    assert r["pressure_amplitude"][rig.pump.ports[0]] > 0
    assert ("note" in r) == (30.0 > lab.analysis.max_frequency)
    assert "Pump flow ripple at 30 Hz" in format_text(res)
    fast = rig.replace(pump=replace(rig.pump, flow_ripple=0.02, ripple_frequency=10 * lab.analysis.max_frequency))
    assert "analysis.max_frequency" in analyze(fast)["pump_ripple"][0]["note"]
    assert analyze(rig)["pump_ripple"] == []
