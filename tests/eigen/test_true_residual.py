"""Every eigenpair checked against the operator as assembled (issue 27, "confident wrong
answers"): the true residual ||A x - Omega B x|| / (||A||_F ||x||) of every pair the SLEPc
solver returns (fast path, reference path, the moving surface's bordered pencil), of the
Newton chief search's corrected pairs, of the Lagrangian K_x = 0 modes and of the periodic
2D problem; the pairs of an inexact spectral transformation (-st_pc_type jacobi) are never
reported; the one stability verdict. Resolution: P3 on 16 cells unless the probe says."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from petsc4py import PETSc

from fem_granular.cli.main import main
from fem_granular.core import Material, Resolution, SolverError
from fem_granular.eigen import (SOLVER_FLOOR, TRUE_RESIDUAL_BOUND, Branch, BranchError, Spectrum,
                                StabilityProblem, UnverifiedEigenpairs, true_residual, verdict)
from fem_granular.eigen.residual import check_pairs
from fem_granular.eigen.solver import to_dense
from fem_granular.chiefs.newton import eigenvector_of

from conftest import MATERIAL_IDS, MATERIALS, POINTS

SMALL = Resolution(16, 3)
CASES = [(p, m) for p in POINTS for m in MATERIALS]
IDS = [f"{p[0]:g},{p[1]:g}-{i}" for p in POINTS for i in MATERIAL_IDS]
PROBE = ("--Mt", "4.75", "--Qt", "51.31", "--K", "2.2")     # the jacobi probe


@pytest.fixture(scope="module")
def problems():
    return {surface: StabilityProblem(SMALL, surface=surface) for surface in ("flat", "moving")}


@pytest.fixture
def petsc_option():
    """Set PETSc options for the objects a test builds; removed afterwards."""
    opts, names = PETSc.Options(), []

    def set_option(name, value=""):
        opts[name] = value
        names.append(name)

    yield set_option
    for name in names:
        opts.delValue(name)


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _numpy_residual(A, B, omega, x):
    A, B = to_dense(A), to_dense(B)
    return np.linalg.norm(A @ x - omega * (B @ x)) / (np.linalg.norm(A) * np.linalg.norm(x))


# ---- the check itself ----------------------------------------------------------------------
@pytest.mark.consistency
@pytest.mark.parametrize("surface", ["flat", "moving"])
@pytest.mark.parametrize("point, material", CASES, ids=IDS)
def test_every_pair_satisfies_the_assembled_pencil(problems, surface, point, material):
    """Fast path and reference path, flat and bordered (moving) pencil: every pair returned
    is verified, its true residual is the one numpy computes from the dense matrices (checked
    off round-off, at a perturbed Omega, where the value is not noise), and both paths give
    the same eigenvalues."""
    P = problems[surface]
    P.base(*point, material)
    P.K.value = 1.3
    got = {}
    for full in (False, True):
        pairs = P.eig.solve(6, 2.0, vectors=True, reassemble=full)
        A, B = (P.eig.A, P.eig.B) if P.moving is None else (P.moving.A, P.moving.B)
        assert all(p.verified and p.true_residual <= TRUE_RESIDUAL_BOUND for p in pairs)
        omega, _, x = pairs[0]
        xa = x.array.copy()
        assert _numpy_residual(A, B, omega, xa) <= TRUE_RESIDUAL_BOUND
        off = omega + 1e-6
        assert true_residual(A, B, off, x) == pytest.approx(_numpy_residual(A, B, off, xa),
                                                              rel=1e-8)
        got[full] = np.array([p[0] for p in pairs])
    np.testing.assert_allclose(got[False], got[True], atol=1e-9)


@pytest.mark.consistency
@pytest.mark.parametrize("point, K", [((3.0, 1000.0), 0.0), ((2.0, 140.0), 2.0)],
                         ids=["dilute-3-1000-K0", "dilute-2-140-K2"])
@pytest.mark.slow
def test_very_dilute_beds_are_verified_at_the_default_options(point, K):
    """Beds with H/d_p in the hundreds to thousands: round-off of their badly scaled pencils
    stays below the bound with the exact transformation (a bound of 1e-11 refused both)."""
    s = Spectrum(Resolution(), Material())
    s.set_point(*point)
    lead = s.leading(K)
    assert lead.verified and lead.true_residual <= TRUE_RESIDUAL_BOUND


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("point, material", CASES, ids=IDS)
def test_spectrum_eigenvalues_carry_their_true_residual(point, material):
    """Every Eigenvalue of the error-estimated spectrum is verified at the default options,
    on both meshes; `converged` implies verified."""
    s = Spectrum(SMALL, material)
    s.set_point(*point, material)
    for e in s.eigenvalues(0.9, nev=5):
        assert e.verified and 0.0 <= e.true_residual <= TRUE_RESIDUAL_BOUND
        assert e.as_dict()["true_residual"] == e.true_residual
    lead = s.leading(0.9, variant="fine")
    assert lead.verified


@pytest.mark.consistency
@pytest.mark.parametrize("point, material", CASES[::3], ids=IDS[::3])
def test_newton_corrected_pairs_pass_the_same_rule(problems, point, material):
    """The Newton chief search's bordered corrections (fem_granular.eigen.branch) report the
    true residual against A(K), B themselves, under the same bound, and it is numpy's."""
    P = problems["flat"]
    P.base(*point, material)
    omega = P.solve(1.1, nev=4)[0].omega
    branch = Branch(P)
    p = branch.correct(1.1, eigenvector_of(P, omega), omega)
    assert p.true_residual <= TRUE_RESIDUAL_BOUND
    p2 = branch.move(p, 1.15)
    assert p2.true_residual <= TRUE_RESIDUAL_BOUND
    A = branch._sparse[0] + 1.15 * branch._sparse[1] + 1.15**2 * branch._sparse[2]
    B = branch._sparse[3]
    r = np.linalg.norm(A @ p2.q - p2.omega * (B @ p2.q))
    assert r / (np.linalg.norm(A.data) * np.linalg.norm(p2.q)) == pytest.approx(
        p2.true_residual, rel=1e-6, abs=1e-16)


@pytest.mark.contract
def test_check_pairs_accepts_only_a_verified_prefix():
    good, bad = TRUE_RESIDUAL_BOUND / 10, TRUE_RESIDUAL_BOUND * 10
    check_pairs([good, good, bad], lambda: "cause")          # unverified tail: flagged later
    check_pairs([], lambda: "cause")
    for residuals in ([bad], [bad, good], [good, bad, good], [float("nan"), good]):
        with pytest.raises(UnverifiedEigenpairs, match="cause"):
            check_pairs(residuals, lambda: "cause")


# ---- the jacobi probe and other options ------------------------------------------------------
@pytest.mark.slow
@pytest.mark.contract
def test_eig_with_jacobi_transformation_is_an_error_not_a_wrong_answer(capsys):
    """Probe: `eig --Mt 4.75 --Qt 51.31 --K 2.2 --petsc-option=-st_pc_type=jacobi` printed six
    "converged" eigenvalues near 0.2 and "leading 0.20140052 (unstable)", exit 0 (the truth
    is -0.0013911). Now: one error line naming the transformation, exit 1, nothing printed."""
    code, out, err = run(capsys, "eig", *PROBE, "--petsc-option=-st_pc_type=jacobi")
    assert code == 1 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:")
    assert "spectral transformation is inexact" in lines[0] and "st_pc_type" in lines[0]
    code, out, err = run(capsys, "eig", *PROBE, "--json", "--petsc-option=-st_pc_type=jacobi")
    assert code == 1 and out == "" and len(err.strip().splitlines()) == 1


@pytest.mark.slow
@pytest.mark.consistency
def test_an_exact_transformation_by_other_options_gives_the_same_answer(capsys):
    """The check depends on the assembled pencil only: GMRES preconditioned by the same LU
    (an exact transformation by other options) passes and gives the default's answer."""
    code, out, _ = run(capsys, "eig", *PROBE, "--cells", 16, "--json")
    assert code == 0
    want = json.loads(out)["leading"]
    code, out, _ = run(capsys, "eig", *PROBE, "--cells", 16, "--json",
                       "--petsc-option=-st_ksp_type=gmres")
    assert code == 0
    got = json.loads(out)
    assert got["leading"]["re"] == pytest.approx(want["re"], abs=1e-9)
    assert all(e["true_residual"] <= TRUE_RESIDUAL_BOUND for e in got["eigenvalues"])


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("point", POINTS[:2])
def test_a_loose_eps_tolerance_never_makes_an_unverified_pair_converged(point, petsc_option):
    """-eps_tol 1e-4 leaves the lower pairs' true residuals far above round-off: such a pair
    is reported as not converged (or the solve refused), and the leading one is verified."""
    petsc_option("fem_granular_eps_tol", "1e-4")
    s = Spectrum(SMALL)
    s.set_point(*point)
    try:
        vals = s.eigenvalues(1.0, nev=6)
        lead = s.leading(1.0, nev=6)
    except UnverifiedEigenpairs:
        return
    assert lead.verified and lead.converged
    assert all(not e.converged for e in vals if not e.verified)


@pytest.mark.contract
def test_library_solves_refuse_an_inexact_transformation(petsc_option):
    """Spectrum (every variant) and the K_x = 0 Lagrangian modes of `evolve` under Jacobi in
    place of LU: UnverifiedEigenpairs (a SolverError) naming the option, never a value."""
    petsc_option("fem_granular_st_pc_type", "jacobi")
    s = Spectrum(SMALL)
    s.set_point(4.75, 51.31)
    for variant in ("resolved", "this_mesh", "fine"):
        with pytest.raises(UnverifiedEigenpairs, match="fem_granular_st_pc_type"):
            s.leading(2.2, variant=variant)
    from fem_granular.evolve import LagrangianProblem

    petsc_option("fem_granular_lagrangian_st_pc_type", "jacobi")
    lag = LagrangianProblem(SMALL)
    lag.base(3.0, 19.83)
    with pytest.raises(SolverError, match="fem_granular_lagrangian_st_pc_type"):
        lag.modes(4)


@pytest.mark.contract
def test_branch_with_an_inexact_factorisation_never_returns_an_unverified_pair(problems,
                                                                               petsc_option):
    """A PETSc option under the Newton search's own prefix (Jacobi for the bordered LU):
    the correction either fails (BranchError) or returns a pair that passes the rule."""
    P = problems["flat"]
    P.base(4.75, 51.31)
    omega = P.solve(2.2, nev=4)[0].omega
    q = eigenvector_of(P, omega)
    petsc_option("fem_granular_branch_pc_type", "jacobi")
    branch = Branch(P)
    try:
        p = branch.correct(2.2, q, omega + 1e-3)
    except BranchError:
        return
    assert p.true_residual <= TRUE_RESIDUAL_BOUND


PERIODIC_SCRIPT = """
import sys
from petsc4py import PETSc
if len(sys.argv) > 1:
    PETSc.Options()["fem_granular_periodic_st_pc_type"] = "jacobi"
from fem_granular.core import SolverError
from fem_granular.eigen.periodic import PeriodicPlaneProblem
p = PeriodicPlaneProblem(2.2, 4, 8, 3, 3.0)
p.base(4.75, 51.31)
try:
    print(p.solve(nev=6)[0].real)
except SolverError as exc:
    print("error:", exc)
"""


@pytest.mark.slow
@pytest.mark.contract
def test_periodic_2d_problem_gets_the_same_check():
    """The real-PETSc periodic 2D problem (a subprocess, as periodic_check runs it): a
    number by default, UnverifiedEigenpairs's message under Jacobi in place of LU."""
    env = {**os.environ, "FEM_GRANULAR_SCALAR": "real"}
    outs = []
    for extra in ([], ["jacobi"]):
        proc = subprocess.run([sys.executable, "-c", PERIODIC_SCRIPT, *extra], env=env,
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-500:]
        outs.append(proc.stdout.strip().splitlines()[-1])
    assert float(outs[0]) < 0.1
    assert outs[1].startswith("error:") and "true residual" in outs[1]


# ---- the verdict -----------------------------------------------------------------------------
@pytest.mark.contract
def test_verdict_is_neutral_within_the_error_estimate():
    assert verdict(1e-3, 1e-5) == "unstable" and verdict(-1e-3, 1e-5) == "stable"
    assert verdict(1e-6, 1e-5) == "neutral" and verdict(-1e-6, 1e-5) == "neutral"
    assert verdict(0.5 * SOLVER_FLOOR) == "neutral" and verdict(complex(0.0, 3.0)) == "neutral"
    assert verdict(10 * SOLVER_FLOOR) == "unstable" and verdict(-10 * SOLVER_FLOOR) == "stable"
    assert verdict(2e-5, float("nan")) == "unstable"      # no estimate: the floor alone


@pytest.mark.regression
def test_eig_near_zero_is_neutral_not_unstable(capsys):
    """Probe: `eig --Mt 3 --Qt 19.83 --K 1e-8 --surface moving` printed "+0.00000000
    (unstable)" from Omega_r = +1.1e-15 with an error estimate of 4.5e-15. Now "neutral", in
    the summary and the JSON (the leading mode here is the near-neutral mass mode)."""
    argv = ("eig", "--Mt", "3", "--Qt", "19.83", "--K", "1e-8", "--surface", "moving")
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "(neutral)" in out and "unstable" not in out
    code, out, _ = run(capsys, *argv, "--json")
    lead = json.loads(out)["leading"]
    assert lead["verdict"] == "neutral" and abs(lead["re"]) <= lead["error_estimate"] + SOLVER_FLOOR
