"""The ``sweep`` command kind: a sine sweep (chirp), linear or logarithmic, then held.

Independent references:

* the phase is ``scipy.signal.chirp``'s (``phi=-90`` turns its cosine into our sine), both laws;
* the mean |dr/dt| over the sweep (the linear valve's operating point) has the closed form
  ``(A/T) int_0^Phi |cos u| du``; it is checked against a fine numerical derivative of the
  position, and against ``4 A f_mean`` (a sine's ``(2/pi) omega X``) for many cycles;
* the compiled kernel's command is the class's closed form: the ``frameA.command`` trace of a
  check on ``tests/labs/sweep_lab.toml`` (the datasheet two-frame lab with its disturber
  sweeping 2-10 Hz) is compared with ``scipy.signal.chirp`` sample by sample.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import chirp

from linhydro.commands import Profile, Sweep, command_from_table
from linhydro.errors import LabError

LAB = Path(__file__).parent / "labs" / "sweep_lab.toml"
SCIPY_LAW = {"linear": "linear", "log": "logarithmic"}


def run(*args):
    return subprocess.run([sys.executable, "-m", "linhydro.cli", *args], capture_output=True, text=True, timeout=900)


def _chirp(sw, t):
    """r(t) from scipy: offset before the start, the chirp, its last value held after the end."""
    tau = np.clip(np.asarray(t) - sw.start, 0.0, sw.duration)
    return sw.offset + sw.amplitude * chirp(tau, sw.start_frequency, sw.duration, sw.end_frequency,
                                            method=SCIPY_LAW[sw.law], phi=-90)


@pytest.mark.parametrize("law", ["linear", "log"])
@pytest.mark.parametrize("f0, f1", [(2.0, 10.0), (30.0, 1.5)])
def test_the_sweep_is_scipys_chirp_then_held(law, f0, f1):
    sw = Sweep(0.004, f0, f1, 2.0, offset=0.001, start=0.5, law=law)
    t = np.linspace(0.0, 3.5, 7001)
    # double-precision phase of up to 2 pi * 30 Hz * 2 s = 377 rad: sin to ~1e-13 of the amplitude
    assert np.abs(sw.position(t) - _chirp(sw, t)).max() < 1e-12
    assert sw.position(np.array([0.0, 0.49]))[0] == pytest.approx(0.001, abs=1e-15)     # before: the offset
    end = sw.offset + sw.amplitude * math.sin(sw.total_phase())
    assert np.allclose(sw.position(np.array([2.5, 3.0, 10.0])), end, atol=1e-15)         # after: held
    # the instantaneous frequency is the phase's derivative / 2 pi
    tau = np.linspace(0.1, 1.9, 7)
    h = 1e-6
    num = (sw.phase(tau + h) - sw.phase(tau - h)) / (2 * h) / (2 * math.pi)
    assert np.allclose(num, sw.frequency_at(tau), rtol=1e-6)
    assert sw.frequency_at(np.array([0.0, 2.0])) == pytest.approx([f0, f1], rel=1e-12)


@pytest.mark.parametrize("law", ["linear", "log"])
def test_its_samples_are_the_closed_form_with_every_peak(law):
    sw = Sweep(0.003, 1.0, 8.0, 1.5, offset=-0.002, start=0.2, law=law)
    assert isinstance(sw, Profile)                           # checked and designed for as a profile
    assert np.all(np.diff(sw.time) > 0)
    assert sw.time[0] == pytest.approx(0.2) and sw.time[-1] == pytest.approx(1.7, abs=1e-12)
    assert np.abs(sw.values - _chirp(sw, sw.time)).max() < 1e-12
    # uniform in phase with pi/2 on the grid: the crests are samples, so a profile's half range is A
    assert 0.5 * (sw.values.max() - sw.values.min()) == pytest.approx(0.003, rel=1e-12)
    assert sw.reach() == pytest.approx(0.005, rel=1e-12)
    assert sw.flow_harmonics(1e-3) == []                      # no single harmonic


@pytest.mark.parametrize("law, f0, f1, T", [("linear", 2.0, 10.0, 1.5), ("log", 1.0, 20.0, 2.0),
                                            ("linear", 0.0, 0.3, 1.0), ("log", 5.0, 0.5, 3.0)])
def test_mean_abs_velocity_is_the_closed_form(law, f0, f1, T):
    sw = Sweep(0.002, f0, f1, T, start=0.1, law=law)
    t = np.linspace(0.1, 0.1 + T, 400001)
    numeric = np.sum(np.abs(np.diff(sw.position(t)))) / T
    # the sum of |increments| on 4e5 steps misses each turn by O((dt f)^2) of A
    assert sw.mean_abs_velocity() == pytest.approx(numeric, rel=1e-6)


def test_mean_abs_velocity_of_many_cycles_is_a_sines():
    # (2/pi) A * Phi / T = 4 A f_mean, f_mean = (f0 + f1)/2 (linear), (f1 - f0)/ln(f1/f0) (log)
    a, f0, f1, T = 0.001, 5.0, 50.0, 10.0
    lin, log = Sweep(a, f0, f1, T), Sweep(a, f0, f1, T, law="log")
    # the remainder term is at most 2 A / T out of ~4 A f_mean T / T: < 1/(2 f_mean T) relative
    assert lin.mean_abs_velocity() == pytest.approx(4 * a * (f0 + f1) / 2, rel=1 / (2 * 27.5 * T))
    assert log.mean_abs_velocity() == pytest.approx(4 * a * (f1 - f0) / math.log(f1 / f0),
                                                    rel=1 / (2 * 19.5 * T))


def test_the_lab_file_table_in_its_units():
    sw = command_from_table({"kind": "sweep", "amplitude": "0.5 in", "start_frequency": "2 Hz",
                             "end_frequency": "10 Hz", "rate": "2 Hz/s", "offset": "1 mm", "start": "300 ms"},
                            "loadframe.x.command")
    assert sw == Sweep(0.0127, 2.0, 10.0, 4.0, offset=0.001, start=0.3, law="linear")
    log = command_from_table({"kind": "sweep", "amplitude": "2 mm", "start_frequency": "1 Hz",
                              "end_frequency": "0.1 kHz", "duration": "5 s", "law": "log"}, "x")
    assert (log.law, log.end_frequency, log.duration) == ("log", 100.0, 5.0)


@pytest.mark.parametrize("extra, field, words", [
    ({"duration": "2 s", "law": "cubic"}, "x.law", '"linear" or "log"'),
    ({}, "x.duration", "missing"),
    ({"duration": "2 s", "rate": "1 Hz/s"}, "x.duration", "both duration and rate"),
    ({"rate": "1 Hz/s", "law": "log"}, "x.rate", "no rate in Hz/s"),
    ({"rate": "-1 Hz/s"}, "x.rate", "sign of end_frequency - start_frequency"),
    ({"rate": "2 Hz"}, "x.rate", "Hz/s"),
    ({"duration": "2 s", "law": "log", "start_frequency": "0 Hz"}, "x.start_frequency", "both frequencies must be > 0"),
    ({"duration": "0 s"}, "x.duration", "> 0"),
    ({"duration": "2 s", "sped": "1"}, "x.sped", "unknown key"),
])
def test_bad_sweeps_are_refused_in_one_sentence(extra, field, words):
    table = {"kind": "sweep", "amplitude": "1 mm", "start_frequency": "2 Hz", "end_frequency": "10 Hz", **extra}
    with pytest.raises(LabError, match=words) as e:
        command_from_table(table, "x")
    assert str(e.value).startswith(field)


@pytest.fixture(scope="module")
def checked(tmp_path_factory):
    traces = tmp_path_factory.mktemp("sweep") / "run.csv"
    r = run("check", str(LAB), "--json", "--traces", str(traces))
    assert r.returncode in (0, 1), r.stderr
    return json.loads(r.stdout), traces


def test_check_runs_on_a_lab_whose_disturber_sweeps(checked):
    import pandas as pd

    from linhydro.lab import load_lab

    rep, traces = checked
    assert rep["method"] == "reference run" and rep["disturbed"] == "frameB"
    assert rep["frames"]["frameB"]["disturbers"] == ["frameA"]           # the sweep disturbs the sine
    a = rep["frames"]["frameA"]
    assert a["kind"] == "profile" and a["command"].startswith("linear sweep 2-10 Hz")
    assert a["ripple_amplitude"] is None                                 # no single harmonic to lock in on
    assert rep["t_end"] == pytest.approx(0.5 + 1.5 + 0.5)                # the sweep's end + 0.5 s, as a profile
    df = pd.read_csv(traces)
    t = df["time [s]"].to_numpy()
    sw = load_lab(LAB).loadframe("frameA").command
    # the compiled kernel's command is scipy's chirp (ramp-free: the table holds f0, f1 and the times)
    assert np.abs(df["frameA.command [m]"].to_numpy() - _chirp(sw, t)).max() < 1e-12
    # the supply drawn while sweeping dips the pressure at the frame: the disturbance is there
    assert a["supply_excursion"]["max_deviation_from_undisturbed"] > 0.0


def test_design_runs_on_the_swept_lab_and_agrees_with_check(checked, tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from designer.catalogue import load_catalogue
    from designer.search import search
    from designer.targets import parse_target
    from linhydro.lab import load_lab

    rep, _ = checked
    cat = tmp_path / "parts.toml"
    cat.write_text('[[accumulator]]\nvolume = "1 L"\ncost = 300\n[[orifice]]\ndiameter = "8 mm"\ncost = 60\n')
    lab = load_lab(LAB)
    with ThreadPoolExecutor(1) as ex:          # in this process: no pool of fresh interpreters to start
        res = search(lab, parse_target("frameB error < 0.1 %", lab), load_catalogue(cat), methods=("rc",),
                     loadframes=["frameB"], max_confirm=1, executor=ex)
    # the design's base is the check's own figure for the judged frame, with the same command
    assert res.base.nonlinear["max_abs_error_percent"] == pytest.approx(
        rep["frames"]["frameB"]["max_abs_error_percent"], rel=1e-9)
    assert res.base.nonlinear["frames"]["frameA"]["command"].startswith("linear sweep")
    assert len(res.confirmed) == 1, res.notes
    assert res.confirmed[0].nonlinear["frames"]["frameA"]["kind"] == "profile"


def test_a_sweeping_frame_is_judged_by_its_error_only():
    from designer.targets import judgeable, parse_target
    from linhydro.lab import load_lab

    lab = load_lab(LAB)
    assert judgeable(parse_target("frameA error < 1 %", lab), lab, reference=True).loadframe == "frameA"
    with pytest.raises(LabError, match="frameA' runs a sweep, which has no ripple frequency"):
        judgeable(parse_target("frameA ripple < 10 psi", lab), lab, reference=True)


def test_a_sweep_faster_than_the_valve_is_warned_of():
    from dataclasses import replace

    from linhydro.lab import load_lab
    from nonlinear.check import valve_warnings

    lab = load_lab(LAB)
    lf = lab.loadframe("frameA")
    # fully open at the set pressure: Q_rated sqrt((p_s - p_t) / dp_rated) = 15 gpm * sqrt(3) = 26 gpm;
    # 2 mm at 50 Hz needs A w X = 5.9 in^2 * 2 pi 50 Hz * 2 mm = 38 gpm, at 30 Hz 23 gpm
    have = lf.valve_rated_flow * math.sqrt((lab.pump.set_pressure - lab.tank_pressure) / lf.valve_rated_pressure_drop)
    for f1, warned in ((50.0, True), (30.0, False)):
        sw = replace(lf.command, end_frequency=f1)
        need = lf.piston_area * 2 * math.pi * f1 * sw.amplitude
        assert (need > have) == warned
        got = valve_warnings(lab.replace(loadframes=(replace(lf, command=sw), lab.loadframe("frameB"))))
        assert bool(got) == warned and all("linear sweep 2-50 Hz" in w for w in got)


def test_the_report_of_a_swept_lab_says_where_its_measures_are():
    # the report's time traces and tables read the seed's pre-step window; a swept lab (as any
    # reference-run lab) has none: it raised a KeyError in the "At a glance" section before.  Now the
    # case carries no check but a sentence, as a linear-only report's does (whose sections
    # tests/test_fixed_pump_report.py builds)
    from linhydro.lab import load_lab
    from reports.cases import prepare_cases

    (case,) = prepare_cases(load_lab(LAB), [], run_nonlinear=True)
    assert case.check is None and case.sim is None
    assert "held still" in case.check_error and "linhydro check" in case.check_error
