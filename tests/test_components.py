"""Component physics against closed forms."""

import math

import numpy as np
import pytest

from linhydro.components.accumulator import capacitance_gas, gas_pressure, gas_volume, initial_oil_volume
from linhydro.components.loadframe import valve_coefficients, valve_max_area
from linhydro.components.orifice import (
    critical_pressure,
    flow_coefficient,
    orifice_flow,
    orifice_pressure_drop,
    orifice_resistance,
)

RHO = 880.0


def test_orifice_resistance_tends_to_seed_formula():
    # Eq. 3.2.3: R = 2 Q0 / K^2, K = Cd A sqrt(2/rho); 4 mm, Cd 0.6, 8 gpm -> the seed's 7.81e9
    k = 0.6 * math.pi * 0.002**2 * math.sqrt(2 / RHO)
    q0 = 8 * 3.785411784e-3 / 60
    p_cr = critical_pressure(0.004, k, 46e-6, 12.0)
    r = orifice_resistance(q0, k, p_cr)
    assert r == pytest.approx(2 * q0 / k**2, rel=1e-6)  # q0 / Q_cr ~ 300: laminar part negligible
    assert r == pytest.approx(7.81e9, rel=0.01)


def test_orifice_laminar_region_keeps_r_finite_and_inverse_is_exact():
    k = flow_coefficient(0.004, 0.6, RHO)
    p_cr = 1e4
    assert orifice_resistance(0.0, k, p_cr) == pytest.approx(math.sqrt(p_cr) / k, rel=1e-12)
    for q in (-3e-4, -1e-6, 0.0, 2e-7, 5e-4):
        dp = orifice_pressure_drop(q, k, p_cr)
        assert orifice_flow(dp, k, p_cr) == pytest.approx(q, rel=1e-10, abs=1e-18)
    # R is the derivative of the drop: central difference
    q, h = 2e-4, 1e-8
    num = (orifice_pressure_drop(q + h, k, p_cr) - orifice_pressure_drop(q - h, k, p_cr)) / (2 * h)
    assert orifice_resistance(q, k, p_cr) == pytest.approx(num, rel=1e-5)


def test_accumulator_gas_law_and_capacitance():
    v, pre, n, p = 1.8927e-3, 6.894757e6, 1.4, 20.684e6
    vg = gas_volume(p, v, pre, n)
    assert pre * v**n == pytest.approx(p * vg**n, rel=1e-12)            # Eq. 2.2.8
    assert initial_oil_volume(p, v, pre, n) == pytest.approx(v * (p ** (1 / n) - pre ** (1 / n)) / p ** (1 / n))
    c = capacitance_gas(p, v, pre, n, 0.0, 1.2e9)
    # C = -dV_gas/dP by central difference of the gas law
    h = 1.0
    num = -(gas_volume(p + h, v, pre, n) - gas_volume(p - h, v, pre, n)) / (2 * h)
    assert c == pytest.approx(num + (v - vg) / 1.2e9, rel=1e-6)   # gas + the oil it holds
    # the gas is >10x more compliant than the seed's V/beta
    assert c / (v / 1.207e9) > 10
    # below precharge only the port oil is compliant
    assert capacitance_gas(pre * 0.9, v, pre, n, 1e-4, 1.2e9) == pytest.approx(1e-4 / 1.2e9)
    # gas_pressure inverts the oil volume
    vo = initial_oil_volume(p, v, pre, n)
    assert gas_pressure(vo, v, pre, n, 0.01 * v) == pytest.approx(p, rel=1e-12)


def test_valve_area_and_coefficients():
    qr, dpr = 15 * 3.785411784e-3 / 60, 1000 * 6894.757
    a = valve_max_area(qr, dpr, 0.6, RHO)
    # one land at dP_r/2 passes the rated flow
    assert 0.6 * a * math.sqrt(2 * (dpr / 2) / RHO) == pytest.approx(qr, rel=1e-12)
    ps = 3000 * 6894.757
    kq, kc, kps = valve_coefficients(qr, dpr, ps, 6e-4)
    # Q_L = Q_r u sqrt(dp / dP_r): numeric derivatives
    ql = lambda u, dp: qr * u * np.sqrt(dp / dpr)  # noqa: E731
    u0 = 6e-4 / kq
    assert (ql(u0 + 1e-6, ps) - ql(u0 - 1e-6, ps)) / 2e-6 == pytest.approx(kq, rel=1e-9)
    assert (ql(u0, ps + 10) - ql(u0, ps - 10)) / 20 == pytest.approx(kps, rel=1e-6)
    assert kc == kps


def test_textbook_valve_coefficients_agree_with_the_four_land_model():
    # Away from null (u = 0.3, null opening 0.005 -> its effect ~ (delta/2u)^2 ~ 1e-4) the
    # four-land valve's flow gain into chamber A at P_A = P_s/2 is the textbook Kq of the
    # load-pressure summary, Q_r sqrt((P_s - P_t - P_L)/dP_r).
    from linhydro.components.loadframe import VALVE_P_CR, valve_jacobian

    qr, dpr, ps = 15 * 3.785411784e-3 / 60, 1000 * 6894.757, 3000 * 6894.757
    k_land = qr / math.sqrt(dpr / 2)
    j = valve_jacobian(0.3, ps, 0.0, ps / 2, ps / 2, k_land, VALVE_P_CR, 0.005, 0.0)
    kq, _, _ = valve_coefficients(qr, dpr, ps, 0.0)
    assert j[0, 0] == pytest.approx(kq, rel=1e-3)
