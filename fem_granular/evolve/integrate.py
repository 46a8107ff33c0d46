"""Nonlinear evolution of the layer (K_x = 0) from its base state: PETSc TS on the
Lagrangian problem (fem_granular.evolve.lagrangian, forms.lagrangian).

The semi-discrete system is F(t, x, x_t) = 0, the residual and Jacobian assembled by
dolfinx; PETSc TS integrates it with options prefix TS_PREFIX (`-fem_granular_evolve_ts_type
bdf`, `..._ts_rtol`, `..._ts_adapt_type none`, `..._snes_monitor` all work). The default is
ARKIMEX L2 used fully implicitly: second order, L-stable, with an embedded first-order error
estimate driving the basic step controller. It is a one-step method, so the state of a run
is (t, x, next dt) and nothing else: that is what a checkpoint holds, and every CHECKPOINT
steps the integrator is restarted from exactly that (in an uninterrupted run too), so a
resumed run repeats the uninterrupted one step for step.

Tolerances are relative to the perturbation (`tol` relative, `tol * amplitude` absolute):
the unknowns are departures from the base state in V, logit v and log T*, scale-free and
zero at the base state, so an absolute tolerance fixed in these units would be either
meaningless for a 1e-4 perturbation or wasteful for an O(1) one.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from fem_granular.core import compat
from fem_granular.core import InputError, OutputError, SolverError
from fem_granular.evolve import checkpoint
from fem_granular.evolve.checkpoint import Run
from fem_granular.evolve.lagrangian import DensityProbe, LagrangianProblem, check_physical, leading_mode
from fem_granular.evolve.ts import (CHECKPOINT, TS_OPTIONS, TS_PREFIX, SteppedTS, check_run,
                                    make_ts)
from fem_granular.core import Material, Resolution

FRAMES = 400                 # profiles kept for the images, XDMF and GIF
PROFILE_POINTS = 161         # mass coordinates of each stored profile
HISTORY = ("t", "step", "dt", "height", "v_plate", "T_plate", "v_top", "T_top", "V_top",
           "E_kin", "E_th", "E_pot", "input", "wall_loss", "dissipation", "surface_work",
           "balance_power", "energy_residual", "perturbation_norm")


@dataclasses.dataclass(frozen=True)
class EvolveConfig:
    Mt: float
    Qt: float
    material: Material = Material()
    resolution: Resolution = Resolution()
    amplitude: float = 1e-4
    t_end: float | None = None       # default: from the leading eigenvalue (default_t_end)
    perturb: str = "mode"            # "mode" | "random" | "none"
    seed: int = 0
    tol: float = 1e-6
    max_steps: int = 100_000
    dt0: float | None = None         # first step (default tol-based)
    fixed_dt: float | None = None    # fixed steps (order measurements), no error control

    def key_inputs(self) -> dict:
        """Everything that determines the trajectory (t_end and max_steps may change on
        resume: they only say where to stop), the code version, the physics and the PETSc
        options that change numbers included (fem_granular.evolve.checkpoint)."""
        from fem_granular.core.provenance import result_key

        d = dataclasses.asdict(self)
        d.pop("t_end"), d.pop("max_steps")
        d["material"] = {k: repr(float(v)) for k, v in self.material.as_dict().items()}
        d["resolution"] = self.resolution.as_dict()
        d = json.loads(json.dumps(d, sort_keys=True, default=str))
        return {**d, **result_key(checkpoint.EVOLVE_VERSION)}

    def key(self, inputs: dict | None = None) -> str:
        inputs = self.key_inputs() if inputs is None else inputs
        return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()[:16]


def check_config(cfg: EvolveConfig):
    from fem_granular.core.budget import check_evolution

    check_run(cfg.amplitude, cfg.perturb, cfg.tol, cfg.t_end)
    for name in ("dt0", "fixed_dt"):
        x = getattr(cfg, name)
        if x is not None and not (math.isfinite(x) and x > 0):
            raise InputError(f"{name} must be a positive number, got {float(x)!r}")
    check_evolution(cfg.max_steps, cfg.resolution.cells * cfg.resolution.degree, FRAMES,
                    PROFILE_POINTS)


def default_t_end(omega: complex) -> float:
    """Long enough for the leading mode to change by e^12 (decay to ~1e-5 of its start, or
    growth through saturation from a small amplitude), within [20, 2e4]."""
    rate = abs(omega.real)
    return float(min(max(12.0 / max(rate, 1e-12), 20.0), 2e4))



class Integrator(SteppedTS):
    """PETSc TS on a LagrangianProblem whose base state is set."""

    def __init__(self, problem: LagrangianProblem, atol: float, rtol: float,
                 fixed_dt: float | None = None):
        self.problem = problem
        self.f = compat.create_vector(problem.F)
        self.A = compat.create_matrix(problem.J)
        self.x = self.f.duplicate()
        self.ts = make_ts(MPI.COMM_SELF, self._ifunction, self.f, self._ijacobian, self.A,
                          dict(TS_OPTIONS, ts_rtol=rtol, ts_atol=atol), fixed_dt)
        # petsc4py before 3.20 has no TS.getAdapt: the adaptor setFromOptions chose is the
        # user's option if given, else the default
        self.adapt_type = PETSc.Options().getString(TS_PREFIX + "ts_adapt_type",
                                                    TS_OPTIONS["ts_adapt_type"]
                                                    if fixed_dt is None else "none")
        self.evaluations = 0

    def _ifunction(self, ts, t, x, xdot, f):
        self.evaluations += 1
        f.array[:] = self.problem.residual(x.array_r, xdot.array_r)

    def _ijacobian(self, ts, t, x, xdot, shift, J, P):
        self.problem.jacobian(P, x.array_r, xdot.array_r, shift)
        if J != P:
            J.assemble()
        return True

    def restart(self, t: float, x: np.ndarray, dt: float, step: int):
        """The integrator's whole state: time, solution, next step (module docstring)."""
        self.x.array[:] = x
        self._restart_at(t, dt, step)

    def solution(self) -> np.ndarray:
        return self.ts.getSolution().array_r.copy()

    def settings(self) -> dict:
        """What the TS and its SNES actually use, read back after setFromOptions (the
        user's options for TS_PREFIX included), not the defaults asked for."""
        rtol, atol = self.ts.getTolerances()
        snes_rtol, snes_atol, _, snes_max_it = self.ts.getSNES().getTolerances()
        return {"type": self.kind(), "rtol": _scalar(rtol), "atol": _scalar(atol),
                "adapt": (self.ts.getAdapt().getType() if hasattr(self.ts, "getAdapt")
                          else self.adapt_type),
                "snes": {"type": self.ts.getSNES().getType(), "rtol": float(snes_rtol),
                         "atol": float(snes_atol), "max_it": int(snes_max_it)}}


def _scalar(tol):
    """A TS tolerance: a number, or (vector tolerances) the largest entry."""
    if isinstance(tol, PETSc.Vec):
        return float(np.max(np.abs(tol.array_r)))
    return float(tol)


def initial_state(problem: LagrangianProblem, cfg: EvolveConfig, mode) -> np.ndarray:
    """Base state (zero departures) plus the perturbation, scaled to `amplitude` in the norm
    of LagrangianProblem.scalars (L2 over s of the logit-v and log-T* departures)."""
    n = problem.u.x.array.size
    x = np.zeros(n, dtype=PETSc.ScalarType)
    if cfg.perturb == "none" or cfg.amplitude == 0.0:
        return x
    if cfg.perturb == "mode":
        vec = np.asarray(mode.vector)
        dens = vec[problem.offsets[1]]
        k = int(np.argmax(np.abs(dens)))
        q = np.real(vec * np.conj(dens[k]) / abs(dens[k]))
    else:
        rng = np.random.default_rng(cfg.seed)
        q = np.zeros(n)
        for field in (1, 2):
            dofs = problem.offsets[field]
            s = problem.field_coordinates(field)
            c = rng.standard_normal(6) / np.arange(1, 7)
            q[dofs] = sum(ck * np.cos(k * np.pi * s) for k, ck in enumerate(c))
    q[problem.plate_dofs] = 0.0
    norm = problem.scalars(q.astype(PETSc.ScalarType))["norm"]
    if norm == 0.0:
        raise SolverError("the initial perturbation has zero norm")
    return (q * (cfg.amplitude / norm)).astype(PETSc.ScalarType)


def energy(sc: dict) -> float:
    return sc["E_kin"] + sc["E_th"] + sc["E_pot"]


def power(sc: dict) -> float:
    """dE/dt of forms.lagrangian's budget (units of Q_t). Its columns are the residual's own
    terms (forms.lagrangian.fluxes): "wall_loss" is all the plate takes back
    (forms.constitutive.plate_energy_loss), so a term added to the plate condition is in it."""
    return (sc["input"] - sc["wall_loss"] - sc["dissipation"] - sc["surface_work"]
            + sc["balance_power"])


# The energy budget's closure, max |energy_residual| (E - E(0) - the time integral of the
# power, relative to the energy fed in). Measured at (3, 19.83) over t in [0, 20]: 4e-11 at
# the defaults (amplitude 1e-4, tol 1e-6), 2e-6 at amplitude 0.3, 1.4e-4 at tol 1e-2 and
# 3.2e-3 at the loosest tolerance (0.1) with amplitude 0.3: at most about 2 tol, the time
# discretisation's error. Past ENERGY_WARN_FACTOR * tol the record warns; past ENERGY_TOL
# (above any legitimate run, far below the 0.13 a plate term missing from the budget
# gave) the run is a failure: the budget does not describe the equations integrated.
ENERGY_WARN_FACTOR = 10.0
ENERGY_TOL = 1e-2


def energy_budget_check(residuals, tol: float) -> tuple[float, str | None, str | None]:
    """(max |energy_residual|, a warning or None, a failure cause or None) of a history's
    energy_residual column for a run at relative tolerance `tol`."""
    worst = float(np.max(np.abs(np.asarray(residuals, float)))) if len(residuals) else 0.0
    if not math.isfinite(worst) or worst > ENERGY_TOL:
        return worst, None, (f"the energy budget does not close: max |energy residual| "
                             f"{worst:.3g} > {ENERGY_TOL:g} of the energy fed in (a term of the "
                             "equations outside forms.lagrangian.fluxes, or a failed integration)")
    if worst > ENERGY_WARN_FACTOR * tol:
        return worst, (f"the energy budget closes only to {worst:.2g} of the energy fed in, more "
                       f"than {ENERGY_WARN_FACTOR:g} x the tolerance {tol:g} (an error past "
                       f"{ENERGY_TOL:g})"), None
    return worst, None, None


# ---- the run ------------------------------------------------------------------------------------


@dataclasses.dataclass
class Setup:
    """What a run needs before its first step: the problems with their base states, the
    leading moving-surface and flat-surface K_x = 0 eigenvalues."""

    problem: LagrangianProblem
    mode: object                  # lagrangian.LeadingMode
    flat: object                  # spectrum.Eigenvalue (or None): the leading vertical mode
    setup_s: float
    flat_shear: list = dataclasses.field(default_factory=list)   # the flat lid's U-shear modes


def prepare(cfg: EvolveConfig, flat: bool = True) -> Setup:
    check_config(cfg)
    t0 = time.perf_counter()
    fine = LagrangianProblem(cfg.resolution, cfg.material)
    fine.base(cfg.Mt, cfg.Qt, cfg.material)
    coarse = None
    if cfg.resolution.cells >= 4:
        coarse = LagrangianProblem(cfg.resolution.with_cells(cfg.resolution.cells // 2),
                                   cfg.material)
        coarse.base(cfg.Mt, cfg.Qt, cfg.material)
    mode = leading_mode(fine, coarse)
    leading_flat, shear = None, []
    if flat:
        from fem_granular.eigen import Spectrum, leading_layer_mode

        spectrum = Spectrum(cfg.resolution, cfg.material)
        spectrum.set_point(cfg.Mt, cfg.Qt, cfg.material)
        # the vertical mode, as the moving surface's (LeadingMode) is: at K_x = 0 a U-shear
        # mode may lead the flat lid's spectrum, and it is no mode of the 1D evolution
        leading_flat, shear = leading_layer_mode(spectrum)
    return Setup(fine, mode, leading_flat, time.perf_counter() - t0, shear)


class Interrupted(Exception):
    """Raised by `integrate` after `stop_after` steps (tests of resuming)."""


def check_resume(out: Path, cfg: EvolveConfig):
    """Refuse (InputError) before any work a --resume whose checkpoint is damaged or belongs
    to another run."""
    inputs = cfg.key_inputs()
    checkpoint.read(Path(out) / "checkpoint.npz", cfg.key(inputs), inputs, None,
                    PROFILE_POINTS, len(HISTORY))


def _row(problem, sc, t, step, dt, run: Run):
    E = energy(sc)
    resid = (E - run.energy0 - run.work) / max(run.input_total, 1e-300) if run.input_total else 0.0
    return [t, step, dt, sc["height"], sc["v_plate"], sc["T_plate"], sc["v_top"], sc["T_top"],
            sc["V_top"], sc["E_kin"], sc["E_th"], sc["E_pot"], sc["input"], sc["wall_loss"],
            sc["dissipation"], sc["surface_work"], sc["balance_power"], resid,
            sc["norm"]]


def integrate(setup: Setup, cfg: EvolveConfig, out: Path | None, resume: bool = False,
              progress=None, stop_after: int | None = None) -> dict:
    """Integrate to t_end (or max_steps); returns {"run", "t_end", "failure", "integrator",
    "runtime_s"}. A checkpoint goes to out/checkpoint.npz every CHECKPOINT steps."""
    problem = setup.problem
    t_end = cfg.t_end or default_t_end(setup.mode.omega)
    atol = cfg.tol * max(cfg.amplitude, 1e-6)
    integ = Integrator(problem, atol=atol, rtol=cfg.tol, fixed_dt=cfg.fixed_dt)
    s_prof = np.linspace(0.0, 1.0, PROFILE_POINTS)
    inputs = cfg.key_inputs()
    key = cfg.key(inputs)
    ckpt = None if out is None else Path(out) / "checkpoint.npz"
    t0 = time.perf_counter()
    if resume and ckpt is not None and ckpt.exists():
        run = checkpoint.load(ckpt, cfg.key(inputs), inputs, problem.u.x.array.size,
                              PROFILE_POINTS, len(HISTORY))
    else:
        x0 = initial_state(problem, cfg, setup.mode)
        sc = problem.scalars(x0)
        dt0 = cfg.fixed_dt or cfg.dt0 or min(1e-3, t_end / 100)
        run = Run(t=0.0, x=x0, dt=dt0, step=0, history=[], frames=[], energy0=energy(sc),
                  work=0.0, input_total=0.0, next_frame=0.0)
        run.history.append(_row(problem, sc, 0.0, 0, 0.0, run))
    run.history_x0 = initial_state(problem, cfg, setup.mode)
    density = DensityProbe(problem)
    if progress is not None:
        progress.update(run.t)
    failure = None
    sc_prev = problem.scalars(run.x)
    steps_here = 0
    try:
        while run.t < t_end * (1 - 1e-12) and run.step < cfg.max_steps:
            if run.step % CHECKPOINT == 0:
                integ.restart(run.t, run.x, run.dt, run.step)
                if run.t >= run.next_frame:
                    run.frames.append((run.t, *problem.profiles(run.x, s_prof)))
                    run.next_frame = run.t + t_end / FRAMES
                if ckpt is not None:
                    checkpoint.save(ckpt, run, key, inputs)
                if stop_after is not None and steps_here >= stop_after:
                    raise Interrupted(run.t)
            t_prev = run.t
            t, dt_next = integ.step(cfg.fixed_dt or (t_end - run.t))
            x = integ.solution()
            s_d, v_d = density(x)
            check_physical(problem, x, t, s_d, v_d)
            sc = problem.scalars(x)
            h = t - t_prev
            run.work += 0.5 * h * (power(sc_prev) + power(sc))
            run.input_total += 0.5 * h * (sc_prev["input"] + sc["input"])
            run.t, run.x, run.dt, run.step = t, x, (cfg.fixed_dt or dt_next), run.step + 1
            steps_here += 1
            run.history.append(_row(problem, sc, t, run.step, h, run))
            if run.t >= run.next_frame and run.step % CHECKPOINT != 0:
                run.frames.append((run.t, *problem.profiles(x, s_prof)))
                run.next_frame = run.t + t_end / FRAMES
            sc_prev = sc
            if progress is not None:
                progress.update(h)
    except OutputError:
        raise            # a file that cannot be written is not an outcome of the physics
    except SolverError as exc:
        failure = str(exc)
    except PETSc.Error as exc:
        failure = (f"the time integrator failed at t = {run.t:.6g} (PETSc error "
                   f"{getattr(exc, 'ierr', exc)}): the step could not be made small enough")
    if not run.frames or run.frames[-1][0] < run.t:
        run.frames.append((run.t, *problem.profiles(run.x, s_prof)))
    return {"run": run, "t_end": t_end, "failure": failure, "integrator": integ.kind(),
            "settings": integ.settings(), "evaluations": integ.evaluations,
            "runtime_s": time.perf_counter() - t0}
