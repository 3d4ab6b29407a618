"""Low-rank screening (designer.lowrank_screen) against the full solve of each candidate (designer.search.screen).

Both paths solve the same linear nodal equations in double precision; the low-rank path only orders
the arithmetic differently (one factorised base, a small bordered system per candidate).  Their
figures therefore agree to a few units of eps times the condition of the nodal systems: the seed
baseline's nodal admittance at 0.1-30 Hz has a condition number below 1e6 (asserted below), so
1e-9 relative is a bound with room (measured: about 1e-13).  The attenuation is a difference of
logarithms and is compared in dB with the same 1e-9 (of 20 log10 e times the relative error).
"""

import math
from pathlib import Path

import numpy as np
import pytest

from designer.candidates import Design, Stage, build, enumerate_designs, owned_volumes
from designer.catalogue import load_catalogue
from designer.lowrank_screen import (
    DeferredEvaluation,
    LowRankScreen,
    lowrank_supported,
    port_response,
    port_responses,
    screen_designs,
)
from designer.search import PROXY_FREQS, _screen_chunk, pareto, screen
from designer.targets import parse_target
from linhydro.lab import load_lab
from linhydro.network import Network, choose_segments

RTOL = 1e-9


def _designs(lab, cat, methods):
    lfs = [lf.name for lf in lab.loadframes]
    return list(enumerate_designs(lfs, methods, [p.size for p in cat.accumulators], [p.size for p in cat.orifices],
                                  owned_volumes(lab, lfs)))


def _full(base, d, target, cat, seg, base_ripple, scenarios=(None,)):
    lab = build(base, d)
    s2 = {**seg, **{ln.name: seg.get(ln.name, 1) for ln in lab.lines}}
    return screen(lab, d, target, cat, base, s2, base_ripple, scenarios[0], scenarios[1:])


def _same_figures(full, fast):
    for key in ("ripple_amplitude", "crosstalk_proxy"):
        assert fast.linear[key] == pytest.approx(full.linear[key], rel=RTOL, abs=0.0), key
    if "attenuation_db" in full.linear:
        assert fast.linear["attenuation_db"] == pytest.approx(full.linear["attenuation_db"], rel=0.0, abs=RTOL)
    assert fast.linear["orifice_drops"].keys() == full.linear["orifice_drops"].keys()
    for name, dr in full.linear["orifice_drops"].items():
        for k, v in dr.items():
            assert fast.linear["orifice_drops"][name][k] == pytest.approx(v, rel=1e-12), (name, k)
    assert fast.parts == full.parts and fast.cost == full.cost


@pytest.fixture(scope="module")
def seed():
    base = load_lab("seed_baseline")
    cat = load_catalogue()
    target = parse_target("lf2 error < 1 %", base)
    seg = choose_segments(base)
    ref = screen(base, None, target, cat, base, seg)
    return base, cat, target, seg, ref.linear["ripple_amplitude"]


def test_the_base_nodal_system_is_well_conditioned_enough_for_the_tolerance(seed):
    base, *_ = seed
    Y = Network(base)._assemble(2j * np.pi * PROXY_FREQS)[0]
    assert np.linalg.cond(Y).max() < 1e6          # eps * cond < 2.2e-10: the 1e-9 bound holds


def test_port_response_is_the_loadframes_own_frequency_response(seed):
    base, *_ = seed
    net = Network(base)
    s = 2j * np.pi * np.array([0.3, 10.0, 20.0, 95.0])
    for comp, lp in net.parts:
        ref = lp.response(s)
        assert np.allclose(port_response(lp, s), ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max()), comp.name


def test_port_responses_of_a_loadframe_at_several_pressures_are_each_ones(seed):
    """The batched solve of :func:`port_responses` is :func:`port_response` of each model."""
    from dataclasses import replace

    base, *_ = seed
    net = Network(base)
    lf = base.loadframe("lf2")
    s = 2j * np.pi * np.array([0.3, 10.0, 95.0])
    lps = []
    for dp in (0.0, 2e5, 3e6):
        pressure = {**net.op.pressure, lf.ports[0]: net.op.pressure[lf.ports[0]] - dp}
        lps.append(lf.linear(replace(net.ctx, pressure=pressure)))
    for one, lp in zip(port_responses(lps, s), lps, strict=True):
        ref = port_response(lp, s)
        assert np.allclose(one, ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())


def _frames_states():
    """Loadframes of two labs at supplies from near starving to 30 % above theirs, and velocities 0.01-3x."""
    for name in ("seed_baseline", Path(__file__).parents[1] / "benchmarks" / "labs" / "datasheet_two_frames.toml"):
        lab = load_lab(name)
        net = Network(lab)
        for lf in lab.loadframes:
            pt, v0 = lf.return_pressure(net.ctx), lf.ctx_v0(net.ctx) or 0.01
            for f in (0.3, 0.7, 1.0, 1.3):
                for v in (0.01 * v0, v0, 3 * v0):
                    yield lf, pt + f * (net.op.pressure[lf.ports[0]] - pt), pt, v


def test_the_operating_state_solves_the_valves_flow_equations():
    """q_a(u0, p_A) = A v0 and q_b(u0, p_B) = -A v0 with p_A - p_B = b v0 / A (the friction's
    load), whichever way :meth:`Loadframe.operating_state` found it; to 1e-9 of the flow (the
    searches stop at 1e-12 of the supply pressure and 1e-14 in u)."""
    from linhydro.components.loadframe import VALVE_P_CR, valve_flows
    from linhydro.errors import LabError

    n = 0
    for lf, ps, pt, v in _frames_states():
        try:
            op = lf.operating_state(ps, pt, v)
        except LabError:
            continue
        n += 1
        q0 = lf.piston_area * v
        qa, qb, *_ = valve_flows(op["u"], ps, pt, op["pa"], op["pb"], lf.k_land, VALVE_P_CR, lf.valve_null_opening,
                                 lf.valve_overlap)
        assert qa == pytest.approx(q0, rel=1e-9) and qb == pytest.approx(-q0, rel=1e-9)
        assert op["pa"] - op["pb"] == pytest.approx(lf.friction(v) / lf.piston_area, rel=1e-9, abs=1e-6)
    assert n >= 30


def test_newtons_operating_state_is_the_bracketing_searchs(monkeypatch):
    """Newton's method from the ideal valve's state gives the nested brentq search's state (which
    it falls back to when its Jacobian is singular, forced here); the state is unique in the brackets."""
    import linhydro.components.loadframe as lfm
    from linhydro.errors import LabError

    states = list(_frames_states())
    newton = []
    for lf, ps, pt, v in states:
        try:
            newton.append(lf.operating_state(ps, pt, v))
        except LabError as exc:
            newton.append(exc)
    real = lfm.valve_jacobian
    monkeypatch.setattr(lfm, "valve_jacobian", lambda *a: real(*a) * 0.0)      # Newton's det is 0: it gives up
    for (lf, ps, pt, v), a in zip(states, newton, strict=True):
        try:
            b = lf.operating_state(ps, pt, v)
        except LabError as exc:
            assert isinstance(a, LabError) and str(a) == str(exc)
            continue
        # the search stops within 1e-12 ps of p_B (p_A about half of ps: 2e-12 of it) and 1e-14 in u
        assert a["pa"] == pytest.approx(b["pa"], rel=1e-11) and a["u"] == pytest.approx(b["u"], rel=1e-10, abs=1e-13)


def _same_figures_and_rankings(full, fast):
    """Each candidate's figures agree, and both rank the candidates alike by ripple and by crosstalk."""
    for a, b in zip(full, fast, strict=True):
        _same_figures(a, b)
    n = len(full)
    for key in ("ripple_amplitude", "crosstalk_proxy"):
        order = sorted(range(n), key=lambda i: (full[i].linear[key], full[i].cost))
        assert order == sorted(range(n), key=lambda i: (fast[i].linear[key], fast[i].cost)), key


def test_same_figures_and_ranking_as_the_full_solve_on_the_seed_catalogue(seed):
    """Every candidate of the default methods (close-coupled, rc) on the built-in catalogue."""
    base, cat, target, seg, ref = seed
    designs = _designs(base, cat, ("close-coupled", "rc"))
    fast = screen_designs(base, designs, target, cat, seg, ref)
    assert all(ev is not None for ev in fast)
    full = [_full(base, d, target, cat, seg, ref) for d in designs]
    _same_figures_and_rankings(full, fast)
    for key in ("ripple_amplitude", "crosstalk_proxy"):
        front_full = pareto(full, lambda e, k=key: (e.cost, e.linear[k]))
        front_fast = pareto(fast, lambda e, k=key: (e.cost, e.linear[k]))
        assert [e.design.label() for e in front_full] == [e.design.label() for e in front_fast]
    # the filters do something: the figures span decades, so equal rankings are not trivial
    rip = [e.linear["ripple_amplitude"] for e in full]
    assert max(rip) / min(rip) > 10


def test_second_order_filters_the_full_solve_and_both_small_systems_agree(seed):
    """rc2: a sample against the full solve; every candidate between the closed-form ladder and the
    general bordered system (the path frames with return nodes take)."""
    base, cat, target, seg, ref = seed
    designs = [d for d in _designs(base, cat, ("rc2",))]
    eng = LowRankScreen(base, target, cat, seg, ref)
    ladder = eng.screen(designs)
    eng.ladder = False
    general = eng.screen(designs)
    for a, b in zip(ladder, general, strict=True):
        for key in ("ripple_amplitude", "crosstalk_proxy"):
            assert a.linear[key] == pytest.approx(b.linear[key], rel=RTOL)
    for i in range(0, len(designs), 97):
        _same_figures(_full(base, designs[i], target, cat, seg, ref), ladder[i])


def test_frames_with_return_lines(seed):
    _, cat, _, _, _ = seed
    base = load_lab("seed_baseline_return_lines")
    target = parse_target("lf2 error < 1 %", base)
    seg = choose_segments(base)
    ref = screen(base, None, target, cat, base, seg).linear["ripple_amplitude"]
    designs = _designs(base, cat, ("close-coupled", "rc"))[::4]
    fast = screen_designs(base, designs, target, cat, seg, ref)
    for d, ev in zip(designs, fast, strict=True):
        _same_figures(_full(base, d, target, cat, seg, ref), ev)


@pytest.mark.parametrize("first", ["baseline", "a_steps"])
def test_scenarios_set_the_commands_and_the_orifices_peak_flows(seed, first):
    """Two sine frames (tests/labs/two_sines.toml); in a_steps frameA steps, and its orifice then passes
    the open valve's flow: the scenario first sets the figures' commands, each sets a peak flow."""
    from nonlinear.check import resolve_scenario

    _, cat, _, _, _ = seed
    base = load_lab(Path(__file__).parent / "labs" / "two_sines.toml")
    target = parse_target("frameB error < 1 %", base)
    seg = choose_segments(base)
    steps = resolve_scenario(base, "a_steps")
    scenarios = [None, steps] if first == "baseline" else [steps, None]
    ref = screen(base, None, target, cat, base, seg, scenario=scenarios[0]).linear["ripple_amplitude"]
    designs = _designs(base, cat, ("close-coupled", "rc"))[::3]
    fast = screen_designs(base, designs, target, cat, seg, ref, scenarios)
    assert all(ev is not None for ev in fast)
    for d, ev in zip(designs, fast, strict=True):
        _same_figures(_full(base, d, target, cat, seg, ref, scenarios), ev)


def test_the_search_screens_by_low_rank_updates(seed):
    base, cat, target, seg, ref = seed
    designs = _designs(base, cat, ("rc",))[:5]
    evs, bad = _screen_chunk((base, designs, target, cat, seg, ref, [None]))
    assert bad == 0 and all(isinstance(e, DeferredEvaluation) for e in evs)
    assert [e.design for e in evs] == designs


def test_a_frame_starved_behind_its_filter_is_infeasible_as_in_the_full_solve(seed):
    """Three 2 mm orifices in series drop more than lf2's supply can spare at its mean flow."""
    from linhydro.errors import LabError

    base, cat, target, seg, ref = seed
    v = 1.892705892e-3
    starved = Design("rc3", {lf: (Stage(2e-3, v),) * 3 for lf in ("lf1", "lf2")})
    fine = Design("rc3", {lf: (Stage(3e-3, v), Stage(2e-3, v), Stage(2e-3, v)) for lf in ("lf1", "lf2")})
    got = screen_designs(base, [starved, fine], target, cat, seg, ref)
    assert isinstance(got[0], LabError) and isinstance(got[1], DeferredEvaluation)
    with pytest.raises(LabError) as full:
        _full(base, starved, target, cat, seg, ref)
    assert full.value.field == got[0].field and full.value.message == got[0].message
    _same_figures(_full(base, fine, target, cat, seg, ref), got[1])
    evs, bad = _screen_chunk((base, [starved, fine], target, cat, seg, ref, [None]))
    assert bad == 1 and [e.design for e in evs] == [fine]


@pytest.mark.parametrize("name", ["seed_rc_filter", "seed_second_order_3a"])
def test_a_filter_in_place_of_the_labs_own_orifice(seed, name):
    """The lab has an orifice in front of each frame: an RC design's first orifice takes its place
    (kept as the lab's own when it is the same size, 4 mm here), the chain runs from its upstream node."""
    _, cat, _, _, _ = seed
    base = load_lab(name)
    target = parse_target("lf2 error < 1 %", base)
    seg = choose_segments(base)
    ref = screen(base, None, target, cat, base, seg).linear["ripple_amplitude"]
    designs = _designs(base, cat, ("close-coupled", "rc"))
    designs = designs[::3] + [d for d in designs if d.method == "rc" and d.stages["lf1"][0].diameter == 4e-3][:2]
    designs += _designs(base, cat, ("rc2",))[5::150]
    fast = screen_designs(base, designs, target, cat, seg, ref)
    assert all(isinstance(ev, DeferredEvaluation) for ev in fast)
    for d, ev in zip(designs, fast, strict=True):
        _same_figures(_full(base, d, target, cat, seg, ref), ev)
    assert any(p["kind"] == "orifice" for ev in fast for p in ev.parts["kept"])        # the lab's own, kept
    assert any(p["kind"] == "orifice" for ev in fast for p in ev.parts["removed"])     # or replaced


def test_what_it_cannot_represent_goes_to_the_full_solve(seed):
    import copy

    from linhydro.lab import lab_from_dict

    _, cat, _, _, _ = seed
    rc = load_lab("seed_rc_filter")
    doc = copy.deepcopy(dict(rc.raw))
    for ln in doc["line"]:
        if ln["name"] == "hardline_2":
            ln["from"] = "lf1"         # the line to lf2 now leaves lf1's node, behind lf1's orifice
    lab = lab_from_dict(doc, source=rc.source)
    target = parse_target("lf2 error < 1 %", lab)
    seg = choose_segments(lab)
    designs = _designs(lab, cat, ("rc",))[:3]
    assert screen_designs(lab, designs, target, cat, seg) == [None] * 3
    ref = screen(lab, None, target, cat, lab, seg).linear["ripple_amplitude"]
    evs, bad = _screen_chunk((lab, designs, target, cat, seg, ref, [None]))
    assert bad == 0 and [e.design for e in evs] == designs
    assert not any(isinstance(e, DeferredEvaluation) for e in evs)
    zema = load_lab("zema_rig")                     # a fixed-displacement pump: every pressure moves
    assert not lowrank_supported(zema)


def test_the_candidates_lab_is_built_when_read(seed):
    base, cat, target, seg, ref = seed
    d = Design("rc", {"lf1": (Stage(4e-3, 1.892705892e-3),), "lf2": (Stage(4e-3, 1.892705892e-3),)})
    ev = screen_designs(base, [d], target, cat, seg, ref)[0]
    assert ev._lab is None
    assert ev.lab.raw == build(base, d).raw and ev.lab.name == build(base, d).name
    assert math.isfinite(ev.linear["attenuation_db"]) and ev.linear["attenuation_db"] > 0


def test_a_compensating_controller_goes_to_the_full_solve(seed):
    """Compensation changes the frame's own linear port, which the low-rank update does not model."""
    from designer.candidates import Compensation

    base, cat, target, seg, ref = seed
    v = 1.892705892e-3
    d = Design("compensation+rc", {"lf2": (Stage(6e-3, v),)}, {"lf2": Compensation(2.0, 2e-3)})
    assert screen_designs(base, [d], target, cat, seg, ref) == [None]
    evs, bad = _screen_chunk((base, [d], target, cat, seg, ref, [None]))
    assert bad == 0 and [e.design for e in evs] == [d]
    assert evs[0].parts["parts"] and any(p["kind"] == "pressure_transducer" for p in evs[0].parts["parts"])


@pytest.mark.parametrize("lab, frame", [("benchmarks/labs/datasheet_two_frames.toml", "frameB"),
                                        ("tests/labs/three_frames.toml", "frameC")])
def test_same_figures_and_ranking_on_labs_that_are_not_the_seeds(seed, lab, frame):
    """Labs written from datasheets (no orifice in front of the frames, one a step, the others sines;
    three frames on one pump): a spread of the catalogue's candidates of each method."""
    _, cat, _, _, _ = seed
    base = load_lab(Path(__file__).parents[1] / lab)
    target = parse_target(f"{frame} error < 1 %", base)
    seg = choose_segments(base)
    ref = screen(base, None, target, cat, base, seg).linear["ripple_amplitude"]
    designs = _designs(base, cat, ("close-coupled", "rc"))[::6] + _designs(base, cat, ("rc2",))[::200]
    fast = screen_designs(base, designs, target, cat, seg, ref)
    assert all(isinstance(ev, DeferredEvaluation) for ev in fast)
    full = [_full(base, d, target, cat, seg, ref) for d in designs]
    _same_figures_and_rankings(full, fast)
    rip = [e.linear["ripple_amplitude"] for e in full]
    assert max(rip) / min(rip) > 3
