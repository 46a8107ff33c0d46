"""The nonlinear, time-dependent layer from its base state: the 1D Lagrangian problem
(K_x = 0, moving surface; `lagrangian`), PETSc TS (`ts`, shared with the (X, Y) layer of
`layer2d*`) with checkpoints (`integrate`), what a run did (`analysis`), its files (`output`)
and one run from set-up to record (`run.evolve`)."""

from fem_granular.evolve.analysis import OUTCOME_CRITERIA, fit_growth, outcome, relative_error
from fem_granular.evolve.integrate import (HISTORY, EvolveConfig, Interrupted, check_config,
                                           check_resume, default_t_end, integrate, prepare)
from fem_granular.evolve.lagrangian import LagrangianProblem, leading_mode
from fem_granular.evolve.run import evolve, mass_drift
from fem_granular.evolve.ts import TS_PREFIX

__all__ = [
    "HISTORY", "OUTCOME_CRITERIA", "TS_PREFIX", "EvolveConfig", "Interrupted",
    "LagrangianProblem", "check_config", "check_resume",
    "default_t_end", "evolve", "fit_growth", "integrate", "leading_mode", "mass_drift",
    "outcome", "prepare", "relative_error",
]
