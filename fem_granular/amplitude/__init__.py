"""Weakly nonlinear amplitude equations at a stationary onset: the residual of forms/ in waves
of several wave vectors (`Expansion`), the coefficients of stripes, squares and hexagons by
solvability with the adjoint (`Landau`), the pattern they select (`predict`), the command's
computation with mesh-convergence estimates (`compute`), and the independent route on the
(X, Y) layer's 2D mesh (`PlaneDerivatives`)."""

from fem_granular.amplitude.expansion import WNL_PREFIX, Expansion
from fem_granular.amplitude.landau import KSP_PREFIX, Landau
from fem_granular.amplitude.onset import (RESOLUTION, THETAS, MeshCoefficients, coefficients, compute,
                                         find_onset)
from fem_granular.amplitude.plane import PlaneDerivatives
from fem_granular.amplitude.selection import amplitude_slope, predict

__all__ = [
    "KSP_PREFIX", "RESOLUTION", "THETAS", "WNL_PREFIX", "Expansion", "Landau", "MeshCoefficients",
    "PlaneDerivatives", "amplitude_slope", "coefficients", "compute", "find_onset", "predict",
]
