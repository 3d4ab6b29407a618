"""Hydraulic lines: steady friction, the segmented lumped model and the exact distributed line.

All quantities are SI: lengths [m], pressures [Pa], flows [m^3/s], density ``rho`` [kg/m^3],
kinematic viscosity ``nu`` [m^2/s], dynamic viscosity ``mu`` [Pa s], bulk moduli [Pa].

Three descriptions of one circular line of length L and inner diameter d, radius r = d/2:

* steady friction -- the Darcy drop with the piecewise friction factor of the seed thesis
  (Eqs. 2.2.5-2.2.6, after White and Haaland);
* the segmented lumped R-L-C model of the seed thesis (Eqs. 2.2.2-2.2.7, the Simscape Fluids
  "segmented pipeline" after Streeter), linearised around zero mean flow, as a
  :class:`~linhydro.linear.LinearPort`;
* the exact distributed line as a four-pole (ABCD) matrix, with either lossless or laminar
  frequency-dependent (Womersley / D'Souza-Oldenburger) series impedance.

Sign convention of the four-pole: ``(p1, q1) = T (p2, q2_out)``, q1 into the line at port 1,
q2_out out of the line at port 2.  :func:`abcd_to_admittance` converts to the
:mod:`linhydro.linear` convention (both flows *into* the line).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from linhydro.linear import LinearPort

__all__ = [
    "darcy_drop",
    "area",
    "hagen_poiseuille_resistance",
    "inertance",
    "line_capacitance",
    "effective_bulk_modulus",
    "reynolds_number",
    "friction_factor",
    "darcy_pressure_drop",
    "segments_for_frequency",
    "series_impedance_lossless",
    "series_impedance_dissipative",
    "shunt_admittance",
    "propagation_constant",
    "characteristic_impedance",
    "abcd",
    "abcd_to_admittance",
    "lumped_line",
    "closed_end_response",
    "lumped_line_abcd",
    "segments_for_error",
    "series_impedance_unsteady",
    "unsteady_friction_drop",
    "unsteady_friction_rates",
    "TRIKHA_M",
    "TRIKHA_N",
]

#: |x| below which the viscous factor is evaluated by its power series instead of Bessel functions.
BESSEL_SERIES_LIMIT = 1.0
_SERIES_TERMS = 16

ImpedanceSpec = ArrayLike | Callable[[NDArray[np.complex128]], ArrayLike]


# --------------------------------------------------------------------------------------------
# Lumped constants
# --------------------------------------------------------------------------------------------


def area(d: float) -> float:
    """Bore area ``A = pi d^2 / 4`` [m^2].

    Parameters
    ----------
    d : float
        Inner diameter [m].
    """
    return math.pi * d * d / 4.0


def hagen_poiseuille_resistance(length: float, d: float, mu: float) -> float:
    """Laminar resistance ``R = 128 mu L / (pi d^4)`` [Pa s/m^3] (Hagen-Poiseuille).

    Source: fully developed laminar pipe flow, e.g. White, *Fluid Mechanics*, Ch. 6; it is
    also the laminar branch f = 64/Re of seed Eqs. 2.2.5-2.2.6.

    Parameters
    ----------
    length, d : float
        Line length and inner diameter [m].
    mu : float
        Dynamic viscosity [Pa s].
    """
    return 128.0 * mu * length / (math.pi * d**4)


def inertance(length: float, d: float, rho: float) -> float:
    """Fluid inertance ``I = rho L / A`` [Pa s^2/m^3] (seed Eq. 2.2.4, ``dQ/dt = dP A/(rho L)``).

    Parameters
    ----------
    length, d : float
        Line length and inner diameter [m].
    rho : float
        Density [kg/m^3].
    """
    return rho * length / area(d)


def line_capacitance(length: float, d: float, beta_e: float) -> float:
    """Hydraulic capacitance ``C = V / beta_e = A L / beta_e`` [m^3/Pa] (seed Eq. 2.2.7).

    Parameters
    ----------
    length, d : float
        Line length and inner diameter [m].
    beta_e : float
        Effective bulk modulus [Pa] (see :func:`effective_bulk_modulus`).
    """
    return area(d) * length / beta_e


def effective_bulk_modulus(beta_fluid: float, beta_wall: float = math.inf) -> float:
    """Series combination ``1/beta_e = 1/beta_fluid + 1/beta_wall`` [Pa].

    Fluid and wall compliance add (Merritt, *Hydraulic Control Systems*, 1967, Ch. 2).  For a
    thin-walled tube ``beta_wall = E t / d``; ``beta_wall = inf`` is a rigid wall.

    Parameters
    ----------
    beta_fluid : float
        Bulk modulus of the oil [Pa].
    beta_wall : float, optional
        Equivalent bulk modulus of the wall [Pa]; ``inf`` (default) for a rigid wall.
    """
    return 1.0 / (1.0 / beta_fluid + 1.0 / beta_wall)


# --------------------------------------------------------------------------------------------
# Steady friction (seed Eqs. 2.2.5-2.2.6)
# --------------------------------------------------------------------------------------------


def reynolds_number(q: ArrayLike, d: float, nu: float) -> NDArray[np.float64]:
    """Reynolds number ``Re = |q| d / (A nu) = 4 |q| / (pi d nu)`` (non-negative).

    Parameters
    ----------
    q : array_like
        Volume flow [m^3/s] (either sign).
    d : float
        Inner diameter [m].
    nu : float
        Kinematic viscosity [m^2/s].
    """
    return np.abs(np.asarray(q, dtype=float)) * d / (area(d) * nu)


def _haaland(re: NDArray[np.float64], rel_roughness: float) -> NDArray[np.float64]:
    """Haaland (1983): ``1/sqrt(f) = -1.8 log10(6.9/Re + (eps/3.7)^1.11)`` for Re > 0."""
    return 1.0 / (-1.8 * np.log10(6.9 / re + (rel_roughness / 3.7) ** 1.11)) ** 2


def _friction_times_re(
    re: NDArray[np.float64], rel_roughness: float, re_lam: float, re_turb: float
) -> NDArray[np.float64]:
    """``f(Re) * Re`` of seed Eq. 2.2.6; finite (= 64) at Re = 0."""
    f_l = 64.0 / re_lam
    f_t = float(_haaland(np.array(re_turb), rel_roughness))
    out = np.full(re.shape, 64.0)
    trans = (re > re_lam) & (re < re_turb)
    out[trans] = (f_l + (f_t - f_l) / (re_turb - re_lam) * (re[trans] - re_lam)) * re[trans]
    turb = re >= re_turb
    out[turb] = _haaland(re[turb], rel_roughness) * re[turb]
    return out


def friction_factor(
    re: ArrayLike, rel_roughness: float = 0.0, re_lam: float = 2000.0, re_turb: float = 4000.0
) -> NDArray[np.float64]:
    r"""Darcy friction factor of seed Eq. 2.2.6 (White; Haaland), vectorised.

    .. math::

        f = \begin{cases} 64/Re & Re \le Re_L \\
        f_L + \frac{f_T - f_L}{Re_T - Re_L}(Re - Re_L) & Re_L < Re < Re_T \\
        \left[-1.8 \log_{10}\left(6.9/Re + (\varepsilon/3.7)^{1.11}\right)\right]^{-2}
        & Re \ge Re_T \end{cases}

    with ``f_L = 64/Re_L`` and ``f_T`` = Haaland at ``Re_T``, so f is continuous.

    Parameters
    ----------
    re : array_like
        Reynolds number(s), >= 0.
    rel_roughness : float, optional
        Relative roughness eps/d (the seed writes r/D); 0 for a hydraulically smooth tube.
    re_lam, re_turb : float, optional
        Upper Re of the laminar and lower Re of the turbulent regime.

    Returns
    -------
    ndarray
        f, same shape as `re`.  ``f = 64/Re`` is ``inf`` at Re = 0 (no warning); use
        :func:`darcy_pressure_drop`, which is finite and linear through q = 0.
    """
    re_arr = np.asarray(re, dtype=float)
    if np.any(re_arr < 0):
        raise ValueError("friction_factor: Re must be >= 0")
    fre = _friction_times_re(np.atleast_1d(re_arr), rel_roughness, re_lam, re_turb)
    with np.errstate(divide="ignore"):
        f = fre / np.atleast_1d(re_arr)
    return f.reshape(re_arr.shape)


def darcy_pressure_drop(
    q: ArrayLike,
    length: float,
    d: float,
    rho: float,
    nu: float,
    rel_roughness: float = 0.0,
    re_lam: float = 2000.0,
    re_turb: float = 4000.0,
) -> NDArray[np.float64]:
    """Friction drop ``dp = f(Re) (L/d) (rho / (2 A^2)) q |q|`` [Pa] (seed Eq. 2.2.5).

    Evaluated as ``dp = (f Re) rho nu L q / (2 A d^2)`` (using ``|q| = Re nu A / d``), so the
    laminar branch is exactly Hagen-Poiseuille, ``dp = 128 mu L q / (pi d^4)``, linear through
    q = 0 with no 0/0.  dp is odd in q, continuous, and smooth inside each regime (it has kinks,
    not jumps, at Re_L and Re_T, inherited from the piecewise-linear transition).

    Parameters
    ----------
    q : array_like
        Flow [m^3/s], positive in the direction of the drop.
    length, d : float
        Line length and inner diameter [m].
    rho : float
        Density [kg/m^3].
    nu : float
        Kinematic viscosity [m^2/s].
    rel_roughness, re_lam, re_turb : float, optional
        As in :func:`friction_factor`.
    """
    q_arr = np.asarray(q, dtype=float)
    re = np.atleast_1d(reynolds_number(q_arr, d, nu))
    fre = _friction_times_re(re, rel_roughness, re_lam, re_turb).reshape(q_arr.shape)
    return fre * rho * nu * length * q_arr / (2.0 * area(d) * d * d)


def darcy_drop(q: float, length: float, d: float, rho: float, nu: float, rel_roughness: float) -> float:
    """Scalar form of :func:`darcy_pressure_drop` (Re_L = 2000, Re_T = 4000), loop-friendly.

    The nonlinear kernel calls this (numba compiles it); a test ties it to the array form.
    ``dp = (f Re) rho nu L q / (2 A d^2)`` with ``f Re`` from seed Eq. 2.2.6.
    """
    a = math.pi * d * d / 4.0
    re = abs(q) * d / (a * nu)
    if re <= 2000.0:
        fre = 64.0
    else:
        f_t = 1.0 / (-1.8 * math.log10(6.9 / 4000.0 + (rel_roughness / 3.7) ** 1.11)) ** 2
        if re < 4000.0:
            fre = (0.032 + (f_t - 0.032) / 2000.0 * (re - 2000.0)) * re
        else:
            fre = re / (-1.8 * math.log10(6.9 / re + (rel_roughness / 3.7) ** 1.11)) ** 2
    return fre * rho * nu * length * q / (2.0 * a * d * d)


#: Trikha's (1975) fit of Zielke's (1968) laminar weighting function,
#: ``W(tau) = sum_i m_i exp(-n_i tau)`` with ``tau = nu t / r^2`` (A. K. Trikha, "An efficient
#: method for simulating frequency-dependent friction in transient liquid flow", *J. Fluids Eng.*
#: 97, 1975; W. Zielke, "Frequency-dependent friction in transient pipe flow", *J. Basic Eng.*
#: 90, 1968).  ``sum m_i / n_i = 1/12``, so the low-frequency inertance is the laminar
#: profile's 4/3 of ``rho / A``.
TRIKHA_M = (40.0, 8.1, 1.0)
TRIKHA_N = (8000.0, 200.0, 26.4)


def unsteady_friction_drop(y_sum: float, weight: float, length: float, d: float, rho: float, nu: float) -> float:
    r"""Unsteady (frequency-dependent) part of a segment's friction drop [Pa].

    Zielke's laminar wall shear ``tau_w = (4 mu/r) V + (2 mu/r) int W(t - u) dV/du du`` gives the
    pressure gradient ``(8 mu / r^2) V`` (Hagen-Poiseuille, :func:`darcy_drop`'s laminar limit)
    plus ``(4 mu / r^2) sum_i y_i``, where the three states ``y_i`` (in flow units: ``A`` times
    the velocity integrals) obey :func:`unsteady_friction_rates`.  Over a segment of length l:

    .. math:: \Delta p_u = w \, \frac{4 \mu}{r^2} \frac{l}{A} \sum_i y_i

    ``weight`` w scales it: 1 is the laminar theory, 0 steady friction only.  Laminar flow
    (Re < 2000); at higher Re it is an approximation (Vardy & Brown give the turbulent form).
    """
    r = 0.5 * d
    return weight * 4.0 * rho * nu * length * y_sum / (r * r * (math.pi * r * r))


def unsteady_friction_rates(y1: float, y2: float, y3: float, dq_dt: float, d: float,
                            nu: float) -> tuple[float, float, float]:
    """Rates of the three unsteady-friction states [m^3/s^2]: ``dy_i/dt = -n_i (nu/r^2) y_i + m_i dQ/dt``."""
    a = nu / (0.25 * d * d)
    return (-TRIKHA_N[0] * a * y1 + TRIKHA_M[0] * dq_dt, -TRIKHA_N[1] * a * y2 + TRIKHA_M[1] * dq_dt,
            -TRIKHA_N[2] * a * y3 + TRIKHA_M[2] * dq_dt)


def series_impedance_unsteady(s: ArrayLike, d: float, rho: float, nu: float,
                              weight: float = 1.0) -> NDArray[np.complex128]:
    r"""Series impedance per unit length of the lumped model with unsteady friction [Pa s/m^4].

    .. math::

        Z(s) = \frac{\rho s}{A} + \frac{8 \mu}{r^2 A}\left(1 + \frac{w}{2}
               \sum_i \frac{m_i s}{s + n_i \nu / r^2}\right)

    (:func:`unsteady_friction_drop` in the Laplace domain); w = 0 is steady Hagen-Poiseuille
    friction with plug-flow inertance.  It follows :func:`series_impedance_dissipative`, the
    exact laminar line, within a few per cent (``tests/test_unsteady_friction.py``).
    """
    s_arr = np.atleast_1d(_as_s(s))
    r = d / 2.0
    a_pipe = math.pi * r * r
    mu = rho * nu
    tail = sum(m * s_arr / (s_arr + n * nu / (r * r)) for m, n in zip(TRIKHA_M, TRIKHA_N, strict=True))
    z = rho * s_arr / a_pipe + 8.0 * mu / (r * r * a_pipe) * (1.0 + 0.5 * weight * tail)
    return z.reshape(np.shape(s))


def segments_for_frequency(length: float, c: float, f: float, fraction: float = 0.15) -> int:
    """Streeter's segment count, seed Eqs. 2.2.2-2.2.3: ``N = ceil(L / (fraction c / f))``, >= 1.

    Each segment is at most `fraction` of the wavelength ``lambda = c/f`` of the characteristic
    frequency f (Streeter: 15 %).

    Parameters
    ----------
    length : float
        Line length [m].
    c : float
        Speed of sound in the line [m/s], ``sqrt(beta_e/rho)``.
    f : float
        Characteristic frequency [Hz] (the seed uses the command-signal frequency).
    fraction : float, optional
        Maximum segment length as a fraction of the wavelength.
    """
    if length <= 0 or c <= 0 or f <= 0 or fraction <= 0:
        raise ValueError("segments_for_frequency: length, c, f and fraction must be > 0")
    ratio = length / (fraction * c / f)
    # e.g. 1.1 / 0.1 = 11.000000000000002 must give 11, not 12
    return max(1, math.ceil(ratio - 1e-12 * ratio))


# --------------------------------------------------------------------------------------------
# Distributed line (four-pole)
# --------------------------------------------------------------------------------------------


def _as_s(s: ArrayLike) -> NDArray[np.complex128]:
    return np.asarray(s, dtype=complex)


def series_impedance_lossless(s: ArrayLike, d: float, rho: float) -> NDArray[np.complex128]:
    """Inviscid series impedance per unit length ``Z = rho s / A`` [Pa s/m^4].

    Source: momentum equation of the 1-D line without friction (Stecki & Davis, "Fluid
    transmission lines -- distributed parameter models", Proc. IMechE 200(A4), 1986: the
    lossless model).

    Parameters
    ----------
    s : array_like
        Laplace variable(s) [1/s].
    d : float
        Inner diameter [m].
    rho : float
        Density [kg/m^3].
    """
    return rho * _as_s(s) / area(d)


def _viscous_factor_series(t: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """``F = x^2 J0(x) / (8 J2(x))`` as a ratio of power series in ``t = x^2/4``.

    ``J0(x) = sum_k (-t)^k / (k!)^2`` and ``8 J2(x) / x^2 = sum_k 2 (-t)^k / (k! (k+2)!)``
    (Abramowitz & Stegun 9.1.10).  Both start at 1, so there is no cancellation; with
    ``_SERIES_TERMS = 16`` and ``|t| < BESSEL_SERIES_LIMIT^2/4`` the truncation error is far
    below rounding.
    """
    num = np.zeros_like(t)
    den = np.zeros_like(t)
    term = np.ones_like(t)  # (-t)^k
    for k in range(_SERIES_TERMS):
        num += term / math.factorial(k) ** 2
        den += term * (2.0 / (math.factorial(k) * math.factorial(k + 2)))
        term = term * (-t)
    return num / den


def _viscous_factor(s: NDArray[np.complex128], d: float, nu: float) -> NDArray[np.complex128]:
    """``F(s) = x^2 J0(x) / (8 J2(x))``, x = j r sqrt(s/nu); F -> 1 as s -> 0."""
    from scipy import special  # here, not at import: a lab loads without scipy (0.3 s)

    r = d / 2.0
    x = 1j * r * np.sqrt(s / nu)
    small = np.abs(x) < BESSEL_SERIES_LIMIT
    out = np.empty_like(s)
    out[small] = _viscous_factor_series(-(r * r) * s[small] / (4.0 * nu))
    xb = x[~small]
    # jve(v, z) = jv(v, z) exp(-|Im z|): the common scale factor cancels in the ratio
    out[~small] = xb * xb * special.jve(0, xb) / (8.0 * special.jve(2, xb))
    return out


def series_impedance_dissipative(
    s: ArrayLike, d: float, rho: float, nu: float
) -> NDArray[np.complex128]:
    r"""Laminar frequency-dependent series impedance per unit length [Pa s/m^4].

    .. math::

        Z(s) = \frac{\rho s / A}{1 - 2 J_1(x) / (x J_0(x))}, \qquad x = j r \sqrt{s/\nu}

    (Womersley, *J. Physiol.* 127, 1955; D'Souza & Oldenburger, *J. Basic Eng.* 86, 1964;
    Stecki & Davis 1986, the "dissipative model"; laminar, axisymmetric, no mean flow).  With
    the recurrence ``J0 + J2 = 2 J1/x`` the denominator is ``-J2/J0``, so it is evaluated
    without cancellation as

    .. math::

        Z(s) = \frac{8 \rho \nu}{\pi r^4} F(x), \qquad F = \frac{x^2 J_0(x)}{8 J_2(x)},

    F from the exponentially scaled ``scipy.special.jve`` (no overflow at large |x|) for
    ``|x| >= BESSEL_SERIES_LIMIT`` and from the power series in ``x^2`` below it (finite at
    s = 0).  Limits: ``Z -> 8 rho nu / (pi r^4) + s (4/3) rho / A`` as s -> 0 (Hagen-Poiseuille
    resistance per length plus 4/3 of the plug-flow inertance); ``Z / (rho s / A) = 1 + 2/y +
    3/y^2 + ...`` with ``y = r sqrt(s/nu)``, ``|y| = |x|``, as |s| -> inf (Hankel expansion of
    ``-J0(x)/J2(x) = I0(y)/I2(y)``).

    Parameters
    ----------
    s : array_like
        Laplace variable(s) [1/s]; any complex value off the negative real axis zeros of J2.
    d : float
        Inner diameter [m].
    rho : float
        Density [kg/m^3].
    nu : float
        Kinematic viscosity [m^2/s].
    """
    s_arr = np.atleast_1d(_as_s(s))
    r = d / 2.0
    z = 8.0 * rho * nu / (math.pi * r**4) * _viscous_factor(s_arr, d, nu)
    return z.reshape(np.shape(s))


def shunt_admittance(s: ArrayLike, d: float, beta_e: float) -> NDArray[np.complex128]:
    """Compliance admittance per unit length ``Y = A s / beta_e`` [m^4/(Pa s)] (seed Eq. 2.2.7).

    Parameters
    ----------
    s : array_like
        Laplace variable(s) [1/s].
    d : float
        Inner diameter [m].
    beta_e : float
        Effective bulk modulus [Pa].
    """
    return area(d) * _as_s(s) / beta_e


def propagation_constant(z_series: ArrayLike, y_shunt: ArrayLike) -> NDArray[np.complex128]:
    """Propagation constant ``gamma = sqrt(Z Y)`` [1/m], the branch with ``Re(gamma) >= 0``.

    Waves ``exp(-gamma x)`` then decay (or, lossless, keep their amplitude) away from the source
    (telegrapher's equations; Stecki & Davis 1986).  numpy's principal square root has
    ``Re >= 0`` already; lossless ``Z = rho s/A``, ``Y = A s/beta`` give ``gamma = s/c``.

    Parameters
    ----------
    z_series, y_shunt : array_like
        Series impedance [Pa s/m^4] and shunt admittance [m^4/(Pa s)] per unit length.
    """
    return np.sqrt(np.asarray(z_series, dtype=complex) * np.asarray(y_shunt, dtype=complex))


def characteristic_impedance(z_series: ArrayLike, y_shunt: ArrayLike) -> NDArray[np.complex128]:
    """Characteristic impedance ``Zc = sqrt(Z/Y) = Z/gamma`` [Pa s/m^3].

    Taken as ``Z / gamma`` with gamma from :func:`propagation_constant`, so ``gamma Zc = Z`` and
    ``gamma / Zc = Y`` hold with one consistent branch; lossless, ``Zc = rho c / A``.

    Parameters
    ----------
    z_series, y_shunt : array_like
        Series impedance and shunt admittance per unit length (non-zero).
    """
    return np.asarray(z_series, dtype=complex) / propagation_constant(z_series, y_shunt)


def _sinhc(z: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """sinh(z)/z, = 1 at z = 0."""
    small = np.abs(z) < 1e-3
    zs = np.where(small, 1.0, z)
    return np.where(small, 1.0 + z * z / 6.0 + z**4 / 120.0, np.sinh(zs) / zs)


def abcd(
    s: ArrayLike, length: float, z_series: ImpedanceSpec, y_shunt: ImpedanceSpec
) -> NDArray[np.complex128]:
    r"""Four-pole matrix of a uniform line, shape ``(n, 2, 2)`` for n values of s.

    .. math::

        \begin{pmatrix} p_1 \\ q_1 \end{pmatrix} =
        \begin{pmatrix} \cosh \Gamma & Z_c \sinh \Gamma \\
        \sinh \Gamma / Z_c & \cosh \Gamma \end{pmatrix}
        \begin{pmatrix} p_2 \\ q_{2,out} \end{pmatrix}, \quad
        \Gamma = \gamma L,\ \gamma = \sqrt{Z Y},\ Z_c = \sqrt{Z/Y} = Z/\gamma

    (telegrapher's equations in the Laplace domain; Stecki & Davis 1986).  The principal square
    root is taken, so ``Re(gamma) >= 0`` (waves decay away from the source); the matrix is even
    in gamma, so the branch does not change T.  It is evaluated as ``B = Z L sinhc(Gamma)``,
    ``C = Y L sinhc(Gamma)`` so that s = 0 (Gamma = 0, Zc = inf) is finite: ``B(0) = Z(0) L``.

    Parameters
    ----------
    s : array_like
        Laplace variable(s) [1/s].
    length : float
        Line length [m].
    z_series, y_shunt : array_like or callable
        Series impedance and shunt admittance per unit length, either evaluated at `s` (same
        shape) or as functions of s, e.g. ``lambda s: series_impedance_dissipative(s, d, rho,
        nu)``.

    Returns
    -------
    ndarray of complex, shape (n, 2, 2)
        ``[[A, B], [C, D]]`` for each s; ``det T = 1``.
    """
    s_arr = np.atleast_1d(_as_s(s)).ravel()
    z = np.asarray(z_series(s_arr) if callable(z_series) else z_series, dtype=complex)
    y = np.asarray(y_shunt(s_arr) if callable(y_shunt) else y_shunt, dtype=complex)
    z = np.broadcast_to(z.ravel() if z.ndim else z, s_arr.shape)
    y = np.broadcast_to(y.ravel() if y.ndim else y, s_arr.shape)
    gl = propagation_constant(z, y) * length
    ch = np.cosh(gl)
    shc = _sinhc(gl)
    t = np.empty((s_arr.size, 2, 2), dtype=complex)
    t[:, 0, 0] = ch
    t[:, 0, 1] = z * length * shc
    t[:, 1, 0] = y * length * shc
    t[:, 1, 1] = ch
    return t


def abcd_to_admittance(t: ArrayLike) -> NDArray[np.complex128]:
    r"""Four-pole ``T`` -> 2x2 admittance with both flows *into* the component.

    From ``p1 = A p2 + B q2_out``, ``q1 = C p2 + D q2_out`` and ``q2 = -q2_out``:

    .. math::

        \begin{pmatrix} q_1 \\ q_2 \end{pmatrix} = \frac{1}{B}
        \begin{pmatrix} D & -\det T \\ -1 & A \end{pmatrix}
        \begin{pmatrix} p_1 \\ p_2 \end{pmatrix}

    and ``det T = AD - BC = 1`` for a reciprocal line, giving ``[[D, -1], [-1, A]] / B``.

    Parameters
    ----------
    t : array_like, shape (..., 2, 2)
        Four-pole matrices.
    """
    t = np.asarray(t, dtype=complex)
    a, b, c, dd = t[..., 0, 0], t[..., 0, 1], t[..., 1, 0], t[..., 1, 1]
    det = a * dd - b * c
    y = np.empty_like(t)
    y[..., 0, 0] = dd / b
    y[..., 0, 1] = -det / b
    y[..., 1, 0] = -1.0 / b
    y[..., 1, 1] = a / b
    return y


# --------------------------------------------------------------------------------------------
# Segmented lumped line (seed Eqs. 2.2.4-2.2.7)
# --------------------------------------------------------------------------------------------


def lumped_line(
    length: float, d: float, rho: float, nu: float, beta_e: float, n_segments: int, unsteady: float = 0.0
) -> LinearPort:
    r"""Segmented R-L-C line, seed Eqs. 2.2.4-2.2.7 linearised at zero mean flow.

    n segments of length ``l = L/n``, each a series branch ``R = 128 mu l/(pi d^4)``
    (Hagen-Poiseuille, the laminar limit of Eq. 2.2.5), ``I = rho l / A`` (Eq. 2.2.4), between
    n+1 nodes; node compliance ``C = A l / beta_e`` (Eq. 2.2.7) split as C/2 at the two end nodes
    (``port_capacitance``) and C at each interior node (a chain of pi sections):

    .. math::

        I \dot q_k = p_k - p_{k+1} - R q_k \ (k = 0..n-1), \qquad
        C \dot p_j = q_{j-1} - q_j \ (j = 1..n-1),

    with ``p_0``, ``p_n`` the port pressures (inputs).  States ``q0..q{n-1}`` (branch flows,
    node k -> node k+1) then ``p1..p{n-1}``; outputs ``q0`` and ``-q{n-1}`` (flows from the
    port nodes into the line).  With ``unsteady`` = w > 0 each segment also carries the three
    unsteady-friction states of :func:`unsteady_friction_drop` (``y{k}_{i}``, after the
    pressures): ``I q_k' = ... - c w sum_i y_ki``, ``y_ki' = -n_i (nu/r^2) y_ki + m_i q_k'``.

    Parameters
    ----------
    length, d : float
        Line length and inner diameter [m].
    rho : float
        Density [kg/m^3].
    nu : float
        Kinematic viscosity [m^2/s].
    beta_e : float
        Effective bulk modulus [Pa].
    n_segments : int
        Number of segments, >= 1 (see :func:`segments_for_frequency`, :func:`segments_for_error`).
    unsteady : float
        Weight of the unsteady (frequency-dependent) friction, 0 for steady friction only.
    """
    n = int(n_segments)
    if n < 1 or n != n_segments:
        raise ValueError(f"lumped_line: n_segments must be an integer >= 1, got {n_segments!r}")
    seg = length / n
    r_seg = hagen_poiseuille_resistance(seg, d, rho * nu)
    i_seg = inertance(seg, d, rho)
    c_seg = line_capacitance(seg, d, beta_e)
    nu_f = 3 * n if unsteady > 0 else 0
    nx = 2 * n - 1 + nu_f
    a_m = np.zeros((nx, nx))
    b_m = np.zeros((nx, 2))
    for k in range(n):
        a_m[k, k] = -r_seg / i_seg
        if k >= 1:  # p_k is interior state n + k - 1
            a_m[k, n + k - 1] = 1.0 / i_seg
        else:
            b_m[k, 0] = 1.0 / i_seg
        if k + 1 <= n - 1:
            a_m[k, n + k] = -1.0 / i_seg
        else:
            b_m[k, 1] = -1.0 / i_seg
    for j in range(1, n):
        a_m[n + j - 1, j - 1] = 1.0 / c_seg
        a_m[n + j - 1, j] = -1.0 / c_seg
    if nu_f:
        # the drop c w sum_i y_ki in each segment's momentum equation, and y_ki' = -n_i (nu/r^2)
        # y_ki + m_i q_k' (q_k' being row k of the system as it stands with these terms in it)
        c_u = unsteady_friction_drop(1.0, unsteady, seg, d, rho, nu)
        a_nu = nu / (0.25 * d * d)
        base = 2 * n - 1
        for k in range(n):
            for i in range(3):
                a_m[k, base + 3 * k + i] = -c_u / i_seg
        for k in range(n):
            for i in range(3):
                row = base + 3 * k + i
                a_m[row, :] = TRIKHA_M[i] * a_m[k, :]
                b_m[row, :] = TRIKHA_M[i] * b_m[k, :]
                a_m[row, row] -= TRIKHA_N[i] * a_nu
    c_m = np.zeros((2, nx))
    c_m[0, 0] = 1.0
    c_m[1, n - 1] = -1.0
    states = (tuple(f"q{k}" for k in range(n)) + tuple(f"p{j}" for j in range(1, n))
              + tuple(f"y{k}_{i}" for k in range(n) for i in range(3) if nu_f))
    return LinearPort(
        A=a_m,
        B=b_m,
        C=c_m,
        D=np.zeros((2, 2)),
        nports=2,
        port_capacitance=np.array([c_seg / 2.0, c_seg / 2.0]),
        states=states,
    )


def closed_end_response(y: ArrayLike) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Input impedance and pressure ratio of a two-port with port 2 blocked (``q2 = 0``).

    From ``q2 = Y21 p1 + Y22 p2 = 0``: ``p2/p1 = -Y21/Y22`` and
    ``Z_in = p1/q1 = Y22 / det Y``.  (``1/Y11`` is the input impedance with port 2 held at
    zero pressure, not blocked.)  For a four-pole these are ``Z_in = A/C``, ``p2/p1 = 1/A``.

    Parameters
    ----------
    y : array_like, shape (..., 2, 2)
        Admittance matrices in the :mod:`linhydro.linear` convention.

    Returns
    -------
    z_in, p_ratio : ndarray of complex, shape (...)
    """
    y = np.asarray(y, dtype=complex)
    det = y[..., 0, 0] * y[..., 1, 1] - y[..., 0, 1] * y[..., 1, 0]
    return y[..., 1, 1] / det, -y[..., 1, 0] / y[..., 1, 1]


def lumped_line_abcd(
    s: ArrayLike, length: float, d: float, rho: float, nu: float, beta_e: float, n_segments: int,
    unsteady: float = 0.0,
) -> NDArray[np.complex128]:
    r"""Four-pole of :func:`lumped_line` as a cascade of n identical pi sections, ``(n_s, 2, 2)``.

    Each segment is shunt ``y = s C/2``, series ``z = R + s I``, shunt ``y`` (R, I, C of one
    segment as in :func:`lumped_line`), so

    .. math::

        T = \begin{pmatrix} 1 + z y & z \\ y (2 + z y) & 1 + z y \end{pmatrix}^n .

    This is the same linear system as ``lumped_line(...).response(s)`` (the C/2 of neighbouring
    sections add up to the interior node's C), evaluated in O(log n) per frequency instead of a
    dense (2n-1)-state solve; :func:`segments_for_error` uses it to scan n.

    Parameters
    ----------
    s : array_like
        Laplace variable(s) [1/s].
    length, d, rho, nu, beta_e : float
        As in :func:`lumped_line`.
    n_segments : int
        Number of segments, >= 1.
    unsteady : float
        Weight of the unsteady friction, as in :func:`lumped_line`.  Its three states per segment
        are linear, so in the Laplace domain they are the segment's series impedance
        ``l Z(s)`` of :func:`series_impedance_unsteady`: the cascade stays exact with them.
    """
    n = int(n_segments)
    if n < 1 or n != n_segments:
        raise ValueError(
            f"lumped_line_abcd: n_segments must be an integer >= 1, got {n_segments!r}"
        )
    s_arr = np.atleast_1d(_as_s(s)).ravel()
    seg = length / n
    if unsteady:
        z = seg * series_impedance_unsteady(s_arr, d, rho, nu, unsteady)
    else:
        z = hagen_poiseuille_resistance(seg, d, rho * nu) + s_arr * inertance(seg, d, rho)
    y = s_arr * line_capacitance(seg, d, beta_e) / 2.0
    t = np.empty((s_arr.size, 2, 2), dtype=complex)
    t[:, 0, 0] = t[:, 1, 1] = 1.0 + z * y
    t[:, 0, 1] = z
    t[:, 1, 0] = y * (2.0 + z * y)
    return np.linalg.matrix_power(t, n)


def segments_for_error(
    length: float,
    d: float,
    rho: float,
    nu: float,
    beta_e: float,
    f_max: float,
    bound: float = 0.05,
    n_max: int = 400,
    *,
    n_freq: int = 1000,
    reference: Literal["dissipative", "steady"] = "dissipative",
) -> tuple[int, float]:
    r"""Smallest segment count whose lumped line matches the distributed line to `bound`.

    The error of n segments is

    .. math::

        e(n) = \max_{i} \max\left(
        \frac{|Z_{in}^{(n)}(s_i) - Z_{in}(s_i)|}{|Z_{in}(s_i)|},\
        \frac{|H^{(n)}(s_i) - H(s_i)|}{|H(s_i)|}\right),
        \qquad s_i = j 2 \pi f_i,\ f_i = i f_{max} / n_{freq},\ i = 1..n_{freq},

    where, with port 2 blocked (q2 = 0), ``Z_in = p1/q1 = A/C`` is the input impedance and
    ``H = p2/p1 = 1/A`` the pressure transfer of the four-pole.  The lumped values are those of
    :func:`lumped_line` (computed by the equivalent cascade :func:`lumped_line_abcd`), the exact
    ones from :func:`abcd`.  Both are *relative* errors of complex values, so phase errors count
    and the test is most demanding at the quarter-wave resonances, where ``|Z_in|`` is small and
    ``|H|`` large; e(n) is a maximum over the grid only, so a grid that does not resolve a sharp
    resonance under-reports the error there.

    `reference` selects the exact line.  ``"dissipative"`` (the default) uses
    :func:`series_impedance_dissipative`: the error then also contains the modelling error of the
    lumped line's steady Hagen-Poiseuille friction and plug-flow inertance, which does *not*
    vanish as n grows (near a resonance the laminar frequency-dependent friction damps several
    times more than R_HP), so the bound is only reachable well below the first quarter-wave
    frequency c/(4L) (for the seed's 25.4 mm line and 5 %: up to about 0.55-0.6 c/(4L)).
    ``"steady"`` uses the lumped model's own per-length ``R + s I`` and C, so e(n) is the
    discretisation error alone (~1/n^2 for large n).

    Parameters
    ----------
    length, d, rho, nu, beta_e : float
        As in :func:`lumped_line`.
    f_max : float
        Highest frequency of interest [Hz].
    bound : float, optional
        Allowed maximum relative error (0.05 = 5 %).
    n_max : int, optional
        Largest segment count tried.
    n_freq : int, optional
        Number of grid frequencies.
    reference : {"dissipative", "steady"}, optional
        Exact model compared against.

    Returns
    -------
    n, error : int, float
        The smallest n in 1..n_max with ``e(n) <= bound`` and e(n).  n is found by scanning
        upwards, so ``e(n - 1) > bound``; e is not monotone in n, so a larger n is not
        guaranteed to meet the bound as well.

    Raises
    ------
    ValueError
        If no n <= n_max meets the bound; the message gives the smallest error found.
    """
    f = np.arange(1, n_freq + 1) * (f_max / n_freq)
    s = 2j * np.pi * f
    if reference == "dissipative":
        z_series = series_impedance_dissipative(s, d, rho, nu)
    elif reference == "steady":
        z_series = hagen_poiseuille_resistance(1.0, d, rho * nu) + s * inertance(1.0, d, rho)
    else:
        raise ValueError(f"segments_for_error: unknown reference {reference!r}")
    t = abcd(s, length, z_series, shunt_admittance(s, d, beta_e))
    z_ref = t[:, 0, 0] / t[:, 1, 0]
    h_ref = 1.0 / t[:, 0, 0]
    best = (0, math.inf)
    for n in range(1, n_max + 1):
        tn = lumped_line_abcd(s, length, d, rho, nu, beta_e, n)
        e_z = np.abs(tn[:, 0, 0] / tn[:, 1, 0] - z_ref) / np.abs(z_ref)
        e_h = np.abs(1.0 / tn[:, 0, 0] - h_ref) / np.abs(h_ref)
        err = float(max(e_z.max(), e_h.max()))
        if err <= bound:
            return n, err
        if err < best[1]:
            best = (n, err)
    raise ValueError(
        f"segments_for_error: no n <= {n_max} keeps the error under {bound:g} up to "
        f"{f_max:g} Hz; the smallest was {best[1]:.3g} at n = {best[0]}"
    )
