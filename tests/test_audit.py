"""Tests of linhydro.audit against hand calculations written out here (not linhydro's formulas)."""

from __future__ import annotations

import json
import math

import pytest

from linhydro.audit import (
    MIN_TOLERANCE,
    AuditItem,
    audit_seed,
    format_table,
    printed_tolerance,
    summary,
    to_json,
)

# Exact unit definitions (NIST): 1 psi = 6894.757293 Pa, 1 US gal = 3.785411784e-3 m^3.
PSI = 6894.757293168
GAL = 3.785411784e-3
GPM = GAL / 60.0
RHO = 880.0
BETA = 1.207e9

# The seed's RC filter by hand: 4 mm orifice, Cd 0.6, 8 gpm (Eqs. 2.2.1, 3.2.3-3.2.5).
K06 = 0.6 * math.pi * 0.002**2 * math.sqrt(2.0 / RHO)
Q_MEAN = 8 * GPM                                  # 5.047e-4 m^3/s
R_HAND = 2.0 * Q_MEAN / K06**2                    # ~7.81e9 Pa s/m^3
C_HALF_GAL = 0.5 * GAL / BETA                     # ~1.568e-12 m^3/Pa
FC_HAND = 1.0 / (2.0 * math.pi * R_HAND * C_HALF_GAL)


@pytest.fixture(scope="module")
def items() -> dict[str, AuditItem]:
    out = audit_seed()
    return {it.key: it for it in out}


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


# ---- the tolerance rule ------------------------------------------------------------------------
@pytest.mark.parametrize("text, expected", [
    ("0.05", 0.1),              # half of 0.01 over 0.05
    ("7.81e+9", 0.005),         # 0.005/7.81 = 6.4e-4, below the floor
    ("26.9", 0.005),            # 0.05/26.9 = 1.9e-3
    ("0.94", 0.005 / 0.94),     # 5.3e-3, above the floor
    ("6.8", 0.05 / 6.8),
    ("1.6e-3", 0.05 / 1.6),
    ("5", 0.1),
    ("2200", 0.005),
    ("0.005", 0.1),
    ("-0.3", 0.05 / 0.3),
])
def test_printed_tolerance(text: str, expected: float) -> None:
    assert printed_tolerance(text) == pytest.approx(expected, rel=1e-12)


def test_printed_tolerance_floor_and_errors() -> None:
    assert printed_tolerance("123.456") == MIN_TOLERANCE == 0.005
    with pytest.raises(ValueError):
        printed_tolerance("abc")
    with pytest.raises(ValueError):
        printed_tolerance("0.0")


def test_item_rel_diff_and_rule(items: dict[str, AuditItem]) -> None:
    for it in items.values():
        assert it.rel_diff == pytest.approx((it.seed_value - it.recomputed) / it.recomputed)
        assert it.consistent == (abs(it.rel_diff) <= it.tolerance * (1 + 1e-12))
        assert it.tolerance >= MIN_TOLERANCE


# ---- structure ---------------------------------------------------------------------------------
def test_keys_unique_and_fields_filled() -> None:
    out = audit_seed()
    keys = [it.key for it in out]
    assert len(keys) == len(set(keys))
    for it in out:
        assert it.how.strip() and "\n" not in it.how
        assert it.where.strip() and it.quantity.strip() and it.unit.strip()
        float(it.seed_text)
        if it.consistent:
            assert it.note == ""
        else:
            assert it.note.strip() and "\n" not in it.note
        assert math.isfinite(it.seed_value) and math.isfinite(it.recomputed)


def test_item_is_frozen(items: dict[str, AuditItem]) -> None:
    with pytest.raises(AttributeError):
        items["rc_fc"].consistent = False  # type: ignore[misc]


def test_to_json_and_summary() -> None:
    out = audit_seed()
    records = to_json(out)
    text = json.dumps(records)
    back = json.loads(text)
    assert len(back) == len(out)
    for rec, it in zip(back, out, strict=True):
        assert rec["key"] == it.key
        assert rec["rel_diff"] == pytest.approx(it.rel_diff)
        assert isinstance(rec["consistent"], bool)
        assert set(rec) >= {"where", "quantity", "seed_text", "seed_value", "recomputed", "unit",
                            "how", "tolerance", "note"}
    s = summary(out)
    assert s["total"] == len(out) == s["consistent"] + s["inconsistent"]
    assert s["inconsistent"] == len(s["inconsistent_keys"])
    assert s["inconsistent"] > 0 and s["consistent"] > 0


def test_format_table() -> None:
    out = audit_seed()
    table = format_table(out)
    lines = table.splitlines()
    assert max(len(line) for line in lines) <= 120
    for it in out:
        assert any(line.startswith(it.key) for line in lines)
    assert "case3a_R_series (" in table           # the notes of inconsistent items follow
    assert "20.67 MPa (2998 psi)" in table
    assert " NO" in table and " OK" in table


# ---- unit conversions, by hand -------------------------------------------------------------------
def test_1000_psi(items: dict[str, AuditItem]) -> None:
    p = 1000 * PSI                                  # 6.894757e6 Pa
    assert rel(6.78e6, p) > 0.016                   # 6.78 MPa is 1.7 % low
    assert rel(6.89e6, p) < 0.005
    for key in ("p_valve_rating_678", "p_precharge_678"):
        assert items[key].recomputed == pytest.approx(p, rel=1e-9)
        assert not items[key].consistent
    assert items["p_valve_rating_689"].consistent
    assert items["p_ripple_lf2_069"].consistent      # 0.69 MPa for 100 psi
    assert not items["p_ripple_lf2_068"].consistent  # 0.68 MPa for 100 psi


def test_psi_and_gpm_pairs(items: dict[str, AuditItem]) -> None:
    assert items["p_supply_2067"].recomputed == pytest.approx(3000 * PSI)
    assert items["p_supply_2067"].consistent
    assert items["p_min_base"].consistent and items["p_max_base"].consistent
    assert items["p_ripple_pump_base"].consistent    # 0.31 MPa for 45 psi
    assert items["q_hpu_184"].recomputed == pytest.approx(30 * GPM)
    assert rel(1.84e-3, 30 * GPM) == pytest.approx(0.0278, abs=2e-4)
    assert not items["q_hpu_184"].consistent
    assert items["q_hpu_19"].consistent
    assert items["q_valve_946"].consistent
    assert items["q_lf2_mean"].consistent            # 5.04e-4 for 8 gpm
    assert items["q_lf2_peak_757e4"].consistent
    assert not items["q_lf2_peak_757e3"].consistent
    assert items["q_lf2_peak_757e3"].rel_diff == pytest.approx(9.0, rel=1e-3)
    assert items["q_pump_min_base"].consistent and items["q_pump_max_base"].consistent
    assert not items["q_lf1_peak_78"].consistent     # 4.8e-3 is 76 gpm
    assert items["q_lf1_peak_76"].consistent
    assert not items["q_pump_osc_3b"].consistent     # 6.9e-9 for 0.11 gpm


def test_tables_31_32_all_pairs_present(items: dict[str, AuditItem]) -> None:
    t31 = [it for it in items.values() if "Table 3.1" in it.where and it.unit == "Pa"]
    t32 = [it for it in items.values() if "Table 3.2" in it.where and it.unit == "Pa"]
    assert len(t31) == 9                             # 3 volumes x (peak, minimum, ripple)
    # 7 cases x 3 pressures = 21 cells; the RC and 3A ripples print the same 6.8 kPa (1 psi) pair
    assert len(t32) == 20
    assert "RC filter and case 3A" in next(it.quantity for it in t32 if it.seed_text == "6.8")
    assert all(it.consistent for it in t31)


def test_accumulator_volumes(items: dict[str, AuditItem]) -> None:
    v = 0.25 * GAL
    assert items["v_0p25gal"].recomputed == pytest.approx(v)
    assert rel(0.94e-3, v) > 0.94e-3 and not items["v_0p25gal"].consistent
    assert items["acc_baseline_1L"].rel_diff == pytest.approx(1e-3 / v - 1)
    assert not items["acc_baseline_1L"].consistent


# ---- servovalve, piston, LF1 flow, line --------------------------------------------------------
def test_valve_area(items: dict[str, AuditItem]) -> None:
    q = 15 * GPM
    one = q / 0.6 * math.sqrt(RHO / (2 * 1000 * PSI))      # Eq. 2.2.11, 1000 psi on one land
    two = q / 0.6 * math.sqrt(RHO / (2 * 500 * PSI))       # 500 psi on each of two lands
    assert one == pytest.approx(1.26e-5, rel=2e-3)
    assert two == pytest.approx(1.78e-5, rel=2e-3)
    assert items["valve_area_one_land"].recomputed == pytest.approx(one)
    assert items["valve_area_two_lands"].recomputed == pytest.approx(two)
    assert not items["valve_area_one_land"].consistent
    assert not items["valve_area_two_lands"].consistent


def test_piston_area(items: dict[str, AuditItem]) -> None:
    # the flows are the tracked motion's: 2.23 mm of the 3 mm command (Fig. 2.27)
    w, x = 2 * math.pi * 10, 0.00223
    assert items["piston_area_force"].recomputed == pytest.approx(1e5 / (3000 * PSI))
    assert items["piston_area_peak_flow"].recomputed == pytest.approx(12 * GPM / (w * x))
    assert items["piston_area_mean_flow"].recomputed == pytest.approx(
        8 * GPM / (2 / math.pi * w * x))
    for key in ("piston_area_force", "piston_area_peak_flow", "piston_area_mean_flow"):
        assert items[key].seed_value == 5.148e-4
        assert not items[key].consistent
        # the chosen 5.148e-3 m^2 is within 30 % of every estimate
        assert rel(5.148e-3, items[key].recomputed) < 0.3


def test_lf1_peak_flow(items: dict[str, AuditItem]) -> None:
    q_max = 15 * GPM * math.sqrt(3000 / 1000)
    it = items["lf1_peak_flow_valve_limit"]
    assert it.recomputed == pytest.approx(q_max)
    assert it.seed_value == pytest.approx(78 * GPM)
    assert it.rel_diff == pytest.approx(78 / (15 * math.sqrt(3)) - 1)
    assert not it.consistent


def test_line_length(items: dict[str, AuditItem]) -> None:
    it = items["line_length_lf1"]
    assert (it.seed_value, it.recomputed, it.consistent) == (5.0, 8.0, False)


# ---- RC filter -----------------------------------------------------------------------------------
def test_rc_resistance(items: dict[str, AuditItem]) -> None:
    assert R_HAND == pytest.approx(7.81e9, rel=2e-3)
    assert items["rc_R_cd06"].recomputed == pytest.approx(R_HAND, rel=1e-6)
    assert items["rc_R_cd06"].consistent
    r07 = R_HAND * (0.6 / 0.7) ** 2
    assert items["rc_R_cd07"].recomputed == pytest.approx(r07, rel=1e-6)
    assert not items["rc_R_cd07"].consistent


def test_rc_capacitance_and_cutoff(items: dict[str, AuditItem]) -> None:
    assert items["rc_C_0p5gal"].recomputed == pytest.approx(C_HALF_GAL)
    assert items["rc_C_0p5gal"].consistent
    assert FC_HAND == pytest.approx(12.98, rel=1e-3)
    assert items["rc_fc"].recomputed == pytest.approx(FC_HAND, rel=1e-6)
    assert items["rc_fc"].consistent


def test_implied_bulk_modulus(items: dict[str, AuditItem]) -> None:
    for g, c in (("0p5", 1.57e-12), ("1p5", 4.71e-12), ("2p0", 6.27e-12)):
        vol = {"0p5": 0.5, "1p5": 1.5, "2p0": 2.0}[g] * GAL
        assert 1.205e9 < vol / c < 1.209e9
        assert f"{vol / c:.5g}" in items[f"t33_C_{g}gal"].how


def test_table_33_reproduced_in_seed_convention(items: dict[str, AuditItem]) -> None:
    """Table 3.3's RC-filter row and close-coupled rows within 1 %: Cd 0.6, 8 gpm, V/beta."""
    c = {g: g * GAL / BETA for g in (0.5, 1.5, 2.0)}
    assert rel(7.81e9, R_HAND) < 0.01
    assert rel(1.57e-12, c[0.5]) < 0.01
    assert rel(12.98, 1 / (2 * math.pi * R_HAND * c[0.5])) < 0.01
    assert rel(4.71e-12, c[1.5]) < 0.01
    assert rel(6.27e-12, c[2.0]) < 0.01
    for key in ("rc_R_cd06", "rc_fc", "t33_C_0p5gal", "t33_C_1p5gal", "t33_C_2p0gal"):
        assert items[key].consistent
        assert abs(items[key].rel_diff) < 0.01


def test_gas_capacitance(items: dict[str, AuditItem]) -> None:
    p, p_pre = 3000 * PSI, 1000 * PSI
    for g, key_g in ((0.5, "0p5"), (1.5, "1p5"), (2.0, "2p0")):
        vol = g * GAL
        for n, key_n in ((1.4, "1p4"), (1.0, "1p0")):
            v_gas = vol * (p_pre / p) ** (1 / n)
            c_gas = v_gas / (n * p) + (vol - v_gas) / BETA   # the gas, and the oil it holds
            it = items[f"gas_C_{key_g}gal_n{key_n}"]
            assert it.recomputed == pytest.approx(c_gas, rel=1e-9)
            assert c_gas / (vol / BETA) > 10
            assert not it.consistent
    vg = 0.5 * GAL * (1 / 3) ** (1 / 1.4)
    c_gas = vg / (1.4 * p) + (0.5 * GAL - vg) / BETA
    fc = 1 / (2 * math.pi * R_HAND * c_gas)
    assert items["gas_fc_rc_n1p4"].recomputed == pytest.approx(fc, rel=1e-6)
    assert fc < 1.0


# ---- second-order RC filter --------------------------------------------------------------------
def test_case_3a(items: dict[str, AuditItem]) -> None:
    it = items["case3a_R_series"]
    assert it.recomputed == pytest.approx(2 * R_HAND, rel=1e-6)
    assert rel(3.13e10, 2 * 7.81e9) > 0.9                 # 3.13e10 is 4 R, not 2 R
    assert not it.consistent
    c_stage = 0.25 * GAL / BETA                            # 7.84e-13
    assert c_stage == pytest.approx(7.84e-13, rel=1e-3)
    fc2 = 1 / (2 * math.pi * math.sqrt(R_HAND * R_HAND * c_stage * c_stage))
    assert items["case3a_fc_eq326"].recomputed == pytest.approx(fc2, rel=1e-6)
    assert fc2 == pytest.approx(25.98, rel=1e-3)
    assert not items["case3a_fc_eq326"].consistent
    first = 1 / (2 * math.pi * 3.13e10 * 1.568e-12)
    assert items["case3a_fc_first_order"].recomputed == pytest.approx(first)
    assert items["case3a_fc_first_order"].consistent      # 3.25 Hz is this, not Eq. 3.2.6


def test_case_3b(items: dict[str, AuditItem]) -> None:
    k = 0.6 * math.pi * (5.656e-3 / 2) ** 2 * math.sqrt(2 / RHO)
    r_each = 2 * Q_MEAN / k**2
    assert r_each == pytest.approx(R_HAND / 4, rel=1e-3)   # R ~ 1/d^4, d ratio sqrt 2
    it = items["case3b_R_series"]
    assert it.recomputed == pytest.approx(2 * r_each, rel=1e-6)
    assert it.recomputed == pytest.approx(R_HAND / 2, rel=1e-3)
    assert not it.consistent
    d = items["case3b_diameter"]
    assert d.recomputed == pytest.approx(4e-3 * 2**0.25, rel=1e-3)  # 4.757 mm
    assert not d.consistent
    c_stage = 0.25 * GAL / BETA
    fc2 = 1 / (2 * math.pi * r_each * c_stage)
    assert items["case3b_fc_eq326"].recomputed == pytest.approx(fc2, rel=1e-6)
    assert not items["case3b_fc_eq326"].consistent
    assert not items["case3b_fc_first_order"].consistent


# ---- costs ---------------------------------------------------------------------------------------
def test_costs(items: dict[str, AuditItem]) -> None:
    assert items["cost_cc_0p5gal"].recomputed == 2 * 1100
    assert items["cost_cc_0p5gal"].consistent
    assert items["cost_cc_1p5gal"].recomputed == 2 * 2086
    assert not items["cost_cc_1p5gal"].consistent
    assert items["cost_cc_2p0gal"].recomputed == 2 * 3200
    assert not items["cost_cc_2p0gal"].consistent
    assert items["cost_cc_2p0gal_single"].seed_value < 3200
    assert not items["cost_cc_2p0gal_single"].consistent


def test_the_seeds_segment_rule_and_the_quarter_wave(items: dict[str, AuditItem]) -> None:
    # Eqs. 2.2.2-2.2.3 at the 10 Hz command: N = L f / (0.15 c) for the 13 m pump-LF2 line, < 1;
    # its quarter wave c/(4 L) = 22.5 Hz beside the 20 Hz ripple
    c = math.sqrt(1.207e9 / 880.0)
    it = items["segment_rule_13m"]
    assert it.recomputed == pytest.approx(13.0 * 10.0 / (0.15 * c))
    assert it.recomputed < 1 and not it.consistent
    assert "22.5 Hz" in it.note


def test_the_step_time_differs_between_chapters(items: dict[str, AuditItem]) -> None:
    it = items["step_time"]
    assert (it.seed_value, it.recomputed) == (6.0, 5.0) and not it.consistent


def test_the_gas_capacitance_formula_names_the_oil_term(items: dict[str, AuditItem]) -> None:
    # the printed formula is the one the value comes from: V_gas/(nP) + (V - V_gas)/beta
    it = items["gas_C_0p5gal_n1p4"]
    assert "(V - V_gas)/beta" in it.how
    v = 0.5 * 3.785411784e-3
    p, p0, n = 3000 * PSI, 1000 * PSI, 1.4
    vg = v * (p0 / p) ** (1 / n)
    assert it.recomputed == pytest.approx(vg / (n * p) + (v - vg) / 1.207e9, rel=1e-9)
