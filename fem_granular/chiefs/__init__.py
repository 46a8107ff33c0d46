"""Chief eigenvalues (paper section 4): their one definition (`definitions`), the one chief
search at any operating point (`ChiefSearch`: Newton with exact K-derivatives, the scan as its
reference), the maxima along a branch (`extrema`), dispersion relations, and the neutral
points and lines along Q_t and M_t (`neutral`, `neutral_curve`, `follow_zero`)."""

from fem_granular.chiefs.contour import follow_zero, neutral_curve
from fem_granular.chiefs.convergence import UnconvergedChiefs, unconverged_events
from fem_granular.chiefs.crossings import (CHIEF_PARAMS, CRITICAL_PARAMS, Crossing, ModeChange,
                                           QtLine, Vanished, crossing_at, onset_derivatives)
from fem_granular.chiefs.definitions import (DELTA, METHODS, Chief, Chiefs, KSearch, L_is_chief,
                                             brent_max, dominant, interior_maxima,
                                             maximum_brackets)
from fem_granular.chiefs.dispersion_relation import Dispersion, dispersion, find_chiefs, k_grid
from fem_granular.chiefs.neutral_line import NeutralResult, neutral
from fem_granular.chiefs.search import ChiefSearch, search_for

__all__ = [
    "CHIEF_PARAMS", "CRITICAL_PARAMS", "DELTA", "METHODS", "Chief", "ChiefSearch", "Chiefs",
    "Crossing", "Dispersion", "KSearch", "L_is_chief", "ModeChange", "NeutralResult", "QtLine",
    "UnconvergedChiefs", "Vanished", "brent_max", "crossing_at", "dispersion", "dominant",
    "find_chiefs", "follow_zero", "interior_maxima", "k_grid", "maximum_brackets", "neutral",
    "neutral_curve", "onset_derivatives", "search_for", "unconverged_events",
]
