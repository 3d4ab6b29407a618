"""Audit of the seed thesis: its printed numbers recomputed from its own formulas and parameters.

The seed (M.S. thesis "Modelling of a Multiactuator Hydraulic System", chapters 2-3) prints many
values twice -- a quantity in US units beside its SI conversion, a resistance beside the orifice
that gives it, a cutoff beside the R and C it comes from -- and the pairs do not always agree.
:func:`audit_seed` recomputes each printed value with linhydro's own implementations of the
seed's formulas (:mod:`linhydro.units`, :mod:`linhydro.components.orifice`,
:mod:`linhydro.components.accumulator`, :mod:`linhydro.components.loadframe`) and says, for each,
whether the seed is consistent with itself.  It is the evidence for the ``[[choice]]`` tables of
``linhydro/examples/seed_baseline.toml``.

Tolerance rule
--------------
A printed value is *consistent* with its recomputation if it agrees within the rounding of its
printed digits -- half a unit in the last printed digit, relative to the printed mantissa -- or
within 0.5 %, whichever is larger (:func:`printed_tolerance`): ``"0.05"`` may be off by 10 %,
``"26.9"`` and ``"7.81e+9"`` by 0.5 %.  The US customary value the seed prints beside a conversion
(``3000 psi``, ``30 gpm``) is taken as the exact nominal value and the SI number as its rounding.
Where two statements give the same *nominal* quantity (a catalogue size, a length, a price)
rather than a rounded conversion, the printed digits carry no rounding and only the 0.5 % floor
applies (``nominal=True`` in the item builder; recorded as ``tolerance = 0.005``).

Seed parameters used throughout: density 880 kg/m^3 (Table 2.1), Cd 0.6 (Eq. 2.2.1), the mean
LF2 flow 8 gpm (section 3.2.2), 3000 psi supply, 1000 psi precharge, and the bulk modulus
1.207 GPa that the seed's capacitances imply (it prints none).
"""

from __future__ import annotations

import math
import re
import textwrap
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from decimal import Decimal

from linhydro.components.accumulator import capacitance_gas, capacitance_seed, gas_volume
from linhydro.components.loadframe import valve_coefficients, valve_max_area
from linhydro.components.orifice import flow_coefficient, orifice_resistance_turbulent
from linhydro.units import dual, from_si, to_si

__all__ = [
    "AuditItem",
    "MIN_TOLERANCE",
    "printed_tolerance",
    "audit_seed",
    "summary",
    "to_json",
    "format_table",
]

#: The relative tolerance floor of the rule (0.5 %).
MIN_TOLERANCE = 0.005

# ---- the seed's parameters -------------------------------------------------------------------
_RHO = 880.0                 # kg/m^3, Table 2.1
_BETA = 1.207e9              # Pa, implied by Table 3.3 (the seed gives none)
_CD = 0.6                    # Eq. 2.2.1
_CD_322 = 0.7                # the value section 3.2.2 states for the orifice


@dataclass(frozen=True)
class AuditItem:
    """One printed value of the seed, recomputed.

    Attributes
    ----------
    key : str
        Short unique id, e.g. ``"rc_R_cd06"``.
    where : str
        Location(s) in the seed, e.g. ``"Table 3.3"`` or ``"2.3.1; 2.4.1"``.
    quantity : str
        What the value is.
    seed_text : str
        The number as the seed prints it (in the seed's display unit), e.g. ``"7.81e+9"``.
    seed_value : float
        The printed value in SI.
    recomputed : float
        The value recomputed from the seed's formulas and parameters, in SI.
    unit : str
        SI unit of ``seed_value`` and ``recomputed`` (``"USD"`` for costs).
    how : str
        One line: the formula and the inputs used.
    tolerance : float
        Relative tolerance applied (see the module docstring).
    consistent : bool
        ``abs(rel_diff) <= tolerance``.
    note : str
        What the disagreement means physically; empty if consistent.
    """

    key: str
    where: str
    quantity: str
    seed_text: str
    seed_value: float
    recomputed: float
    unit: str
    how: str
    tolerance: float
    consistent: bool
    note: str

    @property
    def rel_diff(self) -> float:
        """Relative difference ``(seed_value - recomputed) / recomputed``."""
        return (self.seed_value - self.recomputed) / self.recomputed


def printed_tolerance(seed_text: str) -> float:
    """Relative tolerance of a printed number: half a unit in its last digit, at least 0.5 %.

    Parameters
    ----------
    seed_text : str
        A number as printed, in Python float syntax: ``"0.05"``, ``"26.9"``, ``"7.81e+9"``,
        ``"2200"``.  Only the mantissa's digits count; the exponent does not change the relative
        rounding.

    Returns
    -------
    float
        ``max(0.5 * 10**-decimals / |mantissa|, MIN_TOLERANCE)``.

    Raises
    ------
    ValueError
        If the text is not a number or its mantissa is zero.

    Examples
    --------
    >>> printed_tolerance("0.05")
    0.1
    >>> printed_tolerance("7.81e+9")
    0.005
    """
    text = seed_text.strip()
    float(text)  # raises ValueError for anything that is not a number
    mantissa = text.lower().split("e", 1)[0].lstrip("+-")
    decimals = len(mantissa.split(".", 1)[1]) if "." in mantissa else 0
    m = Decimal(mantissa)
    if m == 0:
        raise ValueError(f"printed value {seed_text!r} has no significant digit")
    return max(float(Decimal(5).scaleb(-decimals - 1) / m), MIN_TOLERANCE)


def _si(text: str, unit: str) -> float:
    """SI magnitude of a quantity written with units (through :func:`linhydro.units.to_si`)."""
    return to_si(text, unit, "audit")


def _item(key: str, where: str, quantity: str, seed_text: str, seed_value: float,
          recomputed: float, unit: str, how: str, note: str = "", *,
          nominal: bool = False) -> AuditItem:
    """Build an item, applying the tolerance rule; an inconsistent item must carry a note."""
    tol = MIN_TOLERANCE if nominal else printed_tolerance(seed_text)
    ok = abs(seed_value - recomputed) <= tol * abs(recomputed)
    if not ok and not note:
        raise ValueError(f"audit item {key!r} is inconsistent but has no note")
    return AuditItem(key=key, where=where, quantity=quantity, seed_text=seed_text,
                     seed_value=float(seed_value), recomputed=float(recomputed), unit=unit,
                     how=how, tolerance=tol, consistent=ok, note="" if ok else note)


# ---- unit conversions printed as pairs ---------------------------------------------------------
_SI_OF = {"MPa": "Pa", "kPa": "Pa", "m^3/s": "m^3/s", "mm": "m", "m": "m", "L": "m^3"}

_N_678 = ("6.78 MPa is 983 psi, 1.7 % low; 1000 psi is 6.895 MPa (Table 2.1 prints 6.89): a "
          "conversion slip")

#: (key, where, quantity, printed number, its unit, the nominal value it converts, note)
_CONVERSIONS: tuple[tuple[str, str, str, str, str, str, str], ...] = (
    # pressures -- Table 2.1, Table 2.3 and the text of chapter 2
    ("p_supply_2067", "Table 2.1; Table 2.3; 2.2.2.1.1; 2.3.1", "system pressure",
     "20.67", "MPa", "3000 psi", ""),
    ("p_supply_2068", "3.2.1 (Eq. 3.2.1)", "system pressure", "20.68", "MPa", "3000 psi", ""),
    ("p_valve_rating_689", "Table 2.1; Table 2.3", "servovalve rated pressure drop",
     "6.89", "MPa", "1000 psi", ""),
    ("p_valve_rating_678", "2.2.2.4.1", "servovalve rated pressure drop", "6.78", "MPa",
     "1000 psi", _N_678 + "; read as 983 psi it would change the valve's computed area by "
     "only 0.8 % (A ~ dP^-1/2)."),
    ("p_precharge_678", "3.2.1", "accumulator precharge", "6.78", "MPa", "1000 psi",
     _N_678 + "; a 983 psi precharge would hold 1.2 % less gas at 3000 psi "
     "(V_gas ~ P_pre^(1/n))."),
    ("p_return_precharge", "3.2.1", "return accumulator precharge", "0.34", "MPa", "50 psi", ""),
    ("p_resolution", "2.2.2.7", "pressure resolution", "6.89", "kPa", "1 psi", ""),
    ("p_max_simulated", "2.2.2.7", "largest simulated pressure", "31", "MPa", "4500 psi", ""),
    ("p_solver_error", "2.2.2.7", "allowed pressure error", "0.31", "kPa", "0.045 psi", ""),
    ("p_ripple_pump_base", "2.3.1", "baseline ripple at pump and LF1", "0.31", "MPa", "45 psi",
     ""),
    ("p_min_base", "2.3.1; 2.4.1; Table 3.2", "baseline minimum pressure", "15.85", "MPa",
     "2300 psi", ""),
    ("p_max_base", "2.3.1; 2.4.1; Table 3.2", "baseline peak pressure", "26.9", "MPa",
     "3900 psi", ""),
    ("p_ripple_lf2_069", "2.3.1; 2.4.1", "baseline ripple at LF2", "0.69", "MPa", "100 psi", ""),
    ("p_ripple_lf2_068", "3.4.1; Table 3.2", "baseline ripple at LF2", "0.68", "MPa", "100 psi",
     "0.68 MPa is 98.6 psi; the same 100 psi ripple is 0.69 MPa in 2.3/2.4: a 1.4 % rounding "
     "slip, not a different ripple."),
    ("p_min_lf2_base", "2.3.1", "baseline minimum pressure at LF2", "16.2", "MPa", "2350 psi",
     ""),
    ("p_max_lf2_base", "2.3.1", "baseline peak pressure at LF2", "27.2", "MPa", "3950 psi", ""),
    ("p_drop_hardline", "3.3.1", "disturbance lost along LF1-LF2", "0.07", "MPa", "10 psi", ""),
    # Tables 3.1 and 3.2
    ("p_max_cc_0p5gal", "Table 3.1; Table 3.2", "peak pressure at LF1, 0.5 gal", "24.44", "MPa",
     "3550 psi", ""),
    ("p_max_cc_1p5gal", "Table 3.1; Table 3.2", "peak pressure at LF1, 1.5 gal", "21.92", "MPa",
     "3180 psi", ""),
    ("p_max_cc_2p0gal", "Table 3.1; Table 3.2", "peak pressure at LF1, 2.0 gal", "21.65", "MPa",
     "3140 psi", ""),
    ("p_min_cc_0p5gal", "Table 3.1; Table 3.2", "minimum pressure, 0.5 gal", "17.65", "MPa",
     "2560 psi", ""),
    ("p_min_cc_1p5gal", "Table 3.1; Table 3.2", "minimum pressure, 1.5 gal", "19.20", "MPa",
     "2785 psi", ""),
    ("p_min_cc_2p0gal", "Table 3.1; Table 3.2", "minimum pressure, 2.0 gal", "19.58", "MPa",
     "2840 psi", ""),
    ("p_ripple_cc_0p5gal", "Table 3.1; Table 3.2", "ripple at LF2, 0.5 gal", "0.2", "MPa",
     "29 psi", ""),
    ("p_ripple_cc_1p5gal", "Table 3.1; Table 3.2", "ripple at LF2, 1.5 gal", "0.05", "MPa",
     "8 psi", ""),
    ("p_ripple_cc_2p0gal", "Table 3.1; Table 3.2; 3.4.1", "ripple at LF2, 2.0 gal", "0.03",
     "MPa", "5 psi", ""),
    ("p_ripple_rc_3a", "Table 3.2; 3.4.1", "ripple at LF2, RC filter and case 3A", "6.8", "kPa",
     "1 psi", "1 psi is 6.895 kPa (2.2.2.7 prints 6.89 kPa); 6.8 kPa is a 1.4 % rounding "
     "slip, immaterial beside the 'under 1 psi' the plots show."),
    ("p_ripple_3b", "Table 3.2; 3.4.1", "ripple at LF2, case 3B", "55.2", "kPa", "8 psi", ""),
    ("p_max_rc", "Table 3.2; 3.3.2", "peak pressure at LF1, RC filter", "20.78", "MPa",
     "3015 psi", ""),
    ("p_min_rc", "Table 3.2; 3.3.2", "minimum pressure at LF1, RC filter", "19.9", "MPa",
     "2887 psi", ""),
    ("p_max_3a", "Table 3.2; 3.3.3", "peak pressure at LF1, case 3A", "20.92", "MPa",
     "3035 psi", ""),
    ("p_min_3a", "Table 3.2; 3.3.3", "minimum pressure at LF1, case 3A", "20.09", "MPa",
     "2914 psi", ""),
    ("p_max_3b", "Table 3.2; 3.3.3", "peak pressure at LF1, case 3B", "21.56", "MPa",
     "3127 psi", ""),
    ("p_min_3b", "Table 3.2; 3.3.3", "minimum pressure at LF1, case 3B", "19.48", "MPa",
     "2826 psi", ""),
    ("p_min_hpu_rc", "3.3.2", "minimum pressure at the HPU, RC filter", "20.13", "MPa",
     "2920 psi", ""),
    ("p_max_lf2_rc", "3.3.2", "peak pressure at LF2, RC filter", "20.80", "MPa", "3017 psi", ""),
    ("p_min_lf2_rc", "3.3.2", "minimum pressure at LF2, RC filter", "19.91", "MPa", "2888 psi",
     ""),
    ("p_min_hpu_3a", "3.3.3", "minimum pressure at the HPU, case 3A", "20.20", "MPa",
     "2930 psi", ""),
    ("p_min_hpu_3b", "3.3.3", "minimum pressure at the HPU, case 3B", "19.77", "MPa",
     "2868 psi", ""),
    # flows
    ("q_hpu_184", "Table 2.1; 2.2.2.6", "HPU flow rating", "1.84e-3", "m^3/s", "30 gpm",
     "1.84e-3 m^3/s is 29.2 gpm; the 30 gpm MTS 515.30 delivers 1.893e-3 m^3/s (2.3 prints "
     "1.9e-3): the table understates the pump's maximum flow by 2.8 %."),
    ("q_hpu_19", "2.3.1; 3.3.1; 3.3.3", "HPU maximum flow", "1.9e-3", "m^3/s", "30 gpm", ""),
    ("q_valve_946", "Table 2.1; Table 2.3", "servovalve rated flow", "9.46e-4", "m^3/s",
     "15 gpm", ""),
    ("q_valve_947", "2.2.2.4.1", "servovalve rated flow", "9.47e-4", "m^3/s", "15 gpm", ""),
    ("q_pump_min_base", "2.3.1", "pump flow before the step, low", "4.29e-4", "m^3/s",
     "6.8 gpm", ""),
    ("q_pump_max_base", "2.3.1", "pump flow before the step, high", "5.67e-4", "m^3/s", "9 gpm",
     ""),
    ("q_lf1_peak_78", "2.3.1; 3.3.2; 3.3.3", "LF1 peak flow", "4.8e-3", "m^3/s", "78 gpm",
     "4.8e-3 m^3/s is 76 gpm (as 3.3.1 and 3.3.3 also print); 78 gpm is 4.92e-3: the LF1 "
     "peak is uncertain by 2.5 %, small beside the valve limit (lf1_peak_flow_valve_limit)."),
    ("q_lf1_peak_76", "3.3.1", "LF1 peak flow", "4.8e-3", "m^3/s", "76 gpm", ""),
    ("q_lf2_peak_757e4", "2.3.1", "LF2 peak flow", "7.57e-4", "m^3/s", "12 gpm", ""),
    ("q_lf2_peak_757e3", "3.3.1", "LF2 peak flow", "7.57e-3", "m^3/s", "12 gpm",
     "A decimal slip: 7.57e-3 m^3/s is 120 gpm, four times the pump's rating; 12 gpm is "
     "7.57e-4 m^3/s, as 2.3.1 prints."),
    ("q_lf2_dip", "2.3.1", "LF2 peak flow during the disturbance", "7.27e-4", "m^3/s",
     "11.5 gpm", ""),
    ("q_lf2_rise", "2.3.1", "LF2 peak flow at the overshoot", "7.88e-4", "m^3/s", "12.5 gpm",
     ""),
    ("q_lf2_mean", "3.2.2; 3.3.3", "LF2 mean flow (HPU steady flow)", "5.04e-4", "m^3/s",
     "8 gpm", ""),
    ("q_pump_var_0p5gal", "3.3.1", "pump flow variation, 0.5 gal", "1.9e-5", "m^3/s",
     "0.3 gpm", ""),
    ("q_resolution", "2.2.2.7; 3.3.1", "flow resolution", "6.3e-7", "m^3/s", "0.01 gpm", ""),
    ("q_max_simulated", "2.2.2.7", "largest simulated flow", "0.005", "m^3/s", "80 gpm", ""),
    ("q_solver_error", "2.2.2.7", "allowed flow error", "5e-8", "m^3/s", "8e-4 gpm", ""),
    ("q_pump_rc", "3.3.2", "pump peak flow, RC filter", "1.2e-3", "m^3/s", "18.6 gpm", ""),
    ("q_pump_3a", "3.3.3", "pump peak flow, case 3A", "1.3e-3", "m^3/s", "20.3 gpm", ""),
    ("q_pump_osc_3b", "3.3.3", "pump flow oscillation, case 3B", "6.9e-9", "m^3/s", "0.11 gpm",
     "An exponent slip (factor 1000): 0.11 gpm is 6.9e-6 m^3/s, 1.4 % of LF2's 8 gpm mean "
     "flow, not 1.4e-3 %."),
    # lengths and volumes
    ("d_pump_hose", "Table 2.1", "pump outlet hose bore", "31.8", "mm", "1.25 in", ""),
    ("stroke", "Table 2.1; 2.2.2.6", "actuator stroke", "167.6", "mm", "6.6 in", ""),
    ("d_hardline", "Table 2.1; Table 2.3", "hardline bore", "25.4", "mm", "1 in", ""),
    ("step_amplitude", "2.2.2.6; 3.3.1", "LF1 step", "76.2", "mm", "3 in", ""),
    ("x_max_simulated", "2.2.2.7", "largest simulated position", "0.167", "m", "6.6 in", ""),
    ("v_0p25gal", "3.2.1", "baseline accumulator volume", "0.94", "L", "0.25 gal",
     "0.25 gal is 0.946 L, which rounds to 0.95 L; 0.94 is truncated (0.7 %): no physical "
     "consequence."),
    ("v_0p5gal", "3.2.1; Table 3.1", "accumulator volume", "1.9", "L", "0.5 gal", ""),
    ("v_1p5gal", "3.2.1; Table 3.1", "accumulator volume", "5.7", "L", "1.5 gal", ""),
    ("v_2p0gal", "3.2.1; Table 3.1", "accumulator volume", "7.6", "L", "2.0 gal", ""),
)


def _conversion_items() -> list[AuditItem]:
    out = []
    for key, where, quantity, number, unit, nominal, note in _CONVERSIONS:
        si = _SI_OF[unit]
        seed = _si(f"{number} {unit}", si)
        rec = _si(nominal, si)
        how = f"{nominal} = {rec:.6g} {si} (pint; gpm = US gal/min, psi = lbf/in^2)"
        out.append(_item(key, where, quantity, number, seed, rec, si, how, note))
    return out


# ---- the recomputations -----------------------------------------------------------------------
def _fc(r: float, c: float) -> float:
    """Seed Eq. 3.2.2: f_c = 1 / (2 pi R C)."""
    return 1.0 / (2.0 * math.pi * r * c)


def _fc2(r1: float, r2: float, c1: float, c2: float) -> float:
    """Seed Eq. 3.2.6: f_c = 1 / (2 pi sqrt(R1 R2 C1 C2))."""
    return 1.0 / (2.0 * math.pi * math.sqrt(r1 * r2 * c1 * c2))


def _orifice_r(diameter: float, q0: float, cd: float = _CD) -> float:
    """Seed Eq. 3.2.3 for a sharp orifice: R = 2 Q0 / K^2, K = Cd A sqrt(2/rho)."""
    return orifice_resistance_turbulent(q0, flow_coefficient(diameter, cd, _RHO))


def _area_flow(area: float, dp: float, cd: float = _CD) -> float:
    """Eq. 2.2.1 through an opening of ``area`` (as the orifice of equal-area diameter)."""
    return flow_coefficient(math.sqrt(4.0 * area / math.pi), cd, _RHO) * math.sqrt(dp)


def _gpm(q: float) -> float:
    """A flow in m^3/s expressed in gpm (for the notes)."""
    return from_si(q, "m^3/s", "gpm")


def _derived_items() -> list[AuditItem]:
    gpm = "m^3/s"
    p_s = _si("3000 psi", "Pa")
    p_pre = _si("1000 psi", "Pa")
    q_r = _si("15 gpm", gpm)
    dp_r = _si("1000 psi", "Pa")
    q_mean = _si("8 gpm", gpm)
    q_peak = _si("12 gpm", gpm)
    d4 = _si("4 mm", "m")
    d3b = _si("5.656 mm", "m")
    omega = 2.0 * math.pi * _si("10 Hz", "Hz")
    x_cmd = _si("3 mm", "m")
    x_tracked = _si("2.23 mm", "m")       # Fig. 2.27
    v = {g: _si(f"{g} gal", "m^3") for g in ("0.25", "0.5", "1.5", "2.0")}
    c = {g: capacitance_seed(vol, _BETA) for g, vol in v.items()}
    items: list[AuditItem] = []
    add = items.append

    # -- section 2.2.2.6 vs Table 2.1 / section 3.2.1: nominal sizes ---------------------------
    add(_item("acc_baseline_1L", "2.2.2.6 vs 3.2.1", "baseline accumulator volume", "1",
              _si("1 L", "m^3"), v["0.25"], "m^3",
              "2.2.2.6 states 1 L accumulators; 3.2.1 states 0.25 gal = 9.464e-4 m^3",
              "1 L and 0.25 gal (0.946 L) are different catalogue sizes 5.7 % apart (consistent "
              "only if 1 L is read as a one-digit rounding): baseline capacitance uncertain by "
              "5.7 %.", nominal=True))
    add(_item("line_length_lf1", "Table 2.1 vs 2.2.2.6", "line length pump to LF1", "5", 5.0,
              8.0, "m", "Table 2.1: 5 m including hoses; 2.2.2.6: 'connected to the HPU by 8m'",
              "Table 2.1 repeats the 5 m of the single-loadframe tuning rig (Table 2.3); the "
              "baseline has 8 m, 60 % more line inertance and delay between pump and LF1.",
              nominal=True))
    half_stroke = _si("167.6 mm", "m") / 2.0
    add(_item("step_half_stroke", "2.2.2.6; 2.3.1; 3.3.1", "LF1 step = 'half of the maximum "
              "displacement'", "76.2", _si("76.2 mm", "m"), half_stroke, "m",
              f"half the 167.6 mm stroke = {half_stroke:.5g} m",
              "The 76.2 mm (3 in) step is 91 % of the half-stroke: the piston stops 7.6 mm short "
              "of its end stop, not 'at the end of its stroke'; the flow demand is unaffected."))
    add(_item("step_time", "2.3.1 vs 3.3.1-3.3.3", "time of LF1's step", "6", 6.0, 5.0, "s",
              "2.3.1 (baseline, Fig. 2.22): 'at 5 seconds is given a step command'; 3.3.1-3.3.3 (the "
              "mitigation cases, Figs. 3.11, 3.20, 3.23): 'at 6 seconds'",
              "The baseline steps at 5 s, the mitigation cases at 6 s, so their traces are 1 s apart; "
              "the examples step at 5 s throughout and every measure is taken from the step, so the "
              "cases compare as the seed means them.", nominal=True))
    c_wave = math.sqrt(_BETA / _RHO)
    l_lf2 = _si("13 m", "m")                        # pump to LF2: 1.5 m hose + 6.5 m + 5 m (2.2.2.6)
    n_rule = l_lf2 / (0.15 * c_wave / _si("10 Hz", "Hz"))
    f_quarter = c_wave / (4.0 * l_lf2)
    add(_item("segment_rule_13m", "Eqs. 2.2.2-2.2.3; 2.2.2.6", "segments of the 13 m pump-LF2 line by "
              "the seed's rule", "1", 1.0, n_rule, "segments",
              f"N = L/(0.15 lambda), lambda = c/f (Eqs. 2.2.2-2.2.3): L = 13 m, c = sqrt(beta/rho) = "
              f"{c_wave:.0f} m/s, f = 10 Hz (the command, the seed's characteristic frequency)",
              f"The rule gives N = {n_rule:.2f} < 1 for the whole 13 m (each of its three lines less): "
              f"one segment at most, while the line's quarter wave, c/(4L) = {f_quarter:.1f} Hz, sits next "
              "to the 20 Hz ripple the study is about. Taken at the ripple's 20 Hz instead of the "
              "command's 10 Hz the rule still gives 1.5; linhydro segments for analysis.max_frequency "
              "and bounds the lumped line's error against the exact one (pipeline.segments_for_error).",
              nominal=True))
    x_err = 1e-5 * _si("0.167 m", "m")
    add(_item("x_solver_error", "2.2.2.7", "allowed position error", "1.6e-3",
              _si("1.6e-3 mm", "m"), x_err, "m",
              "relative tolerance 1e-5 x largest position 0.167 m",
              "1e-5 x 0.167 m is 1.67e-3 mm; the printed 1.6e-3 mm is truncated: harmless."))

    # -- servovalve maximum area, Eq. 2.2.11 -------------------------------------------------------
    a_one = valve_max_area(q_r, 2.0 * dp_r, _CD, _RHO)     # the whole 1000 psi across one land
    a_two = valve_max_area(q_r, dp_r, _CD, _RHO)           # 500 psi across each of two lands
    a_seed = 3.56e-4
    q_one = _gpm(_area_flow(a_seed, p_s / 2.0))
    q_two = _gpm(_area_flow(a_seed, dp_r / 2.0))
    add(_item("valve_area_one_land", "Table 2.1; Eq. 2.2.11", "servovalve maximum area",
              "3.56e-4", a_seed, a_one, "m^2",
              "A = Q_r/Cd sqrt(rho/(2 dP_r)), Q_r = 15 gpm, dP_r = 1000 psi across one land, "
              "Cd 0.6, rho 880",
              f"3.56e-4 m^2 is {a_seed / a_one:.0f}x the area the valve's own rating gives: one "
              f"such land at 1500 psi (3000 psi supply) would pass {q_one:.0f} gpm, not 26."))
    add(_item("valve_area_two_lands", "Table 2.1; Eq. 2.2.11", "servovalve maximum area",
              "3.56e-4", a_seed, a_two, "m^2",
              "A = Q_r/Cd sqrt(rho/dP_r): 15 gpm at 1000 psi total, 500 psi per land (P->A, "
              "B->T), Cd 0.6, rho 880",
              f"3.56e-4 m^2 is {a_seed / a_two:.1f}x the per-land area of the rating: the valve "
              f"would be rated {q_two:.0f} gpm at 1000 psi, not 15 gpm."))

    # -- piston area, Table 2.1 ----------------------------------------------------------------
    a_p = 5.148e-4
    a_force = _si("100 kN", "N") / p_s
    # the flows the seed reports are those of the motion LF2 makes, 2.23 mm of its 3 mm (Fig. 2.27)
    a_peak = q_peak / (omega * x_tracked)
    a_mean = math.pi * q_mean / (2.0 * omega * x_tracked)
    a_slip = 10.0 * a_p
    add(_item("piston_area_force", "Table 2.1; Table 2.3 vs 2.2.2.4", "piston area", "5.148e-4",
              a_p, a_force, "m^2", "A = F/P_s = 100 kN (Landmark 370.10 rating) / 3000 psi",
              f"5.148e-4 m^2 at 3000 psi makes {a_p * p_s / 1e3:.1f} kN, a tenth of the 100 kN "
              f"frame; 5.148e-3 m^2 (a decimal slip) makes {a_slip * p_s / 1e3:.0f} kN."))
    add(_item("piston_area_peak_flow", "Table 2.1 vs 2.3.1", "piston area", "5.148e-4", a_p,
              a_peak, "m^2", "A = Q_peak/(omega X): 12 gpm peak LF2 flow, 10 Hz, X = 2.23 mm tracked "
              "(Fig. 2.27; the command's 3 mm gives 6.2e-3 m^2)",
              f"With 5.148e-4 m^2 the 3 mm 10 Hz sine draws {_gpm(a_p * omega * x_cmd):.1f} gpm "
              f"peak, not 12; 5.148e-3 m^2 draws {_gpm(a_slip * omega * x_cmd):.1f} gpm at 3 mm "
              f"and {_gpm(a_slip * omega * x_tracked):.1f} gpm at the 2.23 mm tracked "
              "(Fig. 2.27)."))
    add(_item("piston_area_mean_flow", "Table 2.1 vs 3.2.2", "piston area", "5.148e-4", a_p,
              a_mean, "m^2", "A = pi Q_mean/(2 omega X): 8 gpm mean LF2 flow, 10 Hz, X = 2.23 mm tracked "
              "(Fig. 2.27)",
              f"With 5.148e-4 m^2 the mean |flow| would be "
              f"{_gpm(2 / math.pi * a_p * omega * x_cmd):.2f} gpm, not 8; 5.148e-3 m^2 gives "
              f"{_gpm(2 / math.pi * a_slip * omega * x_tracked):.1f} gpm at the 2.23 mm "
              "tracked."))

    # -- LF1 peak flow against the valve ---------------------------------------------------------
    q_lim = valve_coefficients(q_r, dp_r, p_s, 0.0)[0]    # Kq at full spool = Q_r sqrt(Ps/dPr)
    q78 = _si("78 gpm", gpm)
    add(_item("lf1_peak_flow_valve_limit", "2.3.1; 3.3.2; 3.3.3", "LF1 peak flow", "78", q78,
              q_lim, gpm, "Q_max = Q_r sqrt(P_s/dP_r) = 15 gpm sqrt(3000/1000), full spool, no "
              "load",
              f"A 15 gpm (1000 psi) valve passes at most {_gpm(q_lim):.0f} gpm with all 3000 "
              f"psi across it; 78 gpm needs a {_gpm(q78) / math.sqrt(p_s / dp_r):.0f} gpm valve, "
              "so the peak is not flow through the stated valve."))

    # -- section 3.2.2: RC filter --------------------------------------------------------------
    r_rc = _orifice_r(d4, q_mean)
    r_07 = _orifice_r(d4, q_mean, _CD_322)
    fc_rc = _fc(r_rc, c["0.5"])
    k06 = flow_coefficient(d4, _CD, _RHO)
    add(_item("rc_R_cd07", "3.2.2", "RC filter resistance with the stated Cd", "7.81e+9",
              7.81e9, r_07, "Pa*s/m^3",
              "R = 2 Q0/K^2, K = Cd pi d^2/4 sqrt(2/rho): Q0 = 8 gpm, d = 4 mm, Cd = 0.7",
              f"With the Cd 0.7 that 3.2.2 states R is {r_07:.3g} (R ~ 1/Cd^2) and the cutoff "
              f"{_fc(r_07, c['0.5']):.1f} Hz: the printed R was computed with Eq. 2.2.1's 0.6."))
    add(_item("rc_R_cd06", "3.2.2; Table 3.3 (RC row)", "RC filter resistance", "7.81e+9",
              7.81e9, r_rc, "Pa*s/m^3",
              f"R = 2 Q0/K^2: Q0 = 8 gpm, d = 4 mm, Cd = 0.6, rho 880 -> K = {k06:.4g}"))
    add(_item("rc_C_0p5gal", "3.2.2; 3.2.3", "capacitance of 0.5 gal", "1.568e-12", 1.568e-12,
              c["0.5"], "m^3/Pa",
              f"C = V/beta (Eq. 3.2.4): 0.5 gal / 1.207 GPa; printed value implies beta = "
              f"{v['0.5'] / 1.568e-12:.5g} Pa"))
    add(_item("rc_fc", "3.2.2; 3.3.2; 3.4.1; Table 3.3", "RC filter cutoff", "12.98", 12.98, fc_rc,
              "Hz", "fc = 1/(2 pi R C) (Eq. 3.2.5): R(4 mm, 8 gpm, Cd 0.6), C = 0.5 gal/1.207 GPa"))

    # -- Table 3.3 capacitances and the bulk modulus they imply ---------------------------------
    for g, text, rows in (("0.5", "1.57e-12", "close-coupled 0.5 gal, RC, 3A, 3B rows"),
                          ("1.5", "4.71e-12", "close-coupled 1.5 gal row"),
                          ("2.0", "6.27e-12", "close-coupled 2.0 gal row")):
        add(_item(f"t33_C_{g.replace('.', 'p')}gal", f"Table 3.3 ({rows})",
                  f"capacitance of {g} gal", text, float(text), c[g], "m^3/Pa",
                  f"C = V/beta (Eq. 3.2.4): {g} gal / 1.207 GPa; printed value implies beta = "
                  f"{v[g] / float(text):.5g} Pa"))

    # -- the gas-charged capacitance of the same accumulators -----------------------------------
    for g, text in (("0.5", "1.57e-12"), ("1.5", "4.71e-12"), ("2.0", "6.27e-12")):
        for n in (1.4, 1.0):
            cg = capacitance_gas(p_s, v[g], p_pre, n, 0.0, _BETA)
            vg = gas_volume(p_s, v[g], p_pre, n)
            add(_item(f"gas_C_{g.replace('.', 'p')}gal_n{str(n).replace('.', 'p')}",
                      "Table 3.3; Eq. 3.2.4", f"capacitance of {g} gal, gas-charged, n = {n}",
                      text, float(text), cg, "m^3/Pa",
                      f"C = V_gas/(n P) + (V - V_gas)/beta, V_gas = V (P_pre/P)^(1/n) = {vg:.4g} m^3: "
                      f"{g} gal, 1000 psi precharge, 3000 psi, n = {n}, beta 1.207 GPa (the oil it holds)",
                      f"V/beta treats the accumulator as oil; its nitrogen gives {cg:.3g} m^3/Pa, "
                      f"{cg / c[g]:.1f}x more: every seed capacitance and RC cutoff is off by "
                      "this factor."))
    for n in (1.4, 1.0):
        cg = capacitance_gas(p_s, v["0.5"], p_pre, n, 0.0, _BETA)
        add(_item(f"gas_fc_rc_n{str(n).replace('.', 'p')}", "3.2.2; Table 3.3 (RC row)",
                  f"RC filter cutoff with the gas capacitance, n = {n}", "12.98", 12.98,
                  _fc(r_rc, cg), "Hz",
                  f"fc = 1/(2 pi R C_gas): R(4 mm, 8 gpm, Cd 0.6), C_gas of 0.5 gal at 3000 psi, "
                  f"n = {n}",
                  f"With the gas compliance the 4 mm / 0.5 gal filter cuts off at "
                  f"{_fc(r_rc, cg):.2f} Hz, not 12.98: a far stronger filter than the seed's "
                  "design calculation says."))

    # -- Case 3A: two 4 mm orifices, two 0.25 gal ---------------------------------------------
    r_3a = 2.0 * r_rc
    add(_item("case3a_R_series", "3.2.3; Table 3.3 (3A row)", "series resistance of two 4 mm "
              "orifices", "3.13e+10", 3.13e10, r_3a, "Pa*s/m^3",
              "R_series = R1 + R2 = 2 R(4 mm, 8 gpm, Cd 0.6) (same flow through both)",
              f"Two equal orifices in series add: 2R = {r_3a:.3g}; 3.13e10 is "
              f"{3.13e10 / r_rc:.1f}R, as if the pair's K were K/2, not K/sqrt(2): Case 3A's "
              "resistance is overstated twofold."))
    add(_item("case3a_fc_eq326", "3.2.3; Table 3.3 (3A row)", "case 3A cutoff, Eq. 3.2.6",
              "3.25", 3.25, _fc2(r_rc, r_rc, c["0.25"], c["0.25"]), "Hz",
              f"Eq. 3.2.6 per stage: R1 = R2 = R(4 mm) = {r_rc:.3g}, C1 = C2 = C(0.25 gal) = "
              f"{c['0.25']:.3g}",
              "By the Eq. 3.2.6 the seed quotes, case 3A's stages give 26 Hz, above the 20 Hz "
              "ripple; the printed 3.25 Hz is Eq. 3.2.2 with the doubled series R and total C."))
    add(_item("case3a_fc_first_order", "3.2.3; Table 3.3 (3A row)", "what 3.25 Hz is",
              "3.25", 3.25, _fc(3.13e10, 1.568e-12), "Hz",
              "fc = 1/(2 pi R C) (Eq. 3.2.2, not 3.2.6) with the printed R = 3.13e10 and total "
              "C = 1.568e-12"))

    # -- Case 3B: two 5.656 mm orifices, two 0.25 gal -----------------------------------------
    r_each = _orifice_r(d3b, q_mean)
    r_3b = 2.0 * r_each
    d_need = d4 * (2.0 * r_rc / 7.81e9) ** 0.25   # R ~ 1/d^4: each must give 7.81e9 / 2
    add(_item("case3b_R_series", "3.2.3; Table 3.3 (3B row)", "series resistance of two "
              "5.656 mm orifices", "7.81e+9", 7.81e9, r_3b, "Pa*s/m^3",
              f"R_series = 2 R(5.656 mm) = 2 (R/{r_rc / r_each:.2f}) = R/{r_rc / r_3b:.2f}, "
              "R = 2 Q0/K^2 ~ 1/d^4 (8 gpm, Cd 0.6)",
              "5.656 mm = 4 mm x sqrt 2 doubles the area, which would halve R only if R ~ "
              "1/area; R ~ 1/area^2, so each is R/4 and the pair R/2: case 3B has half the "
              "RC filter's resistance."))
    add(_item("case3b_diameter", "3.2.3; 3.3; Table 3.3 (3B row)", "orifice diameter for "
              "R_series = 7.81e9", "5.656", _si("5.656 mm", "m"), d_need, "m",
              "d = 4 mm (2 R(4 mm)/7.81e9)^(1/4) = 4 mm x 2^(1/4) (each orifice R_series/2)",
              f"Two orifices in series give 7.81e9 at d = {d_need * 1e3:.3f} mm; 5.656 mm "
              "orifices pass the same flow with a quarter of the drop each."))
    add(_item("case3b_fc_eq326", "3.2.3; Table 3.3 (3B row)", "case 3B cutoff, Eq. 3.2.6",
              "12.98", 12.98, _fc2(r_each, r_each, c["0.25"], c["0.25"]), "Hz",
              f"Eq. 3.2.6 per stage: R1 = R2 = R(5.656 mm) = {r_each:.3g}, C1 = C2 = C(0.25 gal)",
              f"Case 3B's stages give {_fc2(r_each, r_each, c['0.25'], c['0.25']):.0f} Hz by "
              "Eq. 3.2.6, above the 20 Hz ripple: not an equal-cutoff filter (that needs "
              f"{d4 / 2 ** 0.25 * 1e3:.2f} mm orifices, R1 = R2 = 2R)."))
    add(_item("case3b_fc_first_order", "3.2.3; Table 3.3 (3B row)", "case 3B cutoff, Eq. 3.2.2 "
              "with totals", "12.98", 12.98, _fc(r_3b, c["0.5"]), "Hz",
              "fc = 1/(2 pi R_series C_total), R_series = 2 R(5.656 mm), C_total = 0.5 gal/beta",
              f"Even lumped as the seed lumps case 3A, the 5.656 mm pair gives "
              f"{_fc(r_3b, c['0.5']):.0f} Hz, because its resistance is R/2."))

    # -- Table 3.2 costs against the unit prices of 3.4.4 ---------------------------------------
    price = {"0.5": 1100.0, "1.5": 2086.0, "2.0": 3200.0}
    for g, text in (("0.5", "2200"), ("1.5", "2786"), ("2.0", "3119")):
        add(_item(f"cost_cc_{g.replace('.', 'p')}gal", "Table 3.2 vs 3.4.4",
                  f"cost of close-coupled {g} gal (one at each loadframe)", text, float(text),
                  2.0 * price[g], "USD", f"2 x ${price[g]:.0f} ({g} gal unit price, 3.4.4)",
                  f"${text} buys {float(text) / price[g]:.2f} of the ${price[g]:.0f} {g} gal "
                  "accumulators, not the two the case installs: the cost ranking of Case 1 is "
                  "not supported by the quoted prices.", nominal=True))
    add(_item("cost_cc_2p0gal_single", "Table 3.2 vs 3.4.4", "cost of close-coupled 2.0 gal vs "
              "one accumulator", "3119", 3119.0, price["2.0"], "USD",
              "1 x $3200 (2.0 gal unit price, 3.4.4)",
              "Two 2.0 gal accumulators are priced below one ($3119 < $3200): the table's cost "
              "cannot be a sum of the quoted prices.", nominal=True))
    return items


def audit_seed() -> list[AuditItem]:
    """Recompute the seed's printed numbers from its own formulas and parameters.

    Returns
    -------
    list of AuditItem
        Unit-conversion pairs (Tables 2.1, 2.3, 3.1, 3.2 and the text), then the derived values:
        nominal sizes stated twice, servovalve area (Eq. 2.2.11), piston area, LF1 peak flow,
        the RC filter (Eqs. 3.2.3-3.2.5), Table 3.3 capacitances, the gas-charged capacitance,
        cases 3A/3B (Eq. 3.2.6) and the Table 3.2 costs.  Keys are unique.
    """
    return _conversion_items() + _derived_items()


def summary(items: Iterable[AuditItem]) -> dict[str, object]:
    """Counts of consistent and inconsistent items.

    Returns
    -------
    dict
        ``{"total", "consistent", "inconsistent", "inconsistent_keys"}``.
    """
    items = list(items)
    bad = [it.key for it in items if not it.consistent]
    return {"total": len(items), "consistent": len(items) - len(bad), "inconsistent": len(bad),
            "inconsistent_keys": bad}


def to_json(items: Iterable[AuditItem]) -> list[dict[str, object]]:
    """Plain JSON-serialisable records (str, float, bool), each with its ``rel_diff``."""
    out = []
    for it in items:
        d = asdict(it)
        for k in ("seed_value", "recomputed", "tolerance"):
            d[k] = float(d[k])
        d["consistent"] = bool(d["consistent"])
        d["rel_diff"] = float(it.rel_diff)
        out.append(d)
    return out


# ---- text table -----------------------------------------------------------------------------
_KIND_OF_UNIT = {"Pa": "pressure", "m^3/s": "flow", "m^3": "volume", "m": "length",
                 "m^2": "area", "Hz": "frequency"}
_W = {"key": 25, "where": 20, "value": 28, "diff": 9, "ok": 3}
_LINE_WIDTH = 120


def _show(value: float, unit: str) -> str:
    """A value in a sensible display unit, with the seed's US unit beside it where one fits."""
    kind = _KIND_OF_UNIT.get(unit)
    if kind == "pressure" and abs(value) < 1e5:
        text = f"{value / 1e3:.4g} kPa ({from_si(value, 'Pa', 'psi'):.4g} psi)"
    elif kind == "length" and abs(value) >= 1.0:
        text = f"{value:.4g} m ({from_si(value, 'm', 'ft'):.4g} ft)"
    elif kind:
        text = dual(value, kind)
    else:
        text = f"{value:.4g} {unit}"
    return text if len(text) <= _W["value"] else f"{value:.4g} {unit}"


def _short_where(where: str) -> str:
    """The first location of ``where`` (parenthetical dropped) and how many more there are."""
    if len(where) <= _W["where"]:
        return where
    parts = [re.sub(r"\s*\(.*?\)", "", p).strip()
             for p in where.replace(" vs ", "; ").split(";")]
    more = f" (+{len(parts) - 1})" if len(parts) > 1 else ""
    return parts[0][: _W["where"] - len(more)] + more


def format_table(items: Sequence[AuditItem]) -> str:
    """A fixed-width text table of the audit, with the notes of the inconsistent items below.

    Columns: key, where, seed value, recomputed value (SI with the seed's US unit beside it
    where a kind fits), relative difference in %, OK/NO.  No line exceeds 120 characters.
    """
    w = _W
    head = (f"{'key':<{w['key']}} {'where':<{w['where']}} {'seed':<{w['value']}} "
            f"{'recomputed':<{w['value']}} {'diff %':>{w['diff']}} {'ok':<{w['ok']}}")
    lines = [head, "-" * len(head)]
    for it in items:
        lines.append(f"{it.key[: w['key']]:<{w['key']}} {_short_where(it.where):<{w['where']}} "
                     f"{_show(it.seed_value, it.unit):<{w['value']}} "
                     f"{_show(it.recomputed, it.unit):<{w['value']}} "
                     f"{100.0 * it.rel_diff:>+{w['diff']}.2f} "
                     f"{'OK' if it.consistent else 'NO':<{w['ok']}}".rstrip())
    s = summary(items)
    lines.append("")
    lines.append(f"{s['consistent']} of {s['total']} printed values consistent within their "
                 f"printed rounding (>= 0.5 %); {s['inconsistent']} not:")
    for it in items:
        if not it.consistent:
            lines.extend(textwrap.wrap(f"{it.key} ({it.where}): {it.note}", _LINE_WIDTH,
                                       initial_indent="  ", subsequent_indent="      "))
    return "\n".join(lines)
