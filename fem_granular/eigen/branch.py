"""One eigenvalue of A(K) q = Omega B q followed in K_x, with its exact K-derivatives.

The operator is a polynomial in K (stability.wavenumber_terms): A(K) = A0 + K A1 + K^2 A2
(at the problem's K_z), and B does not depend on K. The coefficient matrices are taken
from the problem's PolynomialOperator (assembled once per base state) as scipy CSR
matrices, so following an eigenvalue in K costs sparse LU factorisations of size n + 1,
not eigen solves. The bordered matrix is a PETSc AIJ matrix factorised by a KSP (preonly,
LU: SuperLU, which pivots, where PETSc has it) under the options prefix BRANCH_PREFIX;
per factorisation only its values change, so the symbolic factorisation is kept.

Eigenpair correction. At fixed K, Newton on (A - Omega B) q = 0, c^H q = 1 (c the starting
vector, normalised): the bordered matrix M = [[A - Omega B, -B q], [c^H, 0]] is regular for
a simple eigenvalue, and the iteration converges quadratically to the eigenpair nearest
the start (it has no notion of "leading": the caller checks that with a full solve).

Derivatives. Differentiating (A - Omega B) q = 0, c^H q = 1 in K gives, with the same M,

    M [q'; Omega'] = [-A' q; 0],
    M [q''; Omega''] = [-A'' q - 2 (A' - Omega' B) q'; 0],

exact derivatives of the discrete eigenvalue (A' = A1 + 2 K A2, A'' = 2 A2). With c = e_k (q normalised by its largest
component, q_k = 1) the last row of M stays sparse. The left eigenvector comes from the same
factorisation: M^H [a; beta] = [0; 1] gives a^H (A - Omega B) = -beta e_k^T with
beta = -a^H (A - Omega B) q / q_k = 0, so a is the left eigenvector (a^H B q = -1).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp
from petsc4py import PETSc

from fem_granular.core import SolverError
from fem_granular.core.options import set_defaults
from fem_granular.eigen.residual import TRUE_RESIDUAL_BOUND, verified

BRANCH_PREFIX = "fem_granular_branch_"


CHORD_RATE = 0.1
# The K-derivatives are solves with the bordered matrix at the converged pair. The chord's
# factorisation, made at the predicted pair, gives them with an error of that distance
# times the bordered matrix's condition: where the predicted eigenvalue lies more than
# REFRESH (relative) from the converged one, the first derivatives get one step of
# iterative refinement with the matrix at the converged pair, and where that step exceeds
# REFACTORISE times their size (near an exceptional point, where the matrix turns
# singular and the error can flip the sign of Omega_r'), a new factorisation is made.
REFRESH = 1e-10
REFACTORISE = 1e-3
# Real and imaginary parts of a vector normalised to max 1 (and of the eigenvalue and its
# derivatives, relative to their modulus) that lie below this are set to 0. They are far
# below round-off and cannot change any result, but carried from point to point (a part
# at round-off shrinks further at every correction) they become subnormal floats, and
# arithmetic on those is slower by one to two orders of magnitude in every LU solve and
# product they enter.
FLUSH = 1e-30


def _flush(v: np.ndarray) -> np.ndarray:
    """v (complex, normalised to max 1 or of that scale) with the real and imaginary parts
    below FLUSH set to 0 (each part on its own: a part can be subnormal while the other
    is not)."""
    parts = v.view(float)
    parts[np.abs(parts) < FLUSH] = 0.0
    return v


def _flushed(z: complex) -> complex:
    """z with a real or imaginary part below FLUSH |z| set to 0 (as _flush)."""
    small = FLUSH * abs(z)
    return complex(0.0 if abs(z.real) < small else z.real, 0.0 if abs(z.imag) < small else z.imag)


def _predicted(p: "Point", K: float):
    """(q, Omega) at K by the second-order Taylor expansion about p."""
    h = K - p.K
    q = p.q + h * p.dq
    if p.d2q is not None:
        q += (0.5 * h * h) * p.d2q
    return q, p.omega + h * p.d1 + 0.5 * h * h * p.d2


class BranchError(SolverError):
    """The eigenpair correction did not converge (the eigenvalue is not simple there, or
    the start was too far from any eigenpair)."""


@dataclasses.dataclass
class Point:
    """An eigenpair at K with its exact first and second K-derivatives."""

    K: float
    omega: complex
    q: np.ndarray
    d1: complex            # dOmega/dK
    d2: complex            # d2Omega/dK2
    dq: np.ndarray         # dq/dK (dq_k = 0 for the normalisation q_k = 1)
    d2q: np.ndarray = dataclasses.field(default=None, repr=False, compare=False)  # d2q/dK2
    # ||A(K) q - Omega B q|| / (||A(K)||_F ||q||): the rule of fem_granular.eigen.solver
    true_residual: float = float("nan")


class Branch:
    """Eigenpairs of one StabilityProblem followed in K (module docstring).
    `factorisations` counts LU factorisations of the bordered matrix."""

    def __init__(self, problem):
        if problem.polynomial is None:
            raise SolverError("following an eigenvalue in K needs the polynomial operator")
        self.problem = problem
        self.factorisations = 0
        self._key = None
        self._last = None           # (Point, its factorisation) of the last correction

    def _matrices(self):
        """A(K) = C0 + K C1 + K^2 C2 and B at the current base state, as value arrays on
        one CSC pattern (so a combination is a sum of arrays, not of sparse matrices)."""
        P = self.problem
        Kz = complex(P.Kz.value)
        poly = P.polynomial
        # The key holds the polynomial's fingerprint array itself (not its id, which a new
        # array may reuse once the old one is freed).
        if (self._key is not None and self._key[0] is poly._key and self._key[1] == Kz
                and not poly.stale()):
            return
        P.eig.assemble()            # coefficient matrices and B up to date
        n = P.eig.A.getSize()[0]
        parts = []                  # (power of K or "B", scale, CSR of the PETSc matrix)
        for i, (_, exps) in enumerate(poly.terms):
            scale = Kz ** (exps[1] if len(exps) > 1 else 0)
            if scale != 0:
                parts.append((exps[0], scale, poly.matrix(i).getValuesCSR()))
        parts.append(("B", 1.0, P.eig.B.getValuesCSR()))
        structure = [(k, csr[0], csr[1]) for k, _, csr in parts]
        if not self._same_layout(structure):
            self._layout_for(structure, n)
        self._values = [np.zeros(self._indices.size, dtype=complex) for _ in range(4)]
        for (k, scale, (_, _, data)), pos in zip(parts, self._positions):
            self._values[3 if k == "B" else k][pos] += scale * data
        for M, v in zip(self._sparse, self._values):
            M.data = v
        self._work = [m.copy() for m in self._sparse[:2]]    # A(K), A'(K): values replaced
        self.n = n
        self._key = (poly._key, Kz)

    def _same_layout(self, structure) -> bool:
        old = getattr(self, "_structure", None)
        return old is not None and len(old) == len(structure) and all(
            a[0] == b[0] and np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2])
            for a, b in zip(old, structure))

    def _layout_for(self, structure, n):
        """The union pattern (CSR) of the matrices' CSR structures, and where each matrix's
        entries go in it; built once, kept while the sparsity stays the same (every base
        state: only the values change)."""
        keys = []
        for _, indptr, indices in structure:
            rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
            keys.append(rows * n + indices.astype(np.int64))
        union = np.unique(np.concatenate(keys))
        self._indices = (union % n).astype(PETSc.IntType)
        self._indptr = np.searchsorted(union // n, np.arange(n + 1)).astype(PETSc.IntType)
        self._positions = [np.searchsorted(union, k) for k in keys]
        self._structure = [(k, indptr.copy(), indices.copy()) for k, indptr, indices in structure]
        self._sparse = [sp.csr_matrix((np.zeros(union.size, dtype=complex), self._indices,
                                       self._indptr), shape=(n, n)) for _ in range(4)]
        self._bordered = _Bordered(self._indptr, self._indices)

    def _combined(self, i, values):
        """Work matrix i with the union pattern and these values (no format checks)."""
        M = self._work[i]
        M.data = values
        return M

    def _op(self, K, omega=None):
        """Values of A(K) (- omega B) on the union pattern."""
        v0, v1, v2, vB = self._values
        out = v0 + K * v1 + (K * K) * v2
        return out if omega is None else out - omega * vB

    def _lu(self, AK_values, omega, Bq, k):
        """The factorised bordered matrix [[A(K) - omega B, -B q], [e_k^T, 0]] (the
        normalisation q_k = 1 keeps the last row sparse), from A(K)'s values."""
        self.factorisations += 1
        return self._bordered.factorise(AK_values - omega * self._values[3], Bq, k, omega)

    def correct(self, K: float, q, omega: complex, maxit: int = 16, tol: float = 1e-11) -> Point:
        """The eigenpair at K nearest (q, omega), by Newton (chord) iteration on the
        bordered system, with its K-derivatives (from the chord's factorisation, refined or
        made again: see REFRESH)."""
        self._matrices()
        A2, B = self._sparse[2], self._sparse[3]
        q = np.array(q, dtype=complex)
        if q.size != self.n or not np.all(np.isfinite(q)) or not np.any(q):
            raise BranchError("eigenvector start is zero, not finite or of the wrong size")
        k = int(np.argmax(np.abs(q)))
        q /= q[k]
        _flush(q)
        omega = _flushed(complex(omega))
        n = self.n
        AK_values = self._op(K)
        AK = self._combined(0, AK_values)
        # Chord iteration: one factorisation at the start, refactorised only when the
        # updates shrink slowly (linear rate above CHORD_RATE).
        lu, last, omega_lu = None, None, omega
        for _ in range(maxit):
            Bq = B @ q
            if lu is None:
                lu, omega_lu = self._lu(AK_values, omega, Bq, k), omega
            r = AK @ q
            r -= omega * Bq
            d = lu.solve(r, 0.0, scale=-1.0)
            if not np.all(np.isfinite(d)):
                raise BranchError("eigenpair correction produced non-finite values")
            q += d[:n]
            _flush(q)
            omega = _flushed(omega + d[n])
            size = abs(d[n]) / max(1.0, abs(omega))
            # after an update this small the error is far below it (round-off ~1e-14)
            if size <= tol and np.linalg.norm(d[:n]) <= 10 * tol * np.linalg.norm(q):
                break
            if last is not None and size > CHORD_RATE * last:
                lu = None
            last = size
        else:
            raise BranchError(f"eigenpair correction at K = {K:g} did not converge in {maxit} steps")
        # The same check as every SLEPc pair's (solver.true_residual), against A(K) and B
        # themselves: the updates' size says nothing if the factorisation is not exact (a
        # PETSc option under BRANCH_PREFIX may replace the LU).
        r = AK @ q
        r -= omega * (B @ q)
        checked = float(np.linalg.norm(r) / (np.linalg.norm(AK_values) * np.linalg.norm(q)))
        if not verified(checked):
            raise BranchError(f"the corrected eigenpair at K = {K:g} does not satisfy "
                              f"A q = Omega B q (true residual {checked:.1e}, above "
                              f"{TRUE_RESIDUAL_BOUND:g})")
        Ap = self._combined(1, self._values[1] + (2 * K) * self._values[2])
        Apq = Ap @ q
        s1 = lu.solve(Apq, 0.0, scale=-1.0)
        refine = abs(omega - omega_lu) > REFRESH * max(1.0, abs(omega))
        if refine:
            Bq = B @ q
            T = self._combined(0, AK_values - omega * self._values[3])     # A(K) - Omega B

            def bordered(x):    # the bordered matrix at the converged pair, times x (top rows)
                return T @ x[:n] - x[n] * Bq

            ds = lu.solve(Apq + bordered(s1), 0.0, scale=-1.0)
            if np.linalg.norm(ds) > REFACTORISE * np.linalg.norm(s1):
                lu, refine = self._lu(AK_values, omega, Bq, k), False
                s1 = lu.solve(Apq, 0.0, scale=-1.0)
            else:
                s1 += ds
        dq, d1 = _flush(s1[:n]), s1[n]
        rhs2 = -(2 * (A2 @ q)) - 2 * (Ap @ dq - d1 * (B @ dq))
        s2 = lu.solve(rhs2, 0.0)
        if refine:
            s2 += lu.solve(rhs2 - bordered(s2), 0.0)
        point = Point(K=float(K), omega=omega, q=q, d1=_flushed(complex(d1)), d2=_flushed(complex(s2[n])),
                      dq=dq, d2q=_flush(s2[:n]), true_residual=checked)
        # the factorisation, and whether it was made at the converged pair (`left`)
        self._last = (point, lu, not refine)
        return point

    def left(self, p: Point) -> np.ndarray:
        """a with a^H (A - Omega B) = 0, a^H B q = -1 at p (the left eigenvector): from the
        factorisation at p's pair, that of the last correction if it was made there, else
        one made by correcting p again."""
        if self._last is None or self._last[0] is not p or not self._last[2]:
            p = self.correct(p.K, p.q, p.omega)
        return self._last[1].solve(np.zeros(self.n, dtype=complex), 1.0, hermitian=True)[:-1]

    def value_at(self, p: Point, K: float, maxit: int = 12, tol: float = 1e-13) -> complex:
        """The eigenvalue of p's branch at K near p.K, by chord iteration on the bordered
        system with p's own factorisation (p must be the last correction's Point): no
        factorisation and no derivatives, for a value a short step away (the L test's
        Omega(delta)). Raises BranchError where the chord does not converge in `maxit`
        steps (the step is too long for the old factorisation); `move` is then the way."""
        if self._last is None or self._last[0] is not p:
            raise BranchError("value_at needs the Point of the last correction")
        lu = self._last[1]
        q, omega = _predicted(p, K)
        AK = self._combined(0, self._op(K))
        B = self._sparse[3]
        n = self.n
        last = None
        for _ in range(maxit):
            r = AK @ q
            r -= omega * (B @ q)
            d = lu.solve(r, 0.0, scale=-1.0)
            if not np.all(np.isfinite(d)):
                break
            # the update relative to the pair (the vector's part as in `correct`)
            size = max(abs(d[n]) / max(1.0, abs(omega)),
                       np.linalg.norm(d[:n]) / (10 * np.linalg.norm(q)))
            # an update that grows (above round-off): the old factorisation is too far
            # (stop before the iterates grow without bound)
            if size > 1.0 or (last is not None and size > max(last, 1e3 * tol)):
                break
            q += d[:n]
            _flush(q)
            omega = _flushed(omega + d[n])
            if size <= tol:
                return omega
            last = size
        raise BranchError(f"the chord from K = {p.K:g} to {K:g} did not converge")

    def move(self, p: Point, K: float, **kw) -> Point:
        """The eigenpair of p's branch at K: second-order Taylor predictor from p (q and
        Omega), then correction."""
        return self.correct(K, *_predicted(p, K), **kw)

    def mode(self, p: Point):
        """A stability.Mode with p's right and left eigenvectors (for fem_granular.eigen.sensitivities)."""
        from dolfinx import fem

        from fem_granular.eigen.mode import Mode

        P = self.problem
        vec, left = fem.Function(P.space), fem.Function(P.space)
        vec.x.array[:] = p.q
        left.x.array[:] = self.left(p)
        return Mode(omega=p.omega, residual=0.0, vector=vec, state=P.state, problem=P, left=left)


class _Bordered:
    """The bordered matrices of one union pattern (CSR: row i holds A's row i, then the
    border column n; row n holds e_k), one PETSc matrix and KSP per k, factorised in place:
    `factorise` returns a solver valid until the next factorisation with the same k."""

    def __init__(self, indptr, indices):
        n = indptr.size - 1
        self.n, self.nnz = n, indices.size
        rows = np.repeat(np.arange(n), np.diff(indptr))
        self.pos_A = np.arange(self.nnz) + rows             # A's entries, shifted by the
        self.pos_b = indptr[1:] + np.arange(n)              # border entries before them
        self.indptr = np.append(indptr + np.arange(n + 1), self.nnz + n + 1).astype(PETSc.IntType)
        self.indices = np.empty(self.nnz + n + 1, dtype=PETSc.IntType)
        self.indices[self.pos_A] = indices
        self.indices[self.pos_b] = n
        self._solvers = {}

    def factorise(self, op_values, Bq, k, omega):
        if k not in self._solvers:
            indices = self.indices.copy()
            indices[-1] = k
            self._solvers[k] = _Factor(self.indptr, indices)
        solver = self._solvers[k]
        values = solver.values            # PETSc's own value array: filled in place
        values[self.pos_A] = op_values
        values[self.pos_b] = -Bq
        values[-1] = 1.0
        try:
            solver.factorise()
        except BranchError as exc:
            del self._solvers[k]          # a failed factorisation leaves the PC unusable
            raise BranchError(f"bordered eigen system singular at Omega = {omega:.6g} ({exc})") from None
        return solver


class _Factor:
    """One bordered matrix (fixed pattern) and its LU (KSP preonly under BRANCH_PREFIX)."""

    def __init__(self, indptr, indices):
        n = indptr.size - 1
        # The matrix uses these arrays itself (no copy): new values are written into
        # `values`, and assembling the matrix marks it changed for the factorisation.
        self.indptr, self.indices = indptr, indices
        self.values = np.zeros(indices.size, dtype=PETSc.ScalarType)
        self.mat = PETSc.Mat().createAIJWithArrays((n, n), (indptr, indices, self.values),
                                                   comm=PETSc.COMM_SELF)
        self.mat.assemble()
        self.ksp = PETSc.KSP().create(PETSc.COMM_SELF)
        defaults = {"ksp_type": "preonly", "pc_type": "lu"}
        # SuperLU pivots (the bordered matrix has a zero diagonal entry and A - Omega B is
        # nearly singular); PETSc's own LU does not. MUMPS pivots too, where SuperLU is absent.
        defaults["pc_factor_mat_solver_type"] = \
            "superlu" if PETSc.Sys.hasExternalPackage("superlu") else "mumps"
        set_defaults(self.ksp, BRANCH_PREFIX, defaults)
        self.ksp.setOperators(self.mat)
        self.x, self.b = self.mat.createVecs()

    def factorise(self):
        self.mat.assemble()
        try:
            self.ksp.setOperators(self.mat)
            self.ksp.setUp()
        except (PETSc.Error, SystemError) as exc:
            raise BranchError(str(exc).strip().splitlines()[-1] if str(exc).strip() else "LU failed") from None
        failed = getattr(self.ksp.getPC(), "getFailedReason", None)   # petsc4py >= 3.20
        if failed is not None and failed() != 0:
            raise BranchError(f"LU factorisation failed (PC failed reason {failed()})")

    def solve(self, top: np.ndarray, last: complex, scale: float = 1.0,
              hermitian: bool = False) -> np.ndarray:
        """M x = scale [top; last], or M^H x = [top; last] (a transposed solve of the
        conjugates)."""
        b = self.b.array
        n = top.size
        if hermitian:
            b[:n], b[n] = np.conj(top), np.conj(last)
        elif scale == 1.0:
            b[:n], b[n] = top, last
        else:
            np.multiply(top, scale, out=b[:n])
            b[n] = scale * last
        del b                     # the Vec's array is released before PETSc reads it
        if hermitian:
            self.ksp.solveTranspose(self.b, self.x)
        else:
            self.ksp.solve(self.b, self.x)
        if self.ksp.getConvergedReason() < 0:
            raise BranchError(f"bordered solve failed (KSP reason {self.ksp.getConvergedReason()})")
        x = self.x.array.copy()
        return np.conj(x) if hermitian else x
