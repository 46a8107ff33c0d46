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

Both are pure UFL: the mesh, measures and constants are handed in.
"""

import ufl


def _is_zero(expr):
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
        if _is_zero(expr):  # an absent component, e.g. W of an in-plane perturbation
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


class PlaneFrame(FourierFrame):
    """(X, s) mesh: x[0] = X (periodic), x[1] = s; no Z dependence."""

    def __init__(self, J, dx, ds_plate, ds_top):
        super().__init__(K=None, Kz=None, J=J, dx=dx, ds_plate=ds_plate, ds_top=ds_top, s_axis=1)

    def dX(self, pert):
        return ufl.zero() if _is_zero(pert) else pert.dx(0)

    def dZ(self, pert):
        return ufl.zero()

    def grad(self, base, pert):
        total = base + pert
        return ufl.as_vector([self.dX(total), self.dY(total), ufl.zero()])
