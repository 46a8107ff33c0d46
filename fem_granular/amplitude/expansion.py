"""The residual of forms.harmonics on the 1D mesh of s: its Jacobian and mass at any wave
vector and its second and third derivatives in directions of their own wave vectors.

Unknowns (U, V, W, v', T'[, dh]): velocities, temperature and the surface's departure dh
(with the surface moving; constant in s, forms.layer2d) of degree p, the solids fraction of
degree p - 1 (as in fem_granular.eigen.problem), on the base state's mesh. The state is the
base state plus a sum of waves, slot j of wave vector k_j (`k[j]`); every form is compiled
once and its wave vectors are Constants:

* `jacobian(k)` = dR/dq at the base state for perturbations of wave vector k (tested at k),
  `mass()` = dR/dq_t: the pencil A = -J, B of the linear problem;
* `second(d1, d2)`: D^2 R[d1, d2] tested at k1 + k2; `third(d1, d2, d3)`: D^3 R[d1, d2, d3]
  at k1 + k2 + k3 (each d a (Function, wave vector)).

V = 0 at the plate is a Dirichlet condition: its rows are the identity in J, zero in B and
in every vector. The eigenproblem is solved by fem_granular.eigen's GeneralisedEigenSolver
(true residuals checked) under the prefix WNL_PREFIX.
"""

from __future__ import annotations

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from forms import coefficients as cf
from forms import harmonics

from fem_granular.base import BaseState, BaseStateSolver, quadrature_degree, solids_fraction, temperature
from fem_granular.core import InputError, Material, Resolution, compat
from fem_granular.core.meshes import PLATE
from fem_granular.core.petsc_build import require_complex
from fem_granular.eigen import GeneralisedEigenSolver, check_surface

WNL_PREFIX = "fem_granular_wnl_"
FLAT_FIELDS = ("U", "V", "W", "nu", "T")
MOVING_FIELDS = FLAT_FIELDS + ("h",)
SLOTS = 3


class Expansion:
    """The forms of one top (`surface` "flat" or "moving") on the mesh of `resolution`."""

    def __init__(self, surface: str, resolution: Resolution = Resolution(),
                 material: Material = Material(), comm=MPI.COMM_SELF):
        require_complex()
        self.surface = check_surface(surface)
        if resolution.degree < 2:
            raise InputError(f"the expansion needs degree 2-6 (the solids fraction uses degree - 1), "
                             f"got {resolution.degree}")
        self.resolution, self.material = resolution, material
        self.fields = MOVING_FIELDS if surface == "moving" else FLAT_FIELDS
        self.base_solver = BaseStateSolver(resolution, material, comm)
        imesh = self.base_solver.imesh
        msh = imesh.mesh
        degree = resolution.degree
        P, Pv = compat.element(msh, degree), compat.element(msh, degree - 1)
        self.space = compat.functionspace(
            msh, compat.mixed_element([Pv if f == "nu" else P for f in self.fields]))

        def constant(x=0.0):
            return fem.Constant(msh, PETSc.ScalarType(x))

        self.hdp, self.Mt, self.Qt = constant(1.0), constant(1.0), constant(1.0)
        self.params = material.bundle(constant)
        p = self.params
        self.k = [(constant(), constant()) for _ in range(SLOTS)]
        phases = harmonics.Phases(constant(), constant())
        self.base_fn = fem.Function(self.base_solver.space, name="base")
        self.Y0 = fem.Function(compat.functionspace(msh, compat.element(msh, degree)), name="Y0")
        a0, theta0 = ufl.split(self.base_fn)
        v0, T0 = solids_fraction(a0, p.v_m), temperature(theta0)
        self.v0 = v0
        C = 1 / self.hdp
        measures = imesh.measures(quadrature_degree(degree))
        self.measures = measures
        self.slots = [fem.Function(self.space) for _ in range(SLOTS)]     # held at zero
        self.dirs = [fem.Function(self.space) for _ in range(SLOTS)]
        rate = fem.Function(self.space)
        test, trial = ufl.TestFunction(self.space), ufl.TrialFunction(self.space)

        def residual(n, with_rate=False, rate_k=None):
            ks = self.k[:n]
            k_rate = ks[0] if rate_k is None else rate_k
            k_test = (sum(k[0] for k in ks), sum(k[1] for k in ks))
            if rate_k is not None:
                k_test = (k_test[0] + rate_k[0], k_test[1] + rate_k[1])
            state = self._waves(phases, self.slots[:n], ks)
            rates = (self._waves(phases, [rate], [k_rate]) if with_rate else self._zero_rates())
            tests = tuple(phases.wave(t, k_test) for t in self.split(test))
            if surface == "moving":
                dY0_ds = self.Mt / (self.hdp * v0)
                return harmonics.moving_residual(phases, p, C, self.Qt, self.Y0, dY0_ds, measures,
                                                 (v0, T0), state, rates, tests)
            J = self.hdp * v0 / self.Mt
            return harmonics.flat_residual(phases, p, C, self.Qt, J, measures, (v0, T0),
                                           state[:3], rates[:3], tests[:3])

        R1 = residual(1, with_rate=True)
        J = ufl.derivative(R1, self.slots[0], trial)
        self.J_form = fem.form(cf.compilable(J))
        self.A_form = fem.form(cf.compilable(-J))
        self.B_form = fem.form(cf.compilable(ufl.derivative(R1, rate, trial)))
        D2 = residual(2)
        for s, d in zip(self.slots[:2], self.dirs[:2]):
            D2 = ufl.derivative(D2, s, d)
        self.D2_form = fem.form(cf.compilable(D2))
        # the rate terms' dependence on the state (B(q) q_t): a state at k1, a rate at k2
        mixed = residual(1, with_rate=True, rate_k=self.k[1])
        mixed = ufl.derivative(ufl.derivative(mixed, self.slots[0], self.dirs[0]), rate, self.dirs[1])
        self.mixed_form = fem.form(cf.compilable(mixed))
        # and its second derivative: states at k1, k2, a rate at k3
        mixed2 = residual(2, with_rate=True, rate_k=self.k[2])
        for s, d in zip(self.slots[:2], self.dirs[:2]):
            mixed2 = ufl.derivative(mixed2, s, d)
        # used by the growing stripe alone: compiled on first use
        self._mixed2_ufl = cf.compilable(ufl.derivative(mixed2, rate, self.dirs[2]))
        self._mixed2_form = None
        D3 = residual(3)
        for s, d in zip(self.slots, self.dirs):
            D3 = ufl.derivative(D3, s, d)
        self.D3_form = fem.form(cf.compilable(D3))
        self.mass_form = None
        if surface == "moving":
            # the layer's mass (forms.layer2d.mass: v det F), differentiated at k = 0
            zero = ufl.as_ufl(0.0)
            u, v1, T1, dh = self._waves(phases, self.slots[:1], [(zero, zero)])
            fr = harmonics.FourierALEFrame(phases, 1.0 + dh, ufl.zero(), self.Y0,
                                           self.Mt / (self.hdp * v0), *measures)
            density = ufl.derivative((v0 + v1) * fr.dY_ds, self.slots[0], test)
            self.mass_form = fem.form(cf.compilable(ufl.conj(density) * measures[0]))
            # its second derivative in two waves (k1 + k2 = 0): the mass a product of two
            # first-order fields holds, which the mean flow must give back
            u, v1, T1, dh = self._waves(phases, self.slots[:2], self.k[:2])
            fr = harmonics.FourierALEFrame(phases, 1.0 + dh, ufl.zero(), self.Y0,
                                           self.Mt / (self.hdp * v0), *measures)
            density = (v0 + v1) * fr.dY_ds
            for s, d in zip(self.slots[:2], self.dirs[:2]):
                density = ufl.derivative(density, s, d)
            self.mass2_form = fem.form(cf.compilable(density * measures[0]))
        plate = imesh.facet_tags.find(PLATE)
        iV = self.fields.index("V")
        V_dofs = fem.locate_dofs_topological(self.space.sub(iV), 0, plate)
        self.bcs = [fem.dirichletbc(PETSc.ScalarType(0), V_dofs, self.space.sub(iV))]
        self.bc_dofs = np.asarray(V_dofs, dtype=np.int64).ravel()
        self.eig = GeneralisedEigenSolver(self.A_form, self.B_form, self.bcs, comm, prefix=WNL_PREFIX)
        self.J = compat.create_matrix(self.J_form)
        self.state: BaseState | None = None

    # ---- fields ----------------------------------------------------------------------------
    def split(self, q):
        """(u 3-vector, v', T'[, dh]) of a mixed argument or function."""
        c = [q[i] for i in range(len(self.fields))]
        return (ufl.as_vector(c[:3]), *c[3:])

    def _waves(self, phases, functions, ks):
        parts = [self.split(f) for f in functions]
        return tuple(phases.superpose([p[i] for p in parts], ks) for i in range(len(parts[0])))

    def _zero_rates(self):
        z = ufl.zero()
        return (ufl.zero(3), z, z, z)[:len(self.fields) - 2]

    def index(self, field: str) -> np.ndarray:
        """The dofs of one field in the mixed space's vectors."""
        return np.asarray(self.space.sub(self.fields.index(field)).collapse()[1], dtype=np.int64).ravel()

    @property
    def size(self) -> int:
        imap = self.space.dofmap.index_map
        return imap.size_local * self.space.dofmap.index_map_bs

    # ---- base state --------------------------------------------------------------------------
    def set_base(self, state: BaseState):
        if state.resolution != self.resolution:
            raise InputError("base state and expansion live on different meshes")
        self.base_fn.x.array[:] = state.function.x.array
        self.hdp.value = state.H_over_dp
        self.Mt.value, self.Qt.value = state.Mt, state.Qt
        state.material.update(self.params)
        Ymap = state.map
        self.Y0.interpolate(lambda x: Ymap.Y(x[0]))
        self.state = state

    def base(self, Mt: float, Qt: float, material: Material | None = None) -> BaseState:
        state = self.base_solver.solve(Mt, Qt, material)
        self.set_base(state)
        return state

    # ---- assembly ----------------------------------------------------------------------------
    def _set_k(self, ks):
        for (kx, kz), k in zip(self.k, ks):
            kx.value, kz.value = float(k[0]), float(k[1])

    def pairs(self, k, nev: int = 4, target: float = 0.5, left: bool = False):
        """The pencil's eigenpairs of largest real part at wave vector k (EigenPairs of
        fem_granular.eigen's solver: true residuals checked)."""
        if self.state is None:
            raise InputError("no base state set: call base() first")
        self._set_k([k])
        return self.eig.solve(nev, target, vectors=True, left=left)

    def jacobian(self, k) -> PETSc.Mat:
        """J = dR/dq at wave vector k (Dirichlet rows: identity). The matrix is reused."""
        self._set_k([k])
        compat.assemble_matrix(self.J, self.J_form, self.bcs, 1.0)
        return self.J

    def _vector(self, form, directions) -> np.ndarray:
        self._set_k([k for _, k in directions])
        for d, (values, _) in zip(self.dirs, directions):
            d.x.array[:] = values
        out = np.array(fem.assemble_vector(form).array, dtype=complex)[:self.size]
        out[self.bc_dofs] = 0.0
        return out

    def mass_vector(self) -> np.ndarray:
        """m with m^T q = the mass a K = 0 perturbation q adds (moving surface)."""
        return np.array(fem.assemble_vector(self.mass_form).array, dtype=complex)[:self.size]

    def mass_second(self, d1, d2) -> complex:
        """D^2 (mass)[d1, d2] for k1 + k2 = 0 (moving surface): the layer's mass is
        int v det F, not linear in the state."""
        self._set_k([k for _, k in (d1, d2)])
        for d, (values, _) in zip(self.dirs, (d1, d2)):
            d.x.array[:] = values
        return complex(fem.assemble_scalar(self.mass2_form))

    def second(self, d1, d2) -> np.ndarray:
        """D^2 R[d1, d2] tested at k1 + k2; d = (values of the mixed vector, wave vector)."""
        return self._vector(self.D2_form, [d1, d2])

    def mixed(self, state, rate) -> np.ndarray:
        """d/dq (B(q) q_t)[state, rate] tested at k_state + k_rate: how the rate terms change
        with the state (each a (values, wave vector) pair)."""
        return self._vector(self.mixed_form, [state, rate])

    def mixed2(self, s1, s2, rate) -> np.ndarray:
        """d^2/dq^2 (B(q) q_t)[s1, s2, rate] tested at k1 + k2 + k_rate."""
        if self._mixed2_form is None:
            self._mixed2_form = fem.form(self._mixed2_ufl)
        return self._vector(self._mixed2_form, [s1, s2, rate])

    def third(self, d1, d2, d3) -> np.ndarray:
        """D^3 R[d1, d2, d3] tested at k1 + k2 + k3."""
        return self._vector(self.D3_form, [d1, d2, d3])
