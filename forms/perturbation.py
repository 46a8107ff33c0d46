r"""The time-dependent equations (1)-(10) as a weak residual, and their linearisation.

Unknowns: velocity u = (U, V, W) in units of sqrt(gH) (zero in the base state), solids
fraction v = v0 + v', temperature T* = T0 + T'; time in sqrt(H/g); C = d_p / H. In these
units (paper eq 11 and MODEL.md) the balances of mass, momentum and pseudo-thermal energy are

    dv/dt + div(v u) = 0,
    (v/C) (du/dt + (grad u) u + e_Y) = -div sigma,
    (3/2) (v/C^(3/2)) (dT/dt + u.grad T) = div Phi - C^(-3/2) sigma : grad u - f5 T^(3/2) / C^2,

with sigma, Phi from forms.constitutive. Boundary conditions, all but one natural:

* plate (Y = 0): V = 0 (Dirichlet, imposed by the solver); partial slip (7),
  t.sigma.n = -k u_t, giving the boundary term k (U xi_X + W xi_Z); energy flux (8),
  Phi_Y = (wall loss - Q_t - slip heating) / C (constitutive.plate_energy_flux);
* free surface, held flat at Y = 1: force balance sigma_YY = (pi/6)(v/v_m)^(2/3) (9), no
  shear (A9) and no flux (10): only the first leaves a boundary term.

Integrating by parts once gives, for test functions (xi, zeta, w),

    R = \int [v_t + v div u + u.grad v] zeta*
      + \int (v/C)(u_t + (grad u) u + e_Y).xi* - sigma : grad xi*
      + \int [(3/2)(v/C^(3/2))(T_t + u.grad T) + C^(-3/2) sigma:grad u + f5 T^(3/2)/C^2] w*
      + \int Phi . grad w*
      + [(pi/6)(v/v_m)^(2/3) xi_Y*]_top + [k (U xi_X* + W xi_Z*) + (loss - Q_t - slip)/C w*]_plate.

`nonlinear_residual` is this R; `linear_operator` and `mass_operator` are its linearisation
about the base state written out by hand (appendix A of the paper, (A1)-(A10), in this
divergence form). The solver can use either; tests check that the hand-written operator
equals ufl.derivative of the residual to round-off, so a researcher who edits the
constitutive relations or the residual gets the linear operator without hand work.

Eigenproblem: with perturbations proportional to exp(Omega t), B q_t + L q = 0 becomes
A q = Omega B q with A = -L.
"""

import ufl

from . import coefficients as cf
from . import constitutive as law

E_Y = ufl.as_vector([0.0, 1.0, 0.0])


def _grad_vector(frame, u):
    """Rows: components of u; columns: d/dX, d/dY, d/dZ (u is a perturbation)."""
    return ufl.as_tensor([frame.grad(0, u[i]) for i in range(3)])


def _contract(a, b):
    """a : b without complex conjugation (a physical product of two real fields)."""
    return ufl.tr(ufl.dot(a, ufl.transpose(b)))


def nonlinear_residual(frame, p, C, Qt, state, rates, tests, top=law.DEFAULT_TOP):
    """R(state, rates; tests) of the module docstring.

    state = (u, v0, v1, T0, T1): perturbation velocity (3-vector), base and perturbation
    solids fraction, base and perturbation temperature; rates = (u_t, v_t, T_t); tests =
    (xi (3-vector), zeta, w). p: parameters (e_p, e_w, phi, alpha, v_m); C, Qt: scalars.
    """
    u, v0, v1, T0, T1 = state
    u_t, v_t, T_t = rates
    xi, zeta, w = tests
    v, T = v0 + v1, T0 + T1
    grad_u = _grad_vector(frame, u)
    grad_v, grad_T = frame.grad(v0, v1), frame.grad(T0, T1)
    grad_xi, grad_w = _grad_vector(frame, xi), frame.grad(0, w)
    sigma = law.stress(v, T, grad_u, C, p)
    Phi = law.heat_flux(v, T, grad_v, grad_T, p)

    continuity = frame.continuity(v, u, grad_u, grad_v, v_t, zeta)
    momentum = (ufl.inner(v / C * (u_t + ufl.dot(grad_u, u) + E_Y), xi)
                - ufl.inner(sigma, grad_xi))
    energy = (ufl.inner(1.5 * v / C**1.5 * (T_t + ufl.dot(u, grad_T))
                        + _contract(sigma, grad_u) / C**1.5
                        + law.dissipation(v, T, p) / C**2, w)
              + ufl.inner(Phi, grad_w))
    k = law.slip_friction(v, T, C, p)
    heating = law.slip_heating(v, T, u[0] ** 2 + u[2] ** 2, C, p)
    plate = (ufl.inner(k * u[0], xi[0]) + ufl.inner(k * u[2], xi[2])
             + ufl.inner(law.plate_energy_flux(v, T, Qt, p, heating) / C, w))
    surface = frame.top_traction(law.top_pressure(v, p, top), xi)
    return cf.compilable(frame.volume(continuity + momentum + energy) + frame.plate(plate)
                         + frame.top(surface))


def _dv(f, v0, p):
    """d f(v, p) / dv at v0 (coefficients.derivative: ufl.diff here)."""
    return cf.derivative(f, v0, p)


def linear_operator(frame, p, C, base, pert, tests, Qt=0.0, top=law.DEFAULT_TOP):
    """L(q'; tests): the linearised residual without its time derivatives, written out
    (appendix A in divergence form). base = (v0, T0); pert = (u, v1, T1). Qt reaches only
    the linearised plate energy condition, through constitutive.plate_energy_flux; the
    paper's input is the constant Q_t, whose linearisation is zero whatever Qt is passed
    (an input that depends on the state at the plate needs the operating point's Qt)."""
    v0, T0 = base
    u, v1, T1 = pert
    xi, zeta, w = tests
    f1, f2, f3, f4, f5, f9 = (f(v0, p) for f in (cf.f1, cf.f2, cf.f3, cf.f4, cf.f5, cf.f9))
    df1, df3, df4, df5 = (_dv(f, v0, p) for f in (cf.f1, cf.f3, cf.f4, cf.f5))
    grad_u = _grad_vector(frame, u)
    div_u = ufl.tr(grad_u)
    grad_v0, grad_T0 = frame.grad(v0, 0), frame.grad(T0, 0)
    grad_v1, grad_T1 = frame.grad(0, v1), frame.grad(0, T1)
    grad_xi, grad_w = _grad_vector(frame, xi), frame.grad(0, w)
    identity = ufl.Identity(3)
    sqrtC, sqrtT0 = C**0.5, T0**0.5

    # (A2), (A3): perturbation stress
    d_sigma = ((df1 * T0 * v1 + f1 * T1 - sqrtC * f9 * sqrtT0 * div_u) * identity
               - 2 * sqrtC * f2 * sqrtT0 * (ufl.sym(grad_u) - div_u / 3 * identity))
    # (A4): perturbation of the flux group
    d_Phi = (f3 * sqrtT0 * grad_T1 + f4 * T0**1.5 * grad_v1
             + (df3 * sqrtT0 * grad_T0 + df4 * T0**1.5 * grad_v0) * v1
             + (0.5 * f3 / sqrtT0 * grad_T0 + 1.5 * f4 * sqrtT0 * grad_v0) * T1)

    continuity = ufl.inner(v0 * div_u + ufl.dot(u, grad_v0), zeta)                    # (A1)
    momentum = ufl.inner(v1 / C * E_Y, xi) - ufl.inner(d_sigma, grad_xi)               # (A2-3)
    energy = (ufl.inner(1.5 * v0 / C**1.5 * ufl.dot(u, grad_T0)                        # (A4)
                        + f1 * T0 * div_u / C**1.5
                        + (df5 * T0**1.5 * v1 + 1.5 * f5 * sqrtT0 * T1) / C**2, w)
              + ufl.inner(d_Phi, grad_w))
    k0 = law.slip_friction(v0, T0, C, p)
    # (A7): the plate energy condition linearised in v' and T'; slip heating is quadratic
    # in the slip velocity and drops out.
    d_flux_dv = _dv(lambda v, p: law.plate_energy_flux(v, T0, Qt, p), v0, p)
    d_flux_dT = _dv(lambda T, p: law.plate_energy_flux(v0, T, Qt, p), T0, p)
    plate = (ufl.inner(k0 * u[0], xi[0]) + ufl.inner(k0 * u[2], xi[2])                # (A5)
             + ufl.inner((d_flux_dv * v1 + d_flux_dT * T1) / C, w))                    # (A7)
    top = ufl.inner(_dv(law.top_condition(top), v0, p) * v1, xi[1])                    # (A8)
    return cf.compilable(frame.volume(continuity + momentum + energy) + frame.plate(plate)
                         + frame.top(top))


def mass_operator(frame, C, base, rates, tests):
    """B(q_t; tests): the time-derivative terms of the linearised residual."""
    v0, _ = base
    u_t, v_t, T_t = rates
    xi, zeta, w = tests
    return cf.compilable(frame.volume(ufl.inner(v_t, zeta) + ufl.inner(v0 / C * u_t, xi)
                                      + ufl.inner(1.5 * v0 / C**1.5 * T_t, w)))

