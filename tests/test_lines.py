"""Tests of linhydro.lines against closed forms and independent derivations.

Seed-like line (seed Table 2.1 / Sec. 2.2.2.2): d = 25.4 mm, rho = 880 kg/m^3,
nu = 46 cSt, beta = 1.207 GPa, L = 8 m and 5 m.  Every expected value below is a closed form, a
hand derivation written out in the comment, or a computation by a different route (mpmath,
sympy, brentq, the pi-section cascade); none is a number the code under test printed.
"""

from __future__ import annotations

import math
import warnings

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from linhydro import lines as P

D = 25.4e-3
R_BORE = D / 2
RHO = 880.0
NU = 46e-6
MU = RHO * NU
BETA = 1.207e9
C_SOUND = math.sqrt(BETA / RHO)  # 1171.1 m/s
AREA = math.pi * D**2 / 4


def z_lossless(s):
    return P.series_impedance_lossless(s, D, RHO)


def z_dissipative(s):
    return P.series_impedance_dissipative(s, D, RHO, NU)


def z_steady(s):
    """Per-length R + s I of the lumped model (Hagen-Poiseuille + plug-flow inertance)."""
    return 128 * MU / (math.pi * D**4) + s * RHO / AREA


def y_shunt(s):
    return P.shunt_admittance(s, D, BETA)


def jw(f):
    return 2j * np.pi * np.atleast_1d(np.asarray(f, dtype=float))


def closed_end(t):
    """Port 2 blocked (q2_out = 0): p1 = A p2, q1 = C p2 -> Z_in = A/C, p2/p1 = 1/A."""
    return t[:, 0, 0] / t[:, 1, 0], 1.0 / t[:, 0, 0]


def closed_end_from_y(y):
    """Port 2 blocked from a 2x2 admittance: q2 = Y21 p1 + Y22 p2 = 0."""
    det = y[:, 0, 0] * y[:, 1, 1] - y[:, 0, 1] * y[:, 1, 0]
    return y[:, 1, 1] / det, -y[:, 1, 0] / y[:, 1, 1]


def rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))


# ---------------------------------------------------------------------------------------------
# lumped constants
# ---------------------------------------------------------------------------------------------


def test_lumped_constants_closed_forms():
    assert P.area(D) == pytest.approx(math.pi * R_BORE**2, rel=1e-15)
    # Hagen-Poiseuille in the radius form 8 mu L / (pi r^4) is the same law written differently
    assert P.hagen_poiseuille_resistance(8.0, D, MU) == pytest.approx(
        8 * MU * 8.0 / (math.pi * R_BORE**4), rel=1e-14
    )
    # hand: 128 * 0.04048 * 8 / (pi * 0.0254^4) = 41.45 / 1.3076e-6 = 3.170e7 Pa s/m^3
    assert P.hagen_poiseuille_resistance(8.0, D, MU) == pytest.approx(3.170e7, rel=1e-3)
    assert P.inertance(5.0, D, RHO) == pytest.approx(RHO * 5.0 / AREA, rel=1e-15)
    # C = V / beta: the oil volume of the line over the bulk modulus
    assert P.line_capacitance(5.0, D, BETA) == pytest.approx(AREA * 5.0 / BETA, rel=1e-15)
    assert P.effective_bulk_modulus(BETA) == BETA  # rigid wall
    assert P.effective_bulk_modulus(BETA, BETA) == pytest.approx(BETA / 2, rel=1e-15)
    assert P.effective_bulk_modulus(BETA, 4 * BETA) == pytest.approx(0.8 * BETA, rel=1e-15)


# ---------------------------------------------------------------------------------------------
# steady friction
# ---------------------------------------------------------------------------------------------


def test_friction_laminar_is_64_over_re():
    re = np.array([1.0, 10.0, 500.0, 1999.0, 2000.0])
    np.testing.assert_allclose(P.friction_factor(re), 64.0 / re, rtol=1e-15)


def test_friction_continuous_at_regime_borders_and_linear_between():
    f_l = 64.0 / 2000.0
    f_t = 1.0 / (-1.8 * math.log10(6.9 / 4000.0)) ** 2  # Haaland, smooth, Re_T = 4000
    # continuity: a jump of dRe = 1e-6 may change f by at most |df/dRe| dRe ~ 1e-11 relative
    for re_b in (2000.0, 4000.0):
        lo, hi = P.friction_factor(np.array([re_b - 1e-6, re_b + 1e-6]))
        assert hi == pytest.approx(lo, rel=1e-9)
    assert float(P.friction_factor(4000.0)) == pytest.approx(f_t, rel=1e-14)
    # transition: straight line between (Re_L, f_L) and (Re_T, f_T)
    assert float(P.friction_factor(3000.0)) == pytest.approx((f_l + f_t) / 2, rel=1e-14)
    assert float(P.friction_factor(2500.0)) == pytest.approx(0.75 * f_l + 0.25 * f_t, rel=1e-14)


def test_friction_zero_re_vectorised_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f = P.friction_factor(np.array([[0.0, 1e3], [3e3, 1e5]]))
    assert f.shape == (2, 2)
    assert f[0, 0] == np.inf  # 64/Re; the finite q = 0 limit lives in darcy_pressure_drop
    assert np.all(np.isfinite(f[[0, 1, 1], [1, 0, 1]]))
    assert np.shape(P.friction_factor(1e4)) == ()
    with pytest.raises(ValueError):
        P.friction_factor(-1.0)


def colebrook(re, eps):
    """Colebrook-White 1/sqrt(f) = -2 log10(eps/3.7 + 2.51/(Re sqrt(f))), solved by brentq."""
    x = brentq(lambda x: x + 2 * math.log10(eps / 3.7 + 2.51 * x / re), 0.5, 100.0, xtol=1e-14)
    return 1.0 / x**2


def test_haaland_against_colebrook():
    # Haaland (1983) states +-1.5 % against Colebrook; allow 2 %.
    for re in np.logspace(4, 6, 13):
        assert float(P.friction_factor(re)) == pytest.approx(colebrook(re, 0.0), rel=0.02)
    for eps in (1e-4, 1e-3, 1e-2):
        for re in np.logspace(np.log10(4000), 8, 9):
            assert float(P.friction_factor(re, eps)) == pytest.approx(colebrook(re, eps), rel=0.02)


def test_darcy_pressure_drop():
    length = 8.0
    r_hp = 128 * MU * length / (math.pi * D**4)
    q_per_re = AREA * NU / D  # q at Re = 1
    assert float(P.darcy_pressure_drop(0.0, length, D, RHO, NU)) == 0.0
    q = q_per_re * np.array([1e-9, 1.0, 100.0, 1999.0, 2000.0, 2500.0, 3999.0, 4000.0, 1e5])
    dp = P.darcy_pressure_drop(q, length, D, RHO, NU, 1e-4)
    np.testing.assert_array_equal(P.darcy_pressure_drop(-q, length, D, RHO, NU, 1e-4), -dp)  # odd
    # laminar: exactly Hagen-Poiseuille, including the slope at q -> 0 (no 0/0)
    np.testing.assert_allclose(dp[:5], r_hp * q[:5], rtol=1e-13)
    # everywhere: the textbook form f (L/D) rho/(2 A^2) q|q| with f from Eq. 2.2.6
    re = q / q_per_re
    f = P.friction_factor(re, 1e-4)
    np.testing.assert_allclose(dp, f * length / D * RHO / (2 * AREA**2) * q * np.abs(q), rtol=1e-12)
    # continuity at the regime borders (dp changes by at most its slope times dq)
    for re_b in (2000.0, 4000.0):
        qb = re_b * q_per_re * np.array([1 - 1e-10, 1 + 1e-10])
        lo, hi = P.darcy_pressure_drop(qb, length, D, RHO, NU)
        assert hi == pytest.approx(lo, rel=1e-8)


# ---------------------------------------------------------------------------------------------
# segment count (seed Eqs. 2.2.2-2.2.3)
# ---------------------------------------------------------------------------------------------


def test_segments_for_frequency_hand_computation():
    # c = sqrt(1.207e9 / 880) = 1171.15 m/s
    # f = 10 Hz:  lambda = 117.1 m, 0.15 lambda = 17.57 m, 8 / 17.57 = 0.455 -> N = 1
    # f = 200 Hz: lambda = 5.856 m, 0.15 lambda = 0.8784 m, 8 / 0.8784 = 9.11 -> N = 10
    #             5 / 0.8784 = 5.69 -> N = 6
    assert P.segments_for_frequency(8.0, C_SOUND, 10.0) == 1
    assert P.segments_for_frequency(8.0, C_SOUND, 200.0) == 10
    assert P.segments_for_frequency(5.0, C_SOUND, 200.0) == 6
    assert P.segments_for_frequency(1e-3, C_SOUND, 1.0) == 1  # at least one
    # exactly 4 segment lengths -> 4, not 5
    assert P.segments_for_frequency(4 * 0.15 * C_SOUND / 200.0, C_SOUND, 200.0) == 4
    # 1.1 m in 0.1 m segments is 11, although 1.1 / 0.1 = 11.000000000000002 in floating point
    assert P.segments_for_frequency(1.1, 1.0, 1.0, fraction=0.1) == 11
    with pytest.raises(ValueError):
        P.segments_for_frequency(8.0, C_SOUND, 0.0)


# ---------------------------------------------------------------------------------------------
# exact line: lossless quarter-wave resonances
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("length", [8.0, 5.0])
def test_lossless_closed_line_quarter_wave(length):
    f_quarter = [(2 * k - 1) * C_SOUND / (4 * length) for k in (1, 2, 3)]
    f_half = [k * C_SOUND / (2 * length) for k in (1, 2)]

    def a_elem(f):
        return P.abcd(jw(f), length, z_lossless, y_shunt)[0, 0, 0]

    # A = cosh(gamma L) is real for the lossless line; its zeros are the quarter-wave frequencies
    for fk in f_quarter:
        assert abs(a_elem(fk).imag) < 1e-12
        root = brentq(lambda f: a_elem(f).real, 0.9 * fk, 1.1 * fk, xtol=1e-12)
        assert root == pytest.approx(fk, rel=1e-10)

    # on a grid of spacing df the peak of |p2/p1| = 1/|cosh| is the grid point nearest f_k
    df = 0.01
    f = np.arange(1.0, 3.2 * f_quarter[0] * 5 / 3, df)  # beyond f_3 = 5 f_1
    t = P.abcd(jw(f), length, z_lossless, y_shunt)
    z_in, h = P.closed_end_response(P.abcd_to_admittance(t))
    z_t, h_t = closed_end(t)
    # admittance route == four-pole route; det Y = (AD - 1)/B^2 cancels near the half-wave
    # frequencies (B, C -> 0), so the rounding there grows like eps |AD| / |BC|
    ad, bc = t[:, 0, 0] * t[:, 1, 1], t[:, 0, 1] * t[:, 1, 0]
    assert np.all(np.abs(z_in - z_t) <= 1e-13 * np.abs(z_t) * (1 + np.abs(ad / bc)))
    np.testing.assert_allclose(h, h_t, rtol=1e-12)
    for fk in f_quarter:
        win = np.abs(f - fk) < C_SOUND / (8 * length)
        assert abs(f[win][np.argmax(np.abs(h[win]))] - fk) <= df
        # Z_in = Zc coth(j theta) = -j Zc cot(theta): zero at the quarter wave, phase -90 -> +90
        assert abs(f[win][np.argmin(np.abs(z_in[win]))] - fk) <= df
        below, above = P.abcd(jw([fk - 0.05, fk + 0.05]), length, z_lossless, y_shunt)
        assert np.angle(below[0, 0] / below[1, 0]) == pytest.approx(-np.pi / 2, abs=1e-9)
        assert np.angle(above[0, 0] / above[1, 0]) == pytest.approx(np.pi / 2, abs=1e-9)
    # |Z_in| itself peaks (poles of cot) at the half-wave frequencies k c/(2L)
    for fk in f_half:
        win = np.abs(f - fk) < C_SOUND / (8 * length)
        assert abs(f[win][np.argmax(np.abs(z_in[win]))] - fk) <= df


def test_propagation_constant_branch_and_characteristic_impedance():
    s = np.concatenate([jw(np.logspace(-1, 4, 30)), -jw(np.logspace(-1, 4, 30)), [1.0 + 5j]])
    for z in (z_lossless(s), z_dissipative(s)):
        g = P.propagation_constant(z, y_shunt(s))
        zc = P.characteristic_impedance(z, y_shunt(s))
        assert np.all(g.real >= 0)
        np.testing.assert_allclose(g * zc, z, rtol=1e-13)
        np.testing.assert_allclose(g / zc, y_shunt(s), rtol=1e-13)
    # lossless: gamma = s/c, Zc = rho c / A
    g = P.propagation_constant(z_lossless(s[:30]), y_shunt(s[:30]))
    np.testing.assert_allclose(g, s[:30] / C_SOUND, rtol=1e-14)
    zc = P.characteristic_impedance(z_lossless(s[:30]), y_shunt(s[:30]))
    np.testing.assert_allclose(zc, RHO * C_SOUND / AREA, rtol=1e-14)
    # dissipative waves decay strictly
    assert np.all(P.propagation_constant(z_dissipative(s[:30]), y_shunt(s[:30])).real > 0)


# ---------------------------------------------------------------------------------------------
# exact line: the laminar (Womersley) series impedance
# ---------------------------------------------------------------------------------------------


def viscous_factor_mpmath(x):
    """F = Z / (8 rho nu / (pi r^4)) from the *literal* formula, 30 digits, via mpmath.

    Z = (rho s / A) / (1 - 2 J1(x) / (x J0(x))), s = -nu x^2 / r^2, so
    F = (rho s / A) / (1 - ...) * pi r^4 / (8 rho nu) = -(x^2 / 8) / (1 - 2 J1/(x J0)).
    """
    with mpmath.workdps(30):
        xm = mpmath.mpc(x)
        g = 2 * mpmath.besselj(1, xm) / (xm * mpmath.besselj(0, xm))
        return complex(-(xm**2 / 8) / (1 - g))


def s_of_x(abs_x, angle_s):
    """s with |x| = |j r sqrt(s/nu)| = abs_x and arg(s) = angle_s."""
    return abs_x**2 * NU / R_BORE**2 * np.exp(1j * angle_s)


R_PER_LENGTH = 128 * MU / (math.pi * D**4)


def test_dissipative_matches_literal_formula_in_high_precision():
    # scipy's AMOS Bessel functions carry ~1e-14 relative error; allow 1e-11
    for angle in (np.pi / 2, np.pi / 4, 0.0, -np.pi / 2, 2.5):
        for ax in (1e-3, 0.1, 0.9, 1.1, 5.0, 50.0, 500.0):
            s = s_of_x(ax, angle)
            x = 1j * R_BORE * np.sqrt(s / NU)
            got = P.series_impedance_dissipative(s, D, RHO, NU) / R_PER_LENGTH
            assert got == pytest.approx(viscous_factor_mpmath(x), rel=1e-11)


def test_dissipative_low_frequency_limit():
    length = 8.0
    r_hp = 128 * MU * length / (math.pi * D**4)
    # s = 0 exactly, and |s| so small that the 4/3-inertance term r^2 s/(6 nu) is < 1e-7
    for s in (0.0, 1e-7j, 1e-7 * (1 + 1j), 1e-7):
        assert complex(z_dissipative(s)) * length == pytest.approx(r_hp, rel=1e-6)
        t = P.abcd(s, length, z_dissipative, y_shunt)[0]
        assert t[0, 1] == pytest.approx(r_hp, rel=1e-6)  # B -> R_HP: a pure resistor at DC
        assert t[0, 0] == pytest.approx(1.0, rel=1e-6)
    # next orders by sympy's series of F = x^2 J0(x) / (8 J2(x)) (independent of the
    # implementation's power-series division): F = 1 - x^2/6 - x^4/1152 - x^6/34560 + ...
    # With x^2 = -r^2 s / nu: Z = R' + s (4/3) rho / A - rho s^2 / (144 pi nu) + ...
    xs = sp.symbols("x")
    ser = sp.series(xs**2 * sp.besselj(0, xs) / (8 * sp.besselj(2, xs)), xs, 0, 30).removeO()
    poly = sp.lambdify(xs, ser, "numpy")
    assert sp.simplify(ser.coeff(xs, 2) + sp.Rational(1, 6)) == 0
    for ax in (1e-3, 0.05, 0.3, 0.9):
        for angle in (np.pi / 2, 0.0, -1.0):
            s = s_of_x(ax, angle)
            x = 1j * R_BORE * np.sqrt(s / NU)
            # the series converges for |x| < j_{2,1} = 5.1356 (first zero of J2), coefficients
            # fall ~1/26 per power of x^2; truncation after x^28 leaves < 1e-20 at |x| <= 0.9
            assert complex(z_dissipative(s)) / R_PER_LENGTH == pytest.approx(poly(x), rel=1e-13)
        s = 1e-3j  # first-order check of the 4/3 plug-flow inertance: error O(s^2) ~ 1e-10
        z = complex(z_dissipative(s))
        assert (z - R_PER_LENGTH) / s == pytest.approx(4 / 3 * RHO / AREA, rel=1e-4)


def test_dissipative_high_frequency_limit():
    # Hankel: I_n(y) ~ e^y / sqrt(2 pi y) (1 - (4n^2-1)/(8y) + (4n^2-1)(4n^2-9)/(2 (8y)^2)),
    # so I0/I2 = (1 + 1/(8y) + 9/(128y^2)) / (1 - 15/(8y) + 105/(128y^2)) = 1 + 2/y + 3/y^2 + ..
    # and Z_diss/Z_lossless = J0(x)/(-J2(x)) = I0(y)/I2(y), y = r sqrt(s/nu), |y| = |x|.
    prev = math.inf
    for f in (1e3, 1e4, 1e5, 1e6):
        s = complex(jw(f)[0])
        y = R_BORE * np.sqrt(s / NU)
        ratio = complex(z_dissipative(s) / z_lossless(s))
        dev = abs(ratio - 1)
        # leading term 2/|x| exactly; the next, 3/|x|^2, makes dev slightly *larger* than 2/|x|
        assert abs(ratio - 1 - 2 / y) <= 4 / abs(y) ** 2
        assert 2 / abs(y) * (1 - 2 / abs(y)) <= dev <= 2 / abs(y) * (1 + 2 / abs(y))
        assert dev < prev
        prev = dev


def test_bessel_series_and_jve_branches_agree(monkeypatch):
    # Both evaluations are exact to rounding for 0.3 <= |x| <= 2.5 (the series of 16 terms has
    # truncation (|x|^2/4)^16 / (16!)^2 < 1e-20 there; AMOS is accurate to ~1e-14), so they must
    # agree to ~1e-13 -- in particular across the switch-over |x| = BESSEL_SERIES_LIMIT.
    s = np.array([s_of_x(ax, a) for ax in np.linspace(0.3, 2.5, 12) for a in (np.pi / 2, 0, -2)])
    monkeypatch.setattr(P, "BESSEL_SERIES_LIMIT", 0.0)
    z_bessel = z_dissipative(s)
    monkeypatch.setattr(P, "BESSEL_SERIES_LIMIT", 10.0)
    z_series = z_dissipative(s)
    monkeypatch.undo()
    np.testing.assert_allclose(z_series, z_bessel, rtol=1e-13)
    lim = P.BESSEL_SERIES_LIMIT
    pair = np.array([s_of_x(lim * (1 - 1e-12), np.pi / 2), s_of_x(lim * (1 + 1e-12), np.pi / 2)])
    zb, za = z_dissipative(pair)
    assert za == pytest.approx(zb, rel=1e-11)  # Z'(s) s / Z ~ 1 so a 2e-12 step moves ~1e-12


# ---------------------------------------------------------------------------------------------
# exact line: reciprocity and passivity
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("z_fun", [z_lossless, z_dissipative])
@pytest.mark.parametrize("length", [8.0, 5.0])
def test_exact_line_reciprocal(z_fun, length):
    s = jw(np.logspace(-1, np.log10(2000), 400))
    t = P.abcd(s, length, z_fun, y_shunt)
    det = t[:, 0, 0] * t[:, 1, 1] - t[:, 0, 1] * t[:, 1, 0]
    np.testing.assert_allclose(det, 1.0, rtol=0, atol=1e-10)
    y = P.abcd_to_admittance(t)
    np.testing.assert_allclose(y[:, 0, 1], y[:, 1, 0], rtol=1e-10)
    np.testing.assert_allclose(y[:, 0, 0], y[:, 1, 1], rtol=1e-10)  # symmetric line


@pytest.mark.parametrize("length", [8.0, 5.0])
def test_dissipative_line_passive(length):
    s = jw(np.logspace(-1, np.log10(2000), 3000))
    t = P.abcd(s, length, z_dissipative, y_shunt)
    z_in, _ = closed_end(t)
    # a closed passive line absorbs mean power: Re Z_in >= 0 (up to rounding of |Z_in|)
    assert np.all(z_in.real >= -1e-12 * np.abs(z_in))
    # stronger: the Hermitian part of the 2x2 admittance is positive semidefinite
    y = P.abcd_to_admittance(t)
    herm = (y + np.conj(np.swapaxes(y, 1, 2))) / 2
    eig = np.linalg.eigvalsh(herm)
    assert np.all(eig >= -1e-12 * np.abs(y).max(axis=(1, 2))[:, None])
    # and the distributed resistance Re Z' is at least Hagen-Poiseuille's (more at high f)
    assert np.all(z_dissipative(s).real >= R_PER_LENGTH * (1 - 1e-12))


@settings(max_examples=60, deadline=None)
@given(
    d=st.floats(5e-3, 50e-3),
    length=st.floats(0.5, 50.0),
    nu=st.floats(1e-6, 1e-4),
    f=st.floats(0.1, 2000.0),
)
def test_exact_line_reciprocal_property(d, length, nu, f):
    s = jw(f)
    t = P.abcd(
        s,
        length,
        P.series_impedance_dissipative(s, d, RHO, nu),
        P.shunt_admittance(s, d, BETA),
    )[0]
    # det = cosh^2 - sinh^2 cancels: rounding is ~1e-16 * |AD| (|cosh| can be ~1e8 here)
    det = t[0, 0] * t[1, 1] - t[0, 1] * t[1, 0]
    assert abs(det - 1) <= 1e-12 * (abs(t[0, 0] * t[1, 1]) + 1)
    y = P.abcd_to_admittance(t[None])[0]
    assert abs(y[0, 1] - y[1, 0]) <= 1e-12 * (abs(t[0, 0] * t[1, 1]) + 1) * abs(y[1, 0])


def test_abcd_to_admittance_inverts_four_pole():
    # pick (p2, q2_out), map with T, check Y (p1, p2) = (q1, -q2_out) for a general (det != 1) T
    rng = np.random.default_rng(1)
    t = rng.normal(size=(5, 2, 2)) + 1j * rng.normal(size=(5, 2, 2))
    p2, q2o = rng.normal(size=5) + 1j, rng.normal(size=5) - 1j
    p1 = t[:, 0, 0] * p2 + t[:, 0, 1] * q2o
    q1 = t[:, 1, 0] * p2 + t[:, 1, 1] * q2o
    y = P.abcd_to_admittance(t)
    np.testing.assert_allclose(y[:, 0, 0] * p1 + y[:, 0, 1] * p2, q1, rtol=1e-12)
    np.testing.assert_allclose(y[:, 1, 0] * p1 + y[:, 1, 1] * p2, -q2o, rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# lumped segmented line
# ---------------------------------------------------------------------------------------------


def test_lumped_line_structure():
    lp = P.lumped_line(8.0, D, RHO, NU, BETA, 3)
    assert lp.nports == 2 and lp.inputs == () and lp.outputs == ()
    assert lp.states == ("q0", "q1", "q2", "p1", "p2")
    assert lp.A.shape == (5, 5) and lp.B.shape == (5, 2) and lp.C.shape == (2, 5)
    c_seg = AREA * (8.0 / 3) / BETA
    np.testing.assert_allclose(lp.port_capacitance, [c_seg / 2, c_seg / 2], rtol=1e-15)
    # open-circuit modes of an R-L-C ladder with R > 0 all decay
    assert np.all(np.linalg.eigvals(lp.A).real < 0)
    with pytest.raises(ValueError):
        P.lumped_line(8.0, D, RHO, NU, BETA, 0)


def test_lumped_single_segment_closed_form():
    # one pi section: shunt sC/2, series z = R + sI, shunt sC/2
    length = 5.0
    s = jw([0.5, 20.0, 130.0])
    lp = P.lumped_line(length, D, RHO, NU, BETA, 1)
    z = 128 * MU * length / (math.pi * D**4) + s * RHO * length / AREA
    yc = s * AREA * length / BETA / 2
    expect = np.empty((3, 2, 2), complex)
    expect[:, 0, 0] = expect[:, 1, 1] = 1 / z + yc
    expect[:, 0, 1] = expect[:, 1, 0] = -1 / z
    np.testing.assert_allclose(lp.response(s), expect, rtol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 7])
def test_lumped_line_dc_and_low_frequency(n):
    length = 8.0
    lp = P.lumped_line(length, D, RHO, NU, BETA, n)
    r_tot = 128 * MU * length / (math.pi * D**4)
    # DC: the n resistances in series, no storage
    y0 = lp.response(0.0)[0]
    np.testing.assert_allclose(y0, np.array([[1, -1], [-1, 1]]) / r_tot, rtol=1e-12)
    # blocked far end, low frequency: the whole oil volume as one capacitor, Z_in ~ 1/(s C_tot);
    # the correction is ~ s R_tot C_tot / 3 ~ 1e-7 at 1 mHz
    c_tot = AREA * length / BETA
    s = jw(1e-3)
    z_in, h = closed_end_from_y(lp.response(s))
    assert complex(z_in[0] * s[0] * c_tot) == pytest.approx(1.0, rel=1e-5)
    assert complex(h[0]) == pytest.approx(1.0, rel=1e-5)


@pytest.mark.parametrize("n", [1, 2, 5, 13])
def test_lumped_line_equals_pi_cascade(n):
    # state space of the ladder vs the product of n pi-section four-poles: same network
    s = jw(np.linspace(0.7, 250.0, 60))
    y_ss = P.lumped_line(8.0, D, RHO, NU, BETA, n).response(s)
    y_casc = P.abcd_to_admittance(P.lumped_line_abcd(s, 8.0, D, RHO, NU, BETA, n))
    np.testing.assert_allclose(y_ss, y_casc, rtol=1e-8)


def lumped_errors(length, n, s, z_ref):
    """Relative errors of Z_in and p2/p1 (port 2 blocked): LinearPort.response vs exact line."""
    z_in, h = closed_end_from_y(P.lumped_line(length, D, RHO, NU, BETA, n).response(s))
    z_ex, h_ex = closed_end(P.abcd(s, length, z_ref, y_shunt))
    return rel(z_in, z_ex), rel(h, h_ex)


@pytest.mark.parametrize("length", [8.0, 5.0])
def test_lumped_converges_second_order_to_distributed_rlc(length):
    f = 0.8 * C_SOUND / (4 * length)
    s = jw(f)
    ns = [2, 4, 8, 16, 32]
    e = np.array([np.concatenate(lumped_errors(length, n, s, z_steady)) for n in ns])
    assert np.all(np.diff(e, axis=0) < 0)  # monotone, both Z_in and p2/p1
    # pi sections are a 2nd-order discretisation: e(n)/e(2n) = 4 (1 + O(theta^2)), theta =
    # omega (L/n) / c the electrical length of one segment
    for i, n in enumerate(ns[:-1]):
        theta = 2 * np.pi * f * length / n / C_SOUND
        np.testing.assert_allclose(e[i] / e[i + 1], 4.0, rtol=theta**2)


def test_lumped_does_not_converge_to_dissipative_line():
    # as n -> inf the ladder becomes the distributed line with *steady* R' + s rho/A, so its
    # error against the Womersley line tends to the model error e_m; by the triangle inequality
    # |e_d(n) - e_m| <= |lumped - steady| / |dissipative| = e_s(n) |steady| / |dissipative|
    length = 8.0
    s = jw(0.8 * C_SOUND / (4 * length))
    z_d, h_d = closed_end(P.abcd(s, length, z_dissipative, y_shunt))
    z_s, h_s = closed_end(P.abcd(s, length, z_steady, y_shunt))
    e_model = rel(z_s, z_d), rel(h_s, h_d)
    for n in (4, 8, 16, 32):
        e_d = lumped_errors(length, n, s, z_dissipative)
        e_s = lumped_errors(length, n, s, z_steady)
        assert abs(e_d[0] - e_model[0]) <= e_s[0] * abs(z_s / z_d) * (1 + 1e-9)
        assert abs(e_d[1] - e_model[1]) <= e_s[1] * abs(h_s / h_d) * (1 + 1e-9)
    # the floor is physical: at 29 Hz, |x| = 25, so the Womersley inertance is ~ (1 + sqrt2/25)
    # of plug flow, the wave ~3 % slower, and near the quarter wave Z_in = -j Zc cot(theta) is
    # ~4x as sensitive to theta -- well above a 5 % bound
    assert e_model[0][0] > 0.05 and e_model[1][0] > 0.05


def check_bound_with_linearport(length, f_max, n, bound, n_freq, z_ref):
    """Max relative error on the segments_for_error grid, computed from LinearPort.response."""
    s = jw(np.arange(1, n_freq + 1) * f_max / n_freq)
    e_z, e_h = lumped_errors(length, n, s, z_ref)
    return max(e_z.max(), e_h.max())


@pytest.mark.parametrize(
    ("length", "f_max", "reference", "z_ref"),
    [(8.0, 20.0, "dissipative", z_dissipative), (5.0, 100.0, "steady", z_steady)],
)
def test_segments_for_error_is_smallest(length, f_max, reference, z_ref):
    n_freq = 400
    n, err = P.segments_for_error(
        length, D, RHO, NU, BETA, f_max, 0.05, n_freq=n_freq, reference=reference
    )
    e_n = check_bound_with_linearport(length, f_max, n, 0.05, n_freq, z_ref)
    assert e_n <= 0.05
    assert err == pytest.approx(e_n, rel=1e-6)
    assert n > 1
    assert check_bound_with_linearport(length, f_max, n - 1, 0.05, n_freq, z_ref) > 0.05


def test_segments_for_error_unreachable_for_dissipative_line_through_resonances():
    # L = 8 m, f_max = 200 Hz spans five quarter-wave resonances; there the Womersley friction
    # damps several times more than R_HP (Re Z'/R' ~ sqrt2 |x|/8 ~ 5 at 37 Hz), so the
    # lightly damped lumped peaks cannot come within 5 % for any n
    with pytest.raises(ValueError, match="no n <= 400"):
        P.segments_for_error(8.0, D, RHO, NU, BETA, 200.0, 0.05, n_freq=200)


def test_a_lines_cascade_response_is_its_state_space_response():
    # Line.lumped_response (pi-section cascade) and Line.linear(ctx).response (the state space the
    # network assembles) are one system; a 12 m line at 239 segments, where the dense solve is slow.
    from linhydro.components import Line
    from linhydro.components.base import LinearContext
    from linhydro.fluid import Fluid

    fl = Fluid(density=870.0, bulk_modulus=1.5e9, kinematic_viscosity=32e-6)
    ln = Line.from_table("run", {"from": "a", "to": "b", "length": "12 m", "inner_diameter": "1 in"}, "line[0]")
    ctx = LinearContext(fl, {"a": 2e7, "b": 2e7}, {}, line_segments={"run": 239})
    s = 2j * np.pi * np.array([0.5, 7.0, 55.0, 180.0])
    fast = ln.lumped_response(s, ctx)
    dense = ln.linear(ctx).response(s)
    assert np.allclose(fast, dense, rtol=1e-7, atol=1e-7 * np.abs(dense).max())
