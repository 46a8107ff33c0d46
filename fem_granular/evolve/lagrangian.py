"""The 1D layer in the Lagrangian mass coordinate: discrete problem and its K_x = 0 modes.

forms.lagrangian holds the equations; here they are discretised on the base state's mesh
and spaces. Unknowns: V (Lagrange p, V = 0 at the plate), and the departures a1, theta1 of
logit(v / v_m) and log T* from the package's base state (a0, theta0, a fem.Function of
fem_granular.base.solver, kept fixed): v = v_m / (1 + exp(-(a0 + a1))), T* = exp(theta0 +
theta1). So every state has 0 < v < v_m and T* > 0, zero unknowns are *the* base state
(exactly representable: a0, theta0 are degree p, a1 adds degree p - 1), and the density
departure has one degree less than V, as in fem_granular.eigen.problem (no spurious modes).

Well balancing. The base state satisfies its momentum equation in the H1 sense
(forms.basestate), the time-dependent equations in the Galerkin sense: their residual at
the base state (`base_residual`) is of the order of the discretisation error in the
momentum rows and at round-off in the others. We subtract it, a fixed vector, from the
residual, so the discrete base state is an exact steady state; the Jacobian, hence the
linearisation and its eigenvalues, is unchanged. Its work on the motion enters the energy
budget as its own term ("balance work").

`modes` is the K_x = 0 moving-surface eigenproblem: A = -dR/dq and B = dR/dq_t
(ufl.derivative) at the base state, solved by the package's SLEPc solver (options prefix
MODES_PREFIX), each eigenvalue with the same half-cells error estimate as
fem_granular.eigen.spectrum.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc
from ufl.algorithms.apply_derivatives import apply_derivatives

from forms import lagrangian as lag_forms

from fem_granular.core import compat
from fem_granular.base import (BaseState, BaseStateSolver, quadrature_degree, solids_fraction,
                               temperature)
from fem_granular.eigen import GeneralisedEigenSolver
from fem_granular.core import InputError, SolverError
from fem_granular.core.meshes import PLATE
from fem_granular.core import Material, Resolution
from fem_granular.core.petsc_build import require_complex

FIELDS = ("V", "a", "theta")
CLOSE_PACKING = 1e-6         # 1 - v/v_m below this: the closures are out of range
DILUTE = 1e-12               # v below this: the continuum has no meaning
MODES_PREFIX = "fem_granular_lagrangian_"


class LagrangianProblem:
    """Compiled residual, Jacobian and linearisation of forms.lagrangian on one mesh."""

    def __init__(self, resolution: Resolution = Resolution(), material: Material = Material(),
                 comm=MPI.COMM_SELF):
        if not isinstance(resolution, Resolution):
            raise InputError(f"resolution must be a Resolution, got {resolution!r}")
        if resolution.degree < 2:
            raise InputError(f"the Lagrangian problem needs degree 2-6 (the density uses "
                             f"degree - 1), got {resolution.degree}")
        self.resolution, self.material = resolution, material
        degree = resolution.degree
        self.base_solver = BaseStateSolver(resolution, material, comm)
        imesh = self.base_solver.imesh
        msh = imesh.mesh
        self.imesh, self.mesh = imesh, msh
        P, Pv = compat.element(msh, degree), compat.element(msh, degree - 1)
        self.space = compat.functionspace(msh, compat.mixed_element([P, Pv, P]))
        self.evaluator = self.base_solver.evaluator

        def constant(x):
            return fem.Constant(msh, PETSc.ScalarType(x))

        self.Mt, self.Qt, self.h = constant(1.0), constant(1.0), constant(1.0)
        self.shift = constant(0.0)
        self.params = material.bundle(constant)
        p = self.params
        self.base_fn = fem.Function(self.base_solver.space, name="base")
        self.u = fem.Function(self.space, name="state")
        self.u_t = fem.Function(self.space, name="rate")
        a0, theta0 = ufl.split(self.base_fn)
        V, a1, th1 = ufl.split(self.u)
        V_t, a_t, th_t = ufl.split(self.u_t)
        var = ufl.variable(a0 + a1)
        v = solids_fraction(var, p.v_m)
        dv_da = ufl.replace(apply_derivatives(ufl.diff(v, var)), {var: a0 + a1})
        v = solids_fraction(a0 + a1, p.v_m)
        T = temperature(theta0 + th1)
        self.v, self.T, self.V = v, T, V
        C = 1 / self.h
        self.C = C
        dx, ds_plate, ds_top = imesh.measures(quadrature_degree(degree))
        self.dx, self.ds_plate, self.ds_top = dx, ds_plate, ds_top
        tests = ufl.TestFunctions(self.space)
        xi, zeta, w = tests
        R = lag_forms.residual((V, v, T), (V_t, dv_da * a_t, T * th_t), (xi, zeta, w),
                               self.Mt, self.Qt, C, p, dx, ds_plate, ds_top)
        trial = ufl.TrialFunction(self.space)
        dR_du = ufl.derivative(R, self.u, trial)
        dR_dut = ufl.derivative(R, self.u_t, trial)
        self.R_form = R
        self.F = fem.form(R)
        self.J = fem.form(dR_du + self.shift * dR_dut)
        self.A_lin = fem.form(-dR_du)     # assembled at u = u_t = 0: the linearisation
        self.B_lin = fem.form(dR_dut)
        plate = imesh.facet_tags.find(PLATE)
        self.plate_dofs = fem.locate_dofs_topological(self.space.sub(0), 0, plate)
        self.bcs = [fem.dirichletbc(PETSc.ScalarType(0), self.plate_dofs, self.space.sub(0))]
        self.offsets = self._field_dofs()
        self.balance = None          # base_residual, a numpy array
        self.state: BaseState | None = None
        self._scalars = self._scalar_forms(V, v, T, C, p)

    # ---- set-up ------------------------------------------------------------------------
    def _field_dofs(self):
        """Indices into the mixed vector of each field's dofs."""
        return [np.asarray(self.space.sub(i).collapse()[1], dtype=np.int64).ravel()
                for i in range(3)]

    def field_coordinates(self, i: int) -> np.ndarray:
        """Mass coordinates of field i's dofs, in the order of `offsets[i]`."""
        coords = self.space.sub(i).collapse()[0].tabulate_dof_coordinates()
        return np.asarray(coords)[:, 0].copy()

    def _scalar_forms(self, V, v, T, C, p):
        x = ufl.SpatialCoordinate(self.mesh)[0]
        Mt, Qt = self.Mt, self.Qt
        kin, th, pot = lag_forms.energies(V, v, T, x, Mt, C)
        one = ufl.as_ufl(1.0)
        inp, loss, diss, work = lag_forms.fluxes(V, v, v, T, v, T, Mt, Qt, C, p)
        dx, top, plate = self.dx, self.ds_top, self.ds_plate
        forms = {"E_kin": kin * dx, "E_th": th * dx, "E_pot": pot * dx,
                 "input": inp * one * plate, "wall_loss": loss * plate,
                 "dissipation": diss * dx, "surface_work": work * top,
                 "height": lag_forms.height_element(v, Mt, C) * dx,
                 "V_top": V * top, "v_top": v * top, "T_top": T * top,
                 "v_plate": v * plate, "T_plate": T * plate,
                 "norm2": (self._departure(0) ** 2 + self._departure(1) ** 2) * dx}
        from forms import coefficients as cf
        return {k: fem.form(cf.compilable(f)) for k, f in forms.items()}

    def _departure(self, i):
        return ufl.split(self.u)[1 + i]

    def set_base(self, state: BaseState):
        from fem_granular.eigen import bind_base

        bind_base(self, state, "Lagrangian problem")
        self.balance = None
        self.balance = self.base_residual()

    def base(self, Mt: float, Qt: float, material: Material | None = None) -> BaseState:
        state = self.base_solver.solve(Mt, Qt, material)
        self.set_base(state)
        return state

    # ---- assembly ------------------------------------------------------------------------
    def _load(self, x, xdot=None):
        self.u.x.array[:] = x
        self.u_t.x.array[:] = 0.0 if xdot is None else xdot

    def residual(self, x, xdot=None, balanced: bool = True) -> np.ndarray:
        """R(x, xdot) as a numpy array (Dirichlet rows: the value itself), the base
        state's residual subtracted when `balanced`."""
        import dolfinx.fem.petsc as fpetsc

        self._load(x, xdot)
        b = compat.create_vector(self.F)
        with b.localForm() as loc:
            loc.set(0.0)
        fpetsc.assemble_vector(b, self.F)
        out = b.array.copy()
        b.destroy()
        if balanced and self.balance is not None:
            out -= self.balance
        out[self.plate_dofs] = np.asarray(x)[self.plate_dofs]
        return out

    def base_residual(self) -> np.ndarray:
        """The residual at the base state (zero unknowns and rates), unbalanced."""
        zero = np.zeros(self.u.x.array.size, dtype=PETSc.ScalarType)
        return self.residual(zero, None, balanced=False)

    def jacobian(self, A, x, xdot, shift: float):
        """dR/dx + shift dR/dxdot into the PETSc matrix A (Dirichlet rows: identity)."""
        self._load(x, xdot)
        self.shift.value = shift
        compat.assemble_matrix(A, self.J, self.bcs, 1.0)
        return A

    def scalars(self, x) -> dict:
        """Integrals and boundary values of the module docstring's budget at state x."""
        self._load(x)
        out = {k: float(np.real(fem.assemble_scalar(f))) for k, f in self._scalars.items()}
        out["norm"] = math.sqrt(max(out.pop("norm2"), 0.0))
        out["balance_power"] = self.balance_power(x)
        return out

    def balance_power(self, x) -> float:
        """Power of the well-balancing vector (module docstring) in the units of Q_t: its
        momentum rows tested with V (times M_t C^(-1/2), the momentum rows' scale in the
        budget of forms.lagrangian) less its energy rows tested with w = 1."""
        bal = np.real(self.balance)
        V = np.real(np.asarray(x))[self.offsets[0]]
        scale = float(np.real(self.Mt.value)) / self.C_value ** 0.5
        return float(scale * bal[self.offsets[0]] @ V - np.sum(bal[self.offsets[2]]))

    @property
    def C_value(self) -> float:
        return 1.0 / float(np.real(self.h.value))

    # ---- profiles ------------------------------------------------------------------------
    def profiles(self, x, s):
        """(Y in units of the base height, V, v, T*) at mass coordinates s for state x."""
        self._load(x)
        pts = np.zeros((len(s), 3))
        pts[:, 0] = s
        ev = self.evaluator
        cells = ev.order[ev.locate(np.asarray(s))].astype(np.int32)
        V = np.real(self.u.sub(0).collapse().eval(pts, cells)).ravel()
        v_expr, T_expr = self._vt_expressions()
        v = np.real(v_expr.eval(pts, cells)).ravel()
        T = np.real(T_expr.eval(pts, cells)).ravel()
        Y = self.heights(x, s)
        return Y, V, v, T

    def _vt_expressions(self):
        """v and T* interpolated nowhere: evaluated from (a0 + a1, theta0 + theta1)."""
        a = self.base_fn.sub(0).collapse()
        th = self.base_fn.sub(1).collapse()
        a1 = self.u.sub(1).collapse()
        th1 = self.u.sub(2).collapse()
        vm = self.material.v_m
        return _Sum(a, a1, lambda z: solids_fraction(z, vm)), _Sum(th, th1, temperature)

    def density_of(self, x):
        """v(s) of state x as a vectorised callable (a copy: later loads do not change it)."""
        self._load(x)
        v_expr, _ = self._vt_expressions()
        ev = self.evaluator

        def v_of_s(q):
            q = np.asarray(q, dtype=float).ravel()
            pts = np.zeros((q.size, 3))
            pts[:, 0] = q
            cells = ev.order[ev.locate(q)].astype(np.int32)
            return np.real(v_expr.eval(pts, cells)).ravel()

        return v_of_s

    def heights(self, x, s):
        """Y(s) = C M_t int_0^s ds / v, in units of the base height, by cell-wise Gauss
        quadrature (fem_granular.base.profile)."""
        from fem_granular.base import MassCoordinateMap

        m = MassCoordinateMap(self.evaluator, self.density_of(x), float(np.real(self.Mt.value)))
        return m.y(np.asarray(s, dtype=float)) * self.C_value

    # ---- linearisation -------------------------------------------------------------------
    def modes(self, nev: int = 6, target: float = 1.0, vectors: bool = False):
        """K_x = 0 eigenpairs of the moving-surface problem on this mesh: [(Omega, residual,
        vector as numpy array or None)], largest real part first."""
        require_complex()
        if self.state is None:
            raise SolverError("no base state set")
        self._load(np.zeros(self.u.x.array.size))
        if not hasattr(self, "_eig"):
            self._eig = GeneralisedEigenSolver(self.A_lin, self.B_lin, self.bcs,
                                               prefix=MODES_PREFIX)
        out = []
        for omega, res, vec in self._eig.solve(nev, target, vectors):
            out.append((omega, res, None if vec is None else vec.array.copy()))
        return out


class _Sum:
    """f(g + g1) of two collapsed Functions on the same mesh, evaluated at points."""

    def __init__(self, g, g1, f):
        self.g, self.g1, self.f = g, g1, f

    def eval(self, pts, cells):
        return self.f(np.real(self.g.eval(pts, cells)) + np.real(self.g1.eval(pts, cells)))


@dataclasses.dataclass
class LeadingMode:
    omega: complex
    error_estimate: float
    vector: np.ndarray | None
    cells: int


def leading_mode(fine: LagrangianProblem, coarse: LagrangianProblem | None, nev: int = 6,
                 target: float = 1.0) -> LeadingMode:
    """The leading K_x = 0 moving-surface eigenvalue on `fine` (base state set), its error
    estimate from `coarse` (half the cells, base state set) as in fem_granular.eigen.spectrum,
    and its eigenvector (a numpy array in `fine`'s mixed space)."""
    for step in (1.0, 2.0, 4.0, 8.0, 16.0, None):
        # shift-and-invert finds the eigenvalues nearest the target: it must lie right of
        # the leading one (the policy of fem_granular.eigen.spectrum, step 1)
        vals = fine.modes(nev, target, vectors=True)
        omega, _, vec = vals[0]
        if omega.real <= target - 0.5:
            break
        if step is None:
            raise SolverError(f"the leading moving-surface eigenvalue {omega.real:g} stays "
                              f"within 0.5 of the shift-and-invert target {target:g}")
        target = omega.real + step
    est = math.nan
    if coarse is not None:
        cvals = np.array([w for w, _, _ in coarse.modes(nev + 4, target)])
        est = float(np.min(np.abs(cvals - omega))) / (2.0 ** fine.resolution.degree - 1.0)
    if abs(omega.imag) <= max(est if math.isfinite(est) else 0.0, 1e-7 * max(abs(omega), 1e-3)):
        omega = complex(omega.real, 0.0)
    return LeadingMode(omega=complex(omega), error_estimate=est, vector=vec,
                       cells=fine.resolution.cells)


def check_physical(problem: LagrangianProblem, x, t: float, s: np.ndarray, v: np.ndarray):
    gap = 1.0 - v / problem.material.v_m
    k = int(np.argmin(gap))
    if gap[k] < CLOSE_PACKING:
        raise SolverError(f"close packing at s = {s[k]:.4f}, t = {t:.6g}: 1 - v/v_m = "
                          f"{gap[k]:.1e}, where the closures are out of range")
    if float(v.min()) < DILUTE:
        j = int(np.argmin(v))
        raise SolverError(f"the bed dilutes to v = {v[j]:.1e} at s = {s[j]:.4f}, t = {t:.6g}")


class DensityProbe:
    """v at the density dofs (mass coordinates of the degree p - 1 nodes), for the close
    packing and dilution checks of every step: the base a0 there is evaluated once."""

    def __init__(self, problem: LagrangianProblem):
        self.dofs = problem.offsets[1]
        self.s = problem.field_coordinates(1)
        ev = problem.evaluator
        pts = np.zeros((self.s.size, 3))
        pts[:, 0] = self.s
        cells = ev.order[ev.locate(self.s)].astype(np.int32)
        self.a0 = np.real(problem.base_fn.sub(0).collapse().eval(pts, cells)).ravel()
        self.v_m = problem.material.v_m

    def __call__(self, x):
        a = self.a0 + np.real(np.asarray(x))[self.dofs]
        return self.s, self.v_m / (1 + np.exp(-np.clip(a, -700, 700)))
