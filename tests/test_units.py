"""Unit parsing at the file boundary, against the unit definitions (inch, g, lbf)."""

import pytest

from hid.errors import UnitError
from hid.units import INCH, LBF, parse_quantity, to_si

EXACT = 1e-15  # the factors are exact definitions; only float round-off remains


@pytest.mark.parametrize("text, quantity, si", [
    ("8.017 g", "mass", 8.017e-3), ("8.017g", "mass", 8.017e-3), ("2ms", "time", 2e-3),
    ("2 ms", "time", 2e-3), ("1e-3", "mass", 1e-3), (".5 kg", "mass", 0.5),
    ("-1.5e2 mm", "length", -0.15),
])
def test_parse_quantity(text, quantity, si):
    assert parse_quantity(text, quantity) == pytest.approx(si, rel=EXACT)


@pytest.mark.parametrize("text", ["g8", "abc", "nan g", "inf", "8 parsec"])
def test_parse_quantity_rejects(text):
    with pytest.raises(UnitError):
        parse_quantity(text, "mass", "added_mass")


def test_to_si_uses_the_definitions():
    assert to_si(1.0, "in", "displacement")[0] == pytest.approx(0.0254, rel=EXACT)
    assert to_si(2.0, "lbf", "force")[0] == pytest.approx(2 * 4.4482216152605, rel=EXACT)
    assert to_si(1.0, "g", "acceleration")[0] == pytest.approx(9.80665, rel=EXACT)
    assert (INCH, LBF) == (0.0254, 4.4482216152605)


def test_unknown_unit_names_the_column_and_the_accepted_units():
    with pytest.raises(UnitError, match=r"data.csv column 'displacement \[ft\]'.*mm.*in"):
        to_si(1.0, "ft", "displacement", "data.csv column 'displacement [ft]'")
