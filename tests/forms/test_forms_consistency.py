"""Consistency of the physics in `forms`: derivatives, the two weak statements, other closures.

(a) coefficients.derivative on numpy input (complex step) agrees with ufl.diff and with
    central differences for every coefficient function;
(b) the time-dependent residual (forms.perturbation.nonlinear_residual), which the
    eigenproblem linearises, vanishes at the base state computed from the mass-coordinate
    form (forms.basestate.residual);
(c) a researcher's closure with a fem.Constant in an exponent (Lun & Savage's g0) compiles
    quickly and gives the same base state as solve_bvp, and both linearisations agree.
"""

import math
from types import SimpleNamespace

import numpy as np
import importlib

import pytest
import ufl
from ufl.algorithms.apply_algebra_lowering import apply_algebra_lowering
from ufl.algorithms.apply_derivatives import apply_derivatives
from ufl.constantvalue import ScalarValue, Zero
from ufl.corealg.traversal import unique_pre_traversal

from fem_granular.core import Material, compat

from forms import basestate as base_forms
from forms import coefficients as cf
from forms import perturbation as pert_forms

pytestmark = pytest.mark.consistency

# every Material field (a field added to Material reaches these too), as float parameters
DEFAULT = Material().bundle(float)
OTHER = Material(e_p=0.8, e_w=0.7, phi=0.3, alpha=1.2, v_m=0.6).bundle(float)
FUNCTIONS = [cf.g0, cf.f1, cf.f2, cf.f3, cf.f4, cf.f5, cf.f6, cf.f9,
             cf.wall_loss_group, cf.slip_friction_group, cf.top_pressure]


def lun_savage_g0(v, p):
    """Lun & Savage (1986): (1 - v/v_m)^(-2.5 v_m); p.v_m is a fem.Constant in the solvers."""
    return (1 - v / p.v_m) ** (-2.5 * p.v_m)


def _load_bvp():
    
    return importlib.import_module("benchmarks.bvp_reference")


# ---- (a) derivatives ------------------------------------------------------------------------

def _mesh():
    from dolfinx import mesh as dmesh
    from mpi4py import MPI

    return dmesh.create_interval(MPI.COMM_SELF, 2, [0.0, 1.0])


def _domain():
    return _mesh().ufl_domain()


def _ufl_derivative_at(f, v_values, p):
    """d f / dv by ufl.diff, evaluated pointwise by UFL itself (no compiler): v is the
    coordinate of an abstract 1D mesh, evaluated at x = v."""
    x = ufl.SpatialCoordinate(_domain())[0]
    expr = apply_derivatives(apply_algebra_lowering(cf.derivative(f, x, p)))
    return np.array([float(expr((v,))) for v in v_values])


@pytest.mark.parametrize("p", [DEFAULT, OTHER], ids=["table1", "other"])
@pytest.mark.parametrize("f", FUNCTIONS + [lun_savage_g0], ids=lambda f: f.__name__)
def test_numpy_derivative_matches_ufl_and_differences(f, p):
    v = np.array([0.01, 0.1, 0.3, 0.5, 0.95 * p.v_m])
    d = cf.derivative(f, v, p)
    assert d.dtype == float
    np.testing.assert_allclose(d, _ufl_derivative_at(f, v, p), rtol=1e-12)
    h = 1e-6 * v
    fd = (f(v + h, p) - f(v - h, p)) / (2 * h)
    np.testing.assert_allclose(d, fd, rtol=1e-7)


def test_second_derivative_nests():
    # derivative of f4, which differentiates v^2 g0 itself: complex step over dual numbers.
    v = np.array([0.05, 0.3, 0.6])
    d = cf.derivative(cf.f4, v, DEFAULT)
    np.testing.assert_allclose(d, _ufl_derivative_at(cf.f4, v, DEFAULT), rtol=1e-12)


# ---- (b) the nonlinear residual at the base state ---------------------------------------------

POINTS = [(3.0, 19.83), (4.75, 51.31), (2.5, 60.0), (5.0, 27.7)]
MATERIALS = [{}, {"e_p": 0.8, "e_w": 0.7, "phi": 0.3, "v_m": 0.6}]


def _residual_at_base(problem):
    """The assembled R(base, q = 0, q_t = 0; tests) of forms.perturbation on `problem`'s
    mesh, space, constants and base function (K = 0), and the same vector for two of its
    terms alone, as the scale each equation's residual is measured against: the weight
    v/C e_Y (balanced by the stress divergence) and the dissipation (balanced by the flux
    divergence)."""
    from dolfinx import fem
    from dolfinx.fem.petsc import assemble_vector

    from fem_granular.base import quadrature_degree, solids_fraction, temperature
    from forms import constitutive as law
    from forms.frames import FourierFrame

    pr = problem
    p, C = pr.params, 1 / pr.h
    a0, theta0 = ufl.split(pr.base_fn)
    v0, T0 = solids_fraction(a0, p.v_m), temperature(theta0)
    dx, ds_plate, ds_top = pr.base_solver.imesh.measures(quadrature_degree(pr.degree))
    frame = FourierFrame(pr.K, pr.Kz, J=pr.h * v0 / pr.Mt, dx=dx, ds_plate=ds_plate, ds_top=ds_top)
    test = ufl.TestFunction(pr.space)
    tests = pr.split(test)
    q, q_t = fem.Function(pr.space), fem.Function(pr.space)   # zero perturbation and rates
    u, v1, T1 = pr.split(q)
    R = pert_forms.nonlinear_residual(frame, p, C, pr.Qt, (u, v0, v1, T0, T1), pr.split(q_t), tests)
    xi, _, w = tests
    weight = frame.volume(ufl.inner(v0 / C, xi[1]))
    dissipation = frame.volume(ufl.inner(law.dissipation(v0, T0, p) / C**2, w))

    def vector(form):
        vec = assemble_vector(fem.form(form))
        vec.assemble()
        return vec.array.copy()

    return vector(R), vector(weight), vector(dissipation)


@pytest.fixture(scope="module")
def residual_problems():
    from fem_granular.core import Resolution
    from fem_granular.eigen import StabilityProblem

    return {cells: StabilityProblem(Resolution(cells, 3)) for cells in (12, 24)}


def _rows(problem, name, exclude_plate=False):
    dofs = np.sort(problem.space.sub(problem.fields.index(name)).collapse()[1])
    if exclude_plate:
        plate = problem.bcs[0].dof_indices()[0]
        dofs = np.setdiff1d(dofs, plate)
    return dofs


def _top_row(problem, name):
    from dolfinx import fem

    from fem_granular.core.meshes import TOP

    facets = problem.base_solver.imesh.facet_tags.find(TOP)
    return fem.locate_dofs_topological(problem.space.sub(problem.fields.index(name)), 0, facets)


@pytest.mark.slow
@pytest.mark.parametrize("changes", MATERIALS, ids=["table1", "other"])
@pytest.mark.parametrize("Mt, Qt", POINTS)
def test_nonlinear_residual_vanishes_at_base_state(residual_problems, Mt, Qt, changes):
    from fem_granular.core import Material

    material = Material(**changes)
    sizes = {}
    for cells, pr in residual_problems.items():
        pr.base(Mt, Qt, material)
        pr.K.value = 0.0
        R, weight, diss = _residual_at_base(pr)
        energy = _rows(pr, "T")
        # Energy: the same Galerkin statement in two coordinates (dY = ds / J, Phi = phi / C):
        # zero to the Newton tolerance of the base solve.
        assert np.max(np.abs(R[energy])) < 1e-9 * np.max(np.abs(diss[energy]))
        # No motion, no X dependence: continuity and U rows vanish identically.
        for name in ("nu", "U"):
            assert np.max(np.abs(R[_rows(pr, name)])) == 0.0
        # Vertical momentum: the base state imposes dP/ds + M_t = 0 in the H1 sense
        # (orthogonal to the derivatives of the test space, plus P(1) = top pressure), the
        # residual tests it with the Lagrange functions themselves. The two agree only to
        # the discretisation error, which falls with h like h^p (the error of the L2
        # projection of dP/ds + M_t onto degree p - 1 against degree p). The difference is
        # not a boundary term: the top row (free-surface force balance) is zero to the
        # Newton tolerance. The V row at the plate is the Dirichlet row (the plate carries
        # the layer's weight).
        V = _rows(pr, "V", exclude_plate=True)
        scale = np.max(np.abs(weight[V]))
        assert np.max(np.abs(R[_top_row(pr, "V")])) < 1e-8 * scale
        sizes[cells] = np.max(np.abs(R[V])) / scale
    assert sizes[24] < 2e-3
    assert sizes[24] < sizes[12] / 4


# ---- (c) a closure with a Constant exponent --------------------------------------------------

def _powers_with_symbolic_exponents(form):
    out = []
    for integral in form.integrals():
        for node in unique_pre_traversal(integral.integrand()):
            if isinstance(node, ufl.classes.Power):
                exponent = node.ufl_operands[1]
                if not isinstance(exponent, (ScalarValue, Zero)):
                    out.append(node)
    return out


def test_constant_exponents_leave_the_compiled_forms(monkeypatch):
    # UFL's complex-mode comparison check evaluates every exponent with float(); on an
    # exponent holding a Constant that recursion practically never ends
    # (coefficients.compilable). No such power may reach the compiler, also not after
    # differentiation (the Newton Jacobian, the automatic linearisation).
    monkeypatch.setattr(cf, "g0", lun_savage_g0)
    from dolfinx import fem

    msh = _mesh()
    V = compat.functionspace(msh, compat.element(msh, 3, shape=(2,)))
    u = fem.Function(V)
    a, theta = ufl.split(u)
    z, w = ufl.TestFunctions(V)
    p = SimpleNamespace(**{k: fem.Constant(msh, 1.0) for k in vars(DEFAULT)})
    Mt, Qt = fem.Constant(msh, 1.0), fem.Constant(msh, 1.0)
    v = p.v_m / (1 + ufl.exp(-a))
    dx, ds = ufl.dx(metadata={"quadrature_degree": 11}), ufl.ds(metadata={"quadrature_degree": 11})
    F = base_forms.residual(v, ufl.exp(theta), z, w, Mt, Qt, p, dx, ds(1), ds(2))
    J = ufl.derivative(F, u)
    for form in (F, J):
        assert _powers_with_symbolic_exponents(apply_derivatives(apply_algebra_lowering(form))) == []


def test_lun_savage_closure_base_state_and_eigenvalues(monkeypatch):
    from fem_granular.base import BaseStateSolver
    from fem_granular.core import Material, Resolution
    from fem_granular.eigen import StabilityProblem

    monkeypatch.setattr(cf, "g0", lun_savage_g0)
    bvp = _load_bvp()
    material = Material()
    Mt, Qt = 3.0, 19.83
    fem_state = BaseStateSolver(Resolution(48, 3), material).solve(Mt, Qt)
    seed = bvp.seed_from(BaseStateSolver(Resolution(10, 1), material).solve(Mt, Qt))
    ref = bvp.solve(Mt, Qt, material, seed, tol=1e-8)
    assert fem_state.H_over_dp == pytest.approx(ref.H_over_dp, rel=1e-7)
    # The closure really changed: table 1's g0 gives a visibly different height.
    assert not math.isclose(fem_state.H_over_dp, 8.6144, rel_tol=1e-2)
    leading = {}
    for lin in ("automatic", "appendix"):
        pr = StabilityProblem(Resolution(24, 3), material, linearisation=lin)
        pr.base(Mt, Qt)
        leading[lin] = pr.solve(0.5, nev=3)[0].omega
    assert leading["automatic"] == pytest.approx(leading["appendix"], rel=1e-9, abs=1e-10)
