"""Parts catalogue and design costs against the seed's Table 3.2."""

import pytest

from designer.catalogue import design_cost, load_catalogue
from linhydro.errors import LabError
from linhydro.lab import load_lab


@pytest.mark.parametrize("case, seed_cost", [
    ("seed_close_coupled_0p5gal", 2200),   # 2 x $1100 (seed 3.4.4): consistent
    ("seed_rc_filter", 2400),              # 2 x $1100 + 2 orifices
])
def test_costs_the_seed_prints_consistently(case, seed_cost):
    cost = design_cost(load_lab(case), load_lab("seed_baseline"), load_catalogue())
    assert cost["total"] == pytest.approx(seed_cost)


def test_parts_the_baseline_owns_cost_nothing_whatever_their_names():
    # case 3A has four 0.25 gal accumulators (1000 psi) and four 4 mm orifices; the two at the
    # loadframes' nodes are the baseline's acc_lf1/acc_lf2 renamed acc_lf1_b/acc_lf2_b.  The seed's
    # Table 3.2 charges all four ($1600); what the lab owns costs nothing: 2 x $300 + 4 x $100.
    base, cat = load_lab("seed_baseline"), load_catalogue()
    cost = design_cost(load_lab("seed_second_order_3a"), base, cat)
    assert cost["total"] == pytest.approx(2 * 300 + 4 * 100)
    assert sorted(p["name"] for p in cost["kept"]) == ["acc_lf1_b", "acc_lf2_b"] and cost["removed"] == []
    # the base lab with its accumulators renamed is the base lab: $0, nothing removed
    import tomllib

    from linhydro.lab import example_path, lab_from_dict

    def lab_from_toml_text(t):
        return lab_from_dict(tomllib.loads(t))

    text = example_path("seed_baseline").read_text().replace('"acc_lf2"', '"bottle_2"').replace('"acc_lf1"', '"b1"')
    renamed = lab_from_toml_text(text)
    cost = design_cost(renamed, base, cat)
    assert cost["total"] == 0 and len(cost["kept"]) == 2 and cost["removed"] == []
    # a different precharge is a different part: bought, and the owned one removed
    repre = lab_from_toml_text(text.replace('precharge = "1000 psi"', 'precharge = "1200 psi"', 1))
    cost = design_cost(repre, base, cat)
    assert cost["total"] == 300 and [p["name"] for p in cost["removed"]] == ["acc_lf1"]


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
