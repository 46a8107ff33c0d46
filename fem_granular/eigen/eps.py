"""The SLEPc EPS of every eigenproblem here: its default options under a prefix (the user's
options for that prefix win), and the Krylov subspace sizes of the fast and reference paths.
"""

from __future__ import annotations

from petsc4py import PETSc
from slepc4py import SLEPc

from fem_granular.core.options import set_defaults

EPS_PREFIX = "fem_granular_"
# A is not symmetric and B is singular (Dirichlet rows): generalised non-Hermitian.
# Shift-and-invert turns the eigenvalues nearest the target into the largest ones of
# (A - sigma B)^-1 B, which Krylov-Schur finds in a few iterations; (A - sigma B) is small
# and banded, so one LU factorisation per solve is cheapest. With the target to the right
# of the spectrum, nearest real part = largest. The tolerance is tight: the eigenvalue
# error must be the discretisation's, not the solver's.
EPS_OPTIONS = {
    "eps_type": "krylovschur",
    "eps_gen_non_hermitian": "",
    "eps_target_real": "",
    "eps_tol": 1e-12,
    "eps_max_it": 500,
    "st_type": "sinvert",
    "st_ksp_type": "preonly",
    "st_pc_type": "lu",
}


def make_eps(comm, prefix: str = EPS_PREFIX, max_it: int | None = None):
    """SLEPc EPS for the few eigenvalues of largest real part of A q = Omega B q, set up
    from EPS_OPTIONS under `prefix` (the user's options for that prefix win); the target
    (to the right of the wanted eigenvalues) and the dimensions are set per solve."""
    eps = SLEPc.EPS().create(comm)
    defaults = dict(EPS_OPTIONS)
    if max_it is not None:
        defaults["eps_max_it"] = max_it
    set_defaults(eps, prefix, defaults)
    return eps


def fast_ncv(nev: int) -> int:
    """Krylov subspace of the fast path: with the target right of the spectrum the wanted
    eigenvalues of the shifted-inverted operator are not its extreme ones, so a few
    restarts of a small subspace beat one pass of a large one (cost per step grows with
    the subspace: orthogonalisation and the dense projected problem)."""
    return max(2 * nev + 4, 16)


def baseline_ncv(nev: int) -> int:
    """Krylov subspace of the reference (reassembly) path."""
    return max(2 * nev + 10, 30)


def subspace_size(prefix: str, nev: int, default: int) -> int:
    """ncv: the user's -<prefix>eps_ncv if given, else `default` (at least nev + 1)."""
    opts = PETSc.Options()
    if opts.hasName(prefix + "eps_ncv"):
        return max(opts.getInt(prefix + "eps_ncv"), nev + 1)
    return default
