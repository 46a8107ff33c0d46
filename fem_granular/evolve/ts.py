"""The PETSc TS both nonlinear evolutions use (the 1D layer, evolve.integrate; the (X, Y)
layer, evolve.layer2d_run): its default options under one prefix, its set-up, and the
one-step driver that restarts it from a whole state (t, x, next dt).
"""

from __future__ import annotations

import math

from petsc4py import PETSc

from fem_granular.core import InputError, SolverError
from fem_granular.core.options import set_defaults

TS_PREFIX = "fem_granular_evolve_"
TS_OPTIONS = {
    "ts_type": "arkimex",
    "ts_arkimex_type": "l2",
    "ts_arkimex_fully_implicit": "",
    "ts_adapt_type": "basic",
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",
    # Newton to 1e-8 of each stage's first residual, or to 1e-10 absolute: the residual of
    # the energy rows cannot fall much below ~1e-11 (round-off of terms of the size of Q_t
    # that cancel), and the stage error this leaves is far below the TS tolerances.
    "snes_rtol": 1e-8,
    "snes_atol": 1e-10,
    "snes_max_it": 20,
    "ksp_type": "preonly",
    "pc_type": "lu",
}
CHECKPOINT = 200             # steps between checkpoints (and integrator restarts)


def make_ts(comm, ifunction, f, ijacobian, A, defaults: dict, fixed_dt: float | None = None):
    """A nonlinear implicit PETSc TS under TS_PREFIX: `defaults` set where the user gave no
    option (fixed steps: no adaptor), integrating to the time of each `step` call's caller."""
    ts = PETSc.TS().create(comm)
    ts.setProblemType(PETSc.TS.ProblemType.NONLINEAR)
    ts.setIFunction(ifunction, f)
    ts.setIJacobian(ijacobian, A)
    # A failed Newton solve only shrinks the step; so does a rejected step, up to 50 in a
    # row. Set through the API: the option names changed in PETSc 3.25, and a deprecated
    # name prints a warning on stdout (set before setFromOptions: the user's wins).
    ts.setMaxSNESFailures(-1)
    ts.setMaxStepRejections(50)
    if fixed_dt is not None:
        defaults = dict(defaults, ts_adapt_type="none")
    set_defaults(ts, TS_PREFIX, defaults)
    ts.setExactFinalTime(PETSc.TS.ExactFinalTime.MATCHSTEP)
    ts.setMaxSteps(10**9)
    ts.setMaxTime(1e300)
    return ts


class SteppedTS:
    """What the 1D and the (X, Y) integrators share: a TS `ts` on a solution vector `x`,
    restarted from a whole state and advanced one accepted step at a time."""

    ts: PETSc.TS
    x: PETSc.Vec

    def _restart_at(self, t: float, dt: float, step: int):
        """After `x` holds the state: the integrator's time, next step and step number."""
        self.ts.setTime(t)
        self.ts.setTimeStep(dt)
        self.ts.setStepNumber(step)
        self.ts.setSolution(self.x)
        self.ts.setUp()
        self.ts.restartStep()

    def step(self, dt_max: float) -> tuple[float, float]:
        """One accepted step no longer than dt_max; returns (t, the controller's next dt)."""
        dt = self.ts.getTimeStep()
        if dt > dt_max:
            self.ts.setTimeStep(dt_max)
        self.ts.step()
        reason = self.ts.getConvergedReason()
        if reason < 0:
            raise SolverError(f"the time integrator failed at t = {self.ts.getTime():.6g} "
                              f"(PETSc TS reason {reason})")
        return self.ts.getTime(), self.ts.getTimeStep()

    def kind(self) -> str:
        t = self.ts.getType()
        if t == "arkimex":
            t += " " + self.ts.getARKIMEXType()
        return t


def check_run(amplitude: float, perturb: str, tol: float, t_end: float | None):
    """The inputs both evolutions share: one InputError naming the flag."""
    if not (math.isfinite(amplitude) and 0.0 <= amplitude <= 1.0):
        raise InputError(f"--amplitude must lie in [0, 1], got {float(amplitude)!r}")
    if perturb not in ("mode", "random", "none"):
        raise InputError(f"--perturb must be mode or random, got {perturb!r}")
    if not (math.isfinite(tol) and 1e-12 <= tol <= 1e-1):
        raise InputError(f"--tol must lie in [1e-12, 0.1], got {float(tol)!r}")
    if t_end is not None and not (math.isfinite(t_end) and t_end > 0):
        raise InputError(f"--t-end must be a positive number, got {float(t_end)!r}")
