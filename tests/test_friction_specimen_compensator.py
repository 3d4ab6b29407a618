"""Seal friction (Coulomb, Stribeck), a specimen's stiffness and the pump compensator's response:
closed forms, the kernel against the component laws, and what each does in a run."""

import math
from dataclasses import replace

import numpy as np
import pytest

from linhydro.commands import Hold
from linhydro.components.base import LinearContext
from linhydro.components.loadframe import friction_force, friction_slope
from linhydro.lab import load_lab
from nonlinear.kernel import make_kernel
from nonlinear.model import build_plant, simulate, steady_state

B, FC, FS, VB = 2000.0, 800.0, 500.0, 0.01


def test_friction_closed_forms():
    # the Stribeck term sqrt(2e) F_s exp(-r^2) r, r = v / (sqrt 2 v_brk), peaks at r = 1/sqrt 2,
    # i.e. at v = v_brk, where it is exactly F_s; the Coulomb step tanh(10 v / v_brk) is 1 - 4e-9
    # there.  Far above v_brk the hump is gone: F -> F_c + b v.
    assert friction_force(VB, B, FC, FS, VB) == pytest.approx(FS + FC * math.tanh(10.0) + B * VB, rel=1e-12)
    v = np.linspace(0.2 * VB, 3 * VB, 2001)
    hump = np.array([friction_force(x, 0.0, 0.0, FS, VB) for x in v])
    assert v[np.argmax(hump)] == pytest.approx(VB, rel=2e-3)
    assert friction_force(0.3, B, FC, FS, VB) == pytest.approx(FC + B * 0.3, rel=1e-9)
    for x in (-0.2, -VB, -1e-4, 1e-4, VB, 0.2):          # odd: friction opposes motion either way
        assert friction_force(-x, B, FC, FS, VB) == pytest.approx(-friction_force(x, B, FC, FS, VB), rel=1e-14)
    assert friction_force(0.0, B, FC, FS, VB) == 0.0


@pytest.mark.parametrize("v", [0.0, 3e-4, 0.004, VB, 0.03, 0.2])
def test_friction_slope_is_the_derivative(v):
    h = 1e-7 * VB
    num = (friction_force(v + h, B, FC, FS, VB) - friction_force(v - h, B, FC, FS, VB)) / (2 * h)
    assert friction_slope(v, B, FC, FS, VB) == pytest.approx(num, rel=1e-6)


def _lab_with(**lf2):
    lab = load_lab("seed_baseline")
    lfs = (replace(lab.loadframes[0], command=Hold()), replace(lab.loadframes[1], command=Hold(), **lf2))
    return lab.replace(loadframes=lfs)


def test_kernel_force_balance_is_the_component_law():
    # m dv/dt = A (p_A - p_B) - F_f(v) - k_s x at an arbitrary state of LF2
    lab = _lab_with(coulomb_friction=FC, stribeck_friction=FS, breakaway_velocity=VB, specimen_stiffness=3e6)
    plant = build_plant(lab)
    y = steady_state(plant)
    s = plant.lf_slice(1).start
    y[s], y[s + 1], y[s + 2], y[s + 3] = 0.004, 0.006, 9e6, 7e6
    dy = np.empty_like(y)
    rhs, _ = make_kernel(True)
    rhs(0.0, y, dy, np.zeros(plant.n_aux), *plant.arrays)
    lf = lab.loadframes[1]
    force = lf.piston_area * 2e6 - friction_force(0.006, lf.viscous_friction, FC, FS, VB) - 3e6 * 0.004
    assert dy[s + 1] == pytest.approx(force / lf.rod_mass, rel=1e-12)


def test_a_specimen_holds_the_pressure_difference_its_deflection_needs():
    # The rig steps 2 cm against a 2e6 N/m specimen; the position loop's integrator holds it there,
    # so at rest A (p_A - p_B) = k_s x (friction is zero at rest): 40 kN, 7.8 MPa across the piston.
    lab = load_lab("seed_tuning_rig")
    lf = replace(lab.loadframes[0], specimen_stiffness=2e6)
    res = simulate(lab.replace(loadframes=(lf,)), 6.0, rtol=1e-7)
    s = res.plant.lf_slice(0).start
    x, pa, pb = res.states[s, -1], res.states[s + 2, -1], res.states[s + 3, -1]
    assert x == pytest.approx(0.02, rel=2e-3)
    assert lf.piston_area * (pa - pb) == pytest.approx(2e6 * x, rel=1e-3)


def test_the_compensator_lag_in_the_linear_model_is_pid_over_a_first_order_lag():
    lab = load_lab("seed_baseline")
    pump = replace(lab.pump, response_time=0.03)
    port = pump.linear(LinearContext.__new__(LinearContext))
    for f in (0.3, 3.0, 30.0):
        s = 2j * math.pi * f
        A, B, C, D = port.A, port.B, port.C, port.D
        y = C[0] @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B[:, 0]) + D[0, 0]
        pid = pump.kp + pump.ki / s
        assert y == pytest.approx(pid / (0.03 * s + 1) + pump.leak_conductance, rel=1e-10)


@pytest.mark.parametrize("lag", [0.0, 0.03])
def test_the_compensator_delay_is_the_first_order_pade_approximant(lag):
    # PID(s) (1 - s T/2) / (1 + s T/2) / (T_r s + 1) + G_leak: python-control's own Pade
    # approximant of e^(-sT), and within 1 degree of the true delay's phase up to f T = 0.09
    import control

    lab = load_lab("seed_baseline")
    pump = replace(lab.pump, response_time=lag, compensator_delay=0.008)
    port = pump.linear(LinearContext.__new__(LinearContext))
    num, den = control.pade(0.008, 1)
    pade = control.tf(num, den)
    for f in (0.3, 3.0, 10.0):             # f T up to 0.08: phase error (w T)^3 / 12 = 0.6 degrees
        s = 2j * math.pi * f
        A, B, C, D = port.A, port.B, port.C, port.D
        y = C[0] @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B[:, 0]) + D[0, 0]
        pid = pump.kp + pump.ki / s
        assert y == pytest.approx(pid * pade(s) / (lag * s + 1) + pump.leak_conductance, rel=1e-10)
        assert abs(np.angle(pade(s)) + 2 * math.pi * f * 0.008) < math.radians(1.0)


def test_both_models_see_a_compensator_delay_destabilise_the_same_line_mode():
    # The tuning rig's pump with a 20 ms swashplate lag is stable, with 21 degrees of phase margin
    # at the hardline's resonance near 63 Hz.  A 2 ms dead time costs 46 degrees there: the linear
    # network has a growing mode at 63.7 Hz (and weaker ones at the line's higher harmonics), and
    # after the 2 cm step the nonlinear model settles into a limit cycle at that frequency (60 Hz:
    # its amplitude, tens of bar, shifts it; within 10 %).  Without the delay neither oscillates:
    # above 20 Hz the stable rig carries under 5 % of the limit cycle (measured 1.7 %).
    from linhydro.network import Network

    lab = load_lab("seed_tuning_rig")
    hf = []
    for delay in (0.0, 0.002):
        rig = lab.replace(pump=replace(lab.pump, response_time=0.02, compensator_delay=delay))
        ev = np.linalg.eigvals(Network(rig, "lumped").state_space().A)
        growing = ev[ev.real > 0]
        res = simulate(rig, 3.0, sample_rate=4000)
        p = res.signals["hpu.pressure"][res.t > 2.0]
        spec = np.abs(np.fft.rfft((p - p.mean()) * np.hanning(p.size)))
        f = np.fft.rfftfreq(p.size, 1 / 4000)
        band = f > 20.0
        hf.append(spec[band].max())
        if delay == 0.0:
            assert growing.size == 0
        else:
            f_lin = abs(growing[np.argmax(growing.real)].imag) / (2 * math.pi)
            assert f[band][np.argmax(spec[band])] == pytest.approx(f_lin, rel=0.1)
    assert hf[0] < 0.05 * hf[1]         # the stable rig only rings down from its step


def test_a_compensator_delay_needs_its_lag(refuses):
    refuses(lambda d: d["hpu"].__setitem__("compensator_delay", "5 ms"), r"hpu\.compensator_delay")


def test_the_stroking_rate_limit_bounds_the_pump_flow_slope():
    # The rig's 2 cm step drops the pressure far enough to drive the compensator at its limit:
    # the delivered flow may rise no faster than R = Q_max / stroke_time, and it reaches that rate.
    lab = load_lab("seed_tuning_rig")
    pump = replace(lab.pump, response_time=0.02, stroke_time=0.1)
    res = simulate(lab.replace(pump=pump), 1.6, rtol=1e-7, sample_rate=20000)
    q = res.states[res.plant.state(pump.name, "response")]
    slope = np.diff(q) / np.diff(res.t)
    r = pump.max_flow / 0.1
    assert slope.max() <= r * (1 + 1e-3)
    assert slope.max() >= 0.9 * r


def test_a_rate_limit_without_a_response_time_is_refused(refuses):
    refuses(lambda d: d["hpu"].__setitem__("stroke_time", "50 ms"), r"hpu\.stroke_time")
    refuses(lambda d: d["hpu"].update(stroke_time="50 ms", response_time="-5 ms"), r"hpu\.response_time")
    refuses(lambda d: d["loadframe"][1].__setitem__("coulomb_friction", "2 psi"),
            r"loadframe\[1\]\.coulomb_friction|lf2\.coulomb_friction")
