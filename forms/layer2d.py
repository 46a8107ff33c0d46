r"""The nonlinear, time-dependent layer in (X, Y), periodic in X, with its free surface moving.

The layer lies between the plate Y = 0 and the free surface Y = h(X, t). Its equations are
those of forms.perturbation (mass, both momentum components, pseudo-thermal energy, with the
closures and boundary terms of forms.constitutive), written on a fixed reference mesh of
(X, s), s in [0, 1] the base state's mass coordinate, mapped to the layer by

    Y = h(X, t) Y0(s)                     (forms.frames.ALEFrame)

with Y0(s) the height of s in the base state, so h = 1 is the base state and the reference
mesh is the 1D mesh of the base state extended in X. The map moves only vertically, with the
surface: an arbitrary Lagrangian-Eulerian frame whose mesh velocity is w = (0, h_t Y0). Every
term of forms.perturbation.nonlinear_residual is carried to the moving layer by the frame
(gradients, volumes, the top's force balance along the tilted normal, mass in conservation
form); rates at a fixed reference point become physical rates by `ALEFrame.eulerian_rate`.

The surface height h(X, t) is one more unknown, a field on the reference mesh that the
equations make constant in s, with the kinematic condition at the surface:

    \int h_s psi_s dX ds + \int_{s=1} (h_t + U h_X - V) psi dX = 0    for every psi.

Testing with psi that vanish at s = 1 gives h_ss = 0 with h_s = 0 at the plate (natural):
h is constant in s; the surface's rows then hold the kinematic condition
h_t + U h_X = V. (A field of the 2D mesh, because dolfinx has no space on a boundary that
enters a mixed problem on every release this project supports.)

Boundary conditions: V = 0 at the plate (Dirichlet, imposed by the solver), its partial slip
and energy flux, the top's force balance, no shear and no flux: all as in
forms.perturbation, the plate's natural terms unchanged (the plate does not move), the top's
force balance through `top_traction`. Periodicity in X is imposed by the solver.
"""

import ufl

from . import constitutive as law
from . import perturbation as pert_forms
from .frames import ALEFrame


def frame(h, h_t, Y0, dY0_ds, dx, ds_plate, ds_top):
    """The ALE frame of the layer whose surface is at height h (forms.frames.ALEFrame)."""
    return ALEFrame(h, h_t, Y0, dY0_ds, dx, ds_plate, ds_top)


def _grad_vector(fr, u):
    return ufl.as_tensor([fr.grad(0, u[i]) for i in range(3)])


def residual(fr, p, C, Qt, state, rates, tests, top=law.DEFAULT_TOP):
    """R(state, rates; tests) of the layer on the reference mesh.

    fr: the ALEFrame (built from the same h and h_t as in `state` and `rates`);
    state = (u, v, T, h): velocity (3-vector, W = 0), solids fraction, temperature, surface
    height field; rates = (u_t, v_t, T_t, h_t) at a fixed reference point; tests = (xi,
    zeta, w, psi). p: parameters; C = d_p / H of the base state; Qt: energy input."""
    u, v, T, h = state
    u_t, v_t, T_t, h_t = rates
    xi, zeta, w, psi = tests
    physical = (fr.eulerian_rate(u_t, _grad_vector(fr, u)),
                fr.eulerian_rate(v_t, fr.grad(v, 0)),
                fr.eulerian_rate(T_t, fr.grad(T, 0)))
    R = pert_forms.nonlinear_residual(fr, p, C, Qt, (u, v, 0, T, 0), physical, (xi, zeta, w),
                                      top)
    if isinstance(psi, ufl.constantvalue.Zero):      # the surface's rows not asked for
        return R
    return R + surface_terms(fr, u, h, h_t, psi)


def surface_terms(fr, u, h, h_t, psi):
    """h constant in s (h_s tested against psi_s over the layer) and the kinematic condition
    h_t + U h_X (+ W h_Z) = V at the surface (module docstring), in the frame's reference
    derivatives (the mesh's, or Fourier phases: forms.harmonics)."""
    slope = u[0] * fr.ref_dX(h)
    h_Z = fr.ref_dZ(h)
    if not isinstance(h_Z, ufl.constantvalue.Zero):
        slope = slope + u[2] * h_Z
    return (ufl.inner(fr.ref_ds(h), fr.ref_ds(psi)) * fr.dx
            + ufl.inner(h_t + slope - u[1], psi) * fr.ds_top)


def mass(fr, v):
    """The layer's mass per unit plate area, as a reference-mesh form: int v dY over the
    period (divide by the period for the mean)."""
    return fr.volume(v)


def energies(fr, u, v, T, C):
    """Kinetic, thermal and potential energy of the layer as reference-mesh forms, in the
    units of forms.lagrangian's budget (per unit plate length once divided by the period):
    int [C^(-3/2) v (|u|^2 / 2 + Y) + (3/2) C^(-1/2) v T*] dX dY."""
    Y = fr.h * fr.Y0
    return (fr.volume(C**-1.5 * v * ufl.dot(u, u) / 2), fr.volume(1.5 * C**-0.5 * v * T),
            fr.volume(C**-1.5 * v * Y))


def power_tests(u, C):
    """The test functions (xi, zeta, w, psi) that turn the residual into the energy budget:
    momentum against C^(-1/2) u, energy against C (everything in the units of Q_t), mass and
    the surface height against nothing. With them, the residual's plate terms are all the
    plate takes from the layer (wall loss less input, slip friction less slip heating) and its
    top terms the work of the top's force balance, whatever terms forms.constitutive holds."""
    zero = ufl.zero()
    return (C**-0.5 * u, zero, C + zero, zero)


def dissipation(fr, v, T, p, C):
    """Collisional dissipation of the layer (a reference-mesh form), units of Q_t."""
    return fr.volume(law.dissipation(v, T, p) / C)


def plate_input(fr, v, T, Qt, p):
    """What the vibrated plate feeds in (constitutive.plate_energy_input), units of Q_t."""
    return law.plate_energy_input(v, T, Qt, p) * fr.ds_plate
