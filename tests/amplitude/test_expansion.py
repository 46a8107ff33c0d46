"""The residual in waves (forms.harmonics, fem_granular.amplitude.expansion) against the
project's other routes, at operating points and materials where nothing happens: its
linearisation is the eigenproblem's, it is isotropic, its second and third derivatives are
the (X, Y) layer's on a 2D mesh, and the expansion's factors reproduce the full nonlinear
residual. None of these needs an onset."""

import math

import numpy as np
import pytest

from conftest import MATERIAL_IDS, MATERIALS
from fem_granular.amplitude import Expansion, PlaneDerivatives
from fem_granular.core import Resolution
from fem_granular.eigen import StabilityProblem

pytestmark = pytest.mark.consistency

POINTS = [(3.0, 19.83), (2.5, 60.0)]
CASES = [(p, m) for p in POINTS for m in MATERIALS]
IDS = [f"{p[0]:g},{p[1]:g}-{i}" for p in POINTS for i in MATERIAL_IDS]
K = 1.7


@pytest.fixture(scope="module")
def expansions():
    r = Resolution(cells=12, degree=2)
    return {s: Expansion(s, r) for s in ("flat", "moving")}


@pytest.fixture(scope="module")
def problems():
    r = Resolution(cells=12, degree=2)
    return {s: StabilityProblem(r, three_d=True, surface=s) for s in ("flat", "moving")}


def _leading(pairs, n=3):
    return np.array([p[0] for p in pairs[:n]])


@pytest.mark.parametrize("point,material", CASES, ids=IDS)
def test_flat_pencil_is_the_eigenproblem(expansions, problems, point, material):
    """The lid flat, the expansion's dR/dq in waves is forms.perturbation's linearisation."""
    E, P = expansions["flat"], problems["flat"]
    E.base(*point, material)
    P.base(*point, material)
    ours = _leading(E.pairs((K, 0.0)))
    theirs = np.array([m.omega for m in P.solve(K, nev=3, target=0.5)])
    assert np.max(np.abs(ours - theirs)) <= 1e-9 * max(1.0, np.max(np.abs(theirs)))


@pytest.mark.parametrize("point,material", CASES, ids=IDS)
def test_moving_pencil_converges_to_the_transfer_problem(point, material):
    """The surface moving, the ALE layer in waves and the eigenproblem with its top
    conditions transferred are two discretisations of one continuum problem: their
    eigenvalues approach each other as the mesh is refined (at the elements' rate)."""
    gaps = []
    for cells in (12, 24):
        r = Resolution(cells=cells, degree=2)
        E, P = Expansion("moving", r), StabilityProblem(r, three_d=True, surface="moving")
        E.base(*point, material)
        P.base(*point, material)
        ours = E.pairs((K, 0.0))[0][0]
        theirs = P.solve(K, nev=1, target=0.5)[0].omega
        gaps.append(abs(ours - theirs))
    # (both at round-off: the leading mode is one the two share exactly, e.g. a shear mode)
    assert gaps[1] <= max(gaps[0] / 3.0, 1e-12), gaps


@pytest.mark.parametrize("surface", ["flat", "moving"])
def test_isotropy(expansions, surface):
    """Omega depends on |k| alone: a wave vector turned by 50 degrees has the same pencil."""
    E = expansions[surface]
    E.base(3.0, 19.83)
    a = _leading(E.pairs((K, 0.0)))
    t = math.radians(50.0)
    b = _leading(E.pairs((K * math.cos(t), K * math.sin(t))))
    assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.max(np.abs(a)))


def test_mass_rows_sum_to_zero(expansions):
    """The moving layer's continuity rows sum (zeta = 1) to the rate of its mass: at K = 0
    no column of J (the rates left out) reaches them; the mass vector is what the mean
    flow's bordered solve holds at zero."""
    E = expansions["moving"]
    for material in MATERIALS:
        E.base(3.0, 19.83, material)
        rows = E.index("nu")
        J = E.jacobian((0.0, 0.0))
        dense = J.convert("dense").getDenseArray()
        assert np.max(np.abs(dense[rows].sum(axis=0))) <= 1e-12 * np.max(np.abs(dense))
        assert abs(np.sum(E.mass_vector()[rows])) > 0.1


def _directions(E):
    """Smooth fields of three wave vectors: the pencil's leading in-plane vectors at k, 0 and
    2k (W = 0: the 2D layer has no Z; a W-shear mode, which leads under some physics, would
    have no 2D counterpart)."""
    out = {}
    iW = E.index("W")
    for name, k in (("one", (K, 0.0)), ("mean", (0.0, 0.0)), ("two", (2 * K, 0.0))):
        for pair in E.pairs(k, nev=6):
            v = np.array(pair[2].array, dtype=complex)
            if np.max(np.abs(v[iW])) <= 1e-8 * np.max(np.abs(v)):
                break
        else:
            raise AssertionError(f"no in-plane mode among the leading six at k = {k}")
        out[name] = (v / np.max(np.abs(v)), k)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("point", POINTS, ids=[f"{p[0]:g},{p[1]:g}" for p in POINTS])
def test_plane_mesh_route(point):
    """D^2 R and D^3 R of the Fourier frame equal the (X, Y) layer's derivatives on its 2D
    mesh projected onto the harmonic (P3 in s, 64 cells per wavelength in X) to 1e-6."""
    E = Expansion("moving", Resolution(cells=8, degree=3))
    E.base(*point)
    d = _directions(E)
    one, mean, two = d["one"], d["mean"], d["two"]
    bar = (np.conj(one[0]), (-K, 0.0))
    test = one[0].copy()
    test[E.bc_dofs] = 0.0
    plane = PlaneDerivatives(E, 2 * math.pi / K, 64)
    cases = [(2, [one, mean], test, K, E.second(one, mean)),
             (2, [one, one], two[0], 2 * K, E.second(one, one)),
             (3, [one, one, bar], test, K, E.third(one, one, bar))]
    for n, dirs, t, kt, fourier in cases:
        ours = complex(np.vdot(t, fourier))
        theirs = plane.project(n, dirs, t, kt)
        assert abs(ours - theirs) <= 1e-6 * abs(ours), (n, ours, theirs)


@pytest.mark.slow
def test_expansion_factors_reproduce_the_residual():
    """F(eps phi + eps^2 Q) projected onto k1 is eps^3 (D^2F[phi, Q_0] + D^2F[conj phi, Q_2k]
    + D^3F[phi, phi, conj phi] / 2) + O(eps^5) once its odd part is taken: the full nonlinear
    residual of the 2D layer confirms the expansion's 1/2 and 1/6 (Richardson in eps)."""
    E = Expansion("moving", Resolution(cells=8, degree=3))
    E.base(3.0, 19.83)
    d = _directions(E)
    one, mean, two = d["one"], d["mean"], d["two"]
    bar = (np.conj(one[0]), (-K, 0.0))
    test = one[0].copy()
    test[E.bc_dofs] = 0.0
    cubic = complex(np.vdot(test, E.second(one, mean) + E.second(bar, two)
                            + E.third(one, one, bar) / 2))
    plane = PlaneDerivatives(E, 2 * math.pi / K, 64)
    lin = plane.field(one[0], K) + plane.field(bar[0], -K)
    Q = plane.field(mean[0], 0.0) + plane.field(two[0], 2 * K) + plane.field(np.conj(two[0]), -2 * K)

    def odd(eps):
        return (plane.residual(eps * lin + eps**2 * Q, test, K)
                - plane.residual(-eps * lin + eps**2 * Q, test, K)) / (2 * eps)

    errors = []
    for eps in (2e-3, 1e-3):
        c3 = (odd(2 * eps) - odd(eps)) / (3 * eps**2)
        errors.append(abs(c3 - cubic) / abs(cubic))
    assert errors[1] <= 1e-3 and errors[1] <= errors[0], errors
