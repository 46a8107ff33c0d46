"""A q = Omega B q from compiled dolfinx forms, solved by SLEPc with shift-and-invert.

One GeneralisedEigenSolver owns the PETSc matrices and the SLEPc objects of one problem;
`solve` brings A and B up to date (the forms' Constants may have changed) and returns the
`nev` eigenvalues of largest real part, on the fast path (the class docstring: the
shifted pencil at target 0, B without its zeros, objects and symbolic factorisation kept)
or, with `reassemble=True`, on the reference path it replaced. Dirichlet rows get 1 on
the diagonal of A and 0 in B: their eigenvalues are infinite, so they never enter the set
nearest a finite target.

Polynomial operators. When A is a polynomial in a few Constants (the wavenumbers),
A(x) = sum_k x^e_k A_k, a PolynomialOperator holds the coefficient matrices A_k, assembled
once for the other values the forms depend on (the base state, the parameters: checked by
value before every solve), and `assemble` only combines them (Mat.axpy on one nonzero
pattern, that of the full form) instead of reassembling A. B is then reassembled only when
those values change. The constant term carries A's Dirichlet diagonal 1, the others 0.

Left eigenvectors. `solve(..., left=True)` runs the two-sided Krylov-Schur of SLEPc and
also returns, for each eigenvalue, a left eigenvector a with a^H A = Omega a^H B.

The true residual. SLEPc's own error belongs to the spectrally transformed problem, and an
inexact transformation (a PETSc option in place of the LU) fools it: every pair returned is
checked against the assembled, unshifted pencil (fem_granular.eigen.residual), and `solve`
returns a verified prefix (largest real part first), possibly followed by unverified pairs,
or raises UnverifiedEigenpairs naming the likely cause.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc
from slepc4py import SLEPc

from fem_granular.core import compat
from fem_granular.core import SolverError
from fem_granular.eigen.eps import EPS_PREFIX, baseline_ncv, fast_ncv, make_eps, subspace_size
from fem_granular.eigen.residual import EigenPair, check_pairs, transformation_cause, true_residual

_RETIRED: list = []


class SolverFailure(SolverError):
    """The EPS solve itself failed (factorisation of the shifted operator, orthogonalisation)."""


SAME = PETSc.Mat.Structure.SAME_NONZERO_PATTERN
UNKNOWN = PETSc.Mat.Structure.UNKNOWN_NONZERO_PATTERN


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
        self._bcs, self._fresh = [], [False] * len(self.terms)

    def fingerprint(self) -> np.ndarray:
        parts = [_values(d) for d in self.dependencies]
        return np.concatenate(parts) if parts else np.zeros(0, dtype=complex)

    def stale(self) -> bool:
        key = self.fingerprint()
        return self._key is None or key.shape != self._key.shape or not np.array_equal(key, self._key)

    def update(self, bcs) -> bool:
        """Mark the coefficient matrices out of date if a dependency changed (True if one
        did); each is assembled when first needed (`matrix`), so a term whose coefficient
        is 0 at the variables' values (the K_z terms of a K_z = 0 problem) costs nothing."""
        if not self.stale():
            return False
        self._key = self.fingerprint()
        self._bcs = bcs
        self._fresh = [False] * len(self.terms)
        return True

    def matrix(self, i: int):
        """Coefficient matrix i, assembled for the current dependencies (after `update`)."""
        if not self._fresh[i]:
            form, exps = self.terms[i]
            compat.assemble_matrix(self.matrices[i], form, self._bcs, 0.0 if any(exps) else 1.0)
            self._fresh[i] = True
        return self.matrices[i]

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
        for i, (_, exps) in enumerate(self.terms):
            coef, e = 1.0 + 0j, list(exps)
            if derivative is not None:
                if e[derivative] == 0:
                    continue
                coef, e[derivative] = complex(e[derivative]), e[derivative] - 1
            for xi, ei in zip(x, e):
                coef *= xi**ei
            if coef == 0.0:
                continue
            M = self.matrix(i)
            if first:
                M.copy(out, SAME)
                if coef != 1.0:
                    out.scale(coef)
                first = False
            else:
                out.axpy(coef, M, SAME)
        if first:
            out.zeroEntries()
        out.assemble()
        return out


def order_by_real_part(found):
    """(omega, index) pairs by descending real part, the member with Im >= 0 of a complex
    conjugate pair first: the two real parts differ only by round-off, and which one comes out
    larger changes with the PETSc/SLEPc release, so the order must not depend on it."""
    found = sorted(found, key=lambda t: (-t[0].real, -t[0].imag))
    for i in range(len(found) - 1):
        a, b = found[i][0], found[i + 1][0]
        scale = max(1.0, abs(a))
        if a.imag < 0 < b.imag and abs(a.real - b.real) <= 1e-9 * scale \
                and abs(a.imag + b.imag) <= 1e-9 * scale:
            found[i], found[i + 1] = found[i + 1], found[i]
    return found


class GeneralisedEigenSolver:
    """The pencil (A, B) of one problem and its SLEPc solvers.

    Fast path (the default). A from the polynomial's terms; SLEPc gets the shifted pencil
    (A - sigma B, B) with target 0 (sigma the requested target), and adds sigma back to
    the eigenvalues it returns. At shift 0 SLEPc's ST uses the matrix it is given as
    A - sigma B itself instead of copying it and adding -sigma B entry by entry (a copy
    across sparsity patterns, the most expensive part of its set-up); here the shift is
    one array operation on the common pattern of A and B. B goes to SLEPc without its
    zero entries (`_Mass`): in the mixed space every field couples to every other in the
    sparsity of both forms, but B (the rate terms) fills a small part of it, and a product
    with B is in every Krylov step. The EPS, ST, KSP and the symbolic LU factorisation
    live as long as the solver; per solve only the numerical factorisation is repeated.
    The Krylov subspace is fast_ncv; solves that return eigenvectors run Krylov-Schur
    without locking (`_solver`).

    `reassemble=True`: the reference path the fast one replaced (full assembly of A and
    B, SLEPc shifting the full-pattern pencil itself, baseline_ncv), on its own EPS
    objects; kept for benchmarks and consistency tests. `border` (A, B) -> (A', B'), when
    set, replaces the assembled pair (the moving surface's bordered operator), which
    SLEPc then shifts itself on either path."""

    def __init__(self, a, b, bcs, comm=MPI.COMM_SELF, prefix: str = EPS_PREFIX,
                 polynomial: PolynomialOperator | None = None):
        self.a, self.b, self.bcs = a, b, bcs
        self.A = compat.create_matrix(a)
        self.B = compat.create_matrix(b)
        self.prefix = prefix
        self.comm = comm
        self.polynomial = polynomial
        self._eps = {}               # (two-sided, reassemble, vectors) -> EPS, made on first use
        self._mass = _Mass()
        self._shifted = None         # A - sigma B on A's pattern (fast path)
        # (A, B) -> (A_ext, B_ext): the moving surface's bordering (fem_granular.eigen.moving_surface)
        self.border = None
        self._added = {}             # per EPS (as _solver's key): the shift of its eigenvalues
        self._true = None            # the assembled, unshifted pair of the last `pencil`
        self._work = None            # Vecs of the true residuals (`_work_vectors`)

    @property
    def eps(self):
        """The one-sided EPS of the fast path (options, views)."""
        return self._solver(False, False, False)

    @property
    def added(self) -> float:
        """What `eps` (the fast path's EPS) subtracted from the eigenvalues of its last
        solve: its eigenvalue i is Omega_i - added."""
        return self._added.get((False, False, False), 0.0)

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

    def pencil(self, target: float, reassemble: bool = False):
        """(A', B', shift SLEPc applies, shift added back) after `assemble`: the pair
        SLEPc solves and how its eigenvalues relate to those of (A, B)."""
        if self.border is not None:
            A, B = self.border(self.A, self.B)
            self._true = (A, B)
            return A, B, target, 0.0
        self._true = (self.A, self.B)
        if reassemble:
            return self.A, self.B, target, 0.0
        B, same = self._mass.of(self.B, self.A)
        if self._shifted is None or not same:
            self._shifted = self.A.duplicate(copy=True)
        else:
            self.A.copy(self._shifted, SAME)
        self._shifted.axpy(-target, self.B, SAME if same else UNKNOWN)
        return self._shifted, B, 0.0, target

    def _solver(self, left: bool, reassemble: bool, vectors: bool):
        key = (bool(left), bool(reassemble), bool(vectors or left))
        if key not in self._eps:
            # Two-sided solves run on their own EPS: switching one that has solved one-sided
            # to two-sided makes SLEPc 3.18 crash (its DS is not reallocated for the left space).
            eps = make_eps(self.comm, self.prefix)
            if key[1:] == (False, True) and \
                    not PETSc.Options().hasName(self.prefix + "eps_krylovschur_locking"):
                # Without locking, converged pairs stay in the restarted basis and keep
                # improving while the others converge: in the small fast_ncv subspace the
                # eigenvectors then are as accurate as in the reference path's large one.
                # Solves for eigenvalues alone keep locking (cheaper; their eigenvalues
                # agree with the reference path's either way).
                eps.setKrylovSchurLocking(False)
            if left:
                eps.setTwoSided(True)
            self._eps[key] = eps
        return self._eps[key]

    def solve(self, nev: int, target: float, vectors: bool = False, left: bool = False,
              reassemble: bool = False):
        """[EigenPair (omega, relative residual, PETSc Vec or None)], largest real part
        first; with `left`, (omega, residual, right Vec, left Vec) from a two-sided solve.
        Each carries its true residual; a verified prefix, else UnverifiedEigenpairs (the
        module docstring). `reassemble`: the reference path (see the class docstring)."""
        self.assemble(reassemble)
        A, B, sigma, added = self.pencil(target, reassemble)
        eps = self._solver(left, reassemble, vectors)
        # this EPS's eigenvalues are Omega - added (the shifted pencil)
        self._added[(bool(left), bool(reassemble), bool(vectors or left))] = added
        # New matrix values: hand them to EPS again so ST refactorises (numerically only:
        # the KSP keeps its symbolic factorisation while the pattern is the same).
        eps.setOperators(A, B)
        eps.setTarget(sigma)
        ncv = subspace_size(self.prefix, nev, baseline_ncv(nev) if reassemble else fast_ncv(nev))
        if tuple(eps.getDimensions()[:2]) != (nev, ncv):
            eps.setDimensions(nev, ncv)
        try:
            eps.solve()
        except (PETSc.Error, SystemError) as exc:
            # petsc4py on Python 3.14 (Debian unstable) raises a zero pivot inside EPSSolve as
            # SystemError ("returned a result with an exception set"); it is the same failure.
            self._retire(left, reassemble, vectors)
            if isinstance(exc, PETSc.Error):
                raise
            raise SolverFailure(f"SLEPc's solve failed at target {target:g} ({exc})") from None
        found = []
        for i in range(eps.getConverged()):
            omega = complex(eps.getEigenvalue(i)) + added
            if np.isfinite(omega.real) and np.isfinite(omega.imag):
                found.append((omega, i))
        if not found:
            raise SolverError(f"SLEPc found no eigenvalue near target {target:g} "
                              f"(converged reason {eps.getConvergedReason()})")
        found = order_by_real_part(found)
        true_A, true_B = self._true
        norm_A = true_A.norm(PETSc.NormType.FROBENIUS)
        x, *work = self._work_vectors(true_A)
        out = []
        for omega, i in found[:nev]:     # residuals and vectors only for the pairs returned
            # the eigenvector even for eigenvalues alone: the true residual needs it
            vr = A.createVecRight() if vectors or left else x
            eps.getEigenvector(i, vr)
            checked = true_residual(true_A, true_B, omega, vr, norm_A, work)
            item = (omega, self._residual(eps, i, omega, added),
                    vr if vectors or left else None)
            if left:
                vl = A.createVecLeft()
                eps.getLeftEigenvector(i, vl)
                item = item + (vl,)
            out.append(EigenPair(item, checked))
        check_pairs([p.true_residual for p in out], lambda: transformation_cause(eps, self.prefix))
        return out

    def _work_vectors(self, A):
        """(x, r, Bx): Vecs of A's layout for the true residuals, kept while its size is."""
        size = A.getSizes()
        if getattr(self, "_work", None) is None or self._work[0] != size:
            self._work = (size, A.createVecRight(), A.createVecLeft(), A.createVecLeft())
        return self._work[1:]

    @staticmethod
    def _residual(eps, i, omega, added) -> float:
        """||A q - Omega B q|| / |Omega| for the unit eigenvector q (SLEPc's relative error);
        the shifted pencil has the same residual, relative to Omega - sigma instead."""
        if added == 0.0:
            return float(eps.computeError(i))
        r = float(eps.computeError(i, SLEPc.EPS.ErrorType.ABSOLUTE))
        return r / abs(omega) if omega != 0 else r

    def _retire(self, left: bool, reassemble: bool, vectors: bool):
        """An EPS whose solve raised is left inconsistent inside (its DS still holds a
        submatrix), and destroying it raises again, at exit if not before: keep it alive,
        never destroyed (PETSc frees it with the process); the next solve makes a new one.
        One reference more than Python will ever drop: without it the interpreter's exit
        frees it, and PETSc's finalize prints 20 lines of error stack after the command's
        one `error:` line."""
        import ctypes

        eps = self._eps.pop((bool(left), bool(reassemble), bool(vectors or left)))
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(eps))
        _RETIRED.append(eps)

    def dense(self, full: bool = False):
        """All eigenvalues by a dense QZ of the same matrices (for checks and benchmarks)."""
        import scipy.linalg

        self.assemble(full)
        A, B = (self.A, self.B) if self.border is None else self.border(self.A, self.B)
        A, B = to_dense(A), to_dense(B)
        w = scipy.linalg.eigvals(A, B)
        w = w[np.isfinite(w)]
        return w[np.argsort(-w.real)]


class _Mass:
    """B without its zero entries (for the products with B in the Krylov steps), rebuilt
    when B's values change (a new base state) and refilled in place while its pattern is
    the same, so SLEPc keeps the same Mat object; also whether B's full pattern is A's."""

    def __init__(self):
        self.mat, self.same, self._key, self._pattern = None, False, None, None

    def of(self, B, A):
        """(B without zeros, True if B and A have the same pattern) for B's current values."""
        key = (B.handle, B.stateGet(), A.handle)
        if key == self._key:
            return self.mat, self.same
        indptr, indices, values = B.getValuesCSR()
        a_ptr, a_idx, _ = A.getValuesCSR()
        self.same = np.array_equal(indptr, a_ptr) and np.array_equal(indices, a_idx)
        if B.getComm().getSize() > 1:     # the solvers run on COMM_SELF; keep it general
            self.mat = B
        else:
            keep = values != 0
            rows = np.repeat(np.arange(indptr.size - 1), np.diff(indptr))[keep]
            ptr = np.zeros(indptr.size, dtype=indptr.dtype)
            np.cumsum(np.bincount(rows, minlength=indptr.size - 1), out=ptr[1:])
            cols, vals = indices[keep], values[keep]
            pattern = (ptr.tobytes(), cols.tobytes())
            if self.mat is not None and self.mat is not B and pattern == self._pattern:
                self.mat.setValuesCSR(ptr, cols, vals)
            else:
                self.mat = PETSc.Mat().createAIJ(B.getSizes(), csr=(ptr, cols, vals),
                                                 comm=B.getComm())
                self._pattern = pattern
            self.mat.assemble()
        self._key = (B.handle, B.stateGet(), A.handle)
        return self.mat, self.same


def to_dense(M) -> np.ndarray:
    """A serial AIJ matrix as a numpy array, from its CSR arrays (Mat.convert to dense
    gives wrong values on some PETSc releases, and without a target converts in place)."""
    import scipy.sparse

    indptr, indices, values = M.getValuesCSR()
    return scipy.sparse.csr_matrix((values, indices, indptr), shape=M.getSize()).toarray()
