"""A sine loadframe is linearised at the motion it makes, not the one it is asked for.

The seed baseline's LF2 is commanded 3 mm at 10 Hz but its step-tuned position loop (a 3 Hz
crossover) passes about 40 % of it.  Its valve's flow-pressure coefficients, its mean supply flow
and so its admittance seen from the supply all scale with the flow it actually passes; the
nonlinear model is the referee.
"""

import math
from dataclasses import replace

import control
import numpy as np
import pytest

from linhydro.commands import Hold
from linhydro.components.base import LinearContext
from linhydro.lab import load_lab
from linhydro.network import Network
from linhydro.ripple_prediction import pump_delivery
from nonlinear.model import simulate


@pytest.fixture(scope="module")
def held_lab():
    # LF1 holds (no step): LF2's sine alone, in steady running
    lab = load_lab("seed_baseline")
    lf1, lf2 = lab.loadframes
    return lab.replace(loadframes=(replace(lf1, command=Hold()), lf2))


def test_the_operating_velocity_is_the_fixed_point_of_the_frames_own_tracking(held_lab):
    # v0 = (2/pi) w X |T(jw)|, T = GC / (1 + GC) of the frame alone at v0 (python-control's
    # feedback of the same plant and controller, supply held at the set pressure)
    lf = held_lab.loadframes[1]
    p_set = held_lab.pump.set_pressure
    v0 = lf.tracked_velocity(held_lab.fluid, p_set, 0.0)
    ctx = LinearContext(fluid=held_lab.fluid, pressure={lf.ports[0]: p_set}, flow={}, velocity={lf.name: v0})
    g = control.ss(*lf.plant_state_space(ctx))
    c = control.ss(*lf.pid())
    w = 2 * math.pi * lf.command.frequency
    t = abs(control.feedback(g * c, 1)(1j * w))
    assert v0 == pytest.approx(2 / math.pi * w * lf.command.amplitude * t, rel=1e-8)
    assert 0.3 < v0 / lf.command.mean_abs_velocity() < 0.5          # it tracks about 40 %
    # a lab-given operating velocity is taken as it is
    assert replace(lf, operating_velocity=0.05).tracked_velocity(held_lab.fluid, p_set, 0.0) == 0.05


def _component(t, x, f):
    return 2 * np.mean(x * np.exp(-2j * np.pi * f * t))


def test_mean_supply_flow_and_admittance_match_the_nonlinear_model(held_lab):
    # (1) LF2's mean supply flow: the linear operating point's against the nonlinear mean over
    # 3 s of steady running.  The mean |v| of the tracked first harmonic leaves out the motion's
    # higher harmonics and the valve's null leakage: within 10 %.  (Taken at the commanded
    # motion it is 2.5 times too high.)
    # (2) Its admittance: a 2 % pump flow ripple at 37 Hz, between LF2's own harmonics, reaches
    # LF2's node through the network and LF2's valve, whose supply-pressure sensitivity grows
    # with its flow.  The nonlinear response is the difference of runs with and without the
    # ripple (LF2's own ripple cancels); the linear one within 1 dB.  (At the commanded motion:
    # 6.5 dB high.)
    fr, a = 37.0, 0.02
    lab = held_lab.replace(pump=replace(held_lab.pump, flow_ripple=a, ripple_frequency=fr))
    on = simulate(lab, 4.0, sample_rate=4000)
    off = simulate(held_lab, 4.0, sample_rate=4000)
    keep = on.t >= 1.0
    net = Network(lab)
    q_lin = net.op.flow["lf2"]
    q_nl = float(np.mean(off.signals["lf2.flow"][keep]))
    assert q_lin == pytest.approx(q_nl, rel=0.1)
    assert held_lab.loadframes[1].piston_area * held_lab.loadframes[1].command.mean_abs_velocity() > 2 * q_nl
    dp = on.signals["lf2.pressure"][keep] - off.signals["lf2.pressure"][keep]
    p_nl = abs(_component(on.t[keep], dp, fr))
    h = net.response([fr], ["hpu.flow"], ["lf2.pressure"])[0, 0, 0]
    p_lin = abs(h) * a * pump_delivery(net)
    assert abs(20 * math.log10(p_lin / p_nl)) < 1.0, (p_lin, p_nl)


@pytest.mark.parametrize("coulomb", [0.0, 1e4])
def test_the_tracked_motion_matches_the_nonlinear_model_with_dry_friction(held_lab, coulomb):
    # The frame's tracking of its sine, linear (the fixed point) against the nonlinear first
    # harmonic over 3 s of steady running, within 1 %.  With 10 kN of Coulomb friction (10 % of
    # the frame's force) the tracking falls from 0.406 to 0.393 in the nonlinear model; the linear
    # one follows through the load pressure F_c / A its valve works against at the operating
    # velocity -- the friction's slope there (about b) is all the damping it adds, and the seals'
    # dry friction needs no describing function for the motion or the admittance (a 37 Hz pump
    # ripple at LF2: 326 Pa nonlinear, 298 Pa linear, 0.8 dB).
    lf1, lf2 = held_lab.loadframes
    lab = held_lab.replace(loadframes=(lf1, replace(lf2, coulomb_friction=coulomb)))
    res = simulate(lab, 4.0, sample_rate=2000)
    keep = res.t >= 1.0
    x1 = abs(_component(res.t[keep], res.signals["lf2.position"][keep], lf2.command.frequency))
    v0 = Network(lab).op.velocity["lf2"]
    assert v0 / lf2.command.mean_abs_velocity() == pytest.approx(x1 / lf2.command.amplitude, rel=0.01)
