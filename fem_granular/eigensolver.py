"""A q = Omega B q from compiled dolfinx forms, solved by SLEPc with shift-and-invert.

One instance owns the PETSc matrices and the EPS object of one problem; `solve` reassembles
(the forms' Constants may have changed) and returns the `nev` eigenvalues of largest real
part. Dirichlet rows get 1 on the diagonal of A and 0 in B: their eigenvalues are
infinite, so they never enter the set nearest a finite target.

Polynomial operators. When A is a polynomial in a few Constants (the wavenumbers),
A(x) = sum_k x^e_k A_k, a PolynomialOperator holds the coefficient matrices A_k, assembled
once for the other values the forms depend on (the base state, the parameters: checked by
value before every solve), and `assemble` only combines them (Mat.axpy on one nonzero
pattern, that of the full form) instead of reassembling A. B is then reassembled only when
those values change. The constant term carries A's Dirichlet diagonal 1, the others 0.

Left eigenvectors. `solve(..., left=True)` runs the two-sided Krylov-Schur of SLEPc and
also returns, for each eigenvalue, a left eigenvector a with a^H A = Omega a^H B.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc
from slepc4py import SLEPc

from . import compat
from .errors import SolverError
from .options import set_defaults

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


def subspace_size(prefix: str, nev: int, default: int) -> int:
    """ncv: the user's -<prefix>eps_ncv if given, else `default` (at least nev + 1)."""
    opts = PETSc.Options()
    if opts.hasName(prefix + "eps_ncv"):
        return max(opts.getInt(prefix + "eps_ncv"), nev + 1)
    return default


_RETIRED: list = []


class SolverFailure(SolverError):
    """The EPS solve itself failed (factorisation of the shifted operator, orthogonalisation)."""


class GeneralisedEigenSolver:
    def __init__(self, a, b, bcs, comm=MPI.COMM_SELF, prefix: str = EPS_PREFIX):
        self.a, self.b, self.bcs = a, b, bcs
        self.A = compat.create_matrix(a)
        self.B = compat.create_matrix(b)
        self.prefix = prefix
        self.eps = make_eps(comm, prefix)

    def assemble(self):
        compat.assemble_matrix(self.A, self.a, self.bcs, 1.0)
        compat.assemble_matrix(self.B, self.b, self.bcs, 0.0)

    def solve(self, nev: int, target: float, vectors: bool = False):
        """[(omega, relative residual, PETSc Vec or None)], largest real part first."""
        self.assemble()
        eps = self.eps
        # New matrix values: hand them to EPS again so ST refactorises.
        eps.setOperators(self.A, self.B)
        eps.setTarget(target)
        eps.setDimensions(nev, subspace_size(self.prefix, nev, max(2 * nev + 10, 30)))
        try:
            eps.solve()
        except (PETSc.Error, SystemError) as exc:
            # petsc4py on Python 3.14 (Debian unstable) raises a zero pivot inside EPSSolve as
            # SystemError ("returned a result with an exception set"); it is the same failure.
            self._retire(eps)
            if isinstance(exc, PETSc.Error):
                raise
            raise SolverFailure(f"SLEPc's solve failed at target {target:g} ({exc})") from None
        out = []
        for i in range(eps.getConverged()):
            vr = self.A.createVecRight() if vectors else None
            omega = complex(eps.getEigenpair(i, vr))
            if np.isfinite(omega.real) and np.isfinite(omega.imag):
                out.append((omega, float(eps.computeError(i)), vr))
        if not out:
            raise SolverError(f"SLEPc found no eigenvalue near target {target:g} "
                              f"(converged reason {eps.getConvergedReason()})")
        out.sort(key=lambda t: (-t[0].real, -t[0].imag))
        return out[:nev]

    def _retire(self, eps):
        """An EPS whose solve raised is left inconsistent inside (its DS still holds a
        submatrix), and destroying it raises again, at exit if not before: keep it alive,
        never destroyed (PETSc frees it with the process), and solve on a new one."""
        _RETIRED.append(eps)
        self.eps = make_eps(eps.getComm(), self.prefix)

    def dense(self, full: bool = False):
        """All eigenvalues by a dense QZ of the same matrices (for checks and benchmarks)."""
        import scipy.linalg

        self.assemble(full)
        A, B = to_dense(self.A), to_dense(self.B)
        w = scipy.linalg.eigvals(A, B)
        w = w[np.isfinite(w)]
        return w[np.argsort(-w.real)]


def to_dense(M) -> np.ndarray:
    """A serial AIJ matrix as a numpy array, from its CSR arrays (Mat.convert to dense
    gives wrong values on some PETSc releases, and without a target converts in place)."""
    import scipy.sparse

    indptr, indices, values = M.getValuesCSR()
    return scipy.sparse.csr_matrix((values, indices, indptr), shape=M.getSize()).toarray()
