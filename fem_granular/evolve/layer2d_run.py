"""Time integration of the (X, Y) layer (fem_granular.evolve.layer2d) by PETSc TS.

The semi-discrete system is F(t, x, x_t) = 0 with the constraint's slave and Dirichlet rows
made trivial (LayerProblem.residual); PETSc TS integrates it under the options prefix of the
1D command, TS_PREFIX (`-fem_granular_evolve_ts_type bdf`, `..._ts_rtol`, ...), by default
ARKIMEX L2 used fully implicitly (second order, L-stable, embedded error estimate), LU by
MUMPS under MPI. As in fem_granular.evolve.integrate, the state of a run is (t, x, next dt):
every CHECKPOINT steps the integrator restarts from exactly that, in an uninterrupted run too,
so a resumed run repeats the history step for step.

Tolerances are relative to the perturbation (`tol` relative, `tol * amplitude` absolute),
for the reason given in fem_granular.evolve.integrate.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import time
from pathlib import Path

import numpy as np
from petsc4py import PETSc

from fem_granular.core import InputError, Material, Resolution, SolverError, compat
from fem_granular.core.provenance import forms_hash, package_version, result_options
from fem_granular.evolve.ts import CHECKPOINT, TS_OPTIONS, SteppedTS, check_run, make_ts
from fem_granular.evolve.layer2d import DensityCheck, LayerProblem
from fem_granular.evolve.layer2d_sample import BoxSampler

# X-harmonics whose amplitudes the history records: the surface's up to 12 (a box of several
# wavelengths, where the one that is selected matters), the fields' up to 3.
MODES = {"h": 12, "v": 3, "T": 3, "U": 3, "V": 3}
AMPLITUDE_COLUMNS = tuple(f"{f}_{n}" for f, m in MODES.items() for n in range(1, m + 1))
HISTORY = (("t", "step", "dt") + AMPLITUDE_COLUMNS
           + ("E_kin", "E_th", "E_pot", "input", "wall_loss", "dissipation", "surface_work",
              "balance_power", "energy_residual", "mass", "mean_height", "perturbation_norm"))
FRAMES = 120       # sampled states kept for the images and the animation
# The box's LU factorisation is most of a step; Newton keeps its Jacobian and factorisation
# for several iterations, across stages and steps, and GMRES preconditioned by that
# factorisation makes up for its age (measured: 3-4 times fewer seconds a step, the same
# history). `-fem_granular_evolve_snes_lag_jacobian 1` restores plain Newton.
LAGGED_JACOBIAN = {"snes_lag_jacobian": 8, "snes_lag_jacobian_persists": "",
                   "snes_lag_preconditioner": 8, "snes_lag_preconditioner_persists": "",
                   "ksp_type": "gmres"}


@dataclasses.dataclass(frozen=True)
class LayerConfig:
    """One (X, Y) run: operating point, material, the box (period L, nx cells in X) and the
    1D resolution in s, the initial perturbation, the end time and the tolerance."""

    Mt: float
    Qt: float
    length: float
    nx: int
    material: Material = Material()
    resolution: Resolution = Resolution(cells=24, degree=3, grading=3.0)
    amplitude: float = 1e-4
    perturb: str = "mode"            # "mode" | "random" | "none"
    seed: int = 0
    t_end: float = 50.0
    tol: float = 1e-6
    max_steps: int = 100_000
    fixed_dt: float | None = None

    def key(self) -> str:
        """What determines the trajectory (t_end and max_steps only say where to stop), with
        the code, the physics and the PETSc options that change results."""
        d = dataclasses.asdict(self)
        d.pop("t_end"), d.pop("max_steps")
        d["material"] = self.material.as_dict()
        d["provenance"] = {"version": package_version(), "physics": forms_hash(),
                           "options": result_options(), "history": list(HISTORY)}
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]


def check_config(cfg: LayerConfig):
    if not (math.isfinite(cfg.length) and cfg.length > 0):
        raise InputError(f"the period L must be a positive number, got {cfg.length!r}")
    if not (isinstance(cfg.nx, int) and 2 <= cfg.nx <= 4096):
        raise InputError(f"--nx must be an integer from 2 to 4096, got {cfg.nx!r}")
    check_run(cfg.amplitude, cfg.perturb, cfg.tol, cfg.t_end)


class TimeStepper(SteppedTS):
    """PETSc TS on a problem with residual(x, xdot, f) and jacobian(A, x, xdot, shift)
    methods and vectors of its own (new_vector, new_matrix)."""

    def __init__(self, problem, atol: float, rtol: float, fixed_dt: float | None = None):
        self.problem = problem
        self.f = problem.new_vector()
        self.A = problem.new_matrix()
        self.x = self.f.duplicate()
        comm = problem.mesh.comm
        defaults = dict(TS_OPTIONS, ts_rtol=rtol, ts_atol=atol, **LAGGED_JACOBIAN)
        if comm.size > 1:
            defaults["pc_factor_mat_solver_type"] = "mumps"
        self.ts = make_ts(comm, self._ifunction, self.f, self._ijacobian, self.A, defaults,
                          fixed_dt)
        self._exclude_slaves_from_error()
        self.evaluations = 0

    def _exclude_slaves_from_error(self):
        """The step's error norm over the unknowns only. A slave of the periodic constraint is
        no unknown: its row drives it toward its master, one Newton iteration behind, so the
        two embedded solutions differ there by the last update, not by the truncation error
        (under mpirun, where masters sit on other ranks, by enough that every step was
        rejected at t = 0). The tolerances stay those the options set (the user's win)."""
        rtol, atol = (float(np.max(np.atleast_1d(v))) for v in self.ts.getTolerances())
        self.rtol, self.atol = rtol, atol
        slaves = getattr(self.problem, "slaves", None)
        if slaves is None:
            return
        vectors = []
        for value in (rtol, atol):
            v = self.x.duplicate()
            v.set(value)
            n = v.getLocalSize()
            v.array[slaves[slaves < n]] = 1e300      # a weight of zero in the error norm
            vectors.append(v)
        self.ts.setTolerances(rtol=vectors[0], atol=vectors[1])

    def _ifunction(self, ts, t, x, xdot, f):
        self.evaluations += 1
        self.problem.residual(x, xdot, f)

    def _ijacobian(self, ts, t, x, xdot, shift, J, P):
        self.problem.jacobian(P, x, xdot, shift)
        if J != P:
            J.assemble()
        return True

    def restart(self, t: float, x: PETSc.Vec, dt: float, step: int):
        x.copy(self.x)
        self._restart_at(t, dt, step)

    def tolerances(self) -> dict:
        """What the TS actually uses, after the user's options."""
        return {"type": self.kind(), "rtol": self.rtol, "atol": self.atol}


# ---- initial states ---------------------------------------------------------------------
def initial_state(problem: LayerProblem, cfg: LayerConfig, mode=None) -> PETSc.Vec:
    """The base state (zero departures) plus the perturbation scaled to `amplitude` in the
    norm of `perturbation_norm`: the leading eigenvector of the linearisation (`mode`, real
    part), or a smooth random field (a few X-harmonics times a few cosines in s, in the
    departures of logit v and log T*)."""
    x = problem.new_vector()
    x.set(0.0)
    if cfg.perturb == "none" or cfg.amplitude == 0.0:
        return x
    if cfg.perturb == "mode":
        if mode is None:
            raise SolverError("a mode perturbation needs the leading eigenvector")
        mode.copy(x)
    else:
        rng = np.random.default_rng(cfg.seed)
        K = 2.0 * math.pi / problem.length
        coeffs = rng.standard_normal((2, 6, 4, 2)) / np.arange(1, 7)[None, :, None, None]
        for j, field in enumerate((2, 3)):
            space, dofs = problem.space.sub(field).collapse()
            X, s = space.tabulate_dof_coordinates()[:, 0], space.tabulate_dof_coordinates()[:, 1]
            dofs = np.asarray(dofs, dtype=np.int64).ravel()
            n = x.getLocalSize()
            keep = dofs < n
            val = np.zeros(dofs.size)
            for m in range(1, 7):
                for k in range(4):
                    c, d = coeffs[j, m - 1, k]
                    val += (c * np.cos(m * K * X) + d * np.sin(m * K * X)) * np.cos(k * math.pi * s)
            x.array[dofs[keep]] = val[keep]
    compat.mpc_set_slaves(problem.mpc, x)
    norm = perturbation_norm(problem, x)
    if norm == 0.0:
        raise SolverError("the initial perturbation has zero norm")
    if cfg.perturb == "mode" and norm < 1e-3 * x.norm():
        # A mode that barely moves v and T (the X-independent shear U(s)) would be scaled up
        # by orders of magnitude in the fields the norm does not see.
        raise SolverError("the mode hardly perturbs v and T (perturbation_norm is "
                          f"{norm / x.norm():.1e} of its size): it cannot be scaled by that norm")
    x.scale(cfg.amplitude / norm)
    return x


def perturbation_norm(problem: LayerProblem, x: PETSc.Vec) -> float:
    """sqrt of the box mean of int (a1^2 + theta1^2) ds: the departures of logit v and log T*
    (the norm of the 1D problem, fem_granular.evolve.lagrangian, averaged over X)."""
    return problem.budget(x)["perturbation_norm"]


# ---- the run --------------------------------------------------------------------------------
@dataclasses.dataclass
class Run:
    """Everything a run has produced so far (what a checkpoint holds)."""

    t: float
    x: np.ndarray              # local part of the solver's vector
    dt: float
    step: int
    history: list
    frames: list               # (t, sampled fields dict)
    states: list               # (t, PETSc Vec) for the time series
    energy0: float
    work: float
    input_total: float
    next_frame: float


def energy(b: dict) -> float:
    return b["E_kin"] + b["E_th"] + b["E_pot"]


def power(b: dict) -> float:
    """de/dt of the budget (forms.layer2d; LayerProblem.budget), units of Q_t."""
    return b["input"] - b["wall_loss"] - b["dissipation"] - b["surface_work"] + b["balance_power"]


def _row(b: dict, amps: dict, t: float, step: int, dt: float, run: Run) -> list:
    resid = (energy(b) - run.energy0 - run.work) / run.input_total if run.input_total else 0.0
    return ([t, step, dt] + [amps[c] for c in AMPLITUDE_COLUMNS]
            + [b["E_kin"], b["E_th"], b["E_pot"], b["input"], b["wall_loss"], b["dissipation"],
               b["surface_work"], b["balance_power"], resid, b["mass"], b["mean_height"],
               b["perturbation_norm"]])


def _vec(problem, array) -> PETSc.Vec:
    x = problem.new_vector()
    x.array[:] = array
    return x


def _save_checkpoint(path: Path, run: Run, key: str, comm):
    """Rank 0 writes the gathered state (the solver's vector in global order)."""
    from fem_granular.core.files import atomic_path

    parts = comm.gather(np.asarray(run.x), root=0)
    if comm.rank != 0:
        return
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, key=key, t=run.t, x=np.concatenate(parts), dt=run.dt, step=run.step,
                     sizes=np.array([p.size for p in parts]),
                     history=np.array(run.history, dtype=float),
                     scalars=np.array([run.energy0, run.work, run.input_total, run.next_frame]))


def _load_checkpoint(path: Path, key: str, comm) -> Run:
    data = None
    if comm.rank == 0:
        with np.load(path, allow_pickle=False) as d:
            data = {k: d[k] for k in d.files}
    data = comm.bcast(data, root=0)
    if str(data["key"]) != key:
        raise InputError(f"{path} belongs to another run (operating point, material, box, "
                         "resolution, perturbation, tolerance, code, physics or PETSc "
                         "options): resume with the same ones, or start without --resume")
    sizes = data["sizes"]
    if sizes.size != comm.size:
        raise InputError(f"{path} was written by {sizes.size} ranks; resume on as many")
    start = int(np.sum(sizes[:comm.rank]))
    x = data["x"][start:start + sizes[comm.rank]]
    e0, work, inp, nxt = (float(v) for v in data["scalars"])
    return Run(t=float(data["t"]), x=x, dt=float(data["dt"]), step=int(data["step"]),
               history=[list(r) for r in data["history"]], frames=[], states=[], energy0=e0,
               work=work,
               input_total=inp, next_frame=nxt)


def integrate(problem: LayerProblem, cfg: LayerConfig, x0: PETSc.Vec, out: Path | None,
              resume: bool = False, progress=None, stop_after: int | None = None) -> dict:
    """Integrate to t_end (or max_steps): {"run", "failure", "integrator", "evaluations",
    "runtime_s"}; a checkpoint goes to out/checkpoint.npz every CHECKPOINT steps."""
    comm = problem.mesh.comm
    atol = cfg.tol * max(cfg.amplitude, 1e-6)
    stepper = TimeStepper(problem, atol=atol, rtol=cfg.tol, fixed_dt=cfg.fixed_dt)
    sampler = BoxSampler(problem)
    density = DensityCheck(problem)
    key = cfg.key()
    ckpt = None if out is None else Path(out) / "checkpoint.npz"
    t0 = time.perf_counter()
    exists = comm.bcast(bool(ckpt is not None and comm.rank == 0 and ckpt.exists()), root=0)
    if resume and exists:
        run = _load_checkpoint(ckpt, key, comm)
    else:
        b = problem.budget(x0)
        run = Run(t=0.0, x=x0.array_r.copy(), dt=cfg.fixed_dt or min(1e-3, cfg.t_end / 100),
                  step=0, history=[], frames=[], states=[], energy0=energy(b), work=0.0,
                  input_total=0.0, next_frame=0.0)
        run.history.append(_row(b, sampler.amplitudes(sampler.fields(x0), MODES), 0.0, 0, 0.0,
                                run))
    failure = None
    x = _vec(problem, run.x)
    b_prev = problem.budget(x)
    steps_here = 0
    if progress is not None:
        progress.update(run.t)
    try:
        while run.t < cfg.t_end * (1 - 1e-12) and run.step < cfg.max_steps:
            if run.step % CHECKPOINT == 0:
                stepper.restart(run.t, _vec(problem, run.x), run.dt, run.step)
                if ckpt is not None:
                    _save_checkpoint(ckpt, run, key, comm)
                if stop_after is not None and steps_here >= stop_after:
                    raise Interrupted(run.t)
            t_prev = run.t
            t, dt_next = stepper.step(cfg.fixed_dt or (cfg.t_end - run.t))
            x = stepper.ts.getSolution()
            density(x, t)
            b = problem.budget(x)
            h = t - t_prev
            run.work += 0.5 * h * (power(b_prev) + power(b))
            run.input_total += 0.5 * h * (b_prev["input"] + b["input"])
            run.t, run.x, run.dt, run.step = t, x.array_r.copy(), (cfg.fixed_dt or dt_next), run.step + 1
            steps_here += 1
            fields = sampler.fields(x)
            run.history.append(_row(b, sampler.amplitudes(fields, MODES), t, run.step, h, run))
            if run.t >= run.next_frame:
                run.frames.append((run.t, fields))
                run.states.append((run.t, x.copy()))
                run.next_frame = run.t + cfg.t_end / FRAMES
            b_prev = b
            if progress is not None:
                progress.update(h)
    except SolverError as exc:
        failure = str(exc)
    except PETSc.Error as exc:
        failure = (f"the time integrator failed at t = {run.t:.6g} (PETSc error "
                   f"{getattr(exc, 'ierr', exc)}): the step could not be made small enough")
    if not run.frames or run.frames[-1][0] < run.t:
        last = _vec(problem, run.x)
        run.frames.append((run.t, sampler.fields(last)))
        run.states.append((run.t, last))
    return {"run": run, "failure": failure, "integrator": stepper.tolerances(),
            "evaluations": stepper.evaluations, "sampler": sampler,
            "runtime_s": time.perf_counter() - t0}


class Interrupted(Exception):
    """Raised by `integrate` after `stop_after` steps (tests of resuming)."""
