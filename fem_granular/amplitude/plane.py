"""The second and third derivatives of the (X, Y) layer's residual on its 2D mesh, projected
onto a harmonic: the independent route to the Fourier frame's (fem_granular.amplitude.expansion).

forms.layer2d.residual is differentiated by ufl.derivative on the (X, s) mesh of one period
(fem_granular.eigen.periodic.plane_mesh, forms.frames.ALEFrame: the reference derivative in X
is the mesh's), at the base state, in directions that are the Fourier frame's waves
interpolated onto the mesh: q(s) exp(i k X) with q from the 1D solution (same s-nodes and
degree, so exact in s) and exp(i k X) interpolated by the elements in X. The projection of
D^n R onto the test field a(s) exp(i k_t X) over the period, divided by its length, is the
Fourier frame's a^H D^n F: they differ by the interpolation error in X alone, which falls with
the cells per wavelength. Complex build, no periodic constraint (the residual has no term on
the box's sides, and every field is periodic by construction). Stripes only: the layer has no
Z. Unknowns as the 1D expansion's less W: (U, V, v', T', dh).
"""

from __future__ import annotations

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from forms import coefficients as cf
from forms import layer2d as layer_forms

from fem_granular.base import quadrature_degree, solids_fraction, temperature
from fem_granular.core import compat
from fem_granular.core.meshes import PLATE, TOP
from fem_granular.eigen.periodic import plane_mesh

FIELDS = ("U", "V", "nu", "T", "h")


class PlaneDerivatives:
    """D^2 R and D^3 R of the layer on one period, for an Expansion (moving surface) whose
    base state is set."""

    def __init__(self, expansion, length: float, nx: int):
        E = self.E = expansion
        r = E.resolution
        self.length = float(length)
        msh, tags = plane_mesh(self.length, nx, r.cells, r.grading, MPI.COMM_SELF)
        degree = r.degree
        P, Pv = compat.element(msh, degree), compat.element(msh, degree - 1)
        self.space = compat.functionspace(msh, compat.mixed_element([P, P, Pv, P, P]))
        base_space = compat.functionspace(msh, compat.element(msh, degree, shape=(3,)))
        self.base_fn = fem.Function(base_space)
        state, ev = E.state, E.state.evaluator
        Ymap = state.map

        def base_values(x):
            ab = ev.eval(state.function, x[1])
            return np.vstack([ab[:, 0], ab[:, 1], Ymap.Y(x[1])])

        self.base_fn.interpolate(base_values)
        def constant(x):
            return fem.Constant(msh, PETSc.ScalarType(x))

        # the 1D expansion's constants, on this mesh
        hdp, Mt, Qt = (constant(c.value) for c in (E.hdp, E.Mt, E.Qt))
        p = state.material.bundle(constant)
        a0, theta0, Y0 = ufl.split(self.base_fn)
        v0, T0 = solids_fraction(a0, p.v_m), temperature(theta0)
        metadata = {"quadrature_degree": quadrature_degree(degree)}
        dx = ufl.Measure("dx", domain=msh, metadata=metadata)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags, metadata=metadata)
        self.slots = [fem.Function(self.space) for _ in range(3)]
        self.dirs = [fem.Function(self.space) for _ in range(3)]
        U, V, v1, T1, dh = (sum(s[i] for s in self.slots) for i in range(5))
        h = 1.0 + dh
        zero = ufl.zero()
        fr = layer_forms.frame(h, zero, Y0, Mt / (hdp * v0), dx, ds(PLATE), ds(TOP))
        xi_U, xi_V, zeta, w, psi = ufl.TestFunctions(self.space)
        R = layer_forms.residual(fr, p, 1 / hdp, Qt, (ufl.as_vector([U, V, zero]), v0 + v1,
                                                           T0 + T1, h),
                                 (ufl.zero(3), zero, zero, zero),
                                 (ufl.as_vector([xi_U, xi_V, zero]), zeta, w, psi))
        self.forms = {0: fem.form(cf.compilable(R))}
        for n in (1, 2, 3):
            D = R
            for s, d in zip(self.slots[:n], self.dirs[:n]):
                D = ufl.derivative(D, s, d)
            self.forms[n] = fem.form(cf.compilable(D))
        # the 1D expansion's fields on this space (W left out)
        self._map = [E.fields.index(f) for f in FIELDS]
        self._x = [self.space.sub(i).collapse() for i in range(len(FIELDS))]

    def field(self, values: np.ndarray, k: float) -> np.ndarray:
        """The mixed 2D vector of the 1D field `values` (Expansion layout) times exp(i k X)."""
        E = self.E
        out = fem.Function(self.space)
        one_d = fem.Function(E.space)
        one_d.x.array[:] = values
        ev = E.state.evaluator
        for i, j in enumerate(self._map):
            sub_space, dofs = self._x[i]
            component = one_d.sub(j).collapse()
            re, im = component.copy(), component.copy()
            re.x.array[:] = component.x.array.real
            im.x.array[:] = component.x.array.imag
            target = fem.Function(sub_space)
            # the evaluator returns real parts: the complex field in two calls
            target.interpolate(lambda x: (ev.eval(re, x[1]).ravel() + 1j * ev.eval(im, x[1]).ravel())
                               * np.exp(1j * k * x[0]))
            out.x.array[np.asarray(dofs)] = target.x.array
        return out.x.array.copy()

    def residual(self, state: np.ndarray, test: np.ndarray, k_test: float) -> complex:
        """(1/L) int R(state) conj(test(s) exp(i k_test X)): the full nonlinear residual at
        the 2D state (a mixed vector of this space, e.g. a sum of `field`s)."""
        self.slots[0].x.array[:] = state
        b = np.array(fem.assemble_vector(self.forms[0]).array, dtype=complex)
        self.slots[0].x.array[:] = 0.0
        return complex(np.vdot(self.field(test, k_test), b)) / self.length

    def project(self, n: int, directions, test: np.ndarray, k_test: float) -> complex:
        """(1/L) int D^n R[directions] conj(test(s) exp(i k_test X)): directions are
        (1D values, k) pairs as for Expansion.second/third."""
        for d, (values, k) in zip(self.dirs, directions):
            d.x.array[:] = self.field(values, k[0])
        b = np.array(fem.assemble_vector(self.forms[n]).array, dtype=complex)
        t = self.field(test, k_test)
        return complex(np.vdot(t, b)) / self.length
