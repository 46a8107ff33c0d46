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


SAME = PETSc.Mat.Structure.SAME_NONZERO_PATTERN


def _values(dependency) -> np.ndarray:
    """The current values of a fem.Constant or fem.Function, as one complex array."""
    values = dependency.x.array if hasattr(dependency, "x") else dependency.value
    return np.array(values, dtype=complex).ravel()


class PolynomialOperator:
    """A(x) = sum_k prod_i x_i^e_ki A_k for the Constants `variables` x.

    terms: [(compiled form A_k, exponents e_k)], the constant term (all e = 0) first;
    pattern: a compiled form whose sparsity contains every term's (the full A form);
    dependencies: every other Constant and Function the terms (and B) depend on: when one
    of their values changes, the coefficient matrices are assembled again."""

    def __init__(self, terms, variables, pattern, dependencies):
        if not terms or any(terms[0][1]):
            raise ValueError("the first term must be the constant one")
        self.terms = [(form, tuple(int(e) for e in exps)) for form, exps in terms]
        self.variables = list(variables)
        self.dependencies = list(dependencies)
        self.matrices = [compat.create_matrix(pattern) for _ in self.terms]
        self._key = None

    def fingerprint(self) -> np.ndarray:
        parts = [_values(d) for d in self.dependencies]
        return np.concatenate(parts) if parts else np.zeros(0, dtype=complex)

    def stale(self) -> bool:
        key = self.fingerprint()
        return self._key is None or key.shape != self._key.shape or not np.array_equal(key, self._key)

    def update(self, bcs) -> bool:
        """Assemble the coefficient matrices if a dependency changed; True if it did."""
        if not self.stale():
            return False
        for (form, exps), M in zip(self.terms, self.matrices):
            compat.assemble_matrix(M, form, bcs, 0.0 if any(exps) else 1.0)
        self._key = self.fingerprint()
        return True

    def _x(self) -> list[complex]:
        return [complex(_values(v)[0]) for v in self.variables]

    def combine(self, out, derivative: int | None = None):
        """out = A(x) at the variables' current values (or dA/dx_i for derivative = i: the
        Dirichlet diagonal is then 0), on the coefficient matrices' nonzero pattern."""
        if not out.assembled:
            # Preallocated but never assembled: its pattern is not set yet, and a copy of
            # values would leave it empty. Assembling the zero matrix sets it once.
            compat.assemble_matrix(out, self.terms[0][0], [], 0.0)
        x = self._x()
        first = True
        for (_, exps), M in zip(self.terms, self.matrices):
            coef, e = 1.0 + 0j, list(exps)
            if derivative is not None:
                if e[derivative] == 0:
                    continue
                coef, e[derivative] = complex(e[derivative]), e[derivative] - 1
            for xi, ei in zip(x, e):
                coef *= xi**ei
            if first:
                M.copy(out, SAME)
                if coef != 1.0:
                    out.scale(coef)
                first = False
            elif coef != 0.0:
                out.axpy(coef, M, SAME)
        if first:
            out.zeroEntries()
        out.assemble()
        return out


class GeneralisedEigenSolver:
    def __init__(self, a, b, bcs, comm=MPI.COMM_SELF, prefix: str = EPS_PREFIX,
                 polynomial: PolynomialOperator | None = None):
        self.a, self.b, self.bcs = a, b, bcs
        self.A = compat.create_matrix(a)
        self.B = compat.create_matrix(b)
        self.prefix = prefix
        self.eps = make_eps(comm, prefix)
        self.polynomial = polynomial
        self.eps_left = None

    def assemble(self, full: bool = False):
        """A and B at the forms' current Constants: A by combining the polynomial's
        coefficient matrices (B reassembled only with them), or, with `full` or without a
        polynomial, both by assembling the full forms."""
        if self.polynomial is None or full:
            compat.assemble_matrix(self.A, self.a, self.bcs, 1.0)
            compat.assemble_matrix(self.B, self.b, self.bcs, 0.0)
            return
        if self.polynomial.update(self.bcs):
            compat.assemble_matrix(self.B, self.b, self.bcs, 0.0)
        self.polynomial.combine(self.A)

    def solve(self, nev: int, target: float, vectors: bool = False, left: bool = False,
              full: bool = False):
        """[(omega, relative residual, PETSc Vec or None)], largest real part first; with
        `left`, [(omega, residual, right Vec, left Vec)] from a two-sided solve. `full`:
        assemble the full forms instead of combining the polynomial's terms."""
        self.assemble(full)
        # Two-sided solves run on their own EPS: switching one that has solved one-sided to
        # two-sided makes SLEPc 3.18 crash (its DS is not reallocated for the left space).
        if left and self.eps_left is None:
            self.eps_left = make_eps(self.eps.getComm(), self.prefix)
            self.eps_left.setTwoSided(True)
        eps = self.eps_left if left else self.eps
        # New matrix values: hand them to EPS again so ST refactorises.
        eps.setOperators(self.A, self.B)
        eps.setTarget(target)
        eps.setDimensions(nev, subspace_size(self.prefix, nev, max(2 * nev + 10, 30)))
        try:
            eps.solve()
        except (PETSc.Error, SystemError) as exc:
            # petsc4py on Python 3.14 (Debian unstable) raises a zero pivot inside EPSSolve as
            # SystemError ("returned a result with an exception set"); it is the same failure.
            self._retire(eps, left)
            if isinstance(exc, PETSc.Error):
                raise
            raise SolverFailure(f"SLEPc's solve failed at target {target:g} ({exc})") from None
        out = []
        for i in range(eps.getConverged()):
            vr = self.A.createVecRight() if vectors or left else None
            omega = complex(eps.getEigenpair(i, vr))
            if np.isfinite(omega.real) and np.isfinite(omega.imag):
                item = (omega, float(eps.computeError(i)), vr)
                if left:
                    vl = self.A.createVecLeft()
                    eps.getLeftEigenvector(i, vl)
                    item = item + (vl,)
                out.append(item)
        if not out:
            raise SolverError(f"SLEPc found no eigenvalue near target {target:g} "
                              f"(converged reason {eps.getConvergedReason()})")
        out.sort(key=lambda t: (-t[0].real, -t[0].imag))
        return out[:nev]

    def _retire(self, eps, left: bool = False):
        """An EPS whose solve raised is left inconsistent inside (its DS still holds a
        submatrix), and destroying it raises again, at exit if not before: keep it alive,
        never destroyed (PETSc frees it with the process), and solve on a new one."""
        _RETIRED.append(eps)
        if left:
            self.eps_left = None        # made again, two-sided, by the next left solve
        else:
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
