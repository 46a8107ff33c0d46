"""The selection rules of fem_granular.amplitude.selection on coefficients with known answers."""

import pytest

from fem_granular.amplitude import amplitude_slope, predict

pytestmark = pytest.mark.contract


def test_supercritical_stripes_against_squares():
    p = predict(sigma1=1.0, g=-1.0, g90=-2.0, g120=-2.0, mu=0.0)
    assert (p["pattern"], p["bifurcation"]) == ("stripes", "supercritical")


def test_squares_when_the_cross_coupling_is_weak():
    assert predict(1.0, -1.0, -0.5, -2.0, 0.0)["pattern"] == "squares"


def test_hexagons_with_a_quadratic_term_and_their_range():
    p = predict(sigma1=1.0, g=-1.0, g90=-2.0, g120=-2.0, mu=0.5)
    assert p["pattern"] == "hexagons"
    # gamma = 2, mu~^2 = 0.25: from -0.25 / 20, stable to 0.25 * 4 / 1, stripes from 0.25
    assert p["hexagons_from"] == pytest.approx(-0.25 / 20)
    assert p["hexagons_stable_to"] == pytest.approx(1.0)
    assert p["stripes_stable_from"] == pytest.approx(0.25)


def test_subcritical_stripes():
    p = predict(1.0, 2.0, 5.0, 3.0, 0.0)
    assert p["pattern"] == "stripes" and p["bifurcation"].startswith("subcritical")
    assert amplitude_slope(1.0, 2.0) == -0.5


def test_no_growth_no_pattern():
    assert predict(-1.0, -1.0, -2.0, -2.0, 0.0)["pattern"] == "none"
