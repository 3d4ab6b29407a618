"""Measured data in: units converted, every kind of bad data named by column and row."""

import numpy as np
import pytest
from scipy.io import savemat

from linhydro.errors import LabError
from linhydro.lab import load_lab
from nonlinear.calibration.data import read_measurements

PSI = 6894.757293168361
LAB = load_lab("seed_baseline")


def _csv(tmp_path, text):
    p = tmp_path / "d.csv"
    p.write_text(text)
    return p


def _rows(n=30, f=lambda t: 3000.0):
    return "".join(f"{k * 0.01:.2f},{f(k * 0.01)},{k * 0.1}\n" for k in range(n))


def test_csv_in_us_units_becomes_si(tmp_path):
    m = read_measurements(_csv(tmp_path, "# a comment\ntime [s],hpu.pressure [psi],lf2.position [mm]\n" + _rows()), LAB)
    assert m.signals["hpu.pressure"][0] == pytest.approx(3000 * PSI)
    assert m.signals["lf2.position"][10] == pytest.approx(1e-3)
    assert m.sample_rate == pytest.approx(100.0)


def test_mat_and_dataframe(tmp_path):
    t = np.arange(30) * 0.01
    savemat(tmp_path / "d.mat", {"time": t, "lf1__flow__gpm": np.full(30, 8.0)})
    m = read_measurements(tmp_path / "d.mat", LAB)
    assert m.signals["lf1.flow"][0] == pytest.approx(8 * 3.785411784e-3 / 60)
    import pandas as pd
    df = pd.DataFrame({"time [s]": t, "lf2.pressure [bar]": np.full(30, 200.0)})
    assert read_measurements(df, LAB).signals["lf2.pressure"][0] == pytest.approx(2e7)


@pytest.mark.parametrize("header, rows, words", [
    ("time [s],hpu.pressure [gpm],lf2.position [mm]\n", _rows(), "dimension"),
    ("time [s],lf9.pressure [psi],lf2.position [mm]\n", _rows(), "no point 'lf9'"),
    ("time [s],hpu.speed [psi],lf2.position [mm]\n", _rows(), "no known quantity"),
    ("time [s],hpu.position [mm],lf2.position [mm]\n", _rows(), "only a loadframe"),
    ("time [s],hpu.pressure,lf2.position [mm]\n", _rows(), "needs a unit"),
    ("time [s],hpu.pressure [psi],lf2.position [mm]\n", _rows(3), "at least 20"),
    ("time [s],hpu.pressure [psi],lf2.position [mm]\n", _rows().replace("3000.0,1.0", "nan,1.0"), "data row 11"),
    ("time [s],hpu.pressure [psi],lf2.position [mm]\n", _rows().replace("0.10,", "0.05,", 1), "must increase"),
    ("time [s],hpu.pressure [psi],lf2.position [mm]\n", _rows().replace("0.10,3000.0,1.0\n", ""), "gap"),
    ("time [s],hpu.pressure [psi],lf2.position [mm]\n", _rows().replace("3000.0,1.0", "abc,1.0"), "not a number"),
    ("time [s],hpu.pressure [psi],lf2.position [mm]\n", _rows().replace("3000.0,1.0", "inf,1.0"),
     "data row 11 is inf; expected a finite number"),
    ("time [s],hpu.pressure [psi],hpu.pressure [bar]\n", _rows(), "column 'hpu.pressure'.*two columns"),
    ("time [s];hpu.pressure [psi]\n", _rows().replace(",", ";"), "comma-separated"),
])
def test_bad_data_is_named(tmp_path, header, rows, words):
    with pytest.raises(LabError, match=words):
        read_measurements(_csv(tmp_path, header + rows), LAB)


def test_two_mat_variables_for_one_signal_are_refused(tmp_path):
    t = np.arange(30) * 0.01
    savemat(tmp_path / "d.mat", {"time": t, "lf2__position__mm": np.zeros(30), "lf2__position__in": np.zeros(30)})
    with pytest.raises(LabError, match="a second variable for the signal 'lf2.position'"):
        read_measurements(tmp_path / "d.mat", LAB)


def test_flow_through_an_orifice_in_a_csv_header(tmp_path):
    rc = load_lab("seed_rc_filter")
    m = read_measurements(_csv(tmp_path, "time [s],orifice_lf2.flow [gpm],lf2.position [mm]\n" + _rows()), rc)
    assert m.signals["orifice_lf2.flow"][0] == pytest.approx(3000 * 3.785411784e-3 / 60)
    with pytest.raises(LabError, match="only its flow"):
        read_measurements(_csv(tmp_path, "time [s],orifice_lf2.pressure [psi],lf2.position [mm]\n" + _rows()), rc)


def test_a_spreadsheets_byte_order_mark_is_read(tmp_path):
    p = tmp_path / "d.csv"
    p.write_text("time [s],hpu.pressure [psi],lf2.position [mm]\n" + _rows(), encoding="utf-8-sig")
    assert read_measurements(p, LAB).signals["hpu.pressure"][0] == pytest.approx(3000 * PSI)


def test_mat_errors_name_the_variable_and_the_sample(tmp_path):
    t = np.arange(30) * 0.01
    x = np.zeros(30)
    x[7] = np.nan
    savemat(tmp_path / "d.mat", {"time": t, "lf2__position__mm": x})
    with pytest.raises(LabError, match=r"variable 'lf2__position__mm'.*sample 8 is empty or NaN"):
        read_measurements(tmp_path / "d.mat", LAB)
    savemat(tmp_path / "e.mat", {"time": t, "lf2__position__mm": np.zeros(30), "info__x__y": "hello"})
    with pytest.raises(LabError, match=r"variable 'info__x__y'.*expected a numeric vector"):
        read_measurements(tmp_path / "e.mat", LAB)


def test_a_line_flow_is_a_signal_of_the_model(tmp_path):
    # a flow meter in a line: the model's flow at the line's `from` end; over whole cycles of the
    # sine the hardline to LF2 carries LF2's mean draw (its accumulator takes only the ripple)
    from nonlinear.model import simulate

    r = simulate(LAB, 1.0, sample_rate=1000)
    keep = r.t >= 0.5                       # five whole 10 Hz cycles
    q_line = np.mean(r.signals["hardline_2.flow"][keep])
    assert q_line == pytest.approx(np.mean(r.signals["lf2.flow"][keep]), rel=0.01)
    m = read_measurements(_csv(tmp_path, "time [s],hardline_2.flow [gpm],lf2.position [mm]\n" + _rows()), LAB)
    assert "hardline_2.flow" in m.signals
