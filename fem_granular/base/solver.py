"""Base state of the uniformly driven layer (paper section 3): solver and continuation.

The weak form is forms.basestate.residual (mass coordinate, see its docstring). Here we
choose the unknowns, compile the form once, and drive a PETSc SNES Newton solver (dolfinx's
NonlinearProblem, options prefix BASE_PREFIX) along paths in parameter space. The result,
its post-processing and its checks are fem_granular.base.state.BaseState.

Unknowns. We solve for a = logit(v / v_m) and theta = log T*, so that *every* Newton
iterate, whatever its step, has 0 < v < v_m and T* > 0: the closures (g0 diverges at v_m,
T*^(1/2) needs T* > 0) are never evaluated outside their domain. The log/logit variables
also vary more evenly than v and T* across a bed whose temperature spans orders of
magnitude. A step limiter caps each Newton update at MAX_STEP in these variables.

The top condition (forms.constitutive.TOP_CONDITIONS, `top=`) is the paper's force balance
by default. Zero normal stress (Richman & Martin 1992) empties the surface: v(1) = 0, with
v ~ (1 - s) below it, which logit(v/v_m) (-> -infinity) cannot represent. For such a top
the unknown is the *shifted* logit a = logit(v/v_m) - ln(1 - s), i.e.

    v = v_m (1 - s) / ((1 - s) + exp(-a)),

smooth up to the surface (a(1) = ln(M_t / (v_m T*(1))) in the dilute limit), with
0 < v < v_m below the surface and v(1) = 0 exactly, whatever the iterate; the weak form is
the interior statement of forms.basestate for emptying tops. The resulting layer is an
atmosphere without a top (H/d_p infinite); fem_granular.base.state states what its height means.

Parameters (M_t, Q_t, e_p, e_w, phi', alpha, v_m) are fem.Constant: a sweep changes
`.value` and reuses one compiled kernel; a path reuses the previous solution as initial
guess and halves its step where Newton fails.
"""

from __future__ import annotations

import math
import time
from types import SimpleNamespace

import numpy as np
import ufl
from dolfinx import fem, log
from mpi4py import MPI
from petsc4py import PETSc

from forms import basestate as base_forms
from forms import coefficients as cf
from forms import constitutive as law

from fem_granular.core import compat
from fem_granular.core import SolverError
from fem_granular.core.meshes import interval_mesh
from fem_granular.core.options import petsc_options
from fem_granular.core import Material, Resolution, check_dissipative, check_operating_point
from fem_granular.base.profile import IntervalEvaluator
from fem_granular.base.state import (DILUTE_WARN, BaseState, error_estimate, solids_fraction,  # noqa: F401
                    temperature)
from fem_granular.base.tops import check_stability_top, check_top, empties  # noqa: F401

# Newton updates larger than this (in logit v / log T*) are scaled down: a guard against
# overshooting into saturation, not a tuning knob (converged solves never reach it).
MAX_STEP = 2.0
MAX_HALVINGS = 14
MAX_ATTEMPTS = 200
# Root-mean-square Newton increment (in logit v and log T*) at which a solve has converged;
# Newton is quadratic, so the remaining error is far smaller.
INCREMENT_TOL = 1e-10
# The default resolution (parameters.Resolution) is P3 on 48 cells clustered at both ends:
# the dilute top layer (width ~ P_top / M_t in s) needs the grading; README "validated"
# gives its measured accuracy.
DEFAULT_RESOLUTION = Resolution()


def path_keys(material) -> tuple[str, ...]:
    """What a continuation path varies: the operating point and the Material fields marked
    `continued` (parameters.parameter; a new field is continued unless marked otherwise)."""
    cls = material if isinstance(material, type) else type(material)
    return ("Mt", "Qt", *cls.continued_fields())


# Base-state parameters that a continuation path varies, for the table-1 Material class
# (a solver uses `path_keys` of its own material, which may be a subclass with more fields).
PATH_KEYS = path_keys(Material)
# Closer to close packing than this, g0 ~ 3 / (1 - v/v_m) exceeds 3e6: the closures are far
# outside their range and lose precision, so such a state is refused, with the reason.
CLOSE_PACKING_WARN = 1.0 - 1e-6
def quadrature_degree(degree: int) -> int:
    """Fixed quadrature for the non-polynomial integrands: exact for polynomials of degree
    3p + 2, enough to keep the O(h^(p+1)) rate of degree-p elements (tests check it)."""
    return 3 * degree + 2


def residual_form(fn, Mt, Qt, params, imesh, degree: int, top: str = law.DEFAULT_TOP):
    """The base-state residual (forms.basestate.residual) of the unknowns (logit v/v_m,
    log T*; the shifted logit for an emptying top) held in `fn`, tested with its own
    space: the one statement the solver, the eigenproblem's sensitivities and any other
    user of the base state assemble."""
    a, theta = ufl.split(fn)
    z, w = ufl.TestFunctions(fn.function_space)
    dx, ds_plate, ds_top = imesh.measures(quadrature_degree(degree))
    s = ufl.SpatialCoordinate(imesh.mesh)[0] if empties(top) else None
    return base_forms.residual(solids_fraction(a, params.v_m, s), temperature(theta), z, w,
                               Mt, Qt, params, dx, ds_plate, ds_top, top=top)


# PETSc options of the base-state SNES (prefix BASE_PREFIX, so `-fem_granular_base_ksp_type
# gmres` or --petsc-option changes them): plain Newton steps (our own step limiter is the
# line search's pre-check) and a direct solve of the small banded Jacobian.
BASE_PREFIX = "fem_granular_base_"
BASE_OPTIONS = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",
    "snes_max_it": 30,
    "ksp_type": "preonly",
    "pc_type": "lu",
}


class BaseStateSolver:
    """Compiles the base-state form once on the mesh of `resolution`, then solves for any
    (M_t, Q_t, material) by continuation."""

    def __init__(self, resolution: Resolution = DEFAULT_RESOLUTION,
                 material: Material = Material(), comm=MPI.COMM_SELF,
                 top: str = law.DEFAULT_TOP):
        # Failed Newton attempts are part of step halving; dolfinx's own warning about
        # each would only be noise.
        log.set_log_level(log.LogLevel.ERROR)
        if not isinstance(resolution, Resolution):
            from fem_granular.core import InputError
            raise InputError(f"resolution must be a Resolution, got {resolution!r}")
        self.resolution = resolution
        self.cells, self.degree, self.grading = resolution.cells, resolution.degree, resolution.grading
        self.material = material
        self.top = check_top(top)
        self.imesh = interval_mesh(self.cells, self.grading, comm)
        msh = self.imesh.mesh
        self.space = compat.functionspace(msh, compat.element(msh, self.degree, shape=(2,)))
        self.u = fem.Function(self.space, name="a_theta")
        self.evaluator = IntervalEvaluator(msh)

        def constant(x):
            return fem.Constant(msh, PETSc.ScalarType(x))

        self.params = material.bundle(constant)
        # The continuation parameters: the operating point and the material fields a path
        # moves through (PATH_KEYS); every other field is simply set.
        self.path_keys = path_keys(material)
        self.const = {"Mt": constant(1.0), "Qt": constant(1.0),
                      **{k: getattr(self.params, k) for k in self.path_keys[2:]}}
        c, params = self.const, self.params
        F = residual_form(self.u, c["Mt"], c["Qt"], params, self.imesh, self.degree, self.top)
        # Mass coordinate of every dof of a (the shift of an emptying top's unknown).
        self._s_dofs = self.space.tabulate_dof_coordinates()[:, 0]
        self.problem = compat.NonlinearProblem(
            F, self.u, petsc_options_prefix=BASE_PREFIX,
            petsc_options=petsc_options(BASE_PREFIX, BASE_OPTIONS))
        snes = self.problem.solver
        # Convergence is judged on the Newton increment in (logit v, log T*), which are
        # O(1) and scale-free; residual norms are not (stiff dense beds have residual
        # round-off far above any fixed tolerance while the iterate is converged).
        self._increment_tol = INCREMENT_TOL * math.sqrt(self.u.x.array.size)
        snes.setConvergenceTest(self._converged)
        snes.setLineSearchPreCheck(self._limit_step)
        snes.setMonitor(self._record_iterate)
        # Failures are handled here (step halving), not as exceptions.
        snes.setErrorIfNotConverged(False)
        self._state = None  # parameters of the solution held in self.u, if converged
        self._iterate_range = (np.full(2, np.inf), np.full(2, -np.inf))

    # ---- Newton details ----------------------------------------------------------------
    def _converged(self, snes, it, norms):
        _, step, fnorm = norms
        reasons = PETSc.SNES.ConvergedReason
        if not math.isfinite(fnorm) or not math.isfinite(step):
            return reasons.DIVERGED_FNORM_NAN
        if it > 0 and step < self._increment_tol:
            return reasons.CONVERGED_SNORM_RELATIVE
        if it >= snes.getTolerances()[3]:
            return reasons.DIVERGED_MAX_IT
        return reasons.ITERATING

    @staticmethod
    def _limit_step(x, dx, *args):
        """Line-search pre-check: scale the Newton direction down to MAX_STEP (max norm)."""
        step = dx.norm(PETSc.NormType.NORM_INFINITY)
        if np.isfinite(step) and step > MAX_STEP:
            dx.scale(MAX_STEP / step)
            return True
        return False

    def _record_iterate(self, snes, it, fnorm):
        """Record the range every iterate visits: the evidence that Newton stays physical. An
        attempt that overflows fails and is retried from the last solution with a smaller
        step, so its non-finite iterates are not part of any result."""
        arr = snes.getSolution().array_r.real
        if it == 0 or not np.all(np.isfinite(arr)):
            return
        lo, hi = self._iterate_range
        # logit v (monotone in v), or for an emptying top v itself (the shift varies with s)
        a = self._v_dofs(arr, float(np.real(self.params.v_m.value))) if empties(self.top) else arr[0::2]
        self._iterate_range = (np.minimum(lo, [a.min(), arr[1::2].min()]),
                               np.maximum(hi, [a.max(), arr[1::2].max()]))

    def _v_dofs(self, arr, v_m):
        """Solids fraction at the dofs of the unknowns `arr` (a, theta interleaved)."""
        s = self._s_dofs if empties(self.top) else None
        return solids_fraction(np.real(arr[0::2]), v_m, s)

    def _set(self, state: dict):
        for key, value in state.items():
            self.const[key].value = value

    def _newton(self) -> tuple[int, bool]:
        snes = self.problem.solver
        try:
            self.problem.solve()
            n, ok = snes.getIterationNumber(), snes.getConvergedReason() > 0
        except (RuntimeError, PETSc.Error):
            n, ok = snes.getTolerances()[3], False
        ok = bool(ok) and bool(np.all(np.isfinite(self.u.x.array)))
        if not ok:
            # A failed LU factorisation (NaN or zero pivot in a diverging iterate) leaves the
            # PC marked as failed for every later solve unless it is reset.
            snes.getKSP().getPC().reset()
        return n, ok

    def _initial_guess(self, state: dict):
        """Uniform v = 0.3 with T* from the hydrostatic balance P = P_top + M_t (1 - s)."""
        # The material's fields, those on the path at their values in `state`.
        p = SimpleNamespace(**{**self.material.as_dict(),
                               **{k: v for k, v in state.items() if k not in ("Mt", "Qt")}})
        v_m = p.v_m
        vg = min(0.3, 0.5 * v_m)
        a0 = math.log(vg / (v_m - vg))
        top = law.top_pressure(vg, p, self.top)
        f1 = cf.f1(vg, p)

        def guess(x):
            P = top + state["Mt"] * (1 - x[0])
            return np.vstack([np.full_like(x[0], a0), np.log(P / f1)])

        def emptied(x):
            # The same a0, now shifted: v falls from vg at the plate to 0 at the surface,
            # and T* follows from P = f1(v) T* = M_t (1 - s), written with v / (1 - s) so
            # that the surface value is its finite limit.
            s = x[0]
            v = solids_fraction(np.full_like(s, a0), v_m, s)
            psi = v_m * math.exp(a0) / (1 + (1 - s) * math.exp(a0))   # v / (1 - s)
            ratio = 1 + 4 * cf.eta(p) * v * cf.g0(v, p)               # f1(v) / v
            return np.vstack([np.full_like(s, a0), np.log(state["Mt"] / (psi * ratio))])

        self.u.interpolate(emptied if empties(self.top) else guess)

    # ---- public --------------------------------------------------------------------------
    def solve(self, Mt: float, Qt: float, material: Material | None = None) -> BaseState:
        """Base state at (M_t, Q_t) for `material` (default: the solver's). Continues from
        the last converged solution when there is one."""
        check_operating_point(Mt, Qt)
        material = material or self.material
        check_dissipative(material)
        self.material = material
        for name, value in material.as_dict().items():
            if name not in self.path_keys:
                getattr(self.params, name).value = value
        target = {"Mt": float(Mt), "Qt": float(Qt),
                  **{k: getattr(material, k) for k in self.path_keys[2:]}}
        self._iterate_range = (np.full(2, np.inf), np.full(2, -np.inf))
        t0 = time.perf_counter()
        iterations, steps = self._continue_to(target)
        runtime = time.perf_counter() - t0
        self._check_physical(target)
        result = fem.Function(self.space)
        result.x.array[:] = self.u.x.array
        lo, hi = self._iterate_range
        v_range = ((lo[0], hi[0]) if empties(self.top) else
                   (solids_fraction(lo[0], material.v_m), solids_fraction(hi[0], material.v_m)))
        visited = {"v_min": float(v_range[0]), "v_max": float(v_range[1]),
                   "T_min": float(temperature(lo[1])), "T_max": float(temperature(hi[1]))}
        state = BaseState(Mt=float(Mt), Qt=float(Qt), material=material,
                          resolution=self.resolution, function=result,
                          evaluator=self.evaluator, newton_iterations=iterations,
                          continuation_steps=steps, runtime_s=runtime, newton_range=visited,
                          top=self.top)
        try:
            state.validate()
        except SolverError:
            self._state = None  # never continue from a state that failed its checks
            raise
        return state

    def solve_path(self, points, material: Material | None = None, progress=None):
        """Solve along a list of (M_t, Q_t) or (M_t, Q_t, Material), each step starting from
        the previous solution. Returns the list of BaseState."""
        out = []
        for point in points:
            mat = point[2] if len(point) > 2 else material
            out.append(self.solve(point[0], point[1], mat))
            if progress is not None:
                progress.update(1)
        return out

    def _continue_to(self, target: dict) -> tuple[int, int]:
        if self._state is None:
            self._set(target)
            self._initial_guess(target)
            n, ok = self._newton()
            if ok:
                self._state = dict(target)
                return n, 1
            # Cold start failed: start from the paper's point A with table 1's material,
            # which the crude guess is known to reach, and continue from there.
            table1 = type(self.material)()
            start = {"Mt": 3.0, "Qt": 20.0, **{k: getattr(table1, k) for k in self.path_keys[2:]}}
            self._set(start)
            self._initial_guess(start)
            n0, ok = self._newton()
            if not ok:
                raise SolverError("Newton did not converge from the initial guess, even at the "
                                  "reference point (M_t, Q_t) = (3, 20) with table 1's material")
            self._state = start
            n, steps = self._path(start, target)
            return n0 + n, steps + 1
        return self._path(self._state, target)

    def _path(self, start: dict, target: dict) -> tuple[int, int]:
        """Straight path start -> target in self.path_keys (M_t, Q_t and the continued
        Material fields: e_p, e_w, v_m for table 1's); the step halves
        wherever Newton fails and doubles after a success. Fails, naming where, when the
        step falls below 2^-MAX_HALVINGS of the path or after MAX_ATTEMPTS Newton solves
        (so no input can make it run without end)."""
        backup = self.u.x.array.copy()
        t, dt, iterations, steps, attempts = 0.0, 1.0, 0, 0, 0
        while t < 1.0:
            dt = min(dt, 1.0 - t)
            trial = {k: start[k] + (t + dt) * (target[k] - start[k]) for k in self.path_keys}
            self._set(trial)
            n, ok = self._newton()
            iterations += n
            attempts += 1
            if ok:
                t += dt
                steps += 1
                backup[:] = self.u.x.array
                self._state = trial
                dt *= 2.0
            else:
                self.u.x.array[:] = backup
                dt *= 0.5
            if not ok and dt < 2.0**-MAX_HALVINGS or attempts >= MAX_ATTEMPTS and t < 1.0:
                self._set(self._state)
                raise SolverError(self._failure_message(self._state, trial, target, attempts))
        return iterations, steps

    def _failure_message(self, last: dict, trial: dict, target: dict, attempts: int) -> str:
        def fmt(st):
            return ", ".join(f"{k} = {st[k]:.6g}" for k in self.path_keys)

        v = self._v_dofs(self.u.x.array, last["v_m"])
        gap = 1.0 - float(np.max(v)) / last["v_m"]
        cause = ""
        if gap < 1e-3:
            cause = (f"; the bed approaches close packing along the path (1 - v/v_m = {gap:.1e} "
                     "at the last converged point), where g0 diverges and the kinetic-theory "
                     "base state stops being computable")
        if float(np.min(v)) < DILUTE_WARN and not empties(self.top):
            cause += (f"; the top of the bed is extremely dilute along the path (v = "
                      f"{float(np.min(v)):.1e} at the last converged point): its thin atmosphere "
                      "is hard to resolve (try more --cells or --grading) and the kinetic "
                      "theory loses meaning there")
        why = (f"the step shrank below 2^-{MAX_HALVINGS}" if attempts < MAX_ATTEMPTS
               else f"{attempts} Newton solves were not enough")
        return (f"Newton did not converge continuing toward ({fmt(target)}): {why} near "
                f"({fmt(trial)}), last converged at ({fmt(last)}){cause}")

    def _check_physical(self, target: dict):
        arr = self.u.x.array
        v = self._v_dofs(arr, target["v_m"])
        gap = 1.0 - float(np.max(v) / target["v_m"])
        if gap < 1.0 - CLOSE_PACKING_WARN:
            s = self._s_dofs
            k = int(np.argmax(v))
            self._state = None
            raise SolverError(
                f"the bed reaches close packing at (M_t, Q_t) = ({target['Mt']:g}, "
                f"{target['Qt']:g}): 1 - v/v_m = {gap:.1e} < {1.0 - CLOSE_PACKING_WARN:.0e} at mass "
                f"fraction s = {s[k]:.3f} (0 plate, 1 surface), where g0 = {3.0 / gap:.0e} is far "
                "outside the kinetic theory's range (and its double-precision error grows like "
                "1e-16 / (1 - v/v_m)); no base state is reported: raise Q_t or lower M_t")

