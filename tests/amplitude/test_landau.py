"""The amplitude equations at the moving-surface onset along M_t = 3 (the default physics'
onset, found by the project's neutral search): the coefficients' own checks, their mesh
convergence, sigma1 against central differences, the resonant triad's symmetry, and the
stored numbers."""

import math

import numpy as np
import pytest

from fem_granular.amplitude import Expansion, Landau, find_onset
from fem_granular.amplitude.growth import growing_landau
from fem_granular.amplitude.onset import sigma_at
from fem_granular.chiefs import KSearch
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution

pytestmark = pytest.mark.slow

MT = 3.0


@pytest.fixture(scope="module")
def onset():
    # found by the search, not stored: the checks below hold at any physics' onset
    c, spectrum, _ = find_onset(SWEEP_RESOLUTION, Material(), "moving", MT,
                                list(np.arange(5.0, 150.01, 5.0)), KSearch(), 1e-8, 1e-4)
    return c.Qt, c.K, spectrum


@pytest.fixture(scope="module")
def coefficients_by_cells(onset):
    Qt_c, K_c, _ = onset
    out = {}
    for cells in (12, 24, 48):
        L = Landau(Expansion("moving", Resolution(cells=cells, degree=3)), MT, Qt_c, K_c)
        out[cells] = (L, {"g": L.stripes().real, "mu": L.hexagons().real,
                          "g90": L.cross(math.radians(90)).real,
                          "g60": L.cross(math.radians(60)).real,
                          "g120": L.cross(math.radians(120)).real,
                          "g30": L.cross(math.radians(30)).real,
                          "g150": L.cross(math.radians(150)).real})
    return out


@pytest.mark.consistency
def test_harmonics_solve_their_problems(coefficients_by_cells):
    """Every harmonic solves J_k psi = -S (bordered where singular) to round-off, and the mean
    flow's right-hand side has no component on the mass (its rows' sum vanishes)."""
    for L, _ in coefficients_by_cells.values():
        for name, r in L.residuals.items():
            assert r <= 1e-10, (name, r)


@pytest.mark.consistency
def test_coefficients_converge_at_the_elements_rate(coefficients_by_cells):
    """P3 on 12, 24, 48 cells: every coefficient's self-convergence rate is at least the
    degree, unless it has converged below 1e-5 relative already, where the rate is not
    measured (the measured rates are in docs/validation.md)."""
    c = {n: v for n, (_, v) in coefficients_by_cells.items()}
    for key in c[12]:
        d1, d2 = abs(c[12][key] - c[24][key]), abs(c[24][key] - c[48][key])
        assert d2 <= 1e-5 * abs(c[48][key]) or math.log2(d1 / d2) >= 3.0, (key, d1, d2)


@pytest.mark.consistency
def test_angles_are_symmetric(coefficients_by_cells):
    """g(theta) = g(180 - theta): mode 2 and its conjugate carry the same |A_2|^2 (the
    resonant pair 60/120 through the rate the resonance drives)."""
    L, c = coefficients_by_cells[24]
    assert abs(c["g60"] - c["g120"]) <= 1e-8 * abs(c["g120"])
    assert abs(c["g30"] - c["g150"]) <= 1e-8 * abs(c["g150"])


@pytest.mark.consistency
def test_sigma1_against_central_differences(onset):
    """The adjoint formula's dOmega/dQ_t equals central differences of the eigenvalue (the
    base state re-solved at Q_tc +- h) to 1e-6 relative."""
    Qt_c, K_c, spectrum = onset
    P = spectrum.fine
    exact = sigma_at(P, MT, Qt_c, K_c, Material())
    h = 1e-3
    omega = []
    for Qt in (Qt_c + h, Qt_c - h):
        P.base(MT, Qt)
        omega.append(min((m.omega for m in P.solve(K_c, nev=4, target=0.5)), key=abs))
    fd = (omega[0] - omega[1]).real / (2 * h)
    assert abs(exact - fd) <= 1e-6 * abs(exact), (exact, fd)


@pytest.mark.regression
def test_stored_coefficients(coefficients_by_cells, onset):
    """This code's values at M_t = 3 (P3, 48 cells): subcritical stripes (g > 0) and a
    quadratic hexagon coefficient (the layer has no up-down symmetry)."""
    _, c = coefficients_by_cells[48]
    assert c["g"] == pytest.approx(20.1870, rel=1e-4)
    assert c["mu"] == pytest.approx(2.87648, rel=1e-4)
    assert c["g90"] == pytest.approx(197.953, rel=1e-4)
    assert c["g120"] == pytest.approx(21.8481, rel=1e-4)
    assert onset[0] == pytest.approx(45.1425, abs=1e-3)


@pytest.mark.consistency
def test_growing_stripe_at_the_onset_is_the_adjoint_solvability(onset, coefficients_by_cells):
    """The expansion with the growth kept (fem_granular.amplitude.growth: no adjoint, the
    surface harmonic as the amplitude, the rate terms' state dependence) gives at the onset
    the adjoint solvability's g; past the onset, g falls as the mode grows faster."""
    Qt_c, K_c, _ = onset
    L, c = coefficients_by_cells[48]
    at = growing_landau(L.E, MT, Qt_c, K_c)
    assert abs(at["sigma"]) <= 1e-6          # the onset of another mesh
    # the two agree as the onset's Omega -> 0 (measured: 3e-9 relative where |Omega| = 2e-11,
    # 1e-5 where 2e-7): Omega of this mesh is sigma here, zero in the adjoint formula
    assert abs(at["g"] - c["g"]) <= (1e-7 + 300 * abs(at["sigma"])) * abs(c["g"])
    past = growing_landau(L.E, MT, Qt_c + 1.0, K_c)
    assert past["sigma"] > 0 and past["g"] < at["g"]
