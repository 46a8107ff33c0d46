"""Linear stability: the operator two ways, known answers, table 5, convergence, flagging."""

import math

import numpy as np
import pytest
import ufl
from dolfinx import fem
from petsc4py import PETSc

from fem_granular.core import compat

from fem_granular.eigen import GeneralisedEigenSolver
from fem_granular.eigen.solver import to_dense
from fem_granular.core import SolverError
from fem_granular.core.meshes import PLATE, interval_mesh
from fem_granular.core import Resolution
from fem_granular.eigen import Spectrum
from fem_granular.eigen import StabilityProblem
from forms.frames import FourierFrame

from conftest import MATERIAL_IDS, MATERIALS, POINT_A, POINT_B, POINTS


@pytest.fixture(scope="module")
def spectrum_A():
    s = Spectrum()
    s.set_point(*POINT_A)
    return s


def _dense(M):
    return to_dense(M)


@pytest.fixture(scope="module")
def linearisations():
    """Both linearisations, in-plane and 3D, on 16 cells (re-based at each point)."""
    return {(lin, three_d): StabilityProblem(Resolution(16, 3), linearisation=lin, three_d=three_d)
            for lin in ("appendix", "automatic") for three_d in (False, True)}


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
@pytest.mark.parametrize("point", POINTS, ids=lambda p: f"{p[0]:g},{p[1]:g}")
@pytest.mark.parametrize("K, three_d, Kz", [(0.7, False, 0.0), (0.0, False, 0.0), (1.3, True, 0.9)])
def test_appendix_operator_equals_automatic_linearisation(linearisations, K, three_d, Kz, point,
                                                          material):
    """The hand-written (A1)-(A10) and ufl.derivative of the nonlinear residual give the
    same matrices to round-off (same quadrature, same base state), at every point and
    material. Measured: <= 2.6e-17 of max|A| (B: identical); asserted 1e-15 (was 1e-12)."""
    mats = {}
    for lin in ("appendix", "automatic"):
        P = linearisations[lin, three_d]
        P.base(*point, material)
        P.K.value, P.Kz.value = K, Kz
        P.eig.assemble()
        mats[lin] = (_dense(P.eig.A), _dense(P.eig.B))
    for i in range(2):
        a, b = mats["appendix"][i], mats["automatic"][i]
        assert np.max(np.abs(a - b)) <= 1e-15 * np.max(np.abs(a))


@pytest.mark.regression
@pytest.mark.paper
def test_table5_point_A_K05(spectrum_A):
    """Paper table 5, K_x = 0.5, n = 300: -0.12386 +- 0.07488i (not converged itself; the
    paper's sequence drifts by 5e-4 from n = 50 to 300)."""
    lead = spectrum_A.leading(0.5)
    assert lead.converged
    assert lead.re == pytest.approx(-0.12386, rel=1e-2)
    assert abs(lead.im) == pytest.approx(0.07488, rel=1e-2)


@pytest.mark.regression
def test_point_A_layer_mode_is_weakly_unstable(spectrum_A):
    """Paper: at A the dominant eigenvalue is at K_x = 0 and Omega_r > 0 (its table 5 is
    still rising with n)."""
    # Measured: 0.0012904019, error estimate 1.2e-8 (the paper's table 5: 0.00265).
    lead = spectrum_A.leading(0.0)
    assert lead.im == 0.0 and lead.re == pytest.approx(0.00129040, abs=2e-8)  # was abs=1e-6
    assert lead.error_estimate < 1e-7                                           # was 1e-6


@pytest.mark.regression
@pytest.mark.paper
def test_point_B_stationary_mode_near_K22():
    from fem_granular.chiefs import dispersion

    s = Spectrum()
    s.set_point(*POINT_B)
    d = dispersion(s, np.arange(0.0, 4.01, 0.2))
    dom = d.dominant
    assert dom.set == "S" and dom.kind == "standing"
    assert 2.0 < dom.K < 2.4            # paper: K_x near 2.2
    # Paper: Omega_r about 0 (B is on the neutral curve); measured -0.0013707 at K = 2.18772.
    assert dom.re == pytest.approx(-0.0013707, abs=2e-6)
    assert d.chief("L").re < dom.re


@pytest.mark.slow
@pytest.mark.consistency
def test_eigenvalue_convergence_rate():
    """The leading eigenvalue at A, K_x = 0.5, converges at least like h^p for elements
    (p, p - 1): measured P2/P1 3.5-3.8 on the graded default mesh (2.0 uniform), P3/P2 3-5.
    The reference is computed, not stored (P4 on 96 graded cells, drift < 1e-9; at table 1
    -0.1243953886 + 0.0752641888i), so the rates hold for any physics."""
    P = StabilityProblem(Resolution(96, 4))
    P.base(*POINT_A)
    m = P.solve(0.5)[0]
    ref = complex(m.re, abs(m.im))

    def errors(degree, cells):
        out = []
        for n in cells:
            P = StabilityProblem(Resolution(n, degree))
            P.base(*POINT_A)
            m = P.solve(0.5)[0]
            out.append(abs(complex(m.re, abs(m.im)) - ref))
        return np.array(out)

    e2 = errors(2, (24, 48, 96))
    r2 = np.log2(e2[:-1] / e2[1:])
    assert np.all(r2 > 1.8), r2
    e3 = errors(3, (12, 48))
    assert np.log2(e3[0] / e3[1]) / 2 > 3.0, e3


@pytest.mark.consistency
def test_known_answer_heat_equation_through_the_same_path():
    """Omega T = d2T/dY2 - K^2 T on a mapped coordinate, T(0) = 0, T'(1) = 0, assembled with
    the Fourier frame (d/dX -> iK, d/dY = J d/ds, dY = ds/J) and solved by the same
    GeneralisedEigenSolver with a Dirichlet row: Omega_n = -((n - 1/2) pi / L)^2 - K^2 with
    L = int ds / J = ln 2 for J = 1 + s."""
    im = interval_mesh(64, grading=0.0)
    msh = im.mesh
    V = compat.functionspace(msh, compat.element(msh, 3))
    s = ufl.SpatialCoordinate(msh)[0]
    K = fem.Constant(msh, PETSc.ScalarType(0.8))
    dx, ds_plate, ds_top = im.measures(11)
    frame = FourierFrame(K, fem.Constant(msh, PETSc.ScalarType(0.0)), 1 + s, dx, ds_plate, ds_top)
    T, w = ufl.TrialFunction(V), ufl.TestFunction(V)
    a = frame.volume(-ufl.inner(frame.grad(0, T), frame.grad(0, w)))
    b = frame.volume(ufl.inner(T, w))
    dofs = fem.locate_dofs_topological(V, 0, im.facet_tags.find(PLATE))
    bc = fem.dirichletbc(PETSc.ScalarType(0), dofs, V)
    solver = GeneralisedEigenSolver(fem.form(a), fem.form(b), [bc])
    got = np.array([w for w, _, _ in solver.solve(nev=5, target=1.0)])
    L = math.log(2.0)
    exact = np.array([-((n - 0.5) * math.pi / L) ** 2 - 0.8**2 for n in range(1, 6)])
    np.testing.assert_allclose(got.real, exact, rtol=1e-7)
    assert np.max(np.abs(got.imag)) < 1e-8


@pytest.mark.consistency
def test_unconverged_eigenvalues_are_flagged_and_never_leading():
    """Equal-order elements (v' of degree p) produce spurious eigenvalues creeping toward 0:
    they drift between resolutions, get flagged, and the leading converged eigenvalue is
    still the physical one of the stable (p, p-1) discretisation."""
    good = Spectrum(atol=1e-6)
    good.set_point(*POINT_A)
    # At fixed resolution (refinement would only add spurious eigenvalues near 0 and push
    # the physical one out of the computed set; then `leading` raises, see below).
    bad = Spectrum(density_degree=3, atol=1e-6, refinements_left=0)
    bad.set_point(*POINT_A)
    vals = bad.eigenvalues(0.5, nev=8)
    true = good.leading(0.5)
    spurious = [e for e in vals if e.re > true.re + 1e-3]
    assert len(spurious) >= 2 and not any(e.converged for e in spurious)
    lead = bad.leading(0.5, nev=8)
    assert abs(lead.omega.real - true.omega.real) < 2e-8   # measured 1.9e-9 (was 1e-5)


@pytest.mark.regression
def test_unresolved_top_eigenvalue_triggers_refinement():
    """A very dilute bed (2, 140) on a coarse, weakly graded mesh: its leading eigenvalue
    (in the thin top layer) is not resolved on 12 cells, so the leading eigenvalue comes
    from a refined pair of meshes, not from the largest eigenvalue that happens to agree."""
    s = Spectrum(Resolution(24, 3, 2.0))
    s.set_point(2.0, 140.0)
    assert not s.eigenvalues(0.0)[0].converged
    lead = s.leading(0.0)
    assert lead.cells > 24 and lead.converged
    assert lead.re == pytest.approx(0.085580, abs=2e-4)  # 192 cells, grading 3: 0.0855801


@pytest.mark.contract
def test_leading_raises_when_nothing_converges():
    bad = Spectrum(density_degree=3, atol=1e-6, refinements_left=1)
    bad.set_point(*POINT_A)
    with pytest.raises(SolverError, match="no converged eigenvalue"):
        bad.leading(0.5, nev=3)


@pytest.mark.slow
@pytest.mark.consistency
def test_dirichlet_rows_do_not_enter_the_spectrum(spectrum_A):
    """No finite eigenvalue of the BC rows: the dense spectrum of the same matrices has as
    many finite eigenvalues as unconstrained dofs, and SLEPc's set is its right end."""
    P = spectrum_A.fine
    P.K.value = 0.5
    dense = P.eig.dense()
    n_bc = sum(len(bc.dof_indices()[0]) for bc in P.bcs)
    assert len(dense) == P.eig.A.getSize()[0] - n_bc
    slepc = np.array([m.omega for m in P.solve(0.5, nev=4)])
    # QZ on the whole pencil (B singular) is only backward stable: its forward error here is
    # ~1e-9 and depends on the LAPACK build, while SLEPc's values agree across releases to
    # round-off (tests/test_release_reference.py).
    np.testing.assert_allclose(np.sort(slepc.real), np.sort(dense[:4].real), rtol=1e-7)


@pytest.mark.contract
def test_eigenvector_normalisation_is_reproducible(spectrum_A):
    P = spectrum_A.fine
    Y = np.linspace(0, 1, 101)
    f1 = P.fields_at(P.solve(0.0, vectors=True)[0].vector, Y)
    f2 = P.fields_at(P.solve(0.0, vectors=True)[0].vector, Y)
    # Measured: repeat solves differ by 3.2e-14 (was atol=1e-10), Im nu at its maximum 7e-16
    # (was 1e-12), V at the plate 3.4e-16 (was 1e-12); the norm by trapezoid on 101 heights 2e-4.
    for f in P.fields:
        np.testing.assert_allclose(f1[f], f2[f], atol=1e-12)
    k = np.argmax(np.abs(f1["nu"]))
    assert abs(f1["nu"][k].imag) < 1e-14 and f1["nu"][k].real > 0
    norm = compat.trapezoid(sum(np.abs(f1[f]) ** 2 for f in P.fields), Y)
    assert norm == pytest.approx(1.0, rel=1e-3)
    assert np.max(np.abs(f1["V"][0])) < 1e-14  # V = 0 at the plate (A6)


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("point", [POINT_A, POINT_B])
def test_unsafe_target_is_moved_or_raises_naming_the_cause(point, monkeypatch):
    """Spectrum.leading never reports an eigenvalue unless every one computed lies
    SAFE_MARGIN left of the target: from a target inside the spectrum it reaches the
    leading eigenvalue of the default target, and without moves left it raises."""
    import fem_granular.eigen.spectrum as sp

    s = Spectrum(Resolution(24))
    s.set_point(*point)
    want = s.leading(0.0)
    got = s.leading(0.0, target=-10.0)
    assert got.re == pytest.approx(want.re, abs=1e-10) and got.target > got.re + sp.SAFE_MARGIN
    fine = s.leading(0.0, target=-10.0, variant="fine")
    assert fine.re == pytest.approx(want.re, abs=1e-10)
    monkeypatch.setattr(sp, "MAX_RETARGETS", 0)
    with pytest.raises(SolverError, match="larger ones may be missing"):
        s.leading(0.0, target=-10.0)

