"""Linear stability of the base state (paper section 2, eq 19-20, appendix A).

Perturbations (U, V, W, v', T')(Y) exp(Omega tau + i K_x X + i K_z Z) satisfy the
generalised eigenproblem A q = Omega B q assembled from forms.perturbation on the base
state's mesh (mass coordinate; forms.frames.FourierFrame maps d/dY). SLEPc solves it by
shift-and-invert for the few eigenvalues of largest real part.

Discretisation. Velocities and temperature are Lagrange of degree p, the solids fraction
of degree p - 1. At Omega -> 0 the continuity equation, which has no diffusion, turns into
a constraint on the velocity with v' as its multiplier, like pressure in Stokes flow; with
equal-order elements this saddle structure is unstable and a family of spurious
eigenvalues appears that creeps toward Omega = 0 as the mesh is refined (we saw them
converge to 0 like h^p, well above the true leading eigenvalue). One degree less for v'
(the compressible analogue of Taylor-Hood) removes them; `density_degree=p` brings them
back, which the tests use to check that unconverged eigenvalues are flagged.

Boundary rows. V = 0 at the plate is imposed by replacing its rows with the identity in A
and zero in B, which moves those eigenvalues to infinity, far from any target.

K-independent assembly. d/dX -> i K_x and d/dZ -> i K_z appear at most twice in any term,
so A(K, Kz) = sum_{i+j<=2} K^i Kz^j A_ij with A_ij = d^i/dK^i d^j/dKz^j A / (i! j!) at
K = Kz = 0, derived from the A form by ufl.diff (`wavenumber_terms`). They are assembled
once per base state (eigensolver.PolynomialOperator; the constant term carries the
Dirichlet diagonal), and each solve only combines them; B does not depend on K.
"""

from __future__ import annotations

import math

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from forms import perturbation as pert_forms
from forms.frames import FourierFrame

from fem_granular.core import compat
from fem_granular.base import (BaseState, BaseStateSolver, quadrature_degree, solids_fraction,
                               temperature)
from fem_granular.eigen.mode import Mode
from fem_granular.eigen.moving_surface import MovingSurface, check_surface
from fem_granular.eigen.operators import linearised_forms, wavenumber_terms
from fem_granular.eigen.solver import GeneralisedEigenSolver, PolynomialOperator
from fem_granular.core import InputError, SolverError
from fem_granular.core.meshes import PLATE
from fem_granular.core import Material, Resolution
from fem_granular.core.petsc_build import require_complex

IN_PLANE = ("U", "V", "nu", "T")
THREE_D = ("U", "V", "W", "nu", "T")
DEFAULT_TARGET = 1.0
# Eigenvalues whose imaginary part is below this (relative to max(|Omega|, 1e-3)) are real:
# SLEPc returns real eigenvalues of the complex problem with round-off imaginary parts.
REAL_TOL = 1e-7


def bind_base(problem, state: BaseState, what: str) -> None:
    """Load `state` into a problem built on the base-state mesh: its base function, bed
    height, operating point and parameter constants (every form then sees the new state
    without recompiling)."""
    if state.resolution != problem.resolution:
        raise SolverError(f"base state and {what} live on different meshes")
    problem.base_fn.x.array[:] = state.function.x.array
    problem.h.value = state.H_over_dp
    problem.Mt.value = state.Mt
    problem.Qt.value = state.Qt
    state.material.update(problem.params)
    problem.state = state


class StabilityProblem:
    """The eigenproblem on one mesh: compiled once; `solve` changes Constants only."""

    def __init__(self, resolution: Resolution = Resolution(), material: Material = Material(),
                 three_d: bool = False, linearisation: str = "automatic",
                 density_degree: int | None = None, comm=MPI.COMM_SELF, surface: str = "flat"):
        require_complex()
        self.surface = check_surface(surface)
        if linearisation not in ("automatic", "appendix"):
            raise InputError(f"linearisation must be 'automatic' or 'appendix', got {linearisation!r}")
        if not isinstance(resolution, Resolution):
            raise InputError(f"resolution must be a Resolution, got {resolution!r}")
        degree = resolution.degree
        if degree < 2:
            raise InputError(f"the eigenproblem needs degree 2-6 (the solids fraction uses "
                             f"degree - 1), got {degree!r}")
        density_degree = degree - 1 if density_degree is None else int(density_degree)
        self.resolution = resolution
        self.cells, self.degree, self.grading = resolution.cells, degree, resolution.grading
        self.density_degree = density_degree
        self.fields = THREE_D if three_d else IN_PLANE
        self.linearisation = linearisation
        self.base_solver = BaseStateSolver(resolution, material, comm)
        imesh = self.base_solver.imesh
        msh = imesh.mesh
        P = compat.element(msh, degree)
        Pv = compat.element(msh, density_degree)
        self.space = compat.functionspace(
            msh, compat.mixed_element([Pv if f == "nu" else P for f in self.fields]))
        self.evaluator = self.base_solver.evaluator

        def constant(x):
            return fem.Constant(msh, PETSc.ScalarType(x))

        self.K, self.Kz = constant(0.0), constant(0.0)
        self.h, self.Mt, self.Qt = constant(1.0), constant(1.0), constant(1.0)
        self.params = material.bundle(constant)
        p = self.params
        self.base_fn = fem.Function(self.base_solver.space, name="base")
        a0, theta0 = ufl.split(self.base_fn)
        v0, T0 = solids_fraction(a0, p.v_m), temperature(theta0)
        self.v0, self.T0 = v0, T0  # the base state as UFL expressions (sensitivities, surface)
        C = 1 / self.h
        dx, ds_plate, ds_top = imesh.measures(quadrature_degree(degree))
        frame = FourierFrame(self.K, self.Kz, J=self.h * v0 / self.Mt, dx=dx,
                             ds_plate=ds_plate, ds_top=ds_top)
        self.frame = frame
        trial, test = ufl.TrialFunction(self.space), ufl.TestFunction(self.space)
        tests = self.split(test)

        if linearisation == "appendix":
            A_form = -pert_forms.linear_operator(frame, p, C, (v0, T0), self.split(trial), tests)
            B_form = pert_forms.mass_operator(frame, C, (v0, T0), self.split(trial), tests)
        else:
            A_form, B_form = self.automatic_forms(frame, p, C, v0, T0, trial, tests)
        self.A_form, self.B_form = A_form, B_form
        self.a = fem.form(A_form)
        self.b = fem.form(B_form)

        plate = imesh.facet_tags.find(PLATE)
        iV = self.fields.index("V")
        dofs = fem.locate_dofs_topological(self.space.sub(iV), 0, plate)
        self.bcs = [fem.dirichletbc(PETSc.ScalarType(0), dofs, self.space.sub(iV))]
        self.wavenumbers = (self.K, self.Kz)
        terms = wavenumber_terms(A_form, self.wavenumbers)
        self.polynomial = None
        if terms is not None:   # else A is not quadratic in K: reassemble it per solve
            others = [c for c in list(A_form.constants()) + list(B_form.constants())
                      if all(c is not k for k in self.wavenumbers)]
            dependencies = list(dict.fromkeys(others + list(A_form.coefficients())
                                              + list(B_form.coefficients())))
            self.polynomial = PolynomialOperator(
                [(fem.form(form), exps) for form, exps in terms], self.wavenumbers, self.a,
                dependencies)
        self.eig = GeneralisedEigenSolver(self.a, self.b, self.bcs, comm,
                                          polynomial=self.polynomial)
        self.moving = None
        if self.surface == "moving":    # eta borders the matrices (fem_granular.eigen.moving_surface)
            self.moving = MovingSurface(self)
            self.eig.border = self.moving.extend
        self.state: BaseState | None = None

    # ---- forms ---------------------------------------------------------------------------
    def split(self, q):
        """(u 3-vector, v', T') from a mixed argument or function."""
        comps = {f: q[i] for i, f in enumerate(self.fields)}
        u = ufl.as_vector([comps["U"], comps["V"], comps.get("W", ufl.zero())])
        return u, comps["nu"], comps["T"]

    def automatic_forms(self, frame, p, C, v0, T0, trial, tests):
        """A = -dR/dq and B = dR/dq_t of the nonlinear residual at (base, q = 0, q_t = 0),
        by ufl.derivative; the perturbation functions are then replaced by zero so the
        kernels do not carry them."""
        q, q_t = fem.Function(self.space), fem.Function(self.space)
        u, v1, T1 = self.split(q)
        u_t, v_t, T_t = self.split(q_t)
        R = pert_forms.nonlinear_residual(frame, p, C, self.Qt, (u, v0, v1, T0, T1),
                                          (u_t, v_t, T_t), tests)
        return linearised_forms(R, q, q_t, trial, len(self.fields))

    # ---- solver --------------------------------------------------------------------------
    def set_base(self, state: BaseState):
        """Use `state` (solved on this problem's mesh) as the base state."""
        bind_base(self, state, "eigenproblem")

    def base(self, Mt: float, Qt: float, material: Material | None = None) -> BaseState:
        """Solve the base state on this mesh (continuing from the last) and use it."""
        state = self.base_solver.solve(Mt, Qt, material)
        self.set_base(state)
        return state

    def solve(self, K: float, Kz: float = 0.0, nev: int = 6, target: float = DEFAULT_TARGET,
              vectors: bool = False, left: bool = False, full: bool = False) -> list[Mode]:
        """The `nev` eigenvalues of largest real part at wavenumber (K, Kz), sorted by real
        part, descending. `left`: also the left eigenvectors (two-sided solve; implies
        `vectors`). `full`: assemble A from the full form, not from its K terms."""
        if self.state is None:
            raise SolverError("no base state set: call base() or set_base() first")
        self.K.value, self.Kz.value = K, Kz
        vectors = vectors or left
        modes = []
        for pair in self.eig.solve(nev, target, vectors, left, full):
            omega, residual, vec, *lvec = pair
            mode = Mode(omega=_clean(omega), residual=residual, state=self.state, problem=self,
                        true_residual=pair.true_residual)
            if vectors:
                fn = fem.Function(self.space)
                fn.x.array[:] = vec.array[:fn.x.array.size]    # without eta (moving surface)
                normalise(fn, self)
                mode.vector = fn
                if self.moving is not None:
                    mode.eta = self.moving.eta_of(vec.array, fn)
            if left:
                mode.left = self._scaled_left(lvec[0], mode)
            modes.append(mode)
        return modes

    def _scaled_left(self, vl, mode: Mode) -> fem.Function:
        """The left eigenvector `vl` scaled so that a^H B q = 1 for q = mode.vector (with
        eta appended and B_ext for the moving surface; the scaled eta part -> mode.left_eta)."""
        fn = mode.vector
        B = self.eig.B if self.moving is None else self.moving.B
        q = vl.duplicate()
        n = fn.x.array.size
        q.array[:n] = fn.x.array
        if self.moving is not None:
            q.array[n] = mode.eta
        Bq = vl.duplicate()
        B.mult(q, Bq)
        scale = Bq.dot(vl)          # PETSc VecDot(x, y) = y^H x: a^H B q
        scaled = vl.array / np.conj(scale) if scale != 0 else vl.array
        out = fem.Function(self.space)
        out.x.array[:] = scaled[:n]
        if self.moving is not None:
            mode.left_eta = complex(scaled[n])
        return out

    # ---- eigenvector evaluation ---------------------------------------------------------
    def fields_at(self, fn: fem.Function, Y, state: BaseState | None = None) -> dict:
        """Complex values of each field of eigenvector `fn` at heights Y (the Y <-> s map
        of `state`, default the current base state)."""
        state = state or self.state
        Y = np.asarray(Y, dtype=float)
        # The points of the last (state, Y): normalise() asks for the same grid for every
        # mode of a solve, and inverting the Y <-> s map costs far more than the evaluation.
        cached = getattr(self, "_points", None)
        if cached is not None and cached[0] is state and np.array_equal(cached[1], Y):
            pts, cells = cached[2], cached[3]
        else:
            s = state.map.s_of_Y(Y)
            pts = np.zeros((s.size, 3))
            pts[:, 0] = s
            cells = self.evaluator.order[self.evaluator.locate(s)].astype(np.int32)
            self._points = (state, Y.copy(), pts, cells)
        # dolfinx evaluates only non-mixed functions: collapse each field first.
        return {f: fn.sub(i).collapse().eval(pts, cells).ravel()
                for i, f in enumerate(self.fields)}


def _clean(omega: complex) -> complex:
    scale = max(abs(omega), 1e-3)
    if abs(omega.imag) < REAL_TOL * scale:
        return complex(omega.real, 0.0)
    return omega


def normalise(fn: fem.Function, problem: StabilityProblem):
    """Reproducible normalisation and phase: unit L2 norm over the layer (all fields, dY),
    and the solids fraction real and positive where its modulus is largest (the field of
    the patterns); if v' vanishes (e.g. pure shear modes), T' then U is used."""
    Y = np.linspace(0.0, 1.0, 8 * problem.cells * problem.degree + 1)
    vals = problem.fields_at(fn, Y)
    total = sum(np.abs(vals[f]) ** 2 for f in problem.fields)
    norm = math.sqrt(compat.trapezoid(total, Y))
    phase = 1.0
    for f in ("nu", "T", "U", "V", "W"):
        if f in vals and np.max(np.abs(vals[f])) > 1e-8 * max(norm, 1e-300):
            k = int(np.argmax(np.abs(vals[f])))
            phase = vals[f][k] / abs(vals[f][k])
            break
    if norm > 0:
        fn.x.array[:] /= norm * phase
