"""The stability diagram in the (M_t, Q_t) plane (paper fig 8): chief eigenvalues on a grid,
in parallel over MPI ranks, cached on disk point by point.

The work is split in four modules; this one gathers their public names (demos, tests,
benchmarks and the CLI import from here):

- fem_granular.sweep: the pure computation. One point (base state, L and S chiefs with
  their error estimates), one row's root finding (crossings of zero, L/S mode changes),
  and the Diagram that holds the results (fields, CSV rows, JSON).
- fem_granular.cache: the per-point cache, keyed by every input including a hash of the
  forms' sources, every entry validated by schema and content on reading (a damaged one is
  recomputed, with a note), plus the measured run times of earlier runs.
- fem_granular.distribute: the rows over the MPI ranks, in contiguous blocks balanced by
  estimated cost (earlier runs' measured times, cached points ~free), the serpentine
  continuation within a rank, progress, gathering; `sweep_mpirun` for serial callers.
- fem_granular.diagram_figure: the outputs (CSV, JSON, PNG replaced together) and fig 8.
- fem_granular.diagram_curves: the curves of fig 8 (zero contours, L/S divide, set-S
  boundary, only-S zone) located by root finding between grid neighbours (`locate`).

None of them imports the command line (fem_granular.cli); the CLI imports them.
"""

from .cache import (  # noqa: F401
    ALGORITHM_VERSION,
    OMEGA_BOUND,
    Cache,
    Damaged,
    NoCache,
    cache_inputs,
    code_version,
    forms_hash,
)
from .diagram_figure import (  # noqa: F401
    OUTPUT_NAMES,
    POINT_A,
    POINT_B,
    check_writable,
    plot_fig08,
    root_lines,
    write_outputs,
)
from .distribute import (  # noqa: F401
    PROGRESS_TAG,
    balanced_blocks,
    row_blocks,
    row_costs,
    sweep,
    sweep_mpirun,
)
from .parameters import SWEEP_RESOLUTION, Material, Resolution  # noqa: F401
from .sweep import (  # noqa: F401
    ACCURACY,
    Diagram,
    compute_point,
    grid,
    make_search,
    row_order,
    row_roots,
)

# Former private names, for callers that used them.
_NoCache = NoCache
_compute_point = compute_point
_row_roots = row_roots
