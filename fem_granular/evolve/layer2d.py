"""The nonlinear (X, Y) layer with its moving free surface, discretised (forms.layer2d).

The reference mesh is one period [0, L] x [0, 1] of (X, s), its s-nodes those of the base
state's 1D mesh (fem_granular.eigen.periodic.plane_mesh), periodic in X by a dolfinx_mpc
constraint, so this module runs on the real PETSc build (Debian's dolfinx_mpc is real only).
Unknowns: U, V (Lagrange p), the departures a1, theta1 of logit(v/v_m) and log T* from the
base state (degree p - 1 and p, as in the 1D problem: 0 < v < v_m and T* > 0 in every state)
and the departure dh of the surface height from 1 (degree p, constant in s). Zero unknowns
are the base state, interpolated exactly from the 1D solution (same s-nodes and degree).

Well balancing as in fem_granular.evolve.lagrangian: the residual at the base state (of the
order of the discretisation error in the momentum rows) is subtracted, so the discrete base
state is an exact fixed point; the Jacobian, hence the linearisation, is unchanged.

The linearisation A = -dR/dq, B = dR/dq_t at the base state, by ufl.derivative of the same
residual, is a generalised eigenproblem with no Fourier ansatz and no boundary transfer: on a
box of one wavelength its eigenvalues are those of the moving-surface Fourier problem at n K_x,
n = 0, 1, 2, ... (`eigenvalues`; fem_granular.studies.layer_modes compares the two routes).
"""

from __future__ import annotations

import math

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc
from ufl.algorithms.apply_derivatives import apply_derivatives

from forms import coefficients as cf
from forms import layer2d as layer_forms

from fem_granular.base import (BaseState, BaseStateSolver, quadrature_degree, solids_fraction,
                               temperature)
from fem_granular.core import InputError, Material, Resolution, SolverError, compat
from fem_granular.core.meshes import PLATE, TOP
from fem_granular.eigen.periodic import (RIGHT, periodic_constraint, plane_mesh,
                                         real_pair_residual)
from fem_granular.eigen.residual import TRUE_RESIDUAL_BOUND, verified
from fem_granular.eigen.eps import make_eps, subspace_size

FIELDS = ("U", "V", "a", "theta", "h")
LAYER_PREFIX = "fem_granular_layer_"


class LayerProblem:
    """Residual, Jacobian and linearisation of the (X, Y) layer on one periodic box."""

    def __init__(self, length: float, nx: int, resolution: Resolution = Resolution(),
                 material: Material = Material(), comm=MPI.COMM_WORLD):
        if np.dtype(PETSc.ScalarType).kind == "c":
            raise SolverError("the (X, Y) layer runs on the real PETSc build "
                              "(FEM_GRANULAR_SCALAR=real): Debian's dolfinx_mpc is real only")
        if not (math.isfinite(length) and length > 0):
            raise InputError(f"the period L must be a positive number, got {length!r}")
        if int(nx) < 2:
            raise InputError(f"the layer needs at least 2 cells in X, got {nx}")
        degree = resolution.degree
        if degree < 2:
            raise InputError(f"the layer needs degree 2-6 (the density uses degree - 1), got {degree}")
        self.length, self.nx, self.resolution, self.material = float(length), int(nx), resolution, material
        self.base_solver = BaseStateSolver(resolution, material, MPI.COMM_SELF)
        msh, self.facet_tags = plane_mesh(self.length, nx, resolution.cells, resolution.grading, comm)
        self.mesh = msh
        P, Pv = compat.element(msh, degree), compat.element(msh, degree - 1)
        self.space = compat.functionspace(msh, compat.mixed_element([P, P, Pv, P, P]))
        self.base_space = compat.functionspace(msh, compat.element(msh, degree, shape=(3,)))
        self.base_fn = fem.Function(self.base_space, name="base")   # (a0, theta0, Y0)

        def constant(x):
            return fem.Constant(msh, PETSc.ScalarType(x))

        fdim = msh.topology.dim - 1
        plate = self.facet_tags.find(PLATE)
        V_dofs = fem.locate_dofs_topological(self.space.sub(1), fdim, plate)
        self.bcs = [fem.dirichletbc(PETSc.ScalarType(0), V_dofs, self.space.sub(1))]
        self.mpc = periodic_constraint(self.space, len(FIELDS), self.facet_tags, RIGHT,
                                       self.length, self.bcs)
        self.hdp, self.Mt, self.Qt = constant(1.0), constant(1.0), constant(1.0)
        self.shift = constant(0.0)
        self.params = material.bundle(constant)
        p = self.params
        # the state lives on the constraint's space (its vectors are the solver's)
        self.u = fem.Function(self.mpc.function_space, name="state")
        self.u_t = fem.Function(self.mpc.function_space, name="rate")
        a0, theta0, Y0 = ufl.split(self.base_fn)
        U, V, a1, th1, dh = ufl.split(self.u)
        U_t, V_t, a_t, th_t, dh_t = ufl.split(self.u_t)
        var = ufl.variable(a0 + a1)
        dv_da = ufl.replace(apply_derivatives(ufl.diff(solids_fraction(var, p.v_m), var)),
                            {var: a0 + a1})
        v = solids_fraction(a0 + a1, p.v_m)
        T = temperature(theta0 + th1)
        h = 1.0 + dh
        v0 = solids_fraction(a0, p.v_m)
        metadata = {"quadrature_degree": quadrature_degree(degree)}
        dx = ufl.Measure("dx", domain=msh, metadata=metadata)
        ds = ufl.Measure("ds", domain=msh, subdomain_data=self.facet_tags, metadata=metadata)
        fr = layer_forms.frame(h, dh_t, Y0, self.Mt / (self.hdp * v0), dx, ds(PLATE), ds(TOP))
        self.frame = fr
        zero = ufl.zero()
        u = ufl.as_vector([U, V, zero])
        u_t = ufl.as_vector([U_t, V_t, zero])
        xi_U, xi_V, zeta, w, psi = ufl.TestFunctions(self.space)
        xi = ufl.as_vector([xi_U, xi_V, zero])
        C = 1 / self.hdp
        self.C = C
        R = layer_forms.residual(fr, p, C, self.Qt, (u, v, T, h), (u_t, dv_da * a_t, T * th_t, dh_t),
                                 (xi, zeta, w, psi))
        trial = ufl.TrialFunction(self.space)
        dR_du = ufl.derivative(R, self.u, trial)
        dR_dut = ufl.derivative(R, self.u_t, trial)
        self.R_ufl = R
        self.F = fem.form(R)
        self.J = fem.form(dR_du + self.shift * dR_dut)
        self.A_lin = fem.form(-dR_du)
        self.B_lin = fem.form(dR_dut)
        self.mass_form = fem.form(cf.compilable(layer_forms.mass(fr, v)))
        self._departures = (a1, th1)
        self._budget = self._budget_forms(fr, p, C, (u, v, T, h), (u_t, dv_da * a_t, T * th_t, dh_t))

        self.state: BaseState | None = None
        self.balance = None
        self.slaves = np.asarray(self.mpc.slaves, dtype=np.int32)

    def _budget_forms(self, fr, p, C, state, rates):
        """The energy budget's forms (forms.layer2d): energies, dissipation, plate input, and
        the residual's own plate and top terms tested for power (no term listed here)."""
        u, v, T, h = state
        kin, th, pot = layer_forms.energies(fr, u, v, T, C)
        R = layer_forms.residual(fr, p, C, self.Qt, state, rates, layer_forms.power_tests(u, C))
        parts = {PLATE: [], TOP: []}
        for itg in R.integrals():
            if itg.integral_type() == "exterior_facet" and itg.subdomain_id() in parts:
                parts[itg.subdomain_id()].append(itg)
        forms = {"E_kin": kin, "E_th": th, "E_pot": pot,
                 "dissipation": layer_forms.dissipation(fr, v, T, p, C),
                 "input": layer_forms.plate_input(fr, v, T, self.Qt, p),
                 "plate_terms": ufl.Form(parts[PLATE]), "surface_work": ufl.Form(parts[TOP]),
                 "mass": layer_forms.mass(fr, v),
                 "surface": h * fr.ds_top,
                 "norm2": (self._departures[0] ** 2 + self._departures[1] ** 2) * fr.dx}
        return {k: fem.form(cf.compilable(f)) for k, f in forms.items()}

    def budget(self, x: PETSc.Vec) -> dict:
        """The energy budget's terms per unit plate length at state x (units of Q_t and of
        forms.lagrangian's energies): de/dt = input - wall_loss - dissipation - surface_work
        (+ balance_power, the well-balancing vector's power), wall_loss being all the plate
        takes back (its terms in the residual, plus the input)."""
        self._load(x)
        comm = self.mesh.comm
        out = {k: float(np.real(comm.allreduce(fem.assemble_scalar(f), op=MPI.SUM))) / self.length
               for k, f in self._budget.items()}
        out["wall_loss"] = out.pop("plate_terms") + out["input"]
        out["mean_height"] = out.pop("surface")
        out["balance_power"] = self.balance_power(x)
        out["perturbation_norm"] = math.sqrt(max(out.pop("norm2"), 0.0))
        return out

    def balance_power(self, x: PETSc.Vec) -> float:
        """Power of the well-balancing vector: its momentum rows against C^(-1/2) u, its
        energy rows against C (forms.layer2d.power_tests), per unit plate length."""
        if self.balance is None:
            return 0.0
        C = 1.0 / float(np.real(self.hdp.value))
        b, q = self.balance.array_r, x.array_r
        owned = self.owned_masks()
        local = (C**-0.5 * float(b[owned[0]] @ q[owned[0]] + b[owned[1]] @ q[owned[1]])
                 + C * float(np.sum(b[owned[3]])))
        return self.mesh.comm.allreduce(local, op=MPI.SUM) / self.length

    def owned_masks(self) -> list[np.ndarray]:
        """Per field, the owned, non-slave local dofs (indices into the solver's vectors)."""
        if getattr(self, "_owned", None) is None:
            n = self.new_vector().getLocalSize()
            slaves = np.zeros(n, dtype=bool)
            slaves[self.slaves[self.slaves < n]] = True
            self._owned = []
            for i in range(len(FIELDS)):
                dofs = np.asarray(self.space.sub(i).collapse()[1], dtype=np.int64).ravel()
                dofs = dofs[dofs < n]
                self._owned.append(dofs[~slaves[dofs]])
        return self._owned

    @property
    def dofs(self) -> int:
        return self.space.dofmap.index_map.size_global * self.space.dofmap.index_map_bs

    def set_base(self, state: BaseState):
        """The 1D base state (a function of s) on the box: exact (same s-nodes and degree);
        Y0(s), the height of s in the base state, interpolated with it."""
        ev, f, Ymap = state.evaluator, state.function, state.map

        def values(x):
            ab = ev.eval(f, x[1])
            return np.vstack([ab[:, 0], ab[:, 1], Ymap.Y(x[1])])

        self.base_fn.interpolate(values)
        self.hdp.value = state.H_over_dp
        self.Mt.value = state.Mt
        self.Qt.value = state.Qt
        state.material.update(self.params)
        self.state = state
        self.balance = None
        self.balance = self.base_residual()

    def base(self, Mt: float, Qt: float) -> BaseState:
        state = self.base_solver.solve(Mt, Qt, self.material)
        self.set_base(state)
        return state

    # ---- the linearisation ----------------------------------------------------------------
    def eigenvalues(self, nev: int = 12, target: float = 1.0, vectors: bool = False,
                    near: complex | None = None):
        """The `nev` eigenvalues of largest real part of A q = Omega B q at the base state
        (complex ones in conjugate pairs); with `vectors`, [(Omega, real part of its
        eigenvector, imaginary part)] with the slaves set from their masters. `near`: the
        `nev` eigenvalues nearest this value instead (shift-and-invert at its real part,
        nearest in modulus; a complex value is reached through the real shift), nearest
        first."""
        import dolfinx_mpc

        if self.state is None:
            raise SolverError("no base state set")
        self.u.x.array[:] = 0.0
        self.u_t.x.array[:] = 0.0
        A = dolfinx_mpc.assemble_matrix(self.A_lin, self.mpc, bcs=self.bcs, diagval=1.0)
        B = dolfinx_mpc.assemble_matrix(self.B_lin, self.mpc, bcs=self.bcs, diagval=0.0)
        eps = make_eps(self.mesh.comm, LAYER_PREFIX, max_it=1000)
        eps.setOperators(A, B)
        if near is None:
            eps.setTarget(target)
        else:
            from slepc4py import SLEPc

            eps.setTarget(float(np.real(near)))
            eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_MAGNITUDE)
        eps.setDimensions(nev, subspace_size(LAYER_PREFIX, nev, max(3 * nev, 40)))
        eps.solve()
        out = []
        norm_A = A.norm(PETSc.NormType.FROBENIUS)
        for i in range(eps.getConverged()):
            omega = complex(eps.getEigenvalue(i))
            if not (math.isfinite(omega.real) and math.isfinite(omega.imag)):
                continue
            raw = A.createVecRight(), A.createVecRight()
            eps.getEigenpair(i, *raw)
            # the pair must satisfy the assembled pencil, whatever options SLEPc ran under
            if not verified(real_pair_residual(A, B, omega, *raw, norm_A)):
                continue
            if vectors:
                pair = []
                for vec in raw:          # into a ghosted vector of the constraint's space
                    ghosted = self.new_vector()
                    vec.copy(ghosted)
                    ghosted.ghostUpdate(addv=PETSc.InsertMode.INSERT,
                                        mode=PETSc.ScatterMode.FORWARD)
                    compat.mpc_set_slaves(self.mpc, ghosted)
                    pair.append(ghosted)
                out.append((omega, *pair))
            else:
                out.append(omega)
        eps.destroy()
        A.destroy()
        B.destroy()
        if not out:
            raise SolverError("SLEPc found no verified eigenvalue of the (X, Y) layer's "
                              "linearisation (none with a true residual within "
                              f"{TRUE_RESIDUAL_BOUND:g})")
        value = (lambda e: e[0]) if vectors else (lambda w: w)
        if near is None:
            out.sort(key=lambda e: (-value(e).real, -value(e).imag))
        else:
            out.sort(key=lambda e: abs(value(e) - near))
        return out[:nev]

    # ---- the nonlinear problem -------------------------------------------------------------
    def new_vector(self) -> PETSc.Vec:
        """A zero ghosted vector of the constraint's space (the layout of every vector the
        solvers exchange), made without assembling anything."""
        vec = compat.petsc_vec(self.u).duplicate()
        vec.set(0.0)
        vec.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        return vec

    def new_matrix(self) -> PETSc.Mat:
        import dolfinx_mpc

        return dolfinx_mpc.assemble_matrix(self.J, self.mpc, bcs=self.bcs, diagval=1.0)

    def _load(self, x: PETSc.Vec, xdot: PETSc.Vec | None = None):
        """x (and xdot) into the state functions, the constraint's slaves set from their
        masters (the solver's vectors carry slaves that the residual only drives there)."""
        for fn, vec in ((self.u, x), (self.u_t, xdot)):
            target = compat.petsc_vec(fn)
            if vec is None:
                target.set(0.0)
            else:
                vec.copy(target)
            target.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
            compat.mpc_set_slaves(self.mpc, target)

    def residual(self, x: PETSc.Vec, xdot: PETSc.Vec | None, f: PETSc.Vec, balanced: bool = True):
        """f = R(x, xdot), the base state's residual subtracted when `balanced`; Dirichlet
        rows: the value itself; slave rows: the slave less its master's value."""
        import dolfinx_mpc

        self._load(x, xdot)
        with f.localForm() as loc:
            loc.set(0.0)
        dolfinx_mpc.assemble_vector(self.F, self.mpc, b=f)
        f.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        if balanced and self.balance is not None:
            f.axpy(-1.0, self.balance)
        n = f.getLocalSize()
        fa, xa, ua = f.array, x.array_r, compat.petsc_vec(self.u).array_r
        dofs = self.bcs[0]._cpp_object.dof_indices()[0] if hasattr(self.bcs[0], "_cpp_object") \
            else self.bcs[0].dof_indices()[0]
        dofs = dofs[dofs < n]
        fa[dofs] = xa[dofs]
        s = self.slaves[self.slaves < n]
        fa[s] = xa[s] - ua[s]
        return f

    def jacobian(self, A: PETSc.Mat, x: PETSc.Vec, xdot: PETSc.Vec | None, shift: float):
        """dR/dx + shift dR/dxdot (Dirichlet and slave rows: identity)."""
        import dolfinx_mpc

        self._load(x, xdot)
        self.shift.value = shift
        dolfinx_mpc.assemble_matrix(self.J, self.mpc, bcs=self.bcs, diagval=1.0, A=A)
        return A

    def base_residual(self) -> PETSc.Vec:
        zero = self.new_vector()
        zero.set(0.0)
        f = zero.duplicate()
        return self.residual(zero, None, f, balanced=False).copy()

    def mass(self, x: PETSc.Vec) -> float:
        """The layer's mass per unit plate area (the period's mean of int v dY)."""
        self._load(x)
        local = fem.assemble_scalar(self.mass_form)
        return float(np.real(self.mesh.comm.allreduce(local, op=MPI.SUM))) / self.length

    def linear_csr(self) -> dict:
        """The linearisation (A = -dR/dq, B = dR/dq_t at the base state, periodic, Dirichlet
        and slave rows: 1 in A, 0 in B) as CSR arrays {"A": (indptr, indices, data), "B":
        ...}: for an eigen solve elsewhere (a complex shift needs the complex PETSc build,
        fem_granular.studies.two_routes). Serial boxes only."""
        import dolfinx_mpc

        if self.mesh.comm.size > 1:
            raise SolverError("the linearisation's CSR arrays are gathered on one process only")
        self.u.x.array[:] = 0.0
        self.u_t.x.array[:] = 0.0
        out = {}
        for name, form, diag in (("A", self.A_lin, 1.0), ("B", self.B_lin, 0.0)):
            M = dolfinx_mpc.assemble_matrix(form, self.mpc, bcs=self.bcs, diagval=diag)
            indptr, indices, data = M.getValuesCSR()
            out[name] = (indptr.copy(), indices.copy(), np.real(data).copy())
            M.destroy()
        return out


class DensityCheck:
    """Close packing and emptying, checked after every step at the solids fraction's dofs
    (the limits of fem_granular.evolve.lagrangian): a state past them is beyond the closures
    (g0 diverges at v_m; the continuum has no meaning where v vanishes), so the run stops
    with its cause named instead of stepping on."""

    def __init__(self, problem: LayerProblem):
        from fem_granular.evolve.lagrangian import CLOSE_PACKING, DILUTE

        space, dofs = problem.space.sub(2).collapse()
        n = problem.new_vector().getLocalSize()
        dofs = np.asarray(dofs, dtype=np.int64).ravel()
        keep = dofs < n
        self.dofs = dofs[keep]
        self.where = space.tabulate_dof_coordinates()[keep, :2]
        base = fem.Function(space)
        base.interpolate(problem.base_fn.sub(0).collapse())
        self.a0 = np.real(base.x.array[keep])
        self.v_m = problem.material.v_m
        self.limits = (CLOSE_PACKING, DILUTE)
        self.comm = problem.mesh.comm

    def __call__(self, x: PETSc.Vec, t: float):
        v = solids_fraction(self.a0 + np.real(x.array_r[self.dofs]), self.v_m)
        gap = 1.0 - v / self.v_m
        worst = (float(gap.min()), float(v.min())) if v.size else (1.0, 1.0)
        close = self.comm.allreduce(worst[0], op=MPI.MIN)
        low = self.comm.allreduce(worst[1], op=MPI.MIN)
        if close < self.limits[0]:
            k = int(np.argmin(gap)) if v.size and gap.min() == close else None
            at = f" at (X, s) = ({self.where[k][0]:.4g}, {self.where[k][1]:.4g})" if k is not None else ""
            raise SolverError(f"close packing{at}, t = {t:.6g}: 1 - v/v_m = {close:.1e}, where "
                              "the closures are out of range")
        if low < self.limits[1]:
            raise SolverError(f"the layer empties (v = {low:.1e}) at t = {t:.6g}: the continuum "
                              "has no meaning there")
