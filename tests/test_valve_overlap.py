"""An overlapped servovalve: a deadband of the spool around null, in both models."""

import math
import tomllib
from dataclasses import replace

import pytest

from linhydro.analysis import analyze
from linhydro.components.loadframe import VALVE_P_CR, opening, valve_flows
from linhydro.errors import LabError
from linhydro.lab import example_path, lab_from_dict, load_lab
from nonlinear.model import simulate

PS, PT = 2.0e7, 0.0


def _load_flow(u, lap, delta=1e-6):
    # flow into chamber A with both chambers at mid-pressure (no load)
    k = 1e-6
    return valve_flows(u, PS, PT, PS / 2, PS / 2, k, VALVE_P_CR, delta, lap)[0], k * math.sqrt(PS / 2)


@pytest.mark.parametrize("lap", [0.01, 0.05])
def test_no_flow_inside_the_lap_and_the_rated_flow_at_full_signal(lap):
    # Merritt (1967) section 5.2: an overlapped land passes nothing until the spool has crossed its
    # lap; past it the flow is linear in the travel beyond the edge.  With the rating at full
    # signal, the gain past the lap is 1/(1 - lap) of a critically lapped valve's, and u = 1 still
    # gives the rated flow.  (delta = 1e-6: the edge's smoothing leaves ~delta^2/(4 s) of opening;
    # the orifice law's laminar blend leaves (p_cr / dp)^2 / 4 = 2.5e-7 on sqrt(dp) at 100 bar.)
    for u in (0.0, 0.3 * lap, -0.9 * lap):
        q, _ = _load_flow(u, lap)
        assert abs(q) < 1e-9 * _load_flow(1.0, lap)[1]
    q_full, k_sqrt = _load_flow(1.0, lap)
    assert q_full == pytest.approx(k_sqrt, rel=1e-6)
    u = lap + 0.1
    assert _load_flow(u, lap)[0] == pytest.approx(k_sqrt * 0.1 / (1 - lap), rel=1e-6)
    assert _load_flow(-u, lap)[0] == pytest.approx(-k_sqrt * 0.1 / (1 - lap), rel=1e-6)


def test_overlap_closes_the_null_leakage_as_a_clearance_of_growing_length():
    # The smoothed edge leaves every land delta/2 open at null without overlap; with overlap s
    # (of the travel to full opening) it leaves delta^2/(4 s) -- falling as 1/s, as laminar flow
    # through the radial clearance falls with the length of the overlap.
    delta = 0.005
    assert opening(0.0, delta, 0.0) == pytest.approx(delta / 2, rel=1e-12)
    for lap in (0.02, 0.05, 0.1):
        s = lap / (1 - lap)
        assert opening(0.0, delta, lap) == pytest.approx(delta**2 / (4 * s), rel=(delta / (2 * s)) ** 2)


@pytest.mark.parametrize("lap", [0.02, 0.05])
def test_a_proportional_loop_stops_short_by_the_deadband(lap):
    # The tuning rig's 2 cm step under a P-only loop: the flow stops once the spool kp * e is
    # back inside the lap, so the position settles short of the command by e = lap / kp (0.23 and
    # 0.57 mm at kp = 88 /m), approached from outside the deadband.  With a nearly sharp edge
    # (delta = 1e-4) the lands' residual opening delta^2/(4 s) lets it creep only ~1 % closer in
    # the 2 s after the step.  A critically lapped valve settles on the command.
    lab = load_lab("seed_tuning_rig")
    kp = lab.loadframes[0].kp
    for overlap, lo, hi in ((lap, 0.97 * lap / kp, 1.005 * lap / kp), (0.0, -1e-6, 1e-6)):
        lf = replace(lab.loadframes[0], valve_overlap=overlap, ki=0.0, valve_null_opening=1e-4)
        res = simulate(lab.replace(loadframes=(lf,)), 3.0, sample_rate=100)
        err = 0.02 - res.signals["lf1.position"][-1]
        assert lo < err < hi, (overlap, err)


def test_the_linear_analysis_says_when_a_frame_sits_in_its_deadband():
    doc = tomllib.loads(example_path("seed_baseline").read_text())
    for lf in doc["loadframe"]:
        lf["valve_overlap"] = 0.02
    res = analyze(lab_from_dict(doc, source="baseline, overlapped valves"))
    said = [w for w in res["warnings"] if "deadband" in w]
    # lf1 holds at null, inside its deadband; lf2 runs its sine, its spool past the lap
    assert len(said) == 1 and said[0].startswith("lf1:"), said
    assert "0.227 mm" in said[0]                         # 0.02 / 88 /m
    lf2 = next(c for c in res["components"] if c["name"] == "lf2")
    # past the lap the flow gain is the critically lapped valve's / (1 - lap)
    plain = next(c for c in analyze(load_lab("seed_baseline"))["components"] if c["name"] == "lf2")
    assert lf2["kq"] == pytest.approx(plain["kq"] / 0.98, rel=2e-3)


def test_an_overlap_beyond_half_the_travel_is_refused_with_its_field():
    doc = tomllib.loads(example_path("seed_baseline").read_text())
    doc["loadframe"][0]["valve_overlap"] = 0.6
    with pytest.raises(LabError) as err:
        lab_from_dict(doc)
    assert err.value.field.endswith("valve_overlap") and "0.5" in str(err.value)
