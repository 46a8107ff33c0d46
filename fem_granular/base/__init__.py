"""The base state (paper section 3): Newton with continuation in the mass coordinate
(`BaseStateSolver`), and the solved, self-checked `BaseState` with its profiles in the
height Y, balances and error estimate."""

from fem_granular.base.profile import (GAUSS_POINTS, AtmosphereMap, IntervalEvaluator,
                                       MassCoordinateMap, legendre_gauss)
from fem_granular.base.solver import (BASE_PREFIX, BaseStateSolver, path_keys, quadrature_degree,
                                      residual_form)
from fem_granular.base.state import (BaseState, error_estimate, estimate_warnings,
                                     solids_fraction, temperature)
from fem_granular.base.tops import check_stability_top, check_top, empties

__all__ = [
    "BASE_PREFIX", "GAUSS_POINTS", "AtmosphereMap", "BaseState", "BaseStateSolver",
    "IntervalEvaluator", "MassCoordinateMap", "check_stability_top", "check_top", "empties",
    "error_estimate", "estimate_warnings", "legendre_gauss", "path_keys", "quadrature_degree",
    "residual_form", "solids_fraction", "temperature",
]
