"""Modes, real poles, unstable modes and each loop's own verdict (issue 14, item 9)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from linhydro import stability
from linhydro.analysis import analyze, format_text
from linhydro.lab import load_lab
from linhydro.network import Network
from linhydro.stability import classify_poles


def _second_order(f_hz, zeta):
    wn = 2 * math.pi * f_hz
    return np.array([[0.0, 1.0], [-wn * wn, -2 * zeta * wn]])


def _blocks(*mats):
    n = sum(m.shape[0] for m in mats)
    A = np.zeros((n, n))
    i = 0
    for m in mats:
        k = m.shape[0]
        A[i:i + k, i:i + k] = m
        i += k
    return A


def test_modes_real_poles_and_unstable_modes_from_closed_forms():
    # x'' + 2 z wn x' + wn^2 x = 0 has poles wn (-z +- j sqrt(1 - z^2)): |p| = wn, -Re p/|p| = z
    A = _blocks(_second_order(50.0, 0.2), np.array([[-3.0]]), _second_order(362.0, -0.01),
                _second_order(300.0, 0.05))
    parts = ["a", "a", "r", "u", "u", "s", "s"]
    p = classify_poles(A, parts, {"u": "u loop"}, f_max=100.0)
    # the stable 300 Hz mode is above f_max: left out; the unstable 362 Hz one is kept
    assert [round(m.frequency, 9) for m in p.modes] == [50.0, 362.0]
    m50, m362 = p.modes
    assert m50.damping == pytest.approx(0.2, rel=1e-12) and not m50.unstable
    assert m362.damping == pytest.approx(-0.01, rel=1e-9) and m362.unstable
    assert m362.pole.real == pytest.approx(0.01 * 2 * math.pi * 362.0, rel=1e-9)
    # the real pole is a real pole, not a "mode with damping 1"
    assert len(p.real) == 1 and p.real[0].pole == pytest.approx(-3.0, rel=1e-12)
    assert p.real[0].time_constant == pytest.approx(1 / 3, rel=1e-12)
    assert p.real[0].corner_frequency == pytest.approx(3 / (2 * math.pi), rel=1e-12)
    # uncoupled blocks: each pole wholly in its own part; the loop only where its part takes part
    assert (m50.part, m362.part, p.real[0].part) == ("a", "u", "r")
    assert dict(m362.participation) == pytest.approx({"u": 1.0}, abs=1e-12)
    assert (m50.loop, m362.loop) == (None, "u loop")
    assert p.unstable == (m362,)


def test_a_pole_at_the_origin_is_marginal_and_a_positive_real_pole_unstable():
    # a sealed chamber at null leaves a pole at (numerically about) 0: marginal, not unstable; a
    # real pole at +2000 1/s (318 Hz, above f_max) diverges and is listed
    A = _blocks(_second_order(50.0, 0.2), np.array([[1e-10]]), np.array([[2000.0]]))
    p = classify_poles(A, ["m", "m", "z", "d"], f_max=100.0)
    by_part = {r.part: r for r in p.real}
    assert not by_part["z"].unstable
    assert by_part["d"].unstable and by_part["d"].pole == pytest.approx(2000.0)
    assert by_part["d"].corner_frequency == pytest.approx(2000 / (2 * math.pi))
    assert p.unstable == (by_part["d"],)


def test_participation_is_shared_and_independent_of_state_units():
    # A = [[a, b], [b, a]]: eigenvectors (1, 1) and (1, -1), so each pole is half in each state;
    # rescaling a state (Pa instead of MPa, say: D A D^-1) changes the eigenvectors, not the shares
    A = np.array([[-1.0, 0.5], [0.5, -1.0]])
    for d in (1.0, 1e6):
        D = np.diag([1.0, d])
        p = classify_poles(D @ A @ np.linalg.inv(D), ["x", "y"])
        assert sorted(r.pole for r in p.real) == pytest.approx([-1.5, -0.5], rel=1e-9)
        for r in p.real:
            assert dict(r.participation) == pytest.approx({"x": 0.5, "y": 0.5}, rel=1e-9)


@pytest.fixture(scope="module")
def frictionless_lf1():
    # with no seal friction LF1's actuator, at null, has an undamped hydraulic mode its position
    # loop drives unstable (the lab file's viscous_friction choice says so): an unstable mode far
    # above max_frequency (100 Hz) that belongs to LF1, while the pump loop itself is fine
    lab = load_lab("seed_baseline")
    lf1, lf2 = lab.loadframes
    return lab.replace(loadframes=(replace(lf1, viscous_friction=0.0), lf2))


def test_an_unstable_actuator_mode_is_named_and_the_pump_loop_judged_on_its_own(frictionless_lf1):
    lab = frictionless_lf1
    lf1 = lab.loadframes[0]
    net = Network(lab)
    unstable = stability.unstable_modes(net)
    assert len(unstable) == 1
    u = unstable[0]
    # its frequency: the actuator's spring-mass sqrt(4 beta A^2 / (V_t m)), V_t = A stroke + 2 V_dead.
    # The valve's Kc at null (damping ratio -0.005), the position loop (crossover 4.5 Hz, 100 times
    # lower) and the supply node move it by far less than 1 %
    v_t = lf1.piston_area * lf1.stroke + 2 * lf1.dead_volume
    f_h = math.sqrt(4 * lab.fluid.bulk_modulus * lf1.piston_area**2 / (v_t * lf1.rod_mass)) / (2 * math.pi)
    assert u.frequency == pytest.approx(f_h, rel=0.01)
    assert u.frequency > lab.analysis.max_frequency
    assert u.damping < 0 and u.part == "lf1" and u.loop == "lf1 position loop"
    assert dict(u.participation)["lf1"] > 0.9
    # each loop from its own margins: LF1's position loop unstable; the pump's loop has infinite
    # gain margin and ~42 deg of phase, and closing it adds no unstable pole -> stable
    lf_m = {m.loop: m for m in stability.loadframe_margins(net)}
    assert not lf_m["lf1 position loop"].closed_loop_stable
    assert lf_m["lf2 position loop"].closed_loop_stable
    pm = stability.pump_margins(net)
    assert math.isinf(pm.gain_margin_db) and 30 < pm.phase_margin_deg < 60
    assert pm.closed_loop_stable and pm.warning == ""
    # analyze lists it (above max_frequency), names it in a warning, keeps real poles apart
    res = analyze(lab)
    modes = res["resonances"]["modes"]
    assert [m["frequency_hz"] for m in modes if m["unstable"]] == pytest.approx([u.frequency])
    assert all(m["damping"] < 1 - 1e-9 for m in modes)
    assert res["resonances"]["real_poles"] and all(r["part"] for r in res["resonances"]["real_poles"])
    assert any("unstable mode at 402" in w and "lf1 position loop" in w for w in res["warnings"])
    text = format_text(res)
    assert "UNSTABLE lf1 (lf1 position loop)" in text
    assert "pump pressure loop" in text and f"PM {pm.phase_margin_deg:.1f}" in text


def test_a_pump_loop_that_is_unstable_is_called_so():
    # a 20 ms compensator dead time: the pump loop's own gain margin goes negative (its phase
    # crosses -180 deg with |L| > 1); closing it puts poles in the right half plane.  They are
    # line modes (the lines' states carry most of their participation), each put in the pump's
    # loop because the pump's gains, not a loadframe's, move its real part
    lab = load_lab("seed_baseline")
    lab = lab.replace(pump=replace(lab.pump, compensator_delay=0.02))
    net = Network(lab)
    pm = stability.pump_margins(net)
    assert pm.gain_margin_db < 0
    assert not pm.closed_loop_stable and "UNSTABLE" in pm.warning
    unstable = stability.unstable_modes(net)
    assert unstable and all(u.loop == "pump pressure loop" for u in unstable)
    assert {u.part for u in unstable} <= {"hardline_1", "hardline_2", "pump_hose"}
    assert all(m.closed_loop_stable for m in stability.loadframe_margins(net))
