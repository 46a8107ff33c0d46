"""Issue 14, the warm eigen solve: the fast path of GeneralisedEigenSolver (shifted pencil
with target 0, B without its zero entries, EPS/ST/KSP and the symbolic LU kept, a smaller
Krylov subspace) against the reference path `reassemble=True` (full assembly of A and B,
SLEPc shifting the full-pattern pencil, the former subspace), on the same problem.

* The eigenvalues agree to 1e-10 (the leading three, conjugate pairs folded; below them
  SLEPc's own tolerance decides for both paths) at every shared operating point (POINTS),
  for both MATERIALS, at SWEEP_RESOLUTION and the default resolution, in-plane and 3D.
* Residuals, eigenvectors and left eigenvectors of the fast path are those of the pencil
  (A, B), not of the shifted one.
* The matrices SLEPc gets represent the same pencil exactly; the solver objects and the
  compressed B live across solves (no new PETSc objects per K).
"""

import numpy as np
import pytest
from conftest import MATERIAL_IDS, MATERIALS, POINTS

from fem_granular.eigen.solver import to_dense
from fem_granular.core import SWEEP_RESOLUTION, Resolution
from fem_granular.eigen import StabilityProblem

KS = (0.0, 0.5, 2.2)
TOL = 1e-10


def folded(modes, n=3):
    w = sorted((complex(m.omega.real, abs(m.omega.imag)) for m in modes), key=lambda z: -z.real)
    return np.array(w[:n])


@pytest.fixture(scope="module")
def problems():
    out = {}

    def get(resolution, material, three_d=False):
        key = (resolution, material, three_d)
        if key not in out:
            out[key] = StabilityProblem(resolution, material, three_d=three_d)
        return out[key]

    return get


@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
@pytest.mark.parametrize("point", POINTS, ids=[f"{p[0]:g},{p[1]:g}" for p in POINTS])
def test_fast_path_equals_reassembly(problems, point, material):
    P = problems(SWEEP_RESOLUTION, material)
    P.base(*point, material)
    for K in KS:
        fast = P.solve(K, nev=6)
        ref = P.solve(K, nev=6, full=True)
        diff = np.abs(folded(fast) - folded(ref))
        assert diff.max() <= TOL, (K, diff)


@pytest.mark.consistency
@pytest.mark.parametrize("point", POINTS[:2], ids=["A", "B"])
def test_fast_path_equals_reassembly_default_resolution(problems, point):
    P = problems(Resolution(), MATERIALS[0])
    P.base(*point)
    for K in KS:
        diff = np.abs(folded(P.solve(K)) - folded(P.solve(K, full=True)))
        assert diff.max() <= TOL, (K, diff)


@pytest.mark.consistency
def test_fast_path_equals_reassembly_3d(problems):
    P = problems(SWEEP_RESOLUTION, MATERIALS[0], three_d=True)
    P.base(*POINTS[0])
    diff = np.abs(folded(P.solve(1.3, 0.9)) - folded(P.solve(1.3, 0.9, full=True)))
    assert diff.max() <= TOL, diff


@pytest.mark.consistency
@pytest.mark.parametrize("point", POINTS[:2], ids=["A", "B"])
def test_fast_eigenvectors_are_those_of_the_pencil(problems, point):
    """Right and left eigenvectors of the fast path: A q = Omega B q and
    a^H A = Omega a^H B with the unshifted matrices, and the same normalised right
    eigenvector as the reference path."""
    P = problems(SWEEP_RESOLUTION, MATERIALS[0])
    P.base(*point)
    K = 2.2 if point == POINTS[1] else 0.5
    ref = P.solve(K, full=True, vectors=True)[0]
    # a conjugate pair's order is arbitrary (equal real parts): the same member of it
    mode = min(P.solve(K, left=True), key=lambda m: abs(m.omega - ref.omega))
    assert abs(mode.omega - ref.omega) <= TOL
    assert np.abs(mode.vector.x.array - ref.vector.x.array).max() \
        <= 1e-7 * np.abs(ref.vector.x.array).max()
    P.eig.assemble()
    A, B = to_dense(P.eig.A), to_dense(P.eig.B)
    q, a = mode.vector.x.array, mode.left.x.array
    scale = np.abs(A).max()
    residual = np.linalg.norm(A @ q - mode.omega * (B @ q))
    assert residual <= 1e-11 * scale * np.linalg.norm(q)
    # the reported residual is SLEPc's relative error of the unshifted pencil (not relative
    # to Omega - target), up to the round-off of evaluating it (eps ||A|| / |Omega|)
    want = residual / (abs(mode.omega) * np.linalg.norm(q))
    assert abs(mode.residual - want) <= 0.1 * want + 1e-15 * scale / abs(mode.omega)
    assert np.linalg.norm(A.conj().T @ a - np.conj(mode.omega) * (B.conj().T @ a)) \
        <= 1e-11 * scale * np.linalg.norm(a)


@pytest.mark.consistency
def test_matrices_slepc_gets_are_the_same_pencil(problems):
    """The compressed B equals B entry for entry and has no stored zeros; the shifted
    matrix is A - target B."""
    P = problems(SWEEP_RESOLUTION, MATERIALS[0])
    P.base(*POINTS[1])
    P.solve(2.2, target=1.5)
    S, Bc, sigma, added = P.eig.pencil(1.5)
    assert (sigma, added) == (0.0, 1.5)
    A, B = to_dense(P.eig.A), to_dense(P.eig.B)
    assert np.array_equal(to_dense(Bc), B)
    assert np.count_nonzero(Bc.getValuesCSR()[2] == 0) == 0
    assert Bc.getInfo()["nz_used"] < P.eig.B.getInfo()["nz_used"]
    assert np.abs(to_dense(S) - (A - 1.5 * B)).max() <= 1e-15 * np.abs(A).max()


@pytest.mark.consistency
def test_solver_objects_live_across_solves(problems):
    """Along K the same EPS, KSP, shifted matrix and compressed B are reused (only values
    change); a new base state refills the compressed B in place (same pattern)."""
    P = problems(SWEEP_RESOLUTION, MATERIALS[0])
    P.base(*POINTS[0])
    P.solve(0.5)
    eps = P.eig.eps
    ksp = eps.getST().getKSP()
    S, Bc, _, _ = P.eig.pencil(1.0)
    handles = (eps.handle, ksp.handle, S.handle, Bc.handle)
    for K in (0.6, 0.7):
        P.solve(K)
    P.base(*POINTS[3])
    P.solve(0.5)
    S2, Bc2, _, _ = P.eig.pencil(1.0)
    assert (P.eig.eps.handle, P.eig.eps.getST().getKSP().handle, S2.handle, Bc2.handle) \
        == handles
    # and the refilled B is that of the new base state
    assert np.array_equal(to_dense(Bc2), to_dense(P.eig.B))
