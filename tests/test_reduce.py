"""The loop's lab without released air, where the data cannot see it (nonlinear.calibration.reduce).

The check compares the lab's outputs with and without the released air on the measured signals,
each change against the signal's measurement noise; the loop then searches without it and gives
its answer on the lab as the file says.  The outside two-frame lab's return line goes below
atmospheric each cycle (its released air costs most of the integrator's work there): at the
default fraction the data cannot see it; at 0.2, the fraction's upper end, frameB's position can.
"""

from pathlib import Path

import pytest

from linhydro.lab import load_lab
from nonlinear.calibration.effects import trace
from nonlinear.calibration.fit import simulate_like
from nonlinear.calibration.paths import get_param, with_params
from nonlinear.calibration.reduce import AIR_PATH, REDUCE_SHARE, without_released_air
from nonlinear.calibration.synth import synthesize

OUTSIDE = Path(__file__).resolve().parents[1] / "benchmarks" / "labs" / "outside_two_frames.toml"
SIGNALS = ["hpu.pressure", "frameA.pressure", "frameB.pressure", "frameA.position", "frameB.position",
           "frameA.command", "frameB.command"]
NAMES = [s for s in SIGNALS if not s.endswith(".command")]


@pytest.fixture(scope="module")
def outside():
    lab = load_lab(str(OUTSIDE))
    return lab, synthesize(lab, {}, SIGNALS, 3.0, rate=2000.0)


def test_released_air_the_data_cannot_see_is_left_out(outside):
    lab, meas = outside
    assert get_param(lab, AIR_PATH) == pytest.approx(1e-3)
    reduced_lab, reduced, check = without_released_air(lab, meas, simulate_like(lab, meas), NAMES)
    assert check["reduced"] and max(check["share"].values()) < REDUCE_SHARE
    assert get_param(reduced_lab, AIR_PATH) == 0.0
    assert get_param(reduced_lab, "accumulator.acc_b.precharge") == get_param(lab, "accumulator.acc_b.precharge")
    # its outputs are the reduced lab's own
    again = simulate_like(reduced_lab, meas)
    for n in NAMES:
        assert reduced[n] == pytest.approx(again[n], rel=1e-12, abs=1e-9)


def test_released_air_the_data_see_is_kept(outside):
    lab, meas = outside
    lab = with_params(lab, {AIR_PATH: 0.2})
    _, _, check = without_released_air(lab, meas, simulate_like(lab, meas), NAMES)
    assert not check["reduced"] and check["share"]["frameB.position"] > REDUCE_SHARE
    # a lab without released air has nothing to leave out
    assert without_released_air(with_params(lab, {AIR_PATH: 0.0}), meas, {}, NAMES) is None


def test_the_loop_answers_on_the_lab_file_with_its_released_air():
    # the seed baseline, a precharge planted: the loop searches without the released air (which the
    # data cannot see) and says so; the accepted lab keeps the file's fraction, and the final model
    # is that lab's own outputs (simulated again here, with the released air, to rounding)
    lab = load_lab("seed_baseline")
    signals = ["hpu.pressure", "lf2.pressure", "lf2.position", "lf2.command"]
    meas = synthesize(lab, {"accumulator.acc_lf2.precharge": 800 * 6894.757}, signals, 2.0)
    res = trace(lab, meas)
    assert res.reduced is not None and res.reduced["reduced"]
    assert get_param(res.lab, AIR_PATH) == get_param(lab, AIR_PATH) > 0
    assert "accumulator.acc_lf2.precharge" in {a["path"] for a in res.accepted}
    assert res.polish.get("simulations", 0) >= 1        # the answer's fit, on the file's lab
    assert any("without released air" in w for w in res.warnings), res.warnings
    again = simulate_like(res.lab, meas)
    for n in signals[:3]:
        assert res.model[n] == pytest.approx(again[n], rel=1e-9, abs=1e-6)
