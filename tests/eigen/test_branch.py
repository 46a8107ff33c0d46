"""fem_granular.eigen.branch: the eigenpair correction on the bordered system (PETSc LU under the
prefix fem_granular_branch_) against the operator itself, at the shared operating points
and both materials; repeated corrections keep no subnormal parts and the same pair;
the LU is the user's to choose through the prefix. Resolution: the diagram's default."""

import numpy as np
import pytest
from petsc4py import PETSc

from fem_granular.eigen import BRANCH_PREFIX, Branch, BranchError
from fem_granular.chiefs.newton import eigenvector_of
from fem_granular.core import SWEEP_RESOLUTION
from fem_granular.eigen import StabilityProblem

from conftest import MATERIAL_IDS, MATERIALS, POINTS

CASES = [(p, m) for p in POINTS for m in MATERIALS]
IDS = [f"{p[0]:g},{p[1]:g}-{i}" for p in POINTS for i in MATERIAL_IDS]
K = 1.3


@pytest.fixture(scope="module")
def problem():
    return StabilityProblem(SWEEP_RESOLUTION)


def _start(problem, point, material, at=K):
    problem.base(*point, material)
    mode = problem.solve(at, nev=4)[0]
    return eigenvector_of(problem, mode.omega), mode.omega


def _subnormal_parts(*values) -> int:
    parts = np.abs(np.concatenate([np.atleast_1d(np.asarray(v, dtype=complex)).view(float)
                                   for v in values]))
    return int(np.sum((parts > 0) & (parts < np.finfo(float).tiny)))


@pytest.mark.consistency
@pytest.mark.parametrize("point, material", CASES, ids=IDS)
def test_corrected_pair_and_left_vector_satisfy_the_operator(problem, point, material):
    """(A(K) - Omega B) q = 0 and a^H (A(K) - Omega B) = 0, a^H B q = -1 (the left vector of
    the same factorisation), with A(K) and B the Branch's own copies of the operator."""
    q0, omega0 = _start(problem, point, material)
    branch = Branch(problem)
    p = branch.correct(K, q0, omega0)
    A = branch._sparse[0] + K * branch._sparse[1] + K * K * branch._sparse[2]
    B = branch._sparse[3]
    T = A - p.omega * B
    scale = abs(p.omega) * np.linalg.norm(B @ p.q) + np.linalg.norm(A @ p.q)
    assert np.linalg.norm(T @ p.q) <= 1e-10 * scale
    a = branch.left(p)
    assert np.linalg.norm(T.conj().T @ a) <= 1e-9 * np.linalg.norm(a) * scale / np.linalg.norm(p.q)
    assert abs(np.vdot(a, B @ p.q) + 1.0) < 1e-9
    assert abs(p.omega - omega0) < 1e-8 * max(1.0, abs(omega0))


@pytest.mark.consistency
@pytest.mark.parametrize("K_at", [0.0, K])
@pytest.mark.parametrize("point, material", CASES[:4], ids=IDS[:4])
def test_repeated_corrections_keep_no_subnormal_parts(problem, point, material, K_at):
    """A pair corrected again and again (as the chiefs carry it from point to point) stays
    the same pair, and none of its parts becomes subnormal: without the flush, parts at
    round-off shrink at every correction until they are (then every LU solve and product
    with them is one to two orders of magnitude slower)."""
    q0, omega0 = _start(problem, point, material, K_at)
    branch = Branch(problem)
    first = p = branch.correct(K_at, q0, omega0)
    B = branch._sparse[3]
    for _ in range(30):
        p = branch.correct(K_at, p.q, p.omega)
        assert _subnormal_parts(p.q, p.dq, p.omega, p.d1, p.d2, branch.left(p), p.omega * (B @ p.q)) == 0
    assert abs(p.omega - first.omega) < 1e-11 * max(1.0, abs(first.omega))
    assert abs(p.d1 - first.d1) < 1e-9 * max(1.0, abs(first.d1))


@pytest.mark.consistency
def test_branch_lu_is_chosen_through_its_prefix(problem):
    """-fem_granular_branch_pc_factor_mat_solver_type=mumps gives the same pair and
    derivatives as the default LU (SuperLU where PETSc has it)."""
    if not PETSc.Sys.hasExternalPackage("mumps"):
        pytest.skip("PETSc without MUMPS")
    q0, omega0 = _start(problem, POINTS[1], MATERIALS[0])
    default = Branch(problem).correct(K, q0, omega0)
    opts = PETSc.Options()
    opts[BRANCH_PREFIX + "pc_factor_mat_solver_type"] = "mumps"
    try:
        branch = Branch(problem)
        other = branch.correct(K, q0, omega0)
        solver = next(iter(branch._bordered._solvers.values()))
        assert solver.ksp.getPC().getFactorSolverType() == "mumps"
    finally:
        opts.delValue(BRANCH_PREFIX + "pc_factor_mat_solver_type")
    assert abs(other.omega - default.omega) < 1e-12 * max(1.0, abs(default.omega))
    assert abs(other.d1 - default.d1) < 1e-9 * max(1.0, abs(default.d1))
    assert abs(other.d2 - default.d2) < 1e-8 * max(1.0, abs(default.d2))


@pytest.mark.consistency
@pytest.mark.parametrize("point, material", CASES, ids=IDS)
def test_value_at_a_short_step_is_the_corrected_eigenvalue(problem, point, material):
    """Branch.value_at (chord iteration with the last correction's factorisation, the L
    test's Omega(delta)) gives the eigenvalue a full correction at that K gives, or a
    BranchError where the step is too long for the old factorisation (then the correction
    the L test falls back to converges); never an overflow or a wrong pair."""
    q0, omega0 = _start(problem, point, material, 0.0)
    branch = Branch(problem)
    p = branch.correct(0.0, q0, omega0)
    try:
        value = branch.value_at(p, 0.02)
    except BranchError:
        value = None          # too long a step here: the L test then moves (asserted below)
    moved = branch.move(p, 0.02)
    if value is not None:
        assert abs(value - moved.omega) < 1e-11 * max(1.0, abs(moved.omega))   # both to tol 1e-11
    with np.errstate(all="raise"):
        try:
            far = branch.value_at(moved, 3.0)
        except BranchError:
            far = None
    if far is not None:        # converged after all: then to the same pair as a correction
        assert abs(far - branch.move(moved, 3.0).omega) < 1e-10 * max(1.0, abs(far))


def _fresh(branch, p):
    """p corrected again from itself: the chord's factorisation is then made at the
    converged pair, so its derivatives are the bordered solves at that pair."""
    return branch.correct(p.K, p.q, p.omega)


@pytest.mark.consistency
@pytest.mark.parametrize("point, material, K_from, K_to",
                         [(p, m, K, K + 0.5) for p, m in CASES[:4]]
                         + [((5.4856, 10.0), CASES[0][1], 1.25, 1.0156)],
                         ids=IDS[:4] + ["next-to-an-exceptional-point"])
def test_a_long_move_has_the_derivatives_of_the_converged_pair(problem, point, material,
                                                               K_from, K_to):
    """A move whose predicted eigenvalue lies far from the converged one (the chord's
    factorisation made there) gives the same K-derivatives as a correction at the
    converged pair. Next to an exceptional point (M_t = 5.4856, Q_t = 10, where a complex
    pair splits near K = 1.01 and the bordered matrix is nearly singular) the move from
    1.25 to 1.0156 had its Omega_r' wrong by 3e-2 before the refinement. Where the physics
    has no regular stretch of branch that long (a correction that does not converge, which
    Branch reports instead of returning a pair, e.g. near an exceptional point or where two
    branches cross), the move is halved, as the chief search halves it, up to twice."""
    q0, omega0 = _start(problem, point, material, at=K_from)
    branch = Branch(problem)
    start = branch.correct(K_from, q0, omega0)
    for halving in range(3):
        target = K_from + (K_to - K_from) / 2**halving
        try:
            p = branch.move(start, target)
            break
        except BranchError:
            continue
    else:
        pytest.skip(f"no converged move from K = {K_from:g} towards {K_to:g} on this physics' "
                    "branch, even a quarter as long (Branch refused it)")
    f = _fresh(branch, p)
    assert abs(f.omega - p.omega) < 1e-10 * max(1.0, abs(p.omega))
    assert abs(f.d1 - p.d1) <= 1e-6 * max(1.0, abs(f.d1))
    assert abs(f.d2 - p.d2) <= 1e-4 * max(1.0, abs(f.d2))
