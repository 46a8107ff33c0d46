r"""The free surface that moves: its amplitude eta, kinematics and the transferred top conditions.

forms.perturbation holds the top conditions (force balance (9), no shear, no flux (10)) at
the flat surface Y = 1. A free surface at Y = 1 + eta(X, Z, t) conserves mass: it moves with
the material, eta_t + U eta_X + W eta_Z = V, and the base state has no mean motion, so to
first order

    eta_t = V(1)                                                     (kinematics)

and every top condition holds at Y = 1 + eta. A condition F = 0 with base value F0(Y) then
reads, at Y = 1 to first order, F'(1) + eta dF0/dY(1) = 0: each condition gains eta times the
base-state gradient of what it balances,

* normal stress: F = sigma_YY - p_top(v), the gain eta d/dY [sigma0_YY - p_top(v0)]
  = eta (d sigma0_YY/dY - p_top'(v0) dv0/dY);
* heat flux: F = Phi_Y, the gain eta d Phi0_Y/dY;
* shear: t.sigma.n with the tilted normal n = (-eta_X, 1, -eta_Z) gains eta_X (sigma0_YY -
  sigma0_XX) = 0, because the base stress is isotropic, and Phi.n gains -eta_X Phi0_X = 0
  because Phi0 has no horizontal part: the tilt adds nothing at first order.

The gradients are not written by hand. Two ways give the same continuum values:

* "discrete": the frame's d/dY (J d/ds, UFL's chain rule) of the base-state stress and flux of
  forms.constitutive, evaluated at the surface. The flux's derivative is a second derivative
  of the discrete base state, which converges only at order p - 1 at the end point.
* "balance" (the default): the divergence of each base flux replaced by what it balances in
  the base state (the same residual, forms.perturbation at u = 0): d sigma0_YY/dY = -v0/C
  (the weight) and d Phi0_Y/dY = dissipation/C^2; p_top'(v0) dv0/dY stays the frame's d/dY of
  constitutive.top_pressure. Only first derivatives of the base state enter, so the
  eigenvalues keep the order of the flat-surface problem.

Either way an edit of the constitutive relations or of the top force balance reaches them.

In the weak residual R of forms.perturbation the top conditions are natural terms, R ∋
[sigma_YY xi_Y* - Phi_Y w*]_top with sigma_YY = p_top(v) and Phi_Y = 0 there; at the displaced
surface they become sigma_YY(1) = p_top(v(1)) - eta dF0/dY and Phi_Y(1) = -eta dPhi0_Y/dY,
so R gains `transfer_terms` (linear in eta). The kinematic condition is a scalar equation of
its own (eta is one number per Fourier mode); `kinematic_rate` is V(1) as a boundary form.
In the mass coordinate s the surface is s = 1 whatever eta is: only the terms change.
"""

import ufl

from . import constitutive as law


def _zero_gradient():
    return ufl.as_tensor([[0.0] * 3 for _ in range(3)])


def base_normal_stress(v0, T0, C, p):
    """sigma0_YY: the base state's normal stress (no motion: the pressure)."""
    return law.stress(v0, T0, _zero_gradient(), C, p)[1, 1]


def base_heat_flux(frame, v0, T0, p):
    """Phi0_Y: the base state's vertical flux group."""
    return law.heat_flux(v0, T0, frame.grad(v0, 0), frame.grad(T0, 0), p)[1]


GRADIENTS = ("balance", "discrete")


def normal_stress_gradient(frame, v0, T0, C, p, gradients="balance"):
    """d/dY [sigma0_YY - p_top(v0)] = d sigma0_YY/dY - p_top'(v0) dv0/dY: what the
    normal-stress condition gains per unit surface displacement."""
    top = frame.dY(law.top_pressure(v0, p))
    if gradients == "discrete":
        return frame.dY(base_normal_stress(v0, T0, C, p)) - top
    return -v0 / C - top          # momentum of the base state: d sigma0_YY/dY = -v0/C


def heat_flux_gradient(frame, v0, T0, C, p, gradients="balance"):
    """d Phi0_Y / dY: what the zero-flux condition gains per unit surface displacement."""
    if gradients == "discrete":
        return frame.dY(base_heat_flux(frame, v0, T0, p))
    return law.dissipation(v0, T0, p) / C**2      # energy of the base state


def transfer_terms(frame, p, C, v0, T0, eta, tests, gradients="balance"):
    """The first-order terms the top conditions gain at Y = 1 + eta, as they enter the
    residual R of forms.perturbation (to be added to it): -eta dF0/dY xi_Y* for the normal
    stress and +eta dPhi0_Y/dY w* for the flux (module docstring)."""
    if gradients not in GRADIENTS:
        raise ValueError(f"gradients must be one of {GRADIENTS}, got {gradients!r}")
    xi, _, w = tests
    return frame.top(
        -ufl.inner(eta * normal_stress_gradient(frame, v0, T0, C, p, gradients), xi[1])
        + ufl.inner(eta * heat_flux_gradient(frame, v0, T0, C, p, gradients), w))


def kinematic_rate(frame, u):
    """V(1): the rate eta_t of the surface amplitude (base U = 0), as a top form linear in
    the velocity u (3-vector) of the perturbation."""
    return frame.top(u[1])


def column_mass(frame, v1):
    """int_0^1 v' dY as a volume form: with v0(1) eta it is the perturbation of the mass
    above a unit of plate area, which a free surface conserves (at K = 0)."""
    return frame.volume(v1)


def horizontal_mass_flux(frame, v0, u):
    """int_0^1 v0 (dU/dX + dW/dZ) dY: the horizontal divergence of the column's mass flux
    (i K.int v0 u for a Fourier mode); the column balance is
    d/dt [int v' dY + v0(1) eta] + this = 0."""
    return frame.volume(v0 * (frame.dX(u[0]) + frame.dZ(u[2])))
