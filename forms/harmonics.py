r"""Fields of several wave vectors at once: the frames of the weakly nonlinear expansion.

The amplitude equations of a pattern need the residual's second and third derivatives in
directions that carry *different* wave vectors: the critical mode at k1, its conjugate at
-k1, a second mode at k2 (at angle theta), the harmonics they drive at 0, 2 k1, k1 +- k2.
forms.frames.FourierFrame has one wavenumber, d/dX -> i K. Here the horizontal coordinates
X, Z are UFL variables (`Phases`): a field of wave vector k is q(s) exp(i (k_x X + k_z Z))
(`Phases.wave`), d/dX is ufl.diff with respect to X, and each direction of ufl.derivative
brings its own phase. The forms are evaluated at X = Z = 0, where every phase is one: a
product of waves whose wave vectors add up to the test function's (which ufl.inner
conjugates) is the Galerkin projection of that product onto its harmonic, exactly as the
one-wavenumber frame does for a single mode. Which products are resonant is the caller's
business (the harmonic of each form is the sum of its directions' wave vectors).

Two frames, one per top:

* PhaseFrame: the flat lid (forms.perturbation's frame on the 1D mesh of s, d/dY = J d/ds);
* FourierALEFrame: the surface that moves, Y = h(X, Z, t) Y0(s) (forms.frames.ALEFrame with
  reference derivatives d/dX, d/dZ of the phases and d/ds of the mesh), so the residual of
  forms.layer2d, the one the (X, Y) layer integrates, is the residual expanded here.

`flat_residual` and `moving_residual` build the residual of either from waves; all is UFL.
"""

import ufl

from . import layer2d as layer_forms
from . import perturbation as pert_forms
from .frames import ALEFrame, FourierFrame, is_zero


class Phases:
    """X, Z as UFL variables of two Constants held at zero (given by the caller)."""

    def __init__(self, X, Z):
        self.X, self.Z = ufl.variable(X), ufl.variable(Z)

    def wave(self, field, k):
        """field exp(i (k[0] X + k[1] Z)), k two UFL scalars (Constants)."""
        return field * ufl.exp(1j * (k[0] * self.X + k[1] * self.Z))

    def superpose(self, fields, ks):
        """sum_j wave(fields[j], ks[j]) (fields: UFL expressions of one shape)."""
        total = None
        for f, k in zip(fields, ks):
            w = self.wave(f, k)
            total = w if total is None else total + w
        return total

    def dX(self, expr):
        return ufl.zero(*expr.ufl_shape) if is_zero(expr) else ufl.diff(expr, self.X)

    def dZ(self, expr):
        return ufl.zero(*expr.ufl_shape) if is_zero(expr) else ufl.diff(expr, self.Z)


class PhaseFrame(FourierFrame):
    """forms.frames.FourierFrame with d/dX, d/dZ of the phases (the flat lid)."""

    def __init__(self, phases, J, dx, ds_plate, ds_top):
        self.phases = phases
        super().__init__(K=None, Kz=None, J=J, dx=dx, ds_plate=ds_plate, ds_top=ds_top)

    def dX(self, pert):
        return self.phases.dX(pert)

    def dZ(self, pert):
        return self.phases.dZ(pert)


class FourierALEFrame(ALEFrame):
    """forms.frames.ALEFrame on the 1D mesh of s (mesh axis 0) with h(X, Z, s) a sum of
    waves: reference derivatives d/dX, d/dZ of the phases, d/ds of the mesh."""

    S_AXIS = 0

    def __init__(self, phases, h, h_t, Y0, dY0_ds, dx, ds_plate, ds_top):
        self.phases = phases
        super().__init__(h, h_t, Y0, dY0_ds, dx, ds_plate, ds_top)

    def ref_dX(self, f):
        return self.phases.dX(f)

    def ref_dZ(self, f):
        return self.phases.dZ(f)


def flat_residual(phases, p, C, Qt, J, measures, base, state, rates, tests):
    """forms.perturbation.nonlinear_residual with the lid flat, in waves. base = (v0, T0);
    state = (u, v1, T1), rates = (u_t, v_t, T_t), tests = (xi, zeta, w): sums of waves
    (`Phases.superpose`); J = ds/dY of the base state; measures = (dx, ds_plate, ds_top)."""
    frame = PhaseFrame(phases, J, *measures)
    u, v1, T1 = state
    v0, T0 = base
    return pert_forms.nonlinear_residual(frame, p, C, Qt, (u, v0, v1, T0, T1), rates, tests)


def moving_residual(phases, p, C, Qt, Y0, dY0_ds, measures, base, state, rates, tests):
    """forms.layer2d.residual (the (X, Y) layer's) in waves: state = (u, v1, T1, dh) with
    the surface at h = 1 + dh, rates = (u_t, v_t, T_t, dh_t) at a fixed reference point,
    tests = (xi, zeta, w, psi); Y0(s), dY0/ds: the base state's height of s."""
    u, v1, T1, dh = state
    v0, T0 = base
    h = 1.0 + dh
    frame = FourierALEFrame(phases, h, rates[3], Y0, dY0_ds, *measures)
    return layer_forms.residual(frame, p, C, Qt, (u, v0 + v1, T0 + T1, h), rates, tests)
