"""The seed's Simscape model reproduced: the two settings it left open, and what they do.

``seed_simscape_*`` are the ``seed_*`` examples with the servovalve flow calibrated to the seed's
78 gpm and a pump PID without anti-wind-up (``tools/calibrate_seed_simscape.py``).
"""

from dataclasses import replace

import numpy as np
import pytest

from linhydro.lab import load_lab
from nonlinear.check import run_check
from nonlinear.compare import simscape_name
from nonlinear.model import build_plant, steady_state
from nonlinear.seed_reference import SEED_RESULTS

GPM = 6.309019640e-5
PSI = 6894.757293168361


def _rates(lab, pressure_drop, windup_z):
    """Kernel rates with the HPU node pulled down and the integrator state set: (e, dz/dt, plant)."""
    from nonlinear.kernel import make_kernel

    plant = build_plant(lab)
    y = steady_state(plant)
    pn = plant.named_nodes[lab.pump.ports[0]]
    iz = plant.state(lab.pump.name, "integral")
    y[pn] -= pressure_drop
    y[iz] = windup_z
    dy = np.empty_like(y)
    rhs, _ = make_kernel(True)
    rhs(0.0, y, dy, np.zeros(plant.n_aux), *plant.arrays)
    return lab.pump.set_pressure - y[pn], dy[iz], plant


@pytest.mark.parametrize("t_t", [0.0, 0.01, 0.5])
def test_the_pump_integrator_winds_up_only_without_anti_windup(t_t):
    # Back-calculation (Astrom & Hagglund 1995, 3.5, Fig. 3.12) on the whole controller output:
    # dz/dt = e + (sat(u) - u)/(ki T_t), u = kp e + ki z.  Set I = ki z to twice the flow limit,
    # 1 MPa below the set pressure: with T_t = 0 (none) the integrator keeps integrating e; with
    # T_t it is pulled back at (Q_max - u)/(ki T_t) -- u, not I: the P term's share counts too.
    lab = load_lab("seed_baseline")
    lab = lab.replace(pump=replace(lab.pump, anti_windup_time=t_t))
    kp, ki, qmax = lab.pump.kp, lab.pump.ki, lab.pump.max_flow
    e, dz, _ = _rates(lab, 1e6, 2 * qmax / ki)
    u = kp * e + 2 * qmax
    expected = e if t_t == 0 else e + (qmax - u) / (ki * t_t)
    assert dz == pytest.approx(expected, rel=1e-12)
    # inside the output range the tracking term is idle whatever T_t
    e, dz, _ = _rates(lab, 1e4, 0.5 * qmax / ki)
    assert 0 < kp * e + 0.5 * qmax < qmax
    assert dz == pytest.approx(e, rel=1e-12)


def test_anti_windup_time_is_declared_with_its_unit_and_checked(refuses):
    for bad in ("-1 ms", "2 gpm"):
        refuses(lambda d, v=bad: d["hpu"].__setitem__("anti_windup_time", v), r"hpu\.anti_windup_time")
    assert load_lab("seed_simscape_baseline").pump.anti_windup_time == 0.0
    assert load_lab("seed_baseline").pump.anti_windup_time == pytest.approx(0.01)


def test_every_seed_case_has_a_simscape_twin_differing_only_in_the_calibrated_settings():
    for case in SEED_RESULTS:
        a, b = load_lab(case), load_lab(simscape_name(case))
        assert b.pump == replace(a.pump, anti_windup_time=0.0)
        for la, lb in zip(a.loadframes, b.loadframes, strict=True):
            assert lb.valve_rated_flow == pytest.approx(41.9 * GPM, rel=1e-3)
            # the loop gain kp * Kq the tuning rig calibrated stays within 6 % (kp refitted: 29.8 /m)
            assert lb.kp * lb.valve_rated_flow == pytest.approx(la.kp * la.valve_rated_flow, rel=0.06)
            assert replace(lb, valve_rated_flow=la.valve_rated_flow, kp=la.kp, ki=la.ki) == la
        # the seed's Simscape pipeline has steady friction, as linhydro's default: the twins say so
        assert all(ln.unsteady_friction == 0.0 for ln in b.lines)
        assert (a.lines, a.accumulators, a.orifices) == (b.lines, b.accumulators, b.orifices)


def test_the_simscape_twin_reproduces_the_seed_baseline():
    # The seed (section 2.3): LF1 peaks at 78 gpm, the pressure swings 2300-3900 psi, LF2 errs by
    # -4.5/+4.5 %.  The valve was calibrated on the 78 gpm (so that is met to the calibration's
    # 0.05 gpm); the pressures are read off the seed's plots to about 50 psi, so 3 %; the errors
    # come from a loop whose gain was fitted to a different test (the 2 cm step), so 30 %.
    rep, _ = run_check(load_lab("seed_simscape_baseline"))
    m = rep["measures"]
    assert m["peak_flow"]["lf1"] == pytest.approx(78 * GPM, rel=0.01)
    assert m["excursion"]["lf1"]["max"] == pytest.approx(3900 * PSI, rel=0.03)
    assert min(e["min"] for e in m["excursion"].values()) == pytest.approx(2300 * PSI, rel=0.03)
    assert m["tracking_error_min_percent"] == pytest.approx(-4.5, rel=0.3)
    assert m["tracking_error_max_percent"] == pytest.approx(4.5, rel=0.3)
    # the wind-up is what makes the overshoot: with the 10 ms anti-wind-up it stays below 3400 psi
    lab = load_lab("seed_simscape_baseline")
    rep, _ = run_check(lab.replace(pump=replace(lab.pump, anti_windup_time=0.01)))
    assert rep["measures"]["excursion"]["lf1"]["max"] < 3400 * PSI


@pytest.mark.parametrize("case", list(SEED_RESULTS))
def test_every_simscape_twin_puts_the_pressure_extremes_where_the_seed_has_them(case):
    # Tables 3.1-3.2 / section 2.3 give the extremes to 5-10 psi, read off the seed's plots; the
    # twins' worst is 2.7 % (0.5 gal's minimum), so 4 % leaves room for solver differences but not
    # for the 8-18 % of the baseline and 0.5 gal cases without the calibration.
    from nonlinear.compare import seed_measures

    ours = seed_measures(simscape_name(case), 1e-5)
    seed = SEED_RESULTS[case]
    assert ours["peak_pressure"] == pytest.approx(seed["peak_pressure"], rel=0.04)
    assert ours["min_pressure"] == pytest.approx(seed["min_pressure"], rel=0.04)
