"""A second RC stage added in front of a frame's existing RC filter (issue 15 item 3).

``seed_rc_filter`` already has 4 mm + 0.5 gal at each frame (lf2 tracks with 0.28 % error).  The
candidates that add a stage in front of it make the seed's 2nd-order filter (Eq. 3.2.6, Table 3.3
case 3B) out of the lab's own stage and a new one.  Independent references: the isolated two-stage
ladder (pressure source at the tap, output open) has the closed form
``H(s) = 1 / (1 + s (R1 C1 + R1 C2 + R2 C2) + s^2 R1 R2 C1 C2)``, the orifice's linear resistance
is ``rho q / (Cd^2 A^2)`` (from ``q = Cd A sqrt(2 dp / rho)``), and the price of a design is the
catalogue's price of the parts it adds, nothing for what the lab owns.
"""

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from designer.candidates import AHEAD, Design, Stage, build, enumerate_designs, owned_filters
from designer.catalogue import design_cost, load_catalogue
from linhydro.errors import LabError
from linhydro.lab import load_lab

GAL = 3.785411784e-3


@pytest.fixture(scope="module")
def rc():
    return load_lab("seed_rc_filter")


@pytest.fixture(scope="module")
def catalogue(tmp_path_factory):
    p = tmp_path_factory.mktemp("cat") / "parts.toml"
    p.write_text("\n".join(['[[accumulator]]\nvolume = "0.25 gal"\ncost = 300',
                            '[[orifice]]\ndiameter = "6 mm"\ncost = 70',
                            '[[orifice]]\ndiameter = "8 mm"\ncost = 60', ""]))
    return load_catalogue(p)


def _ahead(rc, d=0.006, v=0.25 * GAL):
    own = owned_filters(rc, ["lf2"])["lf2"]
    return Design("rc", {"lf2": (Stage(d, v), own)}, ahead=("lf2",))


def test_the_lab_owns_an_rc_filter_at_each_frame_and_the_baseline_none(rc):
    assert owned_filters(rc, ["lf1", "lf2"]) == {n: Stage(0.004, pytest.approx(0.5 * GAL)) for n in ("lf1", "lf2")}
    assert owned_filters(load_lab("seed_baseline"), ["lf1", "lf2"]) == {}   # accumulators, no orifice


def test_candidates_add_each_catalogue_stage_in_front_for_rc_only(rc):
    own = owned_filters(rc, ["lf2"])
    vols, dias = [0.25 * GAL, 0.5 * GAL], [0.006, 0.008]
    got = [d for d in enumerate_designs(["lf2"], ["rc"], vols, dias, filters=own) if d.ahead]
    assert sorted((d.stages["lf2"][0].diameter, d.stages["lf2"][0].volume) for d in got) == sorted(
        (d, v) for d in dias for v in vols)
    assert all(d.stages["lf2"][1] == own["lf2"] for d in got)                # the owned stage is the last
    assert all(d.label().endswith(f"{AHEAD})") for d in got)
    for method in ("close-coupled", "rc2"):                                   # rc adds one stage; rc2 its own
        assert not any(d.ahead for d in enumerate_designs(["lf2"], [method], vols, dias, filters=own))


def test_the_new_stage_goes_in_front_and_only_it_is_paid_for(rc, catalogue):
    lab = build(rc, _ahead(rc))
    # tap2 -> new 6 mm -> lf2_f1 (new 0.25 gal) -> the lab's own 4 mm -> lf2 (the lab's own 0.5 gal)
    ors = {o.name: (o.ports, o.diameter) for o in lab.orifices}
    assert ors["orifice_lf2_1"] == (("tap2", "lf2_f1"), pytest.approx(0.006))
    assert ors["orifice_lf2"] == (("lf2_f1", "lf2"), pytest.approx(0.004))
    assert ors["orifice_lf1"] == ({o.name: o.ports for o in rc.orifices}["orifice_lf1"], pytest.approx(0.004))
    accs = {a.name: (a.ports[0], a.volume) for a in lab.accumulators if a.side == "pressure"}
    assert accs["acc_lf2_1"] == ("lf2_f1", pytest.approx(0.25 * GAL))
    assert accs["acc_lf2"] == ("lf2", pytest.approx(0.5 * GAL))
    cost = design_cost(lab, rc, catalogue)
    assert cost["total"] == 70 + 300
    assert sorted(p["name"] for p in cost["parts"]) == ["acc_lf2_1", "orifice_lf2_1"]
    assert {"acc_lf2", "orifice_lf2", "acc_lf1", "orifice_lf1"} <= {p["name"] for p in cost["kept"]}
    assert cost["removed"] == []


def test_it_is_the_seeds_second_order_filter(rc):
    from linhydro.filters import analyse_filter, find_filters
    from linhydro.network import Network

    lab = build(rc, _ahead(rc))
    flt = next(f for f in find_filters(lab) if f.loadframe == "lf2")
    r = analyse_filter(Network(lab), flt, lab.ripple_frequency())
    assert r["kind"] == "2-stage RC" and [s["node"] for s in r["stages"]] == ["lf2_f1", "lf2"]
    s1, s2 = r["stages"]
    rho, cd = lab.fluid.density, 0.6
    for s in (s1, s2):                 # linearised orifice: dp = rho q^2 / (2 Cd^2 A^2), R = rho q / (Cd^2 A^2)
        area = math.pi * s["orifice_diameter"] ** 2 / 4
        assert s["resistance"] == pytest.approx(rho * s["operating_flow"] / (cd * area) ** 2, rel=1e-6)
    R1, C1, R2, C2 = s1["resistance"], s1["capacitance_gas"], s2["resistance"], s2["capacitance_gas"]
    iso = r["isolated_gas"]
    assert iso["seed_eq_3_2_6_hz"] == pytest.approx(1 / (2 * math.pi * math.sqrt(R1 * R2 * C1 * C2)), rel=1e-9)
    f = np.logspace(-2, 2, 200001)
    s = 2j * math.pi * f
    h = np.abs(1 / (1 + s * (R1 * C1 + R1 * C2 + R2 * C2) + s * s * R1 * R2 * C1 * C2))
    f3 = f[np.argmin(np.abs(h - 1 / math.sqrt(2)))]
    assert iso["cutoff_3db_hz"] == pytest.approx(f3, rel=1e-4)              # the grid's spacing, 5e-5
    assert iso["rolloff_db_per_decade"] == pytest.approx(-40, abs=0.5)        # 2nd order


def test_a_frame_without_that_filter_is_refused(rc):
    d = Design("rc", {"lf2": (Stage(0.006, 0.25 * GAL), Stage(0.008, 0.5 * GAL))}, ahead=("lf2",))
    with pytest.raises(LabError, match="no RC filter"):
        build(rc, d)


def test_the_low_rank_screen_leaves_it_to_the_full_solve(rc, catalogue):
    from designer.lowrank_screen import screen_designs
    from designer.targets import parse_target
    from linhydro.network import choose_segments

    t = parse_target("lf2 error < 0.2 %", rc)
    plain = Design("rc", {"lf2": (Stage(0.006, 0.25 * GAL),)})
    got = screen_designs(rc, [_ahead(rc), plain], t, catalogue, choose_segments(rc))
    assert got[0] is None and got[1] is not None


def test_design_confirms_a_second_stage_at_its_new_parts_price(rc, tmp_path):
    from designer.output import result_text
    from designer.search import search
    from designer.targets import parse_target

    # one orifice, one accumulator: three candidates (8 mm + 0.25 gal instead of the lab's stage,
    # 8 mm in front of the lab's 0.5 gal, and 8 mm + 0.25 gal in front of the lab's filter)
    p = tmp_path / "parts.toml"
    p.write_text('[[accumulator]]\nvolume = "0.25 gal"\ncost = 300\n[[orifice]]\ndiameter = "8 mm"\ncost = 60\n')
    catalogue = load_catalogue(p)

    with ThreadPoolExecutor(1) as ex:          # in this process: no pool of fresh interpreters to start
        res = search(rc, parse_target("lf2 error < 0.2 %", rc), catalogue, methods=("rc",), loadframes=["lf2"],
                     max_confirm=6, executor=ex)
    assert res.base.nonlinear["max_abs_error_percent"] > 0.2                 # the lab as it stands fails
    ahead = [e for e in res.confirmed if e.design.ahead]
    assert ahead, [e.design.label() for e in res.confirmed]
    for e in ahead:
        new = e.design.stages["lf2"][0]
        assert e.cost == catalogue.price("orifice", new.diameter) + catalogue.price("accumulator", new.volume)
        assert {"acc_lf2", "orifice_lf2"} <= {p["name"] for p in e.parts["kept"]} and not e.parts["removed"]
    text = result_text(res)
    assert f"lf2: 8 mm + 0.25 gal {AHEAD}" in text
    assert {e.design.label() for e in ahead} == {f"rc (lf2: 8 mm + 0.25 gal {AHEAD})"}
