r"""Differential operators of the physical coordinates (X, Y, Z) on the meshes we use.

The weak forms in forms.perturbation are written once, in physical coordinates, through a
frame: ``frame.grad(base, pert)`` is the gradient of a field whose X-independent part is
``base`` and whose perturbation is ``pert``; ``frame.volume``, ``frame.plate`` and
``frame.top`` integrate over the layer and its two boundaries. Two frames exist:

* FourierFrame: the 1D mesh of the mass coordinate s, with perturbations proportional to
  exp(i K_x X + i K_z Z). Then d/dX -> i K_x and d/dZ -> i K_z on perturbations (the base
  state does not depend on X, Z), and d/dY = J d/ds with J = ds/dY = (H/d_p) v0 / M_t, so
  dY = ds / J. Test functions carry the same factors; ufl.inner conjugates them, which is
  the Galerkin projection onto exp(i K X) over one period.
* PlaneFrame: a 2D mesh of (X, s), used to check the Fourier reduction on a mesh that is
  periodic in X: d/dX is the mesh derivative, d/dY = J d/ds as above.
* ALEFrame: the same 2D mesh of (X, s) as the reference of a layer whose free surface moves,
  Y = h(X, t) Y0(s) (forms.layer2d): every derivative and integral is carried to the moving
  layer through the map, and the surface's force balance acts along its tilted normal.

All are pure UFL: the mesh, measures and constants are handed in.

Two pieces of the residual differ between a layer with a fixed top and one whose top moves,
so the frame provides them: `top_traction` (the top's force balance tested against the
velocity test function, n . xi p_top per unit reference length) and `continuity` (the mass
balance: the Fourier and plane frames keep the form of forms.perturbation; the ALE frame writes
it in conservation form, so the discrete mass of the moving layer is conserved to round-off).
"""

import ufl
from ufl.algorithms import extract_arguments


def is_zero(expr):
    return isinstance(expr, ufl.constantvalue.Zero) or (isinstance(expr, (int, float)) and expr == 0)


class FourierFrame:
    def __init__(self, K, Kz, J, dx, ds_plate, ds_top, s_axis=0):
        self.K, self.Kz, self.J = K, Kz, J
        self.dx, self.ds_plate, self.ds_top = dx, ds_plate, ds_top
        self.s_axis = s_axis

    def dX(self, pert):
        return 1j * self.K * pert

    def dZ(self, pert):
        return 1j * self.Kz * pert

    def dY(self, expr):
        if is_zero(expr):  # an absent component, e.g. W of an in-plane perturbation
            return ufl.zero()
        return self.J * expr.dx(self.s_axis)

    def grad(self, base, pert):
        """(d/dX, d/dY, d/dZ) of base(Y) + pert(Y) exp(i K.X); base may be 0."""
        return ufl.as_vector([self.dX(pert), self.dY(base + pert), self.dZ(pert)])

    def volume(self, integrand):
        return integrand / self.J * self.dx

    def plate(self, integrand):
        return integrand * self.ds_plate

    def top(self, integrand):
        return integrand * self.ds_top

    def top_traction(self, pressure, xi):
        """The top's normal stress `pressure` tested against xi: flat top, normal e_Y."""
        return ufl.inner(pressure, xi[1])

    def continuity(self, v, u, grad_u, grad_v, v_t, zeta):
        """The mass balance v_t + div(v u) = 0 tested against zeta (v_t at a fixed point)."""
        return ufl.inner(v_t + v * ufl.tr(grad_u) + ufl.dot(u, grad_v), zeta)


class PlaneFrame(FourierFrame):
    """(X, s) mesh: x[0] = X (periodic), x[1] = s; no Z dependence."""

    def __init__(self, J, dx, ds_plate, ds_top):
        super().__init__(K=None, Kz=None, J=J, dx=dx, ds_plate=ds_plate, ds_top=ds_top, s_axis=1)

    def dX(self, pert):
        return ufl.zero() if is_zero(pert) else pert.dx(0)

    def dZ(self, pert):
        return ufl.zero()

    def grad(self, base, pert):
        total = base + pert
        return ufl.as_vector([self.dX(total), self.dY(total), ufl.zero()])


class ALEFrame(PlaneFrame):
    """(X, s) reference mesh of a layer whose free surface moves: the physical point of the
    reference point (X, s) is (X, Y) with Y = h(X, t) Y0(s), h the surface height (h = 1 at
    rest; a field constant in s, forms.layer2d) and Y0 the base state's height of the mass
    coordinate s (dY0/ds = dY0_ds, given by the base state exactly). The map's Jacobian

        F = [[1, 0], [dY/dX, dY/ds]] = [[1, 0], [h_X Y0, h dY0/ds + Y0 h_s]],

    det F = dY/ds, carries gradients (grad f = F^-T grad_ref f) and volumes (dX dY =
    det F dX ds); the plate (s = 0) stays at Y = 0. The mesh moves with velocity
    w = (0, h_t Y0, 0), so a rate at a fixed reference point is the physical rate plus w.grad:
    `eulerian_rate` converts. The surface s = 1 has normal n dGamma = (-h_X, 1, -h_Z) dX dZ,
    along which the top's force balance acts (`top_traction`). Mass is balanced in
    conservation form (`continuity`): d/dt (det F v) + div_ref(det F F^-1 v (u - w)) = 0,
    tested against zeta, with no flux through plate or surface (the kinematic condition of
    forms.layer2d keeps the surface a material one), so zeta = 1 gives d/dt of the mass = 0
    exactly.

    The derivatives along the reference coordinates are `ref_dX`, `ref_dZ`, `ref_ds`: here
    the mesh's (no Z); forms.harmonics.FourierALEFrame takes X and Z as the variables of
    Fourier phases on the 1D mesh, so the same map serves the weakly nonlinear expansion."""

    S_AXIS = 1

    def __init__(self, h, h_t, Y0, dY0_ds, dx, ds_plate, ds_top):
        self.h, self.h_t, self.Y0 = h, h_t, Y0
        self.dY_dX = self.ref_dX(h) * Y0
        self.dY_dZ = self.ref_dZ(h) * Y0
        self.dY_ds = h * dY0_ds + Y0 * self.ref_ds(h)
        self.dY_ds_t = h_t * dY0_ds + Y0 * self.ref_ds(h_t)     # d(det F)/dt
        self.velocity = ufl.as_vector([0.0, h_t * Y0, 0.0])
        FourierFrame.__init__(self, K=None, Kz=None, J=1 / self.dY_ds, dx=dx,
                              ds_plate=ds_plate, ds_top=ds_top, s_axis=self.S_AXIS)

    # derivatives along the reference coordinates (X, Z, s)
    def ref_dX(self, f):
        return ufl.zero(*f.ufl_shape) if is_zero(f) else f.dx(0)

    def ref_dZ(self, f):
        return ufl.zero()

    def ref_ds(self, f):
        return ufl.zero(*f.ufl_shape) if is_zero(f) else f.dx(self.S_AXIS)

    @staticmethod
    def _factor(pert, factor):
        """The map's `factor` (a function of the state) as it multiplies a derivative of
        `pert`: conjugated when pert is a test function, so that the conjugation ufl.inner
        applies to its second argument (the Galerkin projection's, for complex waves) acts on
        the test function alone. On the real build, conj is the identity."""
        return ufl.conj(factor) if extract_arguments(pert) else factor

    def dY(self, expr):
        if is_zero(expr):
            return ufl.zero()
        return self._factor(expr, self.J) * self.ref_ds(expr)

    def _along(self, ref, slope, pert):
        """The physical derivative along X or Z: the reference one less the map's tilt."""
        d = ref(pert)
        if is_zero(slope):
            return d
        return d - self._factor(pert, slope * self.J) * self.ref_ds(pert)

    def dX(self, pert):
        if is_zero(pert):
            return ufl.zero()
        return self._along(self.ref_dX, self.dY_dX, pert)

    def dZ(self, pert):
        if is_zero(pert) or is_zero(self.ref_dZ(pert)) and is_zero(self.dY_dZ):
            return ufl.zero()
        return self._along(self.ref_dZ, self.dY_dZ, pert)

    def grad(self, base, pert):
        total = base + pert
        return ufl.as_vector([self.dX(total), self.dY(total), self.dZ(total)])

    def volume(self, integrand):
        return integrand * self.dY_ds * self.dx

    def eulerian_rate(self, rate, grad):
        """The physical rate d/dt at a fixed point from the rate at a fixed reference point
        (`rate`) and the field's physical gradient (a vector, or rows of one per component)."""
        return rate - ufl.dot(grad, self.velocity)

    def top_traction(self, pressure, xi):
        # n dGamma = (-h_X, 1, -h_Z): the tilt multiplies the pressure (the state), not xi
        out = ufl.inner(pressure, xi[1]) - ufl.inner(pressure * self.ref_dX(self.h), xi[0])
        h_Z = self.ref_dZ(self.h)
        if not is_zero(h_Z):
            out = out - ufl.inner(pressure * h_Z, xi[2])
        return out

    def continuity(self, v, u, grad_u, grad_v, v_t, zeta):
        # d(det F v)/dt / det F at a fixed reference point
        v_ref_t = v_t + ufl.dot(self.velocity, grad_v)
        return (ufl.inner(v_ref_t + v * self.dY_ds_t * self.J, zeta)
                - ufl.inner(v * (u - self.velocity), self.grad(0, zeta)))
