"""The stability diagram in the (M_t, Q_t) plane (paper fig 8): chief eigenvalues on a grid,
in parallel over MPI ranks, cached on disk point by point, and the figure's curves.

- `sweep`: the pure computation. One point (base state, L and S chiefs with their error
  estimates), one row's root finding (crossings of zero, L/S mode changes), and the Diagram
  that holds the results (fields, CSV rows, JSON).
- `cache`: the per-point cache, keyed by every input that shapes a result (provenance: the
  forms' hash, the code version, the PETSc options), every entry validated by schema and
  content on reading (a damaged one is recomputed, with a note), plus measured run times.
- `distribute`: the rows over the MPI ranks, in contiguous blocks balanced by estimated cost,
  the serpentine continuation within a rank, progress, gathering; `sweep_mpirun` for serial
  callers.
- `curves` (with `bounds` and `paths`): the curves of fig 8 (zero contours, L/S divide, set-S
  boundary, only-S zone) located by root finding between grid neighbours.
- `figure`: the outputs (CSV, JSON, PNG replaced together) and fig 8 itself.
- `run`: `run_sweep`, mpirun where it runs, else serial, with or without the curves (for
  serial callers such as the scenes of figures 8 and 12).
"""

from fem_granular.diagram.cache import OMEGA_BOUND, Cache, Damaged, NoCache, cache_inputs
from fem_granular.diagram.curves import CURVES, PAPER_K_MAX, XTOL, XTOL_MT, Line, locate, locate_on
from fem_granular.diagram.distribute import (PROGRESS_TAG, balanced_blocks, row_blocks, row_costs,
                                             sweep, sweep_mpirun)
from fem_granular.diagram.figure import (OUTPUT_NAMES, check_writable, label_contours, plot_fig08,
                                         root_lines, write_outputs)
from fem_granular.diagram.provenance import (ACCURACY, ALGORITHM_VERSION, CURVE_VERSION,
                                             code_version)
from fem_granular.diagram.run import SweepRun, run_sweep
from fem_granular.diagram.sweep import (CURVE_NAMES, Diagram, compute_point, grid, make_search,
                                        row_order, row_roots, search_for)

__all__ = [
    "ACCURACY", "ALGORITHM_VERSION", "CURVES", "CURVE_NAMES", "CURVE_VERSION", "OMEGA_BOUND",
    "OUTPUT_NAMES", "PAPER_K_MAX", "PROGRESS_TAG", "XTOL", "XTOL_MT", "Cache", "Damaged",
    "Diagram", "Line", "NoCache", "SweepRun", "balanced_blocks", "cache_inputs", "check_writable",
    "code_version", "compute_point", "grid", "label_contours", "locate", "locate_on",
    "make_search", "plot_fig08", "root_lines", "row_blocks", "row_costs", "row_order",
    "row_roots", "run_sweep", "search_for", "sweep", "sweep_mpirun", "write_outputs",
]
