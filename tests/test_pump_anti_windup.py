"""The pump's anti-wind-up is the textbook back-calculation: checked against an independent integration.

An idealised HPU (a PI compensator limited to [0, Q_max], no lag, no leakage) feeds one node of
oil that drains through a switching valve to the tank.  The shut valve opens wide at 0.1 s: the demand
exceeds Q_max, the pump saturates and the pressure sags; at 0.4 s it shuts again and the
pressure recovers, overshooting by as much as the integrator has wound up.

The independent model is written here from the textbook (Astrom & Hagglund, *PID Controllers*,
1995, section 3.5, Fig. 3.12) and integrated by SciPy's LSODA at tight tolerances, two states::

    C dP/dt = sat(u) - a(t) K dP/(dP^2 + p_cr^2)^(1/4),       u = kp e + ki z,  e = P_set - P
    dz/dt   = e + (sat(u) - u) / (ki T_t)                      (T_t = inf: no anti-wind-up)

C the node's oil (V/beta), a(t) the valve's opening schedule, K and p_cr its orifice law.
linhydro's whole lab model (its pump component, its orifice, its node) must follow it within
0.2 % of the pressure swing at every sample, with and without anti-wind-up; and the
anti-wind-up must cut the overshoot (it is what it is for).
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from linhydro.lab import lab_from_dict
from nonlinear.model import simulate

LAB = """
[lab]
name = "Anti-wind-up check"
description = "One node, a PI-limited pump, a switching drain"

[fluid]
density = "870 kg/m^3"
bulk_modulus = "1.5 GPa"
kinematic_viscosity = "32 cSt"
air_release_fraction = 0.0

[hpu]
node = "hpu"
set_pressure = "3000 psi"
max_flow = "20 gpm"
kp = "2e-10 m^3/(s*Pa)"
ki = "8e-9 m^3/(s^2*Pa)"
anti_windup_time = "{t_t}"

[analysis]
node_volume = "2 L"

[[orifice]]
name = "drain"
from = "hpu"
to = "tank"
diameter = "3.5 mm"
opening = [["0 s", 0.0], ["0.1 s", 0.0], ["0.102 s", 1.0], ["0.4 s", 1.0], ["0.402 s", 0.0]]
"""


def _independent(lab, t_eval):
    pump, orf, fl = lab.pump, lab.orifices[0], lab.fluid
    c = sum(v.volume for v in lab.volumes if v.ports[0] == "hpu") / fl.bulk_modulus
    k, p_cr = orf.k(fl.density), orf.p_cr(fl.density, fl.kinematic_viscosity)
    kp, ki, qmax, p_set = pump.kp, pump.ki, pump.max_flow, pump.set_pressure
    t_t = pump.anti_windup_time if pump.anti_windup_time > 0 else math.inf
    times, opens = np.array(orf.opening.arrays())

    def f(t, x):
        p, z = x
        e = p_set - p
        u = kp * e + ki * z
        v = min(max(u, 0.0), qmax)
        dp = p - lab.tank_pressure
        q_out = np.interp(t, times, opens) * k * dp / (dp * dp + p_cr * p_cr) ** 0.25
        return [(v - q_out) / c, e + (v - u) / (ki * t_t)]

    # at rest at the set pressure, the valve shut, the pump delivering nothing
    sol = solve_ivp(f, (0.0, t_eval[-1]), [p_set, 0.0], method="LSODA", t_eval=t_eval, rtol=1e-10,
                    atol=[1e-3, 1e-12], max_step=1e-3)
    assert sol.success
    return sol.y[0]


@pytest.mark.parametrize("t_t", ["10 ms", "0 s"])
def test_the_pump_follows_the_textbook_back_calculation(t_t):
    lab = lab_from_dict(tomllib.loads(LAB.replace("{t_t}", t_t)))
    res = simulate(lab, 0.9, rtol=1e-8, sample_rate=5000)
    ref = _independent(lab, res.t)
    p = res.signals["hpu.pressure"]
    swing = ref.max() - ref.min()
    assert swing > 2e6                                  # the drain pulled the pressure well down
    assert res.signals["hpu.flow"].max() == pytest.approx(lab.pump.max_flow, rel=1e-6)   # it saturated
    assert np.max(np.abs(p - ref)) < 2e-3 * swing


def test_anti_windup_cuts_the_overshoot_as_the_textbook_says():
    # When the valve shuts the pump is still at Q_max: its P term alone needs e = -Q_max/kp to
    # throttle it, so most of the overshoot is proportional action; what the wound-up integrator
    # adds on top (1.3 MPa here in the independent model) is what the anti-wind-up removes.
    over, ref = {}, {}
    for t_t in ("10 ms", "0 s"):
        lab = lab_from_dict(tomllib.loads(LAB.replace("{t_t}", t_t)))
        res = simulate(lab, 0.9, rtol=1e-8, sample_rate=5000)
        over[t_t] = res.signals["hpu.pressure"].max() - lab.pump.set_pressure
        ref[t_t] = _independent(lab, res.t).max() - lab.pump.set_pressure
    cut, cut_ref = over["0 s"] - over["10 ms"], ref["0 s"] - ref["10 ms"]
    assert cut_ref > 0.1 * ref["0 s"]
    assert cut == pytest.approx(cut_ref, rel=0.02)
