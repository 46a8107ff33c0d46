"""A q = Omega B q from compiled dolfinx forms, solved by SLEPc with shift-and-invert.

One instance owns the PETSc matrices and the EPS object of one problem; `solve` reassembles
(the forms' Constants may have changed) and returns the `nev` eigenvalues of largest real
part. Dirichlet rows get 1 on the diagonal of A and 0 in B: their eigenvalues are
infinite, so they never enter the set nearest a finite target.
"""

from __future__ import annotations

import numpy as np
from dolfinx import fem
from dolfinx.fem.petsc import assemble_matrix
from mpi4py import MPI
from petsc4py import PETSc
from slepc4py import SLEPc

from .errors import SolverError


def make_eps(comm, tol: float = 1e-12, max_it: int = 500):
    """SLEPc EPS for the few eigenvalues of largest real part of A q = Omega B q; the target
    (to the right of the wanted eigenvalues) and the dimensions are set per solve."""
    eps = SLEPc.EPS().create(comm)
    # A is not symmetric and B is singular (Dirichlet rows): generalised non-Hermitian.
    eps.setProblemType(SLEPc.EPS.ProblemType.GNHEP)
    st = eps.getST()
    # Shift-and-invert turns the eigenvalues nearest the target into the largest ones
    # of (A - sigma B)^-1 B, which Krylov-Schur finds in a few iterations.
    st.setType(SLEPc.ST.Type.SINVERT)
    ksp = st.getKSP()
    # (A - sigma B) is small and banded: one LU factorisation per solve is cheapest.
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    # With the target to the right of the spectrum, nearest real part = largest.
    eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_REAL)
    # Tight: the eigenvalue error must be the discretisation's, not the solver's.
    eps.setTolerances(tol, max_it)
    return eps


class GeneralisedEigenSolver:
    def __init__(self, a: fem.FormMetaClass, b: fem.FormMetaClass, bcs, comm=MPI.COMM_SELF):
        self.a, self.b, self.bcs = a, b, bcs
        self.A = fem.petsc.create_matrix(a)
        self.B = fem.petsc.create_matrix(b)
        eps = make_eps(comm)
        self.eps = eps

    def assemble(self):
        for M, form, diag in ((self.A, self.a, 1.0), (self.B, self.b, 0.0)):
            M.zeroEntries()
            assemble_matrix(M, form, bcs=self.bcs, diagonal=diag)
            M.assemble()

    def solve(self, nev: int, target: float, vectors: bool = False):
        """[(omega, relative residual, PETSc Vec or None)], largest real part first."""
        self.assemble()
        eps = self.eps
        # New matrix values: hand them to EPS again so ST refactorises.
        eps.setOperators(self.A, self.B)
        eps.setTarget(target)
        eps.setDimensions(nev, max(2 * nev + 10, 30))
        eps.solve()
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

    def dense(self):
        """All eigenvalues by a dense QZ of the same matrices (for checks and benchmarks)."""
        import scipy.linalg

        self.assemble()
        # convert() without a target converts in place: every later solve would be dense.
        A = self.A.convert("dense", PETSc.Mat()).getDenseArray()
        B = self.B.convert("dense", PETSc.Mat()).getDenseArray()
        w = scipy.linalg.eigvals(A, B)
        w = w[np.isfinite(w)]
        return w[np.argsort(-w.real)]
