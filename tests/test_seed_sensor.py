"""The seed comparison reads every pressure at the seed's sensors (issue 14, item 5).

The seed's P_LF1 / P_LF2 sit where each loadframe joins the hardline (section 3.3.1): behind an
RC filter that is the filter's line side, ahead of its first orifice.  The ripple used to be read
behind the orifice, at the loadframe's own node, while the extremes were read on the line side.
"""

import math

import pytest

from linhydro.lab import load_lab
from linhydro.network import Network
from linhydro.ripple_prediction import ripple_prediction
from nonlinear.compare import seed_measures, seed_sensor_nodes


@pytest.mark.parametrize("case,expect", [
    ("seed_baseline", {"lf1": "lf1", "lf2": "lf2"}),                 # no filter: the loadframe's node
    ("seed_close_coupled_0p5gal", {"lf1": "lf1", "lf2": "lf2"}),     # accumulator, no orifice
    ("seed_rc_filter", {"lf1": "tap1", "lf2": "tap2"}),              # ahead of the 4 mm orifice
    ("seed_second_order_3a", {"lf1": "tap1", "lf2": "tap2"}),        # ahead of the first of two
])
def test_the_sensor_is_on_the_line_side_of_the_filter(case, expect):
    assert seed_sensor_nodes(load_lab(case)) == expect


def test_rc_ripple_is_read_at_the_line_side_sensor():
    # the linear prediction of LF2's 20 Hz ripple: ~2 psi at tap2, ~6 psi at LF2's node (the
    # filter keeps 9.7 dB of it off the line; its orifice linearised at the 3.99 gpm LF2 draws).
    # The nonlinear reading must be the tap's: within 3 dB, where the loadframe node's reading
    # would be ~10 dB off.  At LF2's node the models agree within 0.1 dB
    # (tests/test_ripple_agreement.py), but the tap's ripple is the small difference of LF2's
    # 41 kPa and the orifice's 38 kPa drop ripple, so a few degrees of phase between the models
    # move it by dB (-2.6 dB measured; the orifice's slope and mean flow agree within 1 %, and
    # three times the segments change it by 0.5 %).  The report's seed table reads the same sensor.
    lab = load_lab("seed_rc_filter")
    pred = next(r for r in ripple_prediction(Network(lab)) if r["source"] == "lf2")["pressure_amplitude"]
    assert 20 * math.log10(pred["lf2"] / pred["tap2"]) > 6
    nl = seed_measures("seed_rc_filter", 1e-5)["ripple_lf2"]
    assert abs(20 * math.log10(nl / pred["tap2"])) < 3.0, (nl, pred["tap2"])
    from nonlinear.check import run_check
    from reports.seed_tables import our_measures

    rep, _ = run_check(lab, rtol=1e-5)
    assert our_measures(rep)["ripple_lf2"] == pytest.approx(nl, rel=1e-9)
    assert rep["measures"]["ripple_amplitude"] > 2 * nl         # the loadframe's own node
