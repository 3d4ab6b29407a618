"""The loop on the ZeMA rig's real measurements (issue 6): calibrate on one 130 bar cycle, check
on its repeat, and trace the 115 bar cycle's charging phase to the accumulators' gas.

The bounds are the measured figures of the session that built this (see the issue notes) with a
margin for solver and BLAS differences; they state what the model achieves on real data, so a
change that makes it worse fails.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pytest

from linhydro.lab import load_lab
from nonlinear.calibrate import fit, parse_fit_spec
from nonlinear.data import read_measurements
from nonlinear.effects import trace

DATA = Path(str(resources.files("linhydro") / "examples" / "zema"))


@pytest.fixture(scope="module")
def calibrated():
    lab = load_lab("zema_rig")
    meas = read_measurements(DATA / "c1789_acc130.data.toml", lab)
    specs = [parse_fit_spec(f"{u['parameter']}={u['range']}", lab) for u in lab.raw["uncertain"]]
    return fit(lab, meas, specs, weighting="noise")


def test_calibration_on_a_130_bar_cycle_improves_every_pressure(calibrated):
    res = calibrated
    for name in ("ps1.pressure", "ps2.pressure", "ps3.pressure"):
        assert res.after[name]["fit_percent"] >= res.before[name]["fit_percent"] - 0.1, name
    assert res.after["ps1.pressure"]["fit_percent"] > 97.0
    assert res.after["ps3.pressure"]["fit_percent"] > 80.0
    # the gas volume is identified (a narrow interval) where the rig does not publish it
    lo, hi = res.params["accumulator.acc.volume"]["ci95"]
    assert hi / lo < 1.1


def test_repeat_cycle_fits_as_well_as_the_calibration_cycle(calibrated):
    """Cycle 1791 repeats 1789: no parameter is refitted; a fit % far below 1789's would be over-fitting."""
    lab = calibrated.lab
    rep = fit(lab, read_measurements(DATA / "c1791_acc130.data.toml", lab), [], weighting="noise")
    for name, r in rep.after.items():
        assert r["fit_percent"] > calibrated.after[name]["fit_percent"] - 3.0, name


def test_lower_precharge_is_traced_to_the_accumulator(calibrated):
    """Charging phase (V10 shut, PS1 151 -> 191 bar): the loop names the gas precharge, lower at 115 bar."""
    lab = calibrated.lab
    found = {}
    for cycle in ("c1789_acc130", "c1921_acc115"):
        meas = read_measurements(DATA / f"{cycle}_charge.data.toml", lab)
        res = trace(lab, meas, weighting="noise")
        found[cycle] = {a["path"]: a for a in res.accepted}
        assert "accumulator.acc.precharge" in found[cycle], cycle
    p130 = found["c1789_acc130"]["accumulator.acc.precharge"]["value"]
    p115 = found["c1921_acc115"]["accumulator.acc.precharge"]["value"]
    # the same loop on both cycles: the 115 bar cycle's precharge comes out lower, by about the
    # labelled 11.5 % (the absolute values are biased by what the model lacks; see the notes)
    assert p115 < p130
    assert 0.80 < p115 / p130 < 0.97
