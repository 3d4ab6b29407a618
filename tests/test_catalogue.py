"""Parts catalogue and design costs against the seed's Table 3.2."""

import pytest

from designer.catalogue import design_cost, load_catalogue
from linhydro.errors import LabError
from linhydro.lab import load_lab


@pytest.mark.parametrize("case, seed_cost", [
    ("seed_close_coupled_0p5gal", 2200),   # 2 x $1100 (seed 3.4.4): consistent
    ("seed_rc_filter", 2400),              # 2 x $1100 + 2 orifices
    ("seed_second_order_3a", 1600),        # 4 x 0.25 gal + 4 x 4 mm
])
def test_costs_the_seed_prints_consistently(case, seed_cost):
    cost = design_cost(load_lab(case), load_lab("seed_baseline"), load_catalogue())
    assert cost["total"] == pytest.approx(seed_cost)


def test_costs_where_the_seed_disagrees_with_its_prices():
    # Table 3.2 prints $2786 and $3119 for two 1.5 gal and two 2.0 gal accumulators, whose
    # prices it gives as $2086 and $3200 each: we charge the prices.
    base, cat = load_lab("seed_baseline"), load_catalogue()
    assert design_cost(load_lab("seed_close_coupled_1p5gal"), base, cat)["total"] == 2 * 2086
    assert design_cost(load_lab("seed_close_coupled_2p0gal"), base, cat)["total"] == 2 * 3200
    assert design_cost(base, base, cat)["total"] == 0


def test_user_catalogue_errors(tmp_path):
    bad = tmp_path / "parts.toml"
    bad.write_text('[[accumulator]]\nvolume = "1 gal"\ncost = -5\n[[orifice]]\ndiameter = "4 mm"\ncost = 1\n')
    with pytest.raises(LabError, match="cost"):
        load_catalogue(bad)
    with pytest.raises(LabError, match="does not exist"):
        load_catalogue(tmp_path / "none.toml")
    good = tmp_path / "ok.toml"
    good.write_text('[[accumulator]]\nvolume = "1 gal"\ncost = 900\n[[orifice]]\ndiameter = "4 mm"\ncost = 10\n')
    with pytest.raises(LabError, match="no accumulator of 1.893 L"):
        design_cost(load_lab("seed_rc_filter"), load_lab("seed_baseline"), load_catalogue(good))
