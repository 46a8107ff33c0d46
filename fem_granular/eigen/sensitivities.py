"""Exact derivatives of the leading eigenvalue with respect to K_x and the parameters.

With right and left eigenvectors q, a of A q = Omega B q (a^H A = Omega a^H B, from SLEPc's
two-sided solve), differentiating gives

    dOmega/dp = a^H (dA/dp - Omega dB/dp) q / (a^H B q).

* p = K_x: dA/dK = A_10 + 2 K A_20 + K_z A_11 from the K-independent terms of the
  StabilityProblem (dB/dK = 0).
* p in (M_t, Q_t and the Material fields the forms use, Material.form_fields: e_p, e_w,
  phi', alpha, v_m in the paper's model): A and B depend on p directly (ufl.diff of
  their forms with respect to the fem.Constant), through the base state u0 = (logit v/v_m,
  log T*) and through the bed height h = H/d_p (a Constant of the eigenproblem set from
  the base state):

    dA/dp = dA/dp|explicit + (dA/du0)[du0/dp] + dA/dh dh/dp,

  with du0/dp from the base-state tangent J du0/dp = -dF/dp (F the residual of
  forms.basestate, J = dF/du0, both by ufl), and dh/dp from h = M_t int_0^1 ds / v:
  dh/dp = M_t int -(dv/dp) / v^2 ds + [p = M_t] int ds / v (the same 12-point Gauss rule
  as fem_granular.base.profile, so it is the derivative of the h the eigenproblem uses).

All these forms are compiled once per StabilityProblem (seeded by Constants: one form for
dA, one for dB, one for dF, whatever the parameter) and kept with it.
"""

from __future__ import annotations

import weakref

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc
from ufl.algorithms.apply_algebra_lowering import apply_algebra_lowering
from ufl.algorithms.apply_derivatives import apply_derivatives
from ufl.algorithms.map_integrands import map_integrands

from forms import coefficients as cf

from fem_granular.core import compat
from fem_granular.base import residual_form
from fem_granular.core import OPERATING_POINT, InputError, Material, SolverError
from fem_granular.base import GAUSS_POINTS
from fem_granular.eigen.operators import constant_derivative
from fem_granular.eigen.problem import DEFAULT_TARGET, StabilityProblem
from fem_granular.eigen.spectrum import Spectrum

# JSON / CLI name -> Material field, for every field the forms use (Material.form_fields:
# today ep, ew, phi, alpha, vm; a new field of Material appears here by itself); K, Mt, Qt
# are the wavenumber and the operating point.
MATERIAL_FIELDS = Material.form_fields()
PARAMS = (*OPERATING_POINT, *MATERIAL_FIELDS)

_FORMS: "weakref.WeakKeyDictionary[StabilityProblem, SensitivityForms]" = weakref.WeakKeyDictionary()


def _derivative(form, what, direction=None):
    """d form / d what: a fem.Constant (ufl.diff) or, in `direction`, a Function."""
    if direction is None:
        return constant_derivative(form, what)
    return apply_derivatives(apply_algebra_lowering(ufl.derivative(form, what, direction)))


def _seeded(form, constants, seeds, base_fn=None, direction=None):
    """sum_c seed_c d form/d c (+ (d form/d base)[direction]): the directional derivative
    d/dt form(c + t seed_c, base + t direction) at t = 0, so one pass of ufl's
    differentiation serves every parameter (instead of a pass and a form per parameter,
    summed: slower to derive and a larger kernel to assemble). The seeds and the direction
    hold real values (the operating point's parameters and the base state are real), so
    conj(c) differentiates as c does. None where the form depends on none of them."""
    t = ufl.variable(ufl.Constant(form.ufl_domain()))
    mapping = {c: c + t * seeds[name] for name, c in constants.items()}
    if base_fn is not None:
        mapping[base_fn] = base_fn + t * direction
    d = apply_derivatives(apply_algebra_lowering(
        map_integrands(lambda e: ufl.diff(e, t), ufl.replace(form, mapping))))
    d = ufl.replace(d, {t: ufl.zero()})   # t = 0 (and the terms it multiplies dropped)
    return None if d.empty() else cf.compilable(d)


class SensitivityForms:
    """The compiled derivative forms of one StabilityProblem (see the module docstring)."""

    def __init__(self, problem: StabilityProblem):
        self.problem = P = problem
        msh = P.space.mesh
        p = P.params

        def constant(x=0.0):
            return fem.Constant(msh, PETSc.ScalarType(x))

        self.constants = {"Mt": P.Mt, "Qt": P.Qt,
                          **{k: getattr(p, f) for k, f in MATERIAL_FIELDS.items()}}
        self.seeds = {k: constant() for k in (*self.constants, "h")}
        space = P.base_solver.space
        self.du0 = fem.Function(space)
        with_h = dict(self.constants, h=P.h)
        dA = _seeded(P.A_form, with_h, self.seeds, P.base_fn, self.du0)
        dB = _seeded(P.B_form, with_h, self.seeds, P.base_fn, self.du0)
        self.dA = fem.form(dA) if dA is not None else None
        self.dB = fem.form(dB) if dB is not None else None
        self.dA_mat = compat.create_matrix(P.a)
        self.dB_mat = compat.create_matrix(P.b)
        # The base-state residual of fem_granular.base.solver, on the eigenproblem's copy of
        # the base state and its Constants (set_base gives them the state's values).
        F = residual_form(P.base_fn, P.Mt, P.Qt, p, P.base_solver.imesh, P.degree)
        self.F = fem.form(F)
        self.J = fem.form(cf.compilable(_derivative(F, P.base_fn, ufl.TrialFunction(space))))
        self.dF = fem.form(_seeded(F, self.constants, self.seeds))
        self.J_mat = compat.create_matrix(self.J)
        import dolfinx.fem.petsc as fpetsc

        self._fpetsc = fpetsc
        self.dF_vec = compat.create_vector(self.dF)
        self.ksp = PETSc.KSP().create(msh.comm)
        self.ksp.setType("preonly")
        self.ksp.getPC().setType("lu")
        # h = M_t int ds / v by 12-point Gauss (profile.MassCoordinateMap) and its derivative
        gauss = ufl.dx(domain=msh, metadata={"quadrature_degree": 2 * GAUSS_POINTS - 1})
        h_form = cf.compilable(P.Mt / P.v0 * gauss)
        self.h = fem.form(h_form)
        self.dh = fem.form(_seeded(h_form, self.constants, self.seeds, P.base_fn, self.du0))

    def base_residual(self) -> np.ndarray:
        vec = compat.create_vector(self.F)
        with vec.localForm() as local:
            local.set(0.0)
        self._fpetsc.assemble_vector(vec, self.F)
        return vec.array.copy()

    def set_direction(self, name: str):
        """Seeds for parameter `name`: du0/dp from the base-state tangent and dh/dp."""
        for key, seed in self.seeds.items():
            seed.value = 0.0
        self.seeds[name].value = 1.0
        compat.assemble_matrix(self.J_mat, self.J, [], 1.0)
        with self.dF_vec.localForm() as local:
            local.set(0.0)
        self._fpetsc.assemble_vector(self.dF_vec, self.dF)
        self.dF_vec.scale(-1.0)
        x = self.dF_vec.duplicate()
        self.ksp.setOperators(self.J_mat)
        self.ksp.solve(self.dF_vec, x)
        self.du0.x.array[:] = x.array
        dh = complex(fem.assemble_scalar(self.dh))
        self.seeds["h"].value = dh
        return dh

    def matrices(self):
        """(dA/dp, dB/dp) in the current direction (Dirichlet diagonal 0)."""
        bcs = self.problem.bcs
        out = []
        for form, M in ((self.dA, self.dA_mat), (self.dB, self.dB_mat)):
            if form is None:
                M = None
            else:
                compat.assemble_matrix(M, form, bcs, 0.0)
            out.append(M)
        return out


def forms_of(problem: StabilityProblem) -> SensitivityForms:
    if problem not in _FORMS:
        _FORMS[problem] = SensitivityForms(problem)
    return _FORMS[problem]


def _explicit_part(sf, name, a, q, omega) -> complex:
    """a^H (dA/dp - Omega dB/dp) q for the parameter `name` (SensitivityForms `sf`)."""
    sf.set_direction(name)
    dA, dB = sf.matrices()
    value = _bilinear(dA, a, q) if dA is not None else 0j
    if dB is not None:
        value -= omega * _bilinear(dB, a, q)
    return value


def _bilinear(M, a, q) -> complex:
    """a^H M q."""
    y = M.createVecLeft()
    M.mult(q, y)
    return complex(y.dot(a))     # VecDot(x, y) = y^H x


def _leading_mode(spectrum_or_problem, K, Kz, nev, target):
    if isinstance(spectrum_or_problem, Spectrum):
        # The package's leading-eigenvalue policy picks the eigenvalue, its target and the
        # mesh it is resolved on; the two-sided solve is repeated there at that target.
        spectrum = spectrum_or_problem
        lead = spectrum.leading(K, Kz, nev=nev, target=target)
        while spectrum.cells != lead.cells:
            spectrum = spectrum.refined()
        modes = spectrum.fine.solve(K, Kz, nev=nev, target=lead.target, left=True)
        return min(modes, key=lambda m: abs(m.omega - lead.omega))
    if isinstance(spectrum_or_problem, StabilityProblem):
        return spectrum_or_problem.solve(K, Kz, nev=nev, target=target, left=True)[0]
    raise InputError(f"sensitivity needs a Spectrum or a StabilityProblem, got {spectrum_or_problem!r}")


def sensitivity(spectrum_or_problem, K: float, params=PARAMS, Kz: float = 0.0, nev: int = 6,
                target: float = DEFAULT_TARGET, mode=None) -> dict:
    """{name: dOmega/dp} of the leading eigenvalue at (K, Kz) for the names in `params`
    (of PARAMS). A Spectrum gives its leading eigenvalue (Spectrum.leading, on the mesh
    it is resolved on); a StabilityProblem, the eigenvalue of largest real part of one
    solve. `mode`: a Mode with left eigenvector to differentiate instead."""
    unknown = [p for p in params if p not in PARAMS]
    if unknown:
        raise InputError(f"unknown sensitivity parameters {unknown}; known: {PARAMS}")
    if mode is None:
        mode = _leading_mode(spectrum_or_problem, K, Kz, nev, target)
    if mode.left is None or mode.vector is None:
        raise SolverError("the sensitivity needs the mode's right and left eigenvectors")
    P = mode.problem
    if getattr(P, "moving", None) is not None:     # eta borders the matrices
        return surface_sensitivity(mode, K, Kz, params)
    P.K.value, P.Kz.value = K, Kz
    P.eig.assemble()                 # A(K), B of this base state (cached when unchanged)
    q = P.eig.A.createVecRight()
    a = q.duplicate()
    q.array[:] = mode.vector.x.array
    a.array[:] = mode.left.x.array
    norm = _bilinear(P.eig.B, a, q)
    omega = _bilinear(P.eig.A, a, q) / norm      # Rayleigh quotient: the exact discrete pair
    out = {}
    for name in params:
        if name == "K":
            if P.polynomial is not None:
                dA = P.polynomial.combine(P.eig.A.duplicate(), derivative=0)
            else:
                sf = forms_of(P)
                dA = sf.dA_mat
                form = fem.form(cf.compilable(constant_derivative(P.A_form, P.K)))
                compat.assemble_matrix(dA, form, P.bcs, 0.0)
            out[name] = _bilinear(dA, a, q) / norm
            continue
        sf = forms_of(P)
        out[name] = _explicit_part(sf, name, a, q, omega) / norm
    return out


# ---- the moving surface: the same formula on the bordered matrices ---------------------------
_SURFACE_FORMS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _vector(form) -> np.ndarray:
    return np.array(fem.assemble_vector(form).array, dtype=complex)

def _derivative_forms(S, sf):
    """d c/dp, d m/dp, d v0(1)/dp in the direction seeded in `sf` (SensitivityForms)."""
    if S not in _SURFACE_FORMS:
        P = S.problem
        with_h = dict(sf.constants, h=P.h)
        _SURFACE_FORMS[S] = [None if f is None else fem.form(f) for f in
                             (_seeded(u, with_h, sf.seeds, P.base_fn, sf.du0)
                              for u in (S.c_ufl, S.m_ufl, S.v0_ufl))]
    return _SURFACE_FORMS[S]


def surface_sensitivity(mode, K: float, Kz: float, params) -> dict:
    """dOmega/dp of a moving-surface eigenpair (fem_granular.eigen.sensitivities's formula on the
    bordered matrices): a_ext^H (dA_ext/dp - Omega dB_ext/dp) q_ext / a_ext^H B_ext q_ext,
    with dA_ext/dp = [[dA/dp, dc/dp], [dm/dp^T, dv0(1)/dp]] at K = 0 (the mass row) and
    [[dA/dp, dc/dp], [0, 0]] otherwise (V(1) does not depend on p); K: dc/dK = 0."""
    P = mode.problem
    S = P.moving
    P.K.value, P.Kz.value = K, Kz
    P.eig.assemble()
    A_ext, B_ext = S.extend(P.eig.A, P.eig.B)
    n = mode.vector.x.array.size
    q, a = A_ext.createVecRight(), A_ext.createVecRight()
    q.array[:n], q.array[n] = mode.vector.x.array, mode.eta
    a.array[:n], a.array[n] = mode.left.x.array, mode.left_eta
    norm = _bilinear(B_ext, a, q)
    omega = _bilinear(A_ext, a, q) / norm
    qn, an = P.eig.A.createVecRight(), P.eig.A.createVecRight()
    qn.array[:], an.array[:] = q.array[:n], a.array[:n]
    eta, a_eta = complex(mode.eta), complex(mode.left_eta)
    out = {}
    for name in params:
        if name == "K":
            if P.polynomial is None:
                raise SolverError("dOmega/dK of the moving surface needs the polynomial operator")
            dA = P.polynomial.combine(P.eig.A.duplicate(), derivative=0)
            out[name] = _bilinear(dA, an, qn) / norm
            continue
        sf = forms_of(P)
        value = _explicit_part(sf, name, an, qn, omega)
        dc, dm, dv0 = _derivative_forms(S, sf)
        if dc is not None and S.transfer:
            vec = _vector(dc)[:n]
            vec[S.bc_dofs] = 0.0
            value += np.vdot(an.array, vec) * eta
        if S.at_rest():
            if dm is not None:
                vec = _vector(dm)[:n]
                vec[S.bc_dofs] = 0.0
                value += np.conj(a_eta) * (vec @ qn.array)
            if dv0 is not None:
                value += np.conj(a_eta) * complex(fem.assemble_scalar(dv0)) * eta
        out[name] = value / norm
    return out
