"""What each section of the report computes and claims (one module per topic, each with
`compute`, and where the report compares, `verdicts` returning studies.verdicts.Verdict),
the warm `Session` the scenes share, and the report itself (`reproduce`: every scene of
demos/, results/report.md, the verdicts rendered in one place, `verdicts.markdown`).

Topics: base_state (figures 2-6), richman_martin (7), stability_diagram (8), dispersion (9),
growth (10-12), neutral_lines (13-14), eigenvectors (15, 18), vertical_patterns (16, 17, 19,
25-26), three_d (20-21), surface_patterns (22-24), moving_surface (27), evolution (28),
sensitivity_map, resolution (tables 3-6), work_precision (error against run time),
extreme_cases, periodic_check (the Fourier reduction against the 2D periodic problem),
two_routes (table 7: the moving surface's eigenvalues from the (X, Y) layer), layer_onset (29).
"""

from fem_granular.studies.report import reproduce, run_scene
from fem_granular.studies.session import Session

__all__ = [
    "Session", "reproduce", "run_scene",
    # modules
    "base_state", "dispersion", "eigenvectors", "evolution", "extreme_cases", "growth",
    "layer_onset", "moving_surface", "neutral_lines", "periodic_check", "report",
    "resolution", "richman_martin", "sensitivity_map", "session", "stability_diagram",
    "surface_patterns", "three_d", "two_routes", "verdicts", "vertical_patterns",
    "work_precision",
]
