"""Base state of the uniformly driven layer (paper section 3): solver, continuation, result.

The weak form is forms.basestate.residual (mass coordinate, see its docstring). Here we
choose the unknowns, compile the form once, and drive dolfinx's NewtonSolver along paths in
parameter space.

Unknowns. We solve for a = logit(v / v_m) and theta = log T*, so that *every* Newton
iterate, whatever its step, has 0 < v < v_m and T* > 0: the closures (g0 diverges at v_m,
T*^(1/2) needs T* > 0) are never evaluated outside their domain. The log/logit variables
also vary more evenly than v and T* across a bed whose temperature spans orders of
magnitude. A step limiter caps each Newton update at MAX_STEP in these variables.

Parameters (M_t, Q_t, e_p, e_w, phi', alpha, v_m) are fem.Constant: a sweep changes
`.value` and reuses one compiled kernel; a path reuses the previous solution as initial
guess and halves its step where Newton fails.
"""

from __future__ import annotations

import dataclasses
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

from . import compat
from .errors import SolverError
from .meshes import interval_mesh
from .options import petsc_options
from .parameters import Material, Resolution, check_dissipative, check_operating_point
from .profile import IntervalEvaluator, MassCoordinateMap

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
# Every returned state closes its energy balance and mass constraint to these (relative)
# tolerances: far above what converged states show even on coarse meshes (README,
# "reliability"), far below what a non-solution gives.
IMBALANCE_TOL = 1e-4
MASS_TOL = 1e-6
# Below this solids fraction a failure message points at the dilute top of the bed.
DILUTE_WARN = 1e-6


def solids_fraction(a, v_m):
    """v = v_m / (1 + exp(-a)) (UFL or numpy)."""
    exp = ufl.exp if isinstance(a, ufl.core.expr.Expr) else np.exp
    return v_m / (1 + exp(-a))


def temperature(theta):
    exp = ufl.exp if isinstance(theta, ufl.core.expr.Expr) else np.exp
    return exp(theta)


def quadrature_degree(degree: int) -> int:
    """Fixed quadrature for the non-polynomial integrands: exact for polynomials of degree
    3p + 2, enough to keep the O(h^(p+1)) rate of degree-p elements (tests check it)."""
    return 3 * degree + 2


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


@dataclasses.dataclass
class BaseState:
    """A converged base state with its post-processing. Profiles are functions of Y."""

    Mt: float
    Qt: float
    material: Material
    resolution: Resolution
    function: fem.Function           # (a, theta) on the mass-coordinate mesh
    evaluator: IntervalEvaluator
    newton_iterations: int
    continuation_steps: int
    runtime_s: float
    newton_range: dict | None = None  # extremes of v and T* over every Newton iterate

    def __post_init__(self):
        self.map = MassCoordinateMap(self.evaluator, self.v_of_s, self.Mt)

    @property
    def cells(self) -> int:
        return self.resolution.cells

    @property
    def degree(self) -> int:
        return self.resolution.degree

    @property
    def grading(self) -> float:
        return self.resolution.grading

    # ---- fields in the mass coordinate -------------------------------------------------
    def _at(self, s):
        return self.evaluator.eval(self.function, s)

    def v_of_s(self, s):
        return solids_fraction(self._at(s)[:, 0], self.material.v_m)

    def T_of_s(self, s):
        return temperature(self._at(s)[:, 1])

    # ---- geometry ------------------------------------------------------------------------
    @property
    def H_over_dp(self) -> float:
        return float(self.map.h)

    @property
    def H(self) -> float:
        return self.H_over_dp * self.material.d_p

    @property
    def C(self) -> float:
        return 1.0 / self.H_over_dp

    def node_Y(self) -> np.ndarray:
        return self.map.y_nodes / self.map.h

    # ---- profiles in Y ---------------------------------------------------------------------
    def profiles(self, Y) -> tuple[np.ndarray, np.ndarray]:
        """Solids fraction and T* at heights Y in [0, 1]."""
        s = self.map.s_of_Y(Y)
        vals = self._at(s)
        return solids_fraction(vals[:, 0], self.material.v_m), temperature(vals[:, 1])

    def v_max(self) -> tuple[float, float]:
        """(Y_c, v_max): height and value of the densest point (the line of v maxima, fig 3)."""
        from scipy.optimize import minimize_scalar

        s = np.linspace(0.0, 1.0, 8 * self.cells * self.degree + 1)
        v = self.v_of_s(s)
        k = int(np.argmax(v))
        if k in (0, len(s) - 1):
            s_star = s[k]
        else:
            res = minimize_scalar(lambda x: -self.v_of_s(np.array([x]))[0],
                                  bounds=(s[k - 1], s[k + 1]), method="bounded",
                                  options={"xatol": 1e-12})
            s_star = res.x
        return float(self.map.Y(np.array([s_star]))[0]), float(self.v_of_s(np.array([s_star]))[0])

    # ---- balances ------------------------------------------------------------------------------
    def _params(self):
        m = self.material
        return m.bundle(float)

    def energy_balance(self) -> dict:
        """Plate input = wall loss + collisional dissipation (units of Q_t), by Gauss
        quadrature of the discrete solution independent of the form's own quadrature; the
        same constitutive functions as the forms (forms.constitutive works on numpy too)."""
        p = self._params()
        s0 = np.array([0.0])
        v0, T0 = self.v_of_s(s0)[0], self.T_of_s(s0)[0]
        # The plate condition as the forms write it (forms.constitutive); no slip heating in
        # a state without mean motion. into_bed is the upward flux just above the plate.
        supply = float(law.plate_energy_input(v0, T0, self.Qt, p))
        loss = float(law.wall_loss(v0, T0, p))
        into_bed = -float(law.plate_energy_flux(v0, T0, self.Qt, p))
        pts, wts = self.evaluator.gauss()
        v, T = self.v_of_s(pts.ravel()), self.T_of_s(pts.ravel())
        diss = float(np.sum(wts.ravel() * self.Mt * law.dissipation(v, T, p) / v))
        return {"input_flux": supply, "wall_loss": loss, "into_bed": into_bed,
                "dissipation": diss, "relative_imbalance": (into_bed - diss) / supply}

    def upward_flux(self, Y) -> np.ndarray:
        """Upward flux of pseudo-thermal energy at heights Y (units of Q_t), from the
        integrated balance: the flux into the bed at the plate (input minus wall loss,
        forms.constitutive.plate_energy_flux), minus dissipation below Y. At Y = 0 this is
        the flux just above the plate; the input itself is Q_t."""
        p = self._params()
        s_targets = self.map.s_of_Y(Y)
        bal = self.energy_balance()
        xi, wt = np.polynomial.legendre.leggauss(16)
        out = np.empty_like(s_targets)
        ev = self.evaluator
        # cumulative dissipation per cell, then a partial cell
        pts, wts = ev.gauss()
        v, T = self.v_of_s(pts.ravel()), self.T_of_s(pts.ravel())
        dens = (self.Mt * law.dissipation(v, T, p) / v).reshape(pts.shape)
        cum = np.concatenate([[0.0], np.cumsum(np.sum(wts * dens, axis=1))])
        for i, s in enumerate(s_targets):
            k = int(ev.locate(np.array([s]))[0])
            a = ev.left[k]
            q = a + 0.5 * (s - a) * (xi + 1)
            vq, Tq = self.v_of_s(q), self.T_of_s(q)
            part = 0.5 * (s - a) * np.sum(wt * self.Mt * law.dissipation(vq, Tq, p) / vq)
            out[i] = bal["into_bed"] - (cum[k] + part)
        return out

    def mass_residual(self) -> float:
        """|M_t - (H/d_p) int_0^1 v dY| / M_t with the integral taken in Y (eq 18): Gauss
        points in Y on the image of every cell, mapped back through s(Y). In the mass
        coordinate the constraint holds by construction; this checks the map Y <-> s and
        the evaluation of profiles in Y that every output goes through."""
        Yn = self.node_Y()
        # v(Y) can change by orders of magnitude inside one cell of a dilute bed.
        xi, wt = np.polynomial.legendre.leggauss(40)
        a, b = Yn[:-1, None], Yn[1:, None]
        Yq = 0.5 * (a + b) + 0.5 * (b - a) * xi[None, :]
        v, _ = self.profiles(Yq.ravel())
        integral = float(np.sum(0.5 * (b - a) * wt[None, :] * v.reshape(Yq.shape)))
        return abs(self.Mt - self.H_over_dp * integral) / self.Mt

    def validate(self):
        """A converged Newton iteration is not yet a solution: the state must close its own
        energy balance, evaluated independently of the weak form (post-processing quadrature;
        cheap, so every solve checks it; the mass constraint in Y is checked where profiles
        in Y are reported, as_dict).
        The global energy balance holds to round-off for the discrete solution up to the
        quadrature error of coarse meshes; an iterate stuck where the equations degenerate
        (e.g. M_t so small that every term is below round-off) fails it by O(1)."""
        H = self.H_over_dp
        if not (math.isfinite(H) and H > 0):
            raise SolverError(f"the base state at (M_t, Q_t) = ({self.Mt:g}, {self.Qt:g}) has no "
                              f"finite bed height (H/d_p = {H!r}): not a solution")
        bal = self.energy_balance()
        imbalance = bal["relative_imbalance"]
        if not (math.isfinite(imbalance) and abs(imbalance) <= IMBALANCE_TOL):
            raise SolverError(
                f"the base state at (M_t, Q_t) = ({self.Mt:g}, {self.Qt:g}) fails its own energy "
                f"balance: input {bal['input_flux']:.6g}, wall loss {bal['wall_loss']:.6g}, "
                f"dissipation {bal['dissipation']:.6g} (relative imbalance {imbalance:.1e} > "
                f"{IMBALANCE_TOL:.0e}); Newton stopped on an iterate that is not a solution "
                "(parameters far outside the model's range, or a mesh too coarse: raise --cells)")

    def _checked_mass_residual(self) -> float:
        """The mass constraint in Y (a check of the s <-> Y map every profile in Y goes
        through): a record whose profiles fail it is an error, not an answer."""
        mass = self.mass_residual()
        if not (math.isfinite(mass) and mass <= MASS_TOL):
            raise SolverError(
                f"the base state at (M_t, Q_t) = ({self.Mt:g}, {self.Qt:g}) fails the mass "
                f"constraint in Y (relative residual {mass:.1e} > {MASS_TOL:.0e}): the bed is so "
                f"dilute (H/d_p = {self.H_over_dp:.3g}) that its profiles in Y are not resolved "
                "by this mesh (raise --cells or --grading)")
        return mass

    def warnings(self) -> list[str]:
        """Where the state, although converged, lies outside the model's comfortable range."""
        out = []
        v_top = float(self.v_of_s(np.array([1.0]))[0])
        if v_top < DILUTE_WARN:
            out.append(f"extremely dilute top: v = {v_top:.1e} at the free surface and H/d_p = "
                       f"{self.H_over_dp:.3g}; the continuum closures lose meaning there and the "
                       "thin atmosphere needs a check of the error estimate")
        return out

    def as_dict(self, at=None) -> dict:
        """The JSON record of `fem-granular base --json`."""
        Y = self.node_Y() if at is None else np.asarray(at, dtype=float)
        v, T = self.profiles(Y)
        Yc, vmax = self.v_max()
        m = self.material
        out = {
            "Mt": self.Mt, "Qt": self.Qt,
            "parameters": m.as_dict(),
            "H_over_dp": self.H_over_dp,
            "H": self.H,
            "C": self.C,
            "m_p_kg_per_m2": self.Mt * m.rho_p * m.d_p,
            "Q0_W_per_m2": self.Qt * m.rho_p * (m.d_p * m.g) ** 1.5,
            "Y": Y.tolist(), "v": v.tolist(), "T": T.tolist(),
            "v_max": {"Y": Yc, "v": vmax},
            "top_pressure": float(law.top_pressure(v[-1] if Y[-1] == 1.0 else self.profiles([1.0])[0][0],
                                                  self._params())),
            "mass_residual": self._checked_mass_residual(),
            "warnings": self.warnings(),
            "energy_balance": self.energy_balance(),
            "solver": {"cells": self.cells, "degree": self.degree, "grading": self.grading,
                       "newton_iterations": self.newton_iterations,
                       "continuation_steps": self.continuation_steps,
                       "newton_range": self.newton_range,
                       "runtime_s": self.runtime_s},
        }
        _assert_finite(out)
        return out


def _assert_finite(obj, path="result"):
    """No NaN or infinity ever leaves as a result."""
    if isinstance(obj, dict):
        for k, x in obj.items():
            _assert_finite(x, f"{path}.{k}")
    elif isinstance(obj, (list, tuple)):
        for i, x in enumerate(obj):
            _assert_finite(x, f"{path}[{i}]")
    elif isinstance(obj, float) and not math.isfinite(obj):
        raise SolverError(f"non-finite value in {path}: the solution is not trustworthy")


class BaseStateSolver:
    """Compiles the base-state form once on the mesh of `resolution`, then solves for any
    (M_t, Q_t, material) by continuation."""

    def __init__(self, resolution: Resolution = DEFAULT_RESOLUTION,
                 material: Material = Material(), comm=MPI.COMM_SELF):
        # Failed Newton attempts are part of step halving; dolfinx's own warning about
        # each would only be noise.
        log.set_log_level(log.LogLevel.ERROR)
        if not isinstance(resolution, Resolution):
            from .errors import InputError
            raise InputError(f"resolution must be a Resolution, got {resolution!r}")
        self.resolution = resolution
        self.cells, self.degree, self.grading = resolution.cells, resolution.degree, resolution.grading
        self.material = material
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
        a, theta = ufl.split(self.u)
        z, w = ufl.TestFunctions(self.space)
        dx, ds_plate, ds_top = self.imesh.measures(quadrature_degree(self.degree))
        F = base_forms.residual(solids_fraction(a, c["v_m"]), temperature(theta), z, w,
                                c["Mt"], c["Qt"], params, dx, ds_plate, ds_top)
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
        self._iterate_range = (np.minimum(lo, [arr[0::2].min(), arr[1::2].min()]),
                               np.maximum(hi, [arr[0::2].max(), arr[1::2].max()]))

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
        top = cf.top_pressure(vg, p)
        f1 = cf.f1(vg, p)

        def guess(x):
            P = top + state["Mt"] * (1 - x[0])
            return np.vstack([np.full_like(x[0], a0), np.log(P / f1)])

        self.u.interpolate(guess)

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
        visited = {"v_min": float(solids_fraction(lo[0], material.v_m)),
                   "v_max": float(solids_fraction(hi[0], material.v_m)),
                   "T_min": float(temperature(lo[1])), "T_max": float(temperature(hi[1]))}
        state = BaseState(Mt=float(Mt), Qt=float(Qt), material=material,
                          resolution=self.resolution, function=result,
                          evaluator=self.evaluator, newton_iterations=iterations,
                          continuation_steps=steps, runtime_s=runtime, newton_range=visited)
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

        v = solids_fraction(self.u.x.array.real[0::2], last["v_m"])
        gap = 1.0 - float(np.max(v)) / last["v_m"]
        cause = ""
        if gap < 1e-3:
            cause = (f"; the bed approaches close packing along the path (1 - v/v_m = {gap:.1e} "
                     "at the last converged point), where g0 diverges and the kinetic-theory "
                     "base state stops being computable")
        if float(np.min(v)) < DILUTE_WARN:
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
        v = solids_fraction(arr.real[0::2], target["v_m"])
        gap = 1.0 - float(np.max(v) / target["v_m"])
        if gap < 1.0 - CLOSE_PACKING_WARN:
            s = self.space.sub(0).collapse()[0].tabulate_dof_coordinates()[:, 0]
            k = int(np.argmax(v))
            self._state = None
            raise SolverError(
                f"the bed reaches close packing at (M_t, Q_t) = ({target['Mt']:g}, "
                f"{target['Qt']:g}): 1 - v/v_m = {gap:.1e} < {1.0 - CLOSE_PACKING_WARN:.0e} at mass "
                f"fraction s = {s[k]:.3f} (0 plate, 1 surface), where g0 = {3.0 / gap:.0e} is far "
                "outside the kinetic theory's range (and its double-precision error grows like "
                "1e-16 / (1 - v/v_m)); no base state is reported: raise Q_t or lower M_t")

def error_estimate(fine: BaseState, coarse: BaseState, heights: int = 201) -> dict:
    """Self-convergence estimate of `fine` from a solve on fewer cells (same degree): the
    drift between them divided by 2^r - 1 per halving, r the observed order (2p for H, an
    integral of the solution; p + 1 for the profiles in the max norm; tests check both)."""
    if fine.degree != coarse.degree:
        raise ValueError("error_estimate compares two resolutions of the same degree")
    halvings = math.log2(fine.cells / coarse.cells)
    p = fine.degree
    Y = np.linspace(0.0, 1.0, heights)
    vf, Tf = fine.profiles(Y)
    vc, Tc = coarse.profiles(Y)
    drift_H = abs(fine.H_over_dp - coarse.H_over_dp) / fine.H_over_dp
    drift_v = float(np.max(np.abs(vf - vc) / vf))
    drift_T = float(np.max(np.abs(Tf - Tc) / Tf))
    profile_factor = 2.0 ** ((p + 1) * halvings) - 1.0
    return {"H_rel": drift_H / (2.0 ** (2 * p * halvings) - 1.0),
            "v_rel": drift_v / profile_factor, "T_rel": drift_T / profile_factor,
            "coarse_cells": coarse.cells,
            "method": "relative drift against coarse_cells / (2^(rate * halvings) - 1), "
                      "rate 2p for H and p+1 for the profiles"}
