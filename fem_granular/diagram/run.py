"""One call for the diagram from a serial caller: `mpirun -n ranks fem-granular diagram`
where it can run (fem_granular.diagram.distribute.sweep_mpirun), else the same sweep in this
process (fem_granular.diagram.distribute.sweep), optionally with the curves of figure 8
(fem_granular.diagram.curves.locate). Both read and fill the same on-disk cache.
"""

from __future__ import annotations

import dataclasses
import time

from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution
from fem_granular.diagram.curves import locate
from fem_granular.diagram.distribute import sweep, sweep_mpirun
from fem_granular.diagram.sweep import Diagram


@dataclasses.dataclass
class SweepRun:
    """The diagram, whether mpirun computed it (`parallel`), on how many ranks, and the
    wall time of the whole call."""

    diagram: Diagram
    parallel: bool
    ranks: int
    runtime_s: float


def run_sweep(Mt_values, Qt_values, material: Material = Material(),
              resolution: Resolution = SWEEP_RESOLUTION, cache_dir=None, ranks: int = 1,
              workdir=None, curves: bool = False, xtol_scale: float = 1.0) -> SweepRun:
    """The diagram on Mt_values x Qt_values with its rows' roots, on `ranks` MPI ranks when
    ranks > 1 and mpirun runs (the child writes WORKDIR/diagram.json), else serially.
    `curves`: also locate figure 8's curves (diagram.curves set); `xtol_scale` (curves only)
    multiplies their tolerances, which the command line does not take, so a scaled run is
    serial. A parallel run that fails or returns no curves falls back to the serial one."""
    t0 = time.perf_counter()
    diagram = None
    if ranks > 1 and (not curves or xtol_scale == 1.0):
        diagram = sweep_mpirun(Mt_values, Qt_values, material, resolution, cache_dir, ranks,
                               workdir, curves=curves)
    parallel = diagram is not None and (not curves or diagram.curves is not None)
    if not parallel:
        diagram = sweep(Mt_values, Qt_values, material, resolution, cache_dir=cache_dir,
                        roots=True, progress=False)
        if curves:
            diagram.curves = locate(diagram, cache_dir=cache_dir,
                                    xtol_scale=xtol_scale).as_dict()
    return SweepRun(diagram, parallel, ranks if parallel else 1, time.perf_counter() - t0)
