"""Data descriptions (.toml): rig files read as they come, each source on its own time base, bad
descriptions and bad data named by file, key, column or row."""

import numpy as np
import pytest

from linhydro.errors import LabError
from linhydro.lab import load_lab
from nonlinear.calibration.data import read_measurements

LAB = load_lab("seed_baseline")          # nodes hpu, wall, lf1, lf2; loadframes lf1, lf2; lines, no orifice
LPM = 1e-3 / 60                           # 1 l/min in m^3/s

N_WIDE, RATE_WIDE = 300, 100.0            # the wide file: 100 Hz, 3 s
N_ROWS, RATE_ROWS = 60, 20.0              # the row file: 20 Hz, 3 s


def _ps1(k):
    return 150.0 + 0.01 * k


def _wide(n=N_WIDE, edit=None, tcol="t_s", tscale=1.0):
    """A wide rig file: a time column in s, two pressure columns in bar (two cycles), a command in mm.

    Sample k is on line k + 3; ``edit`` maps k to a replacement line (None drops it).
    """
    lines = ["# a rig file: comments first", f"{tcol},PS1_bar_c7,PS1_bar_c8,CMD_mm_c7"]
    for k in range(n):
        line = f"{k / RATE_WIDE * tscale:.6g},{_ps1(k):.2f},{_ps1(k) + 1:.2f},{0.5 * np.sin(k / 10):.6f}  # inline"
        line = (edit or {}).get(k, line)
        if line is not None:
            lines.append(line)
    return "\n".join(lines) + "\n"


def _rows(n=N_ROWS):
    """A row file: one row per (cycle, sensor), samples v0.. in l/min."""
    head = "cycle,sensor,valve_pct," + ",".join(f"v{k}" for k in range(n))
    body = [f"{c},{s},100," + ",".join(f"{base + 0.1 * k:g}" for k in range(n))
            for c, s, base in ((7, "FS1", 8.0), (7, "FS2", 10.0), (8, "FS1", 9.0), (8, "FS2", 11.0))]
    return "# flows\n" + "\n".join([head, *body]) + "\n"


WIDE_SOURCE = '''
[[data.source]]
file = "wide.csv"
time = { column = "t_s", unit = "s" }
[data.source.signals]
"hpu.pressure" = { column = "PS1_bar_c7", unit = "bar" }
"lf2.pressure" = { column = "PS1_bar_c8", unit = "bar" }
'''

ROWS_SOURCE = '''
[[data.source]]
file = "rows.csv"
layout = "rows"
samples = "v"
rate = "20 Hz"
[data.source.signals]
"lf1.flow" = { select = { cycle = 7, sensor = "FS1" }, unit = "l/min" }
'''


def _setup(tmp_path, desc, wide=None, rows=None):
    (tmp_path / "wide.csv").write_text(_wide() if wide is None else wide)
    (tmp_path / "rows.csv").write_text(_rows() if rows is None else rows)
    p = tmp_path / "data.toml"
    p.write_text(desc)
    return p


def test_both_layouts_become_si_on_their_own_time_bases(tmp_path):
    desc = '[data]\ndescription = "two cycles"\n' + WIDE_SOURCE + ROWS_SOURCE
    m = read_measurements(_setup(tmp_path, desc), LAB)
    k = np.arange(N_WIDE)
    assert np.array_equal(m.t, np.round(k / RATE_WIDE, 2))
    assert np.array_equal(m.signals["hpu.pressure"], np.round(_ps1(k), 2) * 1e5)       # bar -> Pa, exactly
    assert np.array_equal(m.signals["lf2.pressure"], np.round(_ps1(k) + 1, 2) * 1e5)
    # the 20 Hz flow keeps its own time base beside the 100 Hz pressures; nothing is resampled
    assert set(m.times) == {"lf1.flow"}
    assert m.time_of("hpu.pressure") is m.t
    assert np.array_equal(m.time_of("lf1.flow"), np.arange(N_ROWS) / RATE_ROWS)
    assert m.signals["lf1.flow"] == pytest.approx((8.0 + 0.1 * np.arange(N_ROWS)) * LPM, rel=1e-12)
    assert "two cycles" in m.source and "wide.csv" in m.source and "rows.csv" in m.source
    assert "cropped" not in m.source


def test_a_source_on_the_main_time_base_is_not_given_a_time_base_of_its_own(tmp_path):
    # rows at 100 Hz from 0 s: the same times as the wide file's, so the flow sits on m.t
    rows_100 = ROWS_SOURCE.replace('"20 Hz"', '"100 Hz"').replace('cycle = 7, sensor = "FS1"',
                                                                    'cycle = 8, sensor = "FS2"')
    m = read_measurements(_setup(tmp_path, WIDE_SOURCE + rows_100, rows=_rows(N_WIDE)), LAB)
    assert m.times == {}
    assert m.signals["lf1.flow"] == pytest.approx((11.0 + 0.1 * np.arange(N_WIDE)) * LPM, rel=1e-12)


def test_start_time_and_a_time_unit(tmp_path):
    desc = (WIDE_SOURCE.replace('column = "t_s", unit = "s"', 'column = "t_ms", unit = "ms"')
            + ROWS_SOURCE.replace('rate = "20 Hz"', 'rate = "20 Hz"\nstart_time = "0.5 s"'))
    m = read_measurements(_setup(tmp_path, desc, wide=_wide(tcol="t_ms", tscale=1000.0)), LAB)
    assert m.t[1] == pytest.approx(0.01) and m.t[-1] == pytest.approx(2.99)
    assert m.time_of("lf1.flow")[0] == 0.5 and m.time_of("lf1.flow")[-1] == pytest.approx(0.5 + 59 / 20)


def test_crop_window_applies_to_every_source_and_is_stated(tmp_path):
    desc = '[data]\nstart = "0.5 s"\nstop = "2 s"\n' + WIDE_SOURCE + ROWS_SOURCE
    m = read_measurements(_setup(tmp_path, desc), LAB)
    assert m.t[0] == pytest.approx(0.5) and m.t[-1] == pytest.approx(2.0) and m.t.size == 151
    assert m.signals["hpu.pressure"][0] == pytest.approx(_ps1(50) * 1e5)
    tf = m.time_of("lf1.flow")
    assert tf[0] == 0.5 and tf[-1] == 2.0 and tf.size == 31
    assert m.signals["lf1.flow"][0] == pytest.approx((8.0 + 0.1 * 10) * LPM)
    assert "cropped to 0.5 s .. 2 s" in m.source
    # a gap or a NaN outside the window does not matter: it is cropped away, explicitly
    wide = _wide(edit={250: None, 280: "2.80,nan,1,1"})
    assert read_measurements(_setup(tmp_path, desc, wide=wide), LAB).t.size == 151


def test_flow_through_a_two_port_component_is_a_signal(tmp_path):
    rc = load_lab("seed_rc_filter")                        # orifices orifice_lf1, orifice_lf2
    desc = WIDE_SOURCE + ROWS_SOURCE.replace('"lf1.flow"', '"orifice_lf1.flow"')
    m = read_measurements(_setup(tmp_path, desc), rc)
    assert "orifice_lf1.flow" in m.times
    assert "pump_hose.flow" in read_measurements(_setup(tmp_path, WIDE_SOURCE + ROWS_SOURCE.replace(
        '"lf1.flow"', '"pump_hose.flow"')), LAB).signals    # a line has two ports too
    with pytest.raises(LabError, match="'orifice_lf1' is a two-port component; only its flow"):
        read_measurements(_setup(tmp_path, WIDE_SOURCE.replace('"lf2.pressure"', '"orifice_lf1.pressure"')), rc)
    with pytest.raises(LabError, match="no point 'orifice_lf1'"):           # seed_baseline has no orifice
        read_measurements(_setup(tmp_path, desc), LAB)


def _bad(old, new, text=None):
    return (text or WIDE_SOURCE + ROWS_SOURCE).replace(old, new, 1)


CASES = [
    # the description itself
    (_bad('file = "wide.csv"', 'file = "wide2.csv"'), None, None,
     r"data\.source\[1\]\.file.*wide2\.csv.*does not exist"),
    (_bad('unit = "bar" }', 'unti = "bar" }'), None, None, r"signals\.'hpu\.pressure'.*unknown key 'unti'.*did you "
                                                           r"mean 'unit'"),
    ('[data]\nstopp = "1 s"\n' + WIDE_SOURCE, None, None,
     r"data: unknown key 'stopp' in \[data\] \(did you mean 'stop'"),
    (_bad('samples = "v"', 'sample = "v"'), None, None, r"source\[2\]: unknown key 'sample'.*did you mean 'samples'"),
    (_bad('layout = "rows"', 'layout = "row"'), None, None, r"'row' is not a layout \(did you mean 'rows'"),
    (_bad('layout = "rows"', 'layout = "columns"'), None, None, r"source\[2\]: unknown key 'samples' in a columns"),
    (_bad(', unit = "bar" }', " }"), None, None, r"'hpu\.pressure'.*'unit' is missing.*no unit is ever assumed"),
    (_bad('rate = "20 Hz"', 'rate = 20'), None, None, r"source\[2\]\.rate.*bare number 20; give a unit"),
    (_bad('rate = "20 Hz"', 'rate = "20 s"'), None, None, r"source\[2\]\.rate.*dimension"),
    (_bad('rate = "20 Hz"\n', ''), None, None, r"source\[2\]: the key 'rate' is missing"),
    (_bad('time = { column = "t_s", unit = "s" }\n', ''), None, None, r"source\[1\]: the key 'time' is missing"),
    ('[data]\nstart = "2 s"\nstop = "1 s"\n' + WIDE_SOURCE, None, None, r"data\.stop.*'2 s' \.\. '1 s' is empty"),
    ('[data]\n', None, None, r"has no \[\[data\.source\]\]"),
    ('[data\n', None, None, "not a valid TOML data description"),
    (WIDE_SOURCE + WIDE_SOURCE.replace('"lf2.pressure"', '"lf1.pressure"'), None, None,
     r"source\[2\]\.signals\.'hpu\.pressure'.*already read from 'wide\.csv', column 'PS1_bar_c7'"),
    # columns that are not there
    (_bad('column = "PS1_bar_c7"', 'column = "PS1_bar_c9"'), None, None,
     r"signals\.'hpu\.pressure'\.column.*'wide\.csv' has no column 'PS1_bar_c9'; close matches: 'PS1_bar_c8', "
     r"'PS1_bar_c7'"),
    (_bad('column = "t_s"', 'column = "time"'), None, None, r"time\.column.*no column 'time'"),
    (_bad('cycle = 7', 'cycel = 7'), None, None, r"no label column 'cycel' \(did you mean 'cycle'"),
    (None, None, _rows().replace(",v3,", ",v3x,"), r"source\[2\]\.samples.*up to v59 but no v3"),
    (None, _wide().replace("PS1_bar_c8", "PS1_bar_c7"), None, r"2 columns named 'PS1_bar_c7'"),
    # select
    (_bad('cycle = 7', 'cycle = 9'), None, None,
     r"select.*no row of 'rows\.csv' has cycle = 9 and sensor = 'FS1'; of its 4 rows, cycle has 7, 8; sensor has "
     r"FS1, FS2"),
    (_bad('select = { cycle = 7, sensor = "FS1" }', 'select = { sensor = "FS1" }'), None, None,
     r"2 rows of 'rows\.csv' have sensor = 'FS1' \(lines 3, 5\); select must match one row -- add one of cycle"),
    (_bad('cycle = 7', 'cycle = true'), None, None, r"select\.cycle.*got True; expected a number or text"),
    # units, names, values, time
    (_bad('unit = "l/min"', 'unit = "bar"'), None, None, r"'lf1\.flow'.*line 3 \(cycle = 7 and sensor = 'FS1'\)"
                                                         r".*the unit 'bar' does not fit a flow.*dimension"),
    (_bad('"hpu.pressure"', '"lf9.pressure"'), None, None, r"'lf9\.pressure'.*the lab has no point 'lf9'"),
    (_bad('"hpu.pressure"', '"hpu.position"'), None, None, "only a loadframe has a position"),
    (None, _wide(edit={10: "0.1,,1,1"}), None,
     r"'hpu\.pressure' \('wide\.csv', column 'PS1_bar_c7'\).*line 13 is empty or NaN; expected a finite number"),
    (None, _wide(edit={10: "0.1,abc,1,1"}), None, r"'wide\.csv', line 13, column 'PS1_bar_c7': 'abc' "
                                                                 r"is not a number"),
    (None, None, _rows().replace("7,FS1,100,8,8.1,", "7,FS1,100,8,nan,"),
     r"'lf1\.flow' \('rows\.csv', line 3 \(cycle = 7 and sensor = 'FS1'\)\).*column v1 is empty or NaN"),
    (None, _wide(edit={10: "0.05,1,1,1"}), None, r"'wide\.csv', column 't_s'.*must increase; it does not at line 13"),
    (None, _wide(edit={10: "0.2,1,1,1"}), None, r"it does not at line 14 \(0\.2 s then 0\.11 s\)"),
    (None, _wide(edit={10: None}), None, r"'wide\.csv', column 't_s'.*a gap of 0\.02 s after line 12 \(t = 0\.09 s\)"),
    (None, _wide(edit={10: "nan,1,1,1"}), None,
     r"'wide\.csv', column 't_s'.*line 13 is empty or NaN; expected a finite time"),
    (None, _wide(10), None, r"'wide\.csv', column 't_s'.*has 10 samples; at least 20"),
    (None, _wide(edit={10: "0.1,1,1,1,1"}), None, r"'wide\.csv', line 13: 5 values, but the header \(line 2\)"
                                                         r" has 4 columns"),
    ('[data]\nstart = "2.85 s"\n' + WIDE_SOURCE + ROWS_SOURCE, None, None,
     r"source\[1\]: 'wide\.csv' has 15 samples in the window 2\.85 s \.\. the end \(its time runs from 0 s to "
     r"2\.99 s\)"),
    ('[data]\nstart = "2.3 s"\n' + WIDE_SOURCE + ROWS_SOURCE, None, None,
     r"source\[2\]: 'rows\.csv' has 14 samples in the window 2\.3 s .. the end"),
]


@pytest.mark.parametrize("desc, wide, rows, words", CASES, ids=[c[3][:50] for c in CASES])
def test_bad_descriptions_and_data_are_named(tmp_path, desc, wide, rows, words):
    p = _setup(tmp_path, WIDE_SOURCE + ROWS_SOURCE if desc is None else desc, wide, rows)
    with pytest.raises(LabError, match=words) as err:
        read_measurements(p, LAB)
    assert str(p) in str(err.value)                     # every message names the description file


def test_a_missing_description_is_named(tmp_path):
    with pytest.raises(LabError, match="data file .*nope.toml.* does not exist"):
        read_measurements(tmp_path / "nope.toml", LAB)


# ---- consumers: each signal compared on its own time base -----------------------------------------

def _own_bases(meas, step, *names):
    """``meas`` with ``names`` moved onto time bases of their own (every ``step``-th sample)."""
    from nonlinear.calibration.data import Measurements

    sig = dict(meas.signals)
    for n in names:
        sig[n] = meas.signals[n][::step]
    return Measurements(meas.t, sig, meas.source, {n: meas.t[::step] for n in names})


def test_simulate_like_samples_each_signal_at_its_own_times_to_the_latest():
    from nonlinear.calibration.data import Measurements
    from nonlinear.calibration.fit import FIT_ATOL_SCALE, FIT_RTOL, simulate_like
    from nonlinear.model import simulate

    t_main = np.arange(0, 0.5, 1 / 500)
    t_flow = np.arange(0, 1.0, 1 / 50)           # runs past the main base: the simulation must reach it
    meas = Measurements(t_main, {"lf2.pressure": np.zeros(t_main.size), "lf1.flow": np.zeros(t_flow.size)}, "test",
                        {"lf1.flow": t_flow})
    out = simulate_like(LAB, meas)
    assert out["lf2.pressure"].shape == t_main.shape and out["lf1.flow"].shape == t_flow.shape
    # the same integration as simulate_like's (its tolerance, its end): only the sampling differs
    sim = simulate(LAB, float(t_flow[-1]), sample_rate=500.0, rtol=FIT_RTOL, atol_scale=FIT_ATOL_SCALE)
    assert out["lf1.flow"] == pytest.approx(np.interp(t_flow, sim.t, sim.signals["lf1.flow"]), rel=1e-6, abs=1e-12)
    late = Measurements(t_main, {"lf2.pressure": np.zeros(t_main.size)}, "test", {"lf2.pressure": t_main - 0.1})
    with pytest.raises(LabError, match=r"'lf2\.pressure' starts at t = -0\.1 s"):
        simulate_like(LAB, late)


def test_a_command_on_a_time_base_of_its_own_does_not_drive():
    from nonlinear.calibration.data import Measurements
    from nonlinear.calibration.fit import driven_by

    t = np.arange(0, 1, 1 / 100)
    off_base = Measurements(t, {"lf2.command": np.zeros(t.size // 2)}, "test", {"lf2.command": t[::2]})
    assert driven_by(LAB, off_base).loadframe("lf2").command == LAB.loadframe("lf2").command
    on_base = Measurements(t, {"lf2.command": np.zeros(t.size)}, "test")
    assert driven_by(LAB, on_base).loadframe("lf2").command != LAB.loadframe("lf2").command


def test_residual_report_puts_inputs_on_the_signals_time_base():
    from nonlinear.calibration.residuals import residual_report

    rng = np.random.default_rng(3)
    t_in = np.arange(0, 4, 1 / 200)
    u = np.sin(2 * np.pi * 1.3 * t_in)
    t_sig = np.arange(0, 4, 1 / 20)
    y = 0.5 * np.interp(t_sig - 0.25, t_in, u) + 0.01 * rng.standard_normal(t_sig.size)   # e lags u by 0.25 s
    rep = residual_report(t_sig, y, np.zeros(t_sig.size), {"lf2.command": u}, inputs_t=t_in)
    xc = rep["cross_correlation"]["lf2.command"]
    assert xc["max_abs_correlation"] > 0.9 and xc["lag_s"] == pytest.approx(0.25, abs=0.051)
    assert "notes" not in rep
    skipped = residual_report(t_sig, y, np.zeros(t_sig.size), {"lf2.command": u})      # no time base: named, skipped
    assert skipped["cross_correlation"] == {} and "no time base given" in skipped["notes"][0]
    apart = residual_report(t_sig, y, np.zeros(t_sig.size), {"lf2.command": u}, inputs_t=t_in + 10)
    assert apart["cross_correlation"] == {} and "does not overlap" in apart["notes"][0]


def test_fit_with_signals_on_time_bases_of_their_own():
    # the planted precharge of test_calibrate, with LF2's pressure (and LF1's command) sampled at
    # 100 Hz beside the 500 Hz rest: still recovered, the reports on the pressure's own 100 Hz
    # base, and the off-base command named as not driving
    from nonlinear.calibration.fit import fit, parse_fit_spec, simulate_like
    from nonlinear.calibration.residuals import fit_metrics
    from nonlinear.calibration.synth import synthesize

    path, true = "accumulator.acc_lf2.precharge", 1400 * 6894.757
    names = ["hpu.pressure", "lf2.pressure", "lf2.command", "lf1.command"]
    meas = _own_bases(synthesize(LAB, {path: true}, names, 2.0), 5, "lf2.pressure", "lf1.command")
    res = fit(LAB, meas, [parse_fit_spec(path, LAB)])
    assert res.params[path]["value"] == pytest.approx(true, rel=0.02)
    assert res.params[path]["ci95"][0] < true < res.params[path]["ci95"][1]
    after = res.after["lf2.pressure"]
    assert after["nrmse"] < res.before["lf2.pressure"]["nrmse"]
    model = simulate_like(res.lab, meas)["lf2.pressure"]
    assert model.size == meas.t[::5].size == 201
    assert after["nrmse"] == pytest.approx(fit_metrics(meas.signals["lf2.pressure"], model)["nrmse"])
    assert set(after["cross_correlation"]) == {"lf2.command"}        # the main-base command, interpolated
    assert [w for w in res.warnings if "time base" in w] == [
        "lf1.command is on a time base of its own, not the main one; it does not drive the simulation (the lab's "
        "command does)."]


# ---- the real ZeMA measurements, through descriptions with the ZeMA lab's names -----------------

def test_real_zema_files_read_as_they_come(tmp_path):
    import pandas as pd

    from linhydro.lab import example_path

    zema = load_lab("zema_rig")
    folder = example_path("zema_rig").parent / "zema"
    wide = pd.read_csv(folder / "zema_acc_precharge_100Hz.csv", comment="#")
    flow = pd.read_csv(folder / "zema_acc_precharge_10Hz.csv", comment="#")
    rows = pd.read_csv(folder / "zema_flow_valve_x_leak_10Hz.csv", comment="#")
    # the vendored description: 100 Hz pressures on the main base, the 10 Hz flow on its own
    m = read_measurements(folder / "c1789_acc130.data.toml", zema)
    assert np.array_equal(m.t, wide["t_s"].to_numpy()) and m.t.size == 6000
    assert np.array_equal(m.signals["ps1.pressure"], wide["PS1_bar_c1789_acc130"].to_numpy() * 1e5)
    assert set(m.times) == {"v10.flow"} and np.array_equal(m.time_of("v10.flow"), flow["t_s"].to_numpy())
    assert m.signals["v10.flow"] == pytest.approx(flow["FS1_lpm_c1789_acc130"].to_numpy() * LPM, rel=1e-12)
    # a description of our own: the row file's cycle 1746 beside cycle 1789's pressures, cropped to 0..10 s
    (tmp_path / "z.toml").write_text(f'''
[data]
start = "0 s"
stop = "10 s"
[[data.source]]
file = "{folder / 'zema_acc_precharge_100Hz.csv'}"
time = {{ column = "t_s", unit = "s" }}
[data.source.signals]
"ps2.pressure" = {{ column = "PS2_bar_c1789_acc130", unit = "bar" }}
[[data.source]]
file = "{folder / 'zema_flow_valve_x_leak_10Hz.csv'}"
layout = "rows"
samples = "v"
rate = "10 Hz"
[data.source.signals]
"v10.flow" = {{ select = {{ cycle = 1746, sensor = "FS1" }}, unit = "l/min" }}
''')
    m = read_measurements(tmp_path / "z.toml", zema)
    assert m.t.size == 1001 and m.t[-1] == 10.0 and m.time_of("v10.flow").size == 101
    row = rows[(rows["cycle"] == 1746) & (rows["sensor"] == "FS1")]
    assert m.signals["v10.flow"] == pytest.approx(row[[f"v{k}" for k in range(101)]].to_numpy()[0] * LPM, rel=1e-12)
    assert "cropped to 0 s .. 10 s" in m.source
    with pytest.raises(LabError, match=r"2 rows of .* have cycle = 1746 \(lines .*\); select must match one row -- "
                                       r"add one of sensor"):
        read_measurements(_setup(tmp_path, (tmp_path / "z.toml").read_text().replace(', sensor = "FS1"', "")), zema)
