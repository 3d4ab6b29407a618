"""Units at the edges: conversions against exact definitions, and refusals."""

import pytest

from linhydro.errors import LabError
from linhydro.units import dual, to_si


@pytest.mark.parametrize(
    "text, unit, expected",
    [
        ("3000 psi", "Pa", 3000 * 6894.757293168361),      # 1 psi = 6894.757... Pa (exact def.)
        ("15 gpm", "m^3/s", 15 * 3.785411784e-3 / 60),      # US gallon = 3.785411784 L exactly
        ("0.25 gal", "m^3", 0.25 * 3.785411784e-3),
        ("1 in", "m", 0.0254),
        ("46 cSt", "m^2/s", 46e-6),
        ("130 bar", "Pa", 130e5),
        ("20 lpm", "m^3/s", 20e-3 / 60),
    ],
)
def test_conversions_are_exact(text, unit, expected):
    assert to_si(text, unit, "f") == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    "value, unit, words",
    [
        ("3 furlongs", "Pa", "dimension"),
        ("12 wombats", "m", "unknown unit"),
        (12, "m", "give a unit"),
        ("twelve", "m", "unknown unit"),
        (True, "m", "expected a quantity"),
        ([1], "m", "expected a quantity"),
        ("inf m", "m", "not a finite"),
    ],
)
def test_bad_quantities_name_the_field(value, unit, words):
    with pytest.raises(LabError) as err:
        to_si(value, unit, "line.x.length")
    assert "line.x.length" in str(err.value)
    assert words in str(err.value)


def test_dual_shows_si_and_us():
    assert dual(3000 * 6894.757293168361, "pressure") == "20.68 MPa (3000 psi)"
