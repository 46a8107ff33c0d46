"""The true residual of an eigenpair: ||A x - Omega B x|| / (||A||_F ||x||) against the
assembled, unshifted pencil, and the one rule that accepts a pair (`verified`).

SLEPc's own error estimate belongs to the spectrally transformed problem it iterates on;
with an inexact transformation (an iterative KSP or a preconditioner such as Jacobi where
the LU factorisation was, set by a PETSc option) it reports converged pairs of a different
operator. The true residual is computed from the matrices the forms assembled, so it does
not depend on the transformation or on any option. fem_granular.eigen.solver applies it to
every SLEPc pair, fem_granular.eigen.branch to every corrected pair of the Newton chief
search, fem_granular.eigen.periodic to the real 2D problem's pairs.
"""

from __future__ import annotations

from petsc4py import PETSc

from fem_granular.core import SolverError

# A pair is verified when ||A x - Omega B x|| / (||A||_F ||x||) is at most this. With the
# LU factorisation and eps_tol 1e-12 the true residuals are round-off: two decades and more
# below it at ordinary points, within a decade of 1e-11 in very dilute beds (H/d_p in the
# thousands, whose pencils are badly scaled; docs/reliability.md has the measurements). An
# inexact transformation (Jacobi in place of the LU) leaves some seven decades more. It is a
# check that the pair belongs to the operator, not an eigenvalue error bound: the
# eigenvalue's error is the residual times its condition number.
TRUE_RESIDUAL_BOUND = 1e-9


class UnverifiedEigenpairs(SolverError):
    """SLEPc's pairs do not satisfy the assembled pencil (true residual above the bound)."""


class EigenPair(tuple):
    """One pair of `GeneralisedEigenSolver.solve`: the tuple (omega, SLEPc's relative
    error, right Vec or None[, left Vec]) as unpacked by its callers, with the true residual
    ||A x - Omega B x|| / (||A||_F ||x||) against the assembled, unshifted pencil."""

    true_residual: float

    def __new__(cls, items, true_residual: float):
        pair = super().__new__(cls, items)
        pair.true_residual = float(true_residual)
        return pair

    @property
    def verified(self) -> bool:
        return verified(self.true_residual)


def verified(true_residual: float) -> bool:
    """The one test of a pair's true residual (NaN, unknown, fails)."""
    return bool(true_residual <= TRUE_RESIDUAL_BOUND)


def true_residual(A, B, omega: complex, x, norm_A: float | None = None, work=None) -> float:
    """||A x - Omega B x|| / (||A||_F ||x||) for PETSc matrices A, B and Vec x (inf for a
    zero vector or matrix). `work`: two Vecs of A's row layout to reuse (else made here)."""
    if norm_A is None:
        norm_A = A.norm(PETSc.NormType.FROBENIUS)
    r, Bx = work if work is not None else (A.createVecLeft(), B.createVecLeft())
    A.mult(x, r)
    B.mult(x, Bx)
    r.axpy(-omega, Bx)
    size = norm_A * x.norm()
    return float(r.norm() / size) if size > 0 else float("inf")


def check_pairs(residuals, describe) -> None:
    """Raise UnverifiedEigenpairs unless `residuals` (true residuals, largest real part
    first) are a verified prefix, then unverified ones. `describe()`: the cause (a string)."""
    ok = [verified(r) for r in residuals]
    if not ok:
        return
    first_bad = ok.index(False) if False in ok else len(ok)
    if first_bad == 0 or any(ok[first_bad:]):
        where = "the leading pair" if first_bad == 0 else "a pair above verified ones"
        raise UnverifiedEigenpairs(
            f"the eigensolver's pairs do not satisfy A x = Omega B x ({where} has true "
            f"residual {residuals[first_bad]:.1e}, above the bound {TRUE_RESIDUAL_BOUND:g}): "
            f"{describe()}")


def transformation_cause(eps, prefix: str) -> str:
    """Why an EPS's pairs may fail the true-residual check, from its ST/KSP/PC types."""
    st = eps.getST()
    ksp = st.getKSP()
    st_type, ksp_type, pc_type = st.getType(), ksp.getType(), ksp.getPC().getType()
    if ksp_type != "preonly" or pc_type not in ("lu", "cholesky"):
        return (f"the spectral transformation is inexact (ST {st_type} with KSP {ksp_type} "
                f"and PC {pc_type}, not an LU factorisation): a PETSc option such as "
                f"-{prefix}st_pc_type or -{prefix}st_ksp_type may have replaced it")
    return (f"SLEPc's tolerance or method may have been changed by a PETSc option (e.g. "
            f"-{prefix}eps_tol {eps.getTolerances()[0]:g}, EPS {eps.getType()}, ST {st_type})")
