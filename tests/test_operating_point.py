"""The linear operating point: node pressures from the flows the frames draw (issue 14, item 4).

An orifice's stated ``operating_flow`` (the seed's 8 gpm, section 3.2.2) sets the flow its
small-signal resistance is taken at, nothing else.  The steady pressures follow the mean flows
the loadframes actually draw: on the RC example (``seed_rc_filter``) LF1 idles before its step,
so its orifice passes only its valve's null leakage and drops almost nothing; LF2's 10 Hz sine
draws about 4 gpm, a quarter of the drop at 8 gpm.  Before the fix both accumulators sat at
2713 psi (the drop at 8 gpm), 215-286 psi below the nonlinear run, and their gas capacitance was
3.62e-11 instead of about 3.1e-11 m^3/Pa.
"""

import math

import numpy as np
import pytest

from linhydro.lab import load_lab
from linhydro.network import Network

PSI = 6894.757293168361
GPM = 6.309019640343866e-05


def _k(o, rho):
    # seed Eq. 2.2.1: Q = Cd A sqrt(2 dp / rho)
    return o.cd * math.pi * o.diameter**2 / 4 * math.sqrt(2 / rho)


def _c_gas(p, acc, beta):
    # C = V_gas/(n P) + V_F/beta, V_gas = V_T (P_pre/P)^(1/n)  (seed Eq. 2.2.8 differentiated)
    vg = acc.volume * (acc.precharge / p) ** (1 / acc.polytropic_exponent)
    return vg / (acc.polytropic_exponent * p) + (acc.volume - vg) / beta


@pytest.fixture(scope="module")
def rc():
    # the seed's RC case as the seed states it: every orifice linearised at 8 gpm (3.2.2; the
    # example leaves LF2's to the flow LF2 draws, its [[choice]] says why)
    from dataclasses import replace

    lab = load_lab("seed_rc_filter")
    lab = lab.replace(orifices=tuple(replace(o, operating_flow=8 * GPM) for o in lab.orifices))
    return lab, Network(lab)


def test_the_stated_flow_sets_the_resistance_and_the_drawn_flow_the_drop(rc):
    lab, net = rc
    rho = lab.fluid.density
    for o in lab.orifices:
        up, down = o.ports
        k = _k(o, rho)
        # the resistance at the stated 8 gpm: 2 Q0 / K^2 (Eq. 3.2.3; the seed's 7.81e9 Pa s/m^3)
        assert o.operating_flow == pytest.approx(8 * GPM, rel=1e-12)
        r = o.resistance(net.ctx)
        assert r == pytest.approx(2 * o.operating_flow / k**2, rel=1e-4)
        assert r == pytest.approx(7.81e9, rel=2e-3)
        # the drop at the flow the frame draws: (Q/K)^2 (the laminar blend's p_cr, 23 Pa, moves
        # it by p_cr^2/(2 dp^2) < 1e-6 here)
        q = net.op.flow[o.name]
        drop = net.op.pressure[up] - net.op.pressure[down]
        assert drop == pytest.approx((q / k) ** 2, rel=1e-6, abs=1.0)
    # LF2 draws about 4 gpm (tracked 10 Hz, 3 mm sine): its drop is about (4/8)^2 of the 287 psi at
    # 8 gpm, not 287 psi; LF1 idles: well under 1 psi
    q2 = net.op.flow["orifice_lf2"]
    assert 3.5 * GPM < q2 < 4.5 * GPM
    d1 = net.op.pressure["tap1"] - net.op.pressure["lf1"]
    d2 = net.op.pressure["tap2"] - net.op.pressure["lf2"]
    assert 0 <= d1 < 1 * PSI
    d_8gpm = (8 * GPM / _k(lab.orifices[1], rho)) ** 2
    assert d_8gpm == pytest.approx(287 * PSI, rel=0.01)
    assert d2 == pytest.approx(d_8gpm * (q2 / (8 * GPM)) ** 2, rel=1e-4)


def test_accumulator_pressures_and_capacitance_match_the_nonlinear_run(rc):
    """The nonlinear model's mean pressure at each accumulator over 1.5-4.5 s of steady running
    (LF1 steps at 5 s), against the linear operating point.

    Tolerance 5 psi (0.17 % of 3000 psi).  The linear mean flow of LF2 is the mean |v| of its
    tracked first harmonic (:meth:`Loadframe.tracked_velocity`), which leaves out the motion's
    higher harmonics and the valve's null leakage; 5 psi is 3.5 % of its 71 psi orifice drop, so
    a 1.7 % error of that flow (drop ~ Q^2).  The orifice's own flow is nearly steady (the RC
    stage's 0.56 Hz cutoff filters LF2's 20 Hz ripple), so the mean of its drop is the drop at
    its mean flow.  At 5 psi the gas capacitance (C ~ P^-(1 + 1/n)) moves 0.3 %, against the 15 %
    the 8-gpm drop made.
    """
    from nonlinear.model import simulate

    lab, net = rc
    run = simulate(lab, 4.5, sample_rate=1000)
    keep = run.t >= 1.5
    for acc in (a for a in lab.accumulators if a.side == "pressure"):
        node = acc.ports[0]
        p_nl = float(np.mean(run.signals[f"{node}.pressure"][keep]))
        p_lin = net.op.pressure[node]
        assert abs(p_lin - p_nl) < 5 * PSI, (node, p_lin / PSI, p_nl / PSI)
        beta = lab.fluid.bulk_modulus
        c_lin = acc.capacitance(net.ctx)
        # the component's C is the closed form at the linear pressure ...
        assert c_lin == pytest.approx(_c_gas(p_lin, acc, beta), rel=1e-12)
        # ... and the closed form at the nonlinear mean pressure within the 0.3 % above
        assert c_lin == pytest.approx(_c_gas(p_nl, acc, beta), rel=3e-3)
    # the accumulators sit near 2999 psi (LF1) and 2928 psi (LF2): C about 3.07e-11 and 3.19e-11
    # m^3/Pa, not the 3.62e-11 of 2713 psi
    acc = {a.name: a for a in lab.accumulators}
    beta = lab.fluid.bulk_modulus
    assert acc["acc_lf1"].capacitance(net.ctx) == pytest.approx(_c_gas(2999 * PSI, acc["acc_lf1"], beta), rel=3e-3)
    assert acc["acc_lf2"].capacitance(net.ctx) == pytest.approx(_c_gas(2928 * PSI, acc["acc_lf2"], beta), rel=3e-3)
    assert _c_gas(2713 * PSI, acc["acc_lf2"], beta) > 1.1 * acc["acc_lf2"].capacitance(net.ctx)
