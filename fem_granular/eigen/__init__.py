"""The eigenproblem A(K) q = Omega B q of the linearised layer: its operator from the forms
(`StabilityProblem`, A(K) = A0 + K A1 + K^2 A2 by `ufl.derivative` and `ufl.diff`), the
SLEPc solver behind an options prefix (`GeneralisedEigenSolver`), the spectrum with error
estimates and the one leading-eigenvalue policy (`Spectrum`), the moving free surface, exact
sensitivities, one eigenvalue followed in K (`Branch`) and the 2D periodic problem."""

from fem_granular.eigen.branch import BRANCH_PREFIX, Branch, BranchError, Point
from fem_granular.eigen.layer_modes import family, leading_layer_mode
from fem_granular.eigen.mode import HasOmega, Mode
from fem_granular.eigen.moving_surface import (SURFACES, MovingSurface, check_surface,
                                               leading_mass_record, mass_balance)
from fem_granular.eigen.problem import DEFAULT_TARGET, StabilityProblem, bind_base
from fem_granular.eigen.sensitivities import MATERIAL_FIELDS, PARAMS, sensitivity
from fem_granular.eigen.residual import TRUE_RESIDUAL_BOUND, UnverifiedEigenpairs, true_residual
from fem_granular.eigen.eps import EPS_PREFIX
from fem_granular.eigen.solver import GeneralisedEigenSolver
from fem_granular.eigen.spectrum import (DEFAULT_ATOL, DEFAULT_RTOL, SOLVER_FLOOR, VERDICTS,
                                         Eigenvalue, ShiftError, Spectrum, verdict)

__all__ = [
    "BRANCH_PREFIX", "DEFAULT_ATOL", "DEFAULT_RTOL", "DEFAULT_TARGET", "EPS_PREFIX",
    "MATERIAL_FIELDS", "PARAMS", "SOLVER_FLOOR", "SURFACES", "TRUE_RESIDUAL_BOUND", "VERDICTS",
    "Branch", "BranchError", "Eigenvalue", "GeneralisedEigenSolver", "HasOmega", "Mode",
    "MovingSurface", "Point", "ShiftError", "Spectrum", "StabilityProblem",
    "UnverifiedEigenpairs", "bind_base", "check_surface", "family", "leading_layer_mode",
    "leading_mass_record",
    "mass_balance", "sensitivity", "true_residual", "verdict",
]
