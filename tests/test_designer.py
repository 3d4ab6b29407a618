"""Designer: targets, candidate topology, the search end to end (linear screen, nonlinear confirm)."""

import json
import subprocess
import sys

import pytest

from designer.candidates import Design, Stage, build
from designer.catalogue import load_catalogue
from designer.search import pareto, search
from designer.targets import parse_target
from linhydro.errors import LabError
from linhydro.lab import load_lab
from nonlinear.check import run_check

GAL = 3.785411784e-3


@pytest.fixture(scope="module")
def base():
    return load_lab("seed_baseline")


@pytest.fixture(scope="module")
def small_catalogue(tmp_path_factory):
    p = tmp_path_factory.mktemp("cat") / "parts.toml"
    p.write_text("\n".join([
        '[[accumulator]]\nvolume = "0.25 gal"\ncost = 300',
        '[[accumulator]]\nvolume = "0.5 gal"\ncost = 1100',
        '[[orifice]]\ndiameter = "4 mm"\ncost = 100',
        '[[orifice]]\ndiameter = "8 mm"\ncost = 60', ""]))
    return load_catalogue(p)


def test_targets(base):
    t = parse_target("lf2 error < 1 %", base)
    assert (t.kind, t.loadframe, t.value) == ("error", "lf2", 1.0) and t.met(0.9) and not t.met(1.1)
    t = parse_target("lf2 ripple < 10 psi", base)
    assert t.value == pytest.approx(68947.57, rel=1e-6)
    t = parse_target("lf2 attenuation >= 20 dB at 20 Hz", base)
    assert (t.value, t.frequency) == (20.0, 20.0) and t.met(25.0)
    for bad, words in (("lf9 error < 1 %", "lf9"), ("lf2 error < 1 cats", "not a target"),
                       ("lf2 ripple < 10 gpm", "dimension")):
        with pytest.raises(LabError, match=words):
            parse_target(bad, base)


def test_a_filter_moves_the_hardline_onto_a_tap(base):
    lab = build(base, Design("rc2", {"lf1": (Stage(0.004, 0.25 * GAL), Stage(0.006, 0.5 * GAL))}))
    lines = {ln.name: ln.ports for ln in lab.lines}
    assert lines["hardline_1"] == ("wall", "lf1_tap")
    assert lines["hardline_2"] == ("lf1_tap", "lf2")          # LF2 still fed from the hardline
    assert [o.ports for o in lab.orifices] == [("lf1_tap", "lf1_f1"), ("lf1_f1", "lf1")]
    at_lf1 = [a for a in lab.accumulators if a.ports[0] in ("lf1", "lf1_f1")]
    assert sorted(round(a.volume / GAL, 6) for a in at_lf1) == [0.25, 0.5]   # baseline one replaced


def test_pareto():
    pts = [(1, 5), (2, 3), (3, 4), (4, 1), (5, 1)]
    assert pareto(pts, lambda p: p) == [(1, 5), (2, 3), (4, 1)]


@pytest.fixture(scope="module")
def result(base, small_catalogue):
    return search(base, parse_target("lf2 error < 1 %", base), small_catalogue, methods=("close-coupled", "rc"),
                  max_confirm=4)


def test_search_finds_the_cheapest_confirmed_design(result, small_catalogue):
    assert result.best is not None and result.best.meets
    assert result.best.nonlinear["max_abs_error_percent"] < 1.0
    assert not result.base.meets                              # the lab as it is fails (1.4 %)
    cheaper = [e for e in result.confirmed if e.cost < result.best.cost]
    assert all(not e.meets for e in cheaper)
    # the cost is the catalogue's: an orifice and an accumulator at each of the two loadframes
    parts = [(st.diameter, st.volume) for sts in result.best.design.stages.values() for st in sts]
    expect = sum(small_catalogue.price("orifice", d) if d else 0 for d, _ in parts) + sum(
        small_catalogue.price("accumulator", v) for _, v in parts)
    assert result.best.cost == pytest.approx(expect)
    # each confirmed design carries its filters' cutoffs: an RC stage's -3 dB is 1/(2 pi R C), with
    # R taken at the loadframe's mean flow (LF1, a step, has none: its orifice is nearly transparent)
    import math

    from linhydro.network import Network

    for e in result.confirmed:
        net = Network(e.lab)
        for f in e.linear["filters"]:
            assert f["kind"] in ("RC", "close-coupled") and f["loadframe"] in ("lf1", "lf2")
            if f["kind"] == "RC":
                node = e.lab.loadframe(f["loadframe"]).ports[0]
                o = next(o for o in e.lab.orifices if o.ports[1] == node)
                c = sum(a.capacitance(net.ctx) for a in e.lab.accumulators if a.ports[0] == node)
                fc = 1 / (2 * math.pi * o.resistance(net.ctx) * c)
                assert f["cutoff_3db_hz"] == pytest.approx(fc, rel=1e-6)
                assert f["rolloff_db_per_decade"] == pytest.approx(-20, abs=0.5)
    front = result.pareto_front()
    for a in front:
        for b in result.confirmed:
            assert not (b.cost < a.cost and b.nonlinear["max_abs_error_percent"]
                        < a.nonlinear["max_abs_error_percent"])


def test_design_file_round_trips(base, result, tmp_path):
    from designer.report import write_design

    out = write_design(base, result, tmp_path / "design.toml")
    lab = load_lab(out)
    rep, _ = run_check(lab)
    err = max(abs(rep["measures"]["tracking_error_min_percent"]), abs(rep["measures"]["tracking_error_max_percent"]))
    assert err == pytest.approx(result.best.nonlinear["max_abs_error_percent"], rel=1e-3)
    with pytest.raises(LabError, match="exists"):
        write_design(base, result, out)


def test_search_on_a_local_dask_cluster(base, small_catalogue):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        res = search(base, parse_target("lf2 ripple < 20 psi", base), small_catalogue, methods=("rc",),
                     max_confirm=2, executor=client.get_executor())
    assert len(res.confirmed) == 2 and all(e.nonlinear is not None for e in res.confirmed)


def test_design_cli(tmp_path):
    out = tmp_path / "d.toml"
    r = subprocess.run([sys.executable, "-m", "linhydro.cli", "design", "seed_baseline", "--target",
                        "lf2 error < 1 %", "--methods", "rc", "--confirm", "3", "--json", "-o", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["best"]["meets_target"] and out.is_file()
    r = subprocess.run([sys.executable, "-m", "linhydro.cli", "design", "seed_baseline", "--target",
                        "lf2 error < 1 %", "-o", str(out)], capture_output=True, text=True, timeout=900)
    assert r.returncode == 2 and "exists" in r.stderr and "Traceback" not in r.stderr


class _InterruptingExecutor:
    """Runs jobs inline; the user presses Ctrl-C while the n-th result is awaited."""

    def __init__(self, n):
        self.n, self.calls = n, 0

    def submit(self, fn, *args):
        executor = self

        class _Future:
            def result(self):
                executor.calls += 1
                if executor.calls == executor.n:
                    raise KeyboardInterrupt
                return fn(*args)

        return _Future()


def test_an_interrupted_search_keeps_what_it_found(base, small_catalogue):
    res = search(base, parse_target("lf2 error < 1 %", base), small_catalogue, methods=("close-coupled", "rc"),
                 max_confirm=2, executor=_InterruptingExecutor(3))
    assert res.interrupted and any("interrupted" in n for n in res.notes)
    assert len(res.screened) > 0            # the chunks screened before Ctrl-C are kept
    assert res.best is None and res.confirmed == []
