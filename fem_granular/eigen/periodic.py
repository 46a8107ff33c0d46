"""The perturbation eigenproblem on a 2D (X, s) mesh periodic in X (real PETSc, dolfinx_mpc).

This is the unreduced problem: no Fourier ansatz in X. The mesh covers one period
[0, lambda_x] x [0, 1] of (X, mass coordinate s) with quadrilaterals whose s-nodes are
exactly those of the 1D mesh (same cells, same grading), so the base state, a function of s
only, is represented exactly by Q_p functions (interpolated from the 1D solution). Fields
and elements are those of the 1D problem (U, V, T of degree p, v' of degree p - 1),
derivatives come from forms.frames.PlaneFrame (d/dX is the mesh derivative, d/dY = J d/ds),
and the operators are the linearisation of forms.perturbation.nonlinear_residual, as in
the 1D default ("automatic").

Periodicity is a dolfinx_mpc constraint (right edge slave to the left edge). Debian's
dolfinx_mpc 0.5 is linked against the real PETSc build, so this module runs only in a
process started with FEM_GRANULAR_SCALAR=real; fem_granular.studies.periodic_check starts one.
The real operator returns complex eigenvalues as conjugate pairs (SLEPc's (kr, ki)).

Slave rows: dolfinx_mpc.assemble_matrix puts `diagval` on the diagonal of constrained
rows (Dirichlet and slave): 1 in A and 0 in B moves their eigenvalues to infinity.
"""

from __future__ import annotations

import math

import numpy as np
import ufl
from dolfinx import fem
from dolfinx import mesh as dmesh
from mpi4py import MPI
from petsc4py import PETSc

from forms import perturbation as pert_forms
from forms.frames import PlaneFrame

from fem_granular.base import (BaseState, BaseStateSolver, quadrature_degree, solids_fraction,
                               temperature)
from fem_granular.core import compat
from fem_granular.eigen.residual import check_pairs, transformation_cause, verified
from fem_granular.eigen.eps import make_eps, subspace_size
from fem_granular.core import InputError, SolverError
from fem_granular.core.meshes import PLATE, TOP, graded_nodes
from fem_granular.core import Material, Resolution
from fem_granular.eigen.problem import linearised_forms

FIELDS = ("U", "V", "nu", "T")
RIGHT = 3  # facet marker of the slave edge X = lambda_x
PERIODIC_PREFIX = "fem_granular_periodic_"


def plane_mesh(length: float, nx: int, cells: int, grading: float, comm=MPI.COMM_SELF):
    """Quadrilaterals on [0, length] x [0, 1] in (X, s), s-nodes graded like the 1D mesh;
    facets tagged PLATE (s = 0), TOP (s = 1) and RIGHT (X = length)."""
    msh = dmesh.create_rectangle(comm, [np.array([0.0, 0.0]), np.array([length, 1.0])],
                                 [int(nx), int(cells)], cell_type=dmesh.CellType.quadrilateral)
    x = msh.geometry.x
    x[:, 1] = graded_nodes(x[:, 1], grading)
    fdim = msh.topology.dim - 1
    marked = []
    for tag, where in ((PLATE, lambda p: np.isclose(p[1], 0.0)),
                       (TOP, lambda p: np.isclose(p[1], 1.0)),
                       (RIGHT, lambda p: np.isclose(p[0], length))):
        facets = dmesh.locate_entities_boundary(msh, fdim, where)
        marked.append((facets, np.full(len(facets), tag, dtype=np.int32)))
    entities = np.concatenate([m[0] for m in marked]).astype(np.int32)
    values = np.concatenate([m[1] for m in marked])
    # A corner facet cannot be on two edges; sorting is what meshtags requires.
    order = np.argsort(entities)
    tags = dmesh.meshtags(msh, fdim, entities[order], values[order])
    return msh, tags



def periodic_constraint(space, n_fields: int, facet_tags, right: int, length: float, bcs):
    """The dolfinx_mpc constraint that makes every field of `space` periodic in X with period
    `length`: the dofs on the facets tagged `right` are slaves of those at X - length."""
    import dolfinx_mpc

    def to_master(x):
        out = x.copy()
        out[0] = x[0] - length
        return out

    mpc = dolfinx_mpc.MultiPointConstraint(space)
    # dolfinx_mpc 0.5 constrains one scalar sub-space at a time.
    for i in range(n_fields):
        mpc.create_periodic_constraint_topological(space.sub(i), facet_tags, right, to_master,
                                                   bcs)
    mpc.finalize()
    return mpc

class PeriodicPlaneProblem:
    """A q = Omega B q on one period in X, for the base state at (M_t, Q_t)."""

    def __init__(self, K: float, nx: int, cells: int, degree: int, grading: float,
                 material: Material = Material(), comm=MPI.COMM_SELF):
        import dolfinx_mpc

        if np.dtype(PETSc.ScalarType).kind == "c":
            raise SolverError("the periodic 2D check runs on the real PETSc build "
                              "(FEM_GRANULAR_SCALAR=real): Debian's dolfinx_mpc is real only")
        if not (math.isfinite(K) and K > 0):
            raise InputError(f"the periodic check needs a wavenumber K_x > 0, got {K!r}")
        if nx < 2:
            raise InputError(f"the periodic check needs at least 2 cells in X, got {nx}")
        self.K, self.nx, self.cells, self.degree = float(K), int(nx), int(cells), int(degree)
        self.length = 2.0 * math.pi / self.K
        self.material = material
        self.base_solver = BaseStateSolver(Resolution(cells, degree, grading), material, comm)
        msh, self.facet_tags = plane_mesh(self.length, nx, cells, grading, comm)
        self.mesh = msh
        P, Pv = compat.element(msh, degree), compat.element(msh, degree - 1)
        self.space = compat.functionspace(
            msh, compat.mixed_element([Pv if f == "nu" else P for f in FIELDS]))
        self.base_space = compat.functionspace(msh, compat.element(msh, degree, shape=(2,)))
        self.base_fn = fem.Function(self.base_space)

        def constant(x):
            return fem.Constant(msh, PETSc.ScalarType(x))

        self.h, self.Mt, self.Qt = constant(1.0), constant(1.0), constant(1.0)
        self.params = material.bundle(constant)
        p = self.params
        a0, theta0 = ufl.split(self.base_fn)
        v0, T0 = solids_fraction(a0, p.v_m), temperature(theta0)
        metadata = {"quadrature_degree": quadrature_degree(degree)}
        dx = ufl.Measure("dx", domain=msh, metadata=metadata)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=self.facet_tags, metadata=metadata)
        frame = PlaneFrame(J=self.h * v0 / self.Mt, dx=dx, ds_plate=ds(PLATE), ds_top=ds(TOP))
        A_form, B_form = self._forms(frame, p, 1 / self.h, v0, T0)
        self.a, self.b = fem.form(A_form), fem.form(B_form)

        fdim = msh.topology.dim - 1
        iV = FIELDS.index("V")
        dofs = fem.locate_dofs_topological(self.space.sub(iV), fdim, self.facet_tags.find(PLATE))
        self.bcs = [fem.dirichletbc(PETSc.ScalarType(0), dofs, self.space.sub(iV))]
        self.mpc = periodic_constraint(self.space, len(FIELDS), self.facet_tags, RIGHT,
                                       self.length, self.bcs)
        self._assemble = dolfinx_mpc.assemble_matrix

    @staticmethod
    def split(q):
        u = ufl.as_vector([q[0], q[1], ufl.zero()])
        return u, q[2], q[3]

    def _forms(self, frame, p, C, v0, T0):
        """A = -dR/dq, B = dR/dq_t at q = q_t = 0 (as StabilityProblem.automatic_forms)."""
        trial, test = ufl.TrialFunction(self.space), ufl.TestFunction(self.space)
        q, q_t = fem.Function(self.space), fem.Function(self.space)
        u, v1, T1 = self.split(q)
        R = pert_forms.nonlinear_residual(frame, p, C, self.Qt, (u, v0, v1, T0, T1),
                                          self.split(q_t), self.split(test))
        return linearised_forms(R, q, q_t, trial, len(FIELDS))

    @property
    def dofs(self) -> int:
        return self.space.dofmap.index_map.size_global

    def set_base(self, state: BaseState):
        """Interpolate the 1D base state (a function of s) onto the plane mesh: exact,
        because the plane mesh has the 1D mesh's s-nodes and degree."""
        self.base_fn.interpolate(lambda x: state.evaluator.eval(state.function, x[1]).T)
        self.h.value = state.H_over_dp
        self.Mt.value = state.Mt
        self.Qt.value = state.Qt
        state.material.update(self.params)

    def base(self, Mt: float, Qt: float) -> BaseState:
        state = self.base_solver.solve(Mt, Qt, self.material)
        self.set_base(state)
        return state

    def solve(self, nev: int = 12, target: float = 1.0) -> list[complex]:
        """The `nev` eigenvalues of largest real part (complex pairs both listed)."""
        A = self._assemble(self.a, self.mpc, bcs=self.bcs, diagval=1.0)
        B = self._assemble(self.b, self.mpc, bcs=self.bcs, diagval=0.0)
        eps = make_eps(self.mesh.comm, PERIODIC_PREFIX, max_it=1000)
        eps.setOperators(A, B)
        eps.setTarget(target)
        # Every 1D eigenvalue at K > 0 appears twice here (cos and sin, or both travelling
        # directions): a generous subspace resolves the multiplicities.
        eps.setDimensions(nev, subspace_size(PERIODIC_PREFIX, nev, max(3 * nev, 40)))
        eps.solve()
        norm_A = A.norm(PETSc.NormType.FROBENIUS)
        out = []
        for i in range(eps.getConverged()):
            # Real SLEPc returns (kr, ki); a complex eigenvalue comes with its conjugate.
            vr, vi = A.createVecRight(), A.createVecRight()
            omega = complex(eps.getEigenpair(i, vr, vi))
            if math.isfinite(omega.real) and math.isfinite(omega.imag):
                out.append((omega, real_pair_residual(A, B, omega, vr, vi, norm_A)))
        if not out:
            raise SolverError(f"SLEPc found no eigenvalue of the periodic 2D problem near "
                              f"target {target:g} (reason {eps.getConvergedReason()})")
        out.sort(key=lambda t: (-t[0].real, -t[0].imag))
        out = out[:nev]
        # the rule of every eigenpair (fem_granular.eigen.residual): a verified prefix
        try:
            check_pairs([r for _, r in out], lambda: transformation_cause(eps, PERIODIC_PREFIX))
        finally:
            eps.destroy()
            A.destroy()
            B.destroy()
        return [w for w, r in out if verified(r)]


def real_pair_residual(A, B, omega: complex, xr, xi, norm_A: float) -> float:
    """The true residual ||A x - Omega B x|| / (||A||_F ||x||) of a pair of the real
    problem, x = xr + i xi (SLEPc's real and imaginary parts): the real and imaginary parts
    of the residual are A xr - Re(Omega) B xr + Im(Omega) B xi and A xi - Re(Omega) B xi -
    Im(Omega) B xr. The smaller of the values for x and its conjugate (a conjugate pair's
    member may come with either sign of xi; both belong to the real operator)."""
    Axr, Axi, Bxr, Bxi = (A.createVecLeft() for _ in range(4))
    A.mult(xr, Axr)
    A.mult(xi, Axi)
    B.mult(xr, Bxr)
    B.mult(xi, Bxi)
    size = norm_A * math.hypot(xr.norm(), xi.norm())
    if not size > 0:
        return math.inf
    kr, ki = omega.real, omega.imag
    best = math.inf
    for sign in (1.0, -1.0):
        re = Axr.copy()
        re.axpy(-kr, Bxr)
        re.axpy(sign * ki, Bxi)
        im = Axi.copy()
        im.axpy(-kr, Bxi)
        im.axpy(-sign * ki, Bxr)
        best = min(best, math.hypot(re.norm(), im.norm()) / size)
    return float(best)

