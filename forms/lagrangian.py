r"""The nonlinear, time-dependent 1D layer (K_x = 0) in the Lagrangian mass coordinate.

A material point is labelled by s, the fraction of the holdup below it, so the plate is
s = 0 and the free surface s = 1 *for all time*: the surface moves, mass is conserved by
construction, and the terms a displaced surface brings to the linear theory (kinematics
eta_t = V(1), the top conditions at the displaced surface) appear by themselves. Units are
those of forms.perturbation: velocity V in sqrt(gH), time in sqrt(H/g), T* in g d_p, stress
in rho_p g d_p, heights Y in H, with H the *base state's* height (a fixed scale, C = d_p/H).

The height of a point follows from the mass in a column, dY/ds = C M_t / v (base state:
forms.basestate, J = ds/dY), and its velocity is V = dY/dt at fixed s. With D/Dt = d/dt at
fixed s the balances of forms.perturbation (mass, vertical momentum, pseudo-thermal energy)
become

    d/dt (C M_t / v) = dV/ds                                   (height element moves with V)
    dV/dt + 1 = -(1/M_t) d sigma_YY/ds                         (per unit mass)
    (3/2) M_t C^(1/2) dT*/dt = d phi/ds - C^(-1/2) sigma_YY dV/ds - M_t f5 T*^(3/2) / v

with sigma_YY of constitutive.stress (dV/dY = (v / (C M_t)) dV/ds) and phi = C Phi_Y of
forms.basestate.energy_flux. Boundary conditions: V = 0 at the plate (Dirichlet, imposed by
the solver), the plate's energy flux phi(0) = constitutive.plate_energy_flux (no slip: no
horizontal motion at K_x = 0); at the surface sigma_YY(1) = constitutive.top_pressure(v(1))
and phi(1) = 0, both natural terms. Weak statement, tests (xi, zeta, w), xi(0) = 0:

    R = \int [d/dt(C M_t / v) - dV/ds] zeta ds
      + \int (dV/dt + 1) xi ds - (1/M_t) \int sigma_YY dxi/ds ds + (1/M_t) p_top(v) xi |_{s=1}
      + [the base-state energy form of forms.basestate]
      - \int [(3/2) M_t C^(1/2) dT*/dt + C^(-1/2) sigma_YY dV/ds] w ds.

At V = 0 and zero rates the energy rows are *exactly* the base-state energy form, and the
momentum rows the Galerkin statement of dP/ds = -M_t, P(1) = p_top, which the base state
satisfies in the H1 sense (forms.basestate): `base_momentum_rows` is what the two differ by.

Energy. Testing momentum with xi = V, energy with w = 1 and mass with zeta = 1 - s (in the
density space, of degree p - 1 >= 1) makes the discrete budget exact, term by term (`budget`):
d/dt (E_kin + E_th + E_pot) = Q_t - wall loss - dissipation - surface work, in the units of
Q_t, rho_p (g d_p)^(3/2), with energies per unit area in rho_p (g d_p)^(3/2) sqrt(H/g).
"""

import ufl
from ufl.algorithms.apply_derivatives import apply_derivatives

from . import basestate as base_forms
from . import coefficients as cf
from . import constitutive as law


def vertical_stress(v, T, dV_ds, Mt, C, p):
    """sigma_YY of constitutive.stress for the purely vertical motion V(Y)."""
    dV_dY = v / (C * Mt) * dV_ds
    zero = ufl.as_ufl(0.0) if isinstance(dV_dY, ufl.core.expr.Expr) else 0.0
    grad_u = ufl.as_matrix([[zero, zero, zero], [zero, dV_dY, zero], [zero, zero, zero]])
    return law.stress(v, T, grad_u, C, p)[1, 1]


def height_element(v, Mt, C):
    """dY/ds = C M_t / v: the height one unit of s occupies (in units of H)."""
    return C * Mt / v


def residual(state, rates, tests, Mt, Qt, C, p, dx, ds_plate, ds_top):
    """R(state, rates; tests) of the module docstring.

    state = (V, v, T) as UFL expressions of the solver's unknowns; rates = (V_t, v_t, T_t),
    their time derivatives at fixed s (chain rule already applied by the caller); tests =
    (xi, zeta, w). Mt, Qt, C: holdup, energy input, d_p/H of the base state; p: parameters.
    """
    V, v, T = state
    V_t, v_t, T_t = rates
    xi, zeta, w = tests
    V_s = V.dx(0)
    var = ufl.variable(v)
    # d/dt of the height element, by the chain rule through v (no derivative by hand).
    element_rate = ufl.diff(height_element(var, Mt, C), var) * v_t
    element_rate = ufl.replace(apply_derivatives(element_rate), {var: v})
    sigma = vertical_stress(v, T, V_s, Mt, C, p)
    mass = ufl.inner(element_rate - V_s, zeta) * dx
    momentum = (ufl.inner(V_t + 1.0, xi) * dx - ufl.inner(sigma / Mt, xi.dx(0)) * dx
                + ufl.inner(law.top_pressure(v, p) / Mt, xi) * ds_top)
    energy = _energy(v, T, w, Mt, Qt, p, dx, ds_plate)
    energy -= ufl.inner(1.5 * Mt * C**0.5 * T_t + C**-0.5 * sigma * V_s, w) * dx
    return cf.compilable(mass + momentum + energy)


def _energy(v, T, w, Mt, Qt, p, dx, ds_plate):
    """The energy rows of forms.basestate.residual, term for term (same expressions, same
    measures), so the base state makes them vanish to round-off."""
    phi = base_forms.energy_flux(v, T, v.dx(0), T.dx(0), Mt, p)
    return (-ufl.inner(phi, w.dx(0)) * dx
            - ufl.inner(base_forms.dissipation_density(v, T, Mt, p), w) * dx
            - ufl.inner(law.plate_energy_flux(v, T, Qt, p), w) * ds_plate)


def energies(V, v, T, s, Mt, C):
    """Integrands (in s) of kinetic, thermal and potential energy per unit area, in
    rho_p (g d_p)^(3/2) sqrt(H/g) (so their rates are in the units of Q_t). E_pot is
    M_t^2 C^(1/2) \\int (1 - s) / v ds = (M_t / C^(1/2)) \\int Y ds, the height of the
    centre of mass times the weight; numpy or UFL."""
    scale = Mt / C**0.5
    return (scale * 0.5 * V**2, scale * 1.5 * C * T, scale * (1.0 - s) * height_element(v, Mt, C))


def fluxes(V_top, v_top, v_plate, T_plate, v, T, Mt, Qt, C, p):
    """(input, wall loss, dissipation integrand, surface work) in the units of Q_t: the
    terms of dE/dt = input - wall loss - \\int dissipation ds - surface work, each the
    function the residual uses for that term, so a term added to forms/ appears here too.
    "Wall loss" is all the plate takes back (constitutive.plate_energy_loss: input plus
    plate_energy_flux, whatever terms that holds); the surface work is that of the top force
    balance, C^(-1/2) p_top(v(1)) V(1), the residual's top term tested with xi = V."""
    return (law.plate_energy_input(v_plate, T_plate, Qt, p),
            law.plate_energy_loss(v_plate, T_plate, Qt, p),
            base_forms.dissipation_density(v, T, Mt, p),
            C**-0.5 * law.top_pressure(v_top, p) * V_top)
