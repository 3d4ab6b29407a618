"""Which cutoff is which for a 2-stage RC filter (issue 14, item 8).

Two equal, loaded R-C stages: ``H = 1/((s R C)^2 + 3 s R C + 1)``.  With ``x = w R C``,
``|H|^2 = 1/2`` is ``x^4 + 7 x^2 - 1 = 0``: the -3 dB point is ``x3 = sqrt((sqrt(53) - 7)/2)
= 0.37424`` while Eq. 3.2.6, ``1/(2 pi sqrt(R1 R2 C1 C2))``, is ``x = 1``, the natural frequency:
``1/x3 = 2.6721`` times the -3 dB frequency.  Eq. 3.2.2 with total R and C is ``x = 1/4``.
"""

import math

import control
import numpy as np
import pytest

from linhydro.analysis import analyze, format_text
from linhydro.filters import cutoff_3db, ladder_response, second_order_cutoffs
from linhydro.lab import load_lab

X3 = math.sqrt((math.sqrt(53.0) - 7.0) / 2.0)


def test_equal_stages_closed_form():
    assert X3 == pytest.approx(0.374239, abs=1e-6)
    assert X3**4 + 7 * X3**2 - 1 == pytest.approx(0.0, abs=1e-14)
    r, c = 7.81e9, 1.568e-12                      # the seed's 4 mm orifice, C = V/beta of 0.25 gal
    out = second_order_cutoffs(r, c, r, c)
    wrc = 2 * math.pi * r * c
    assert out["natural_hz"] == pytest.approx(1 / wrc, rel=1e-12)
    assert out["cutoff_3db_hz"] == pytest.approx(X3 / wrc, rel=1e-12)
    assert out["natural_over_3db"] == pytest.approx(1 / X3, rel=1e-12)
    assert out["natural_over_3db"] == pytest.approx(2.672, abs=5e-4)


@pytest.mark.parametrize("r1,c1,r2,c2", [(1.0, 1.0, 1.0, 1.0), (7.81e9, 1.6e-11, 3.9e9, 1.7e-11),
                                         (2.0, 0.1, 0.3, 5.0)])
def test_closed_form_against_two_independent_numerical_cutoffs(r1, c1, r2, c2):
    # the chain-matrix ladder with a root find, and python-control's bandwidth of the same
    # H = 1/(a s^2 + b s + 1) written out from the circuit (b carries the loading term R1 C2)
    out = second_order_cutoffs(r1, c1, r2, c2)
    f_ladder = cutoff_3db(lambda f: ladder_response([r1, r2], [c1, c2], f), f_lo=1e-6 * out["natural_hz"],
                          f_hi=1e3 * out["natural_hz"])
    sys = control.tf([1.0], [r1 * c1 * r2 * c2, r1 * c1 + r2 * c2 + r1 * c2, 1.0])
    f_ct = control.bandwidth(sys, dbdrop=-10 * math.log10(2)) / (2 * math.pi)   # half power, not -3.000 dB
    assert out["cutoff_3db_hz"] == pytest.approx(f_ladder, rel=1e-8)
    assert out["cutoff_3db_hz"] == pytest.approx(f_ct, rel=1e-5)
    # the -3 dB point is below the natural frequency for any real stages (b^2 >= 4a: overdamped)
    assert out["natural_over_3db"] > 1.0
    with pytest.raises(ValueError):
        second_order_cutoffs(r1, 0.0, r2, c2)


def test_analyze_names_each_cutoff():
    # seed_second_order_3b under the seed's C = V/beta: two equal stages (same orifice, same flow,
    # same 0.25 gal) -> the ratio is the closed form's; the gas-law C differs by the stages'
    # pressures, so its ratio is near, not at, 2.672
    res = analyze(load_lab("seed_second_order_3b"))
    for flt in res["filters"]:
        seed = flt["isolated_seed"]
        assert seed["eq_3_2_6_over_3db"] == pytest.approx(1 / X3, rel=1e-6)
        assert seed["seed_eq_3_2_6_hz"] / seed["cutoff_3db_hz"] == pytest.approx(1 / X3, rel=1e-6)
        assert seed["seed_eq_3_2_2_hz"] / seed["cutoff_3db_hz"] == pytest.approx(0.25 / X3, rel=1e-6)
        assert "natural frequency" in seed["meaning"]["seed_eq_3_2_6_hz"]
        assert set(seed["meaning"]) >= {"cutoff_3db_hz", "seed_eq_3_2_2_hz", "seed_eq_3_2_6_hz"}
        gas = flt["isolated_gas"]
        assert gas["eq_3_2_6_over_3db"] == pytest.approx(1 / X3, rel=0.02)
        r = [st["resistance"] for st in flt["stages"]]
        c = [st["capacitance_gas"] for st in flt["stages"]]
        assert gas["cutoff_3db_hz"] == pytest.approx(second_order_cutoffs(r[0], c[0], r[1], c[1])["cutoff_3db_hz"],
                                                     rel=1e-8)
    text = format_text(res)
    assert "natural frequency, not a -3 dB" in text
    assert "2.672 times the -3 dB" in text
    # a 1-stage filter has no Eq. 3.2.6 entry, and Eq. 3.2.2 is its exact -3 dB point
    rc = analyze(load_lab("seed_rc_filter"))["filters"][0]["isolated_gas"]
    assert rc["seed_eq_3_2_6_hz"] is None and "seed_eq_3_2_6_hz" not in rc["meaning"]
    assert rc["seed_eq_3_2_2_hz"] == pytest.approx(rc["cutoff_3db_hz"], rel=1e-8)
    assert np.isfinite(rc["cutoff_3db_hz"])
