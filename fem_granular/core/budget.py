"""Work and memory are estimated and bounded before they are spent.

Every command that sweeps or builds a mesh asks here first; a request above a cap is an
InputError (one `error:` line, exit 2) that says what it would cost, at once and before
anything is compiled. The caps are far above what the paper's figures need and far below
what the machine could not finish: raise them here if a study truly needs more.
"""

from __future__ import annotations

import math

from fem_granular.core.errors import InputError

# Eigen solves of one command (a 1D solve at the default resolution costs milliseconds; the
# error estimate doubles it). 200 000 solves are about an hour on one core.
MAX_EIGEN_SOLVES = 200_000
# Wavenumbers: beyond K = 1000 (a wavelength below 0.006 H, a few particle diameters in
# every bed of the paper) the continuum model has no meaning and the eigenproblem's
# shifted operator loses all precision.
MAX_WAVENUMBER = 1000.0
# Shift-and-invert targets: |target| above this leaves nothing of the spectrum in double
# precision after the shift.
MAX_TARGET = 1e6
# Points of a wavenumber grid (dispersion, surface --scan): two solves each (the error
# estimate), a few minutes at the cap.
MAX_GRID_K = 10_000
# Points of a stability diagram: each takes a base state and a chief search of tens of
# eigen solves; the paper's figure 8 has 405.
MAX_DIAGRAM_POINTS = 4_000
# Points of the K scan of one chief search (K_max / K_step).
MAX_SCAN_POINTS = 4_000
# Cells of a 2D mesh (pattern images, periodic check): 4e6 quadrilaterals of degree 1 hold
# about 0.5 GB in dolfinx, the image's resolution is far below it.
MAX_MESH_CELLS = 4_000_000
BYTES_PER_2D_CELL = 128


def check_eigen_solves(n: float, what: str):
    if not math.isfinite(n) or n > MAX_EIGEN_SOLVES:
        raise InputError(f"{what} would need about {n:.3g} eigen solves, above the cap of "
                         f"{MAX_EIGEN_SOLVES:,} (fem_granular/budget.py): use a coarser grid")


def check_wavenumber(K: float, name: str = "K"):
    if not (math.isfinite(K) and 0.0 <= K <= MAX_WAVENUMBER):
        raise InputError(f"{name} = {float(K)!r} is outside [0, {MAX_WAVENUMBER:g}] (a wavelength "
                         "below 0.006 H is beyond the continuum model)")


def check_target(target: float):
    if not (math.isfinite(target) and abs(target) <= MAX_TARGET):
        raise InputError(f"--target = {float(target)!r} is outside [-{MAX_TARGET:g}, {MAX_TARGET:g}]")


def check_mesh_2d(nx: int, ny: int, what: str):
    cells = int(nx) * int(ny)
    if cells > MAX_MESH_CELLS:
        gib = cells * BYTES_PER_2D_CELL / 2**30
        raise InputError(f"{what}: {nx} x {ny} = {cells:,} cells (about {gib:.3g} GiB) is above "
                         f"the cap of {MAX_MESH_CELLS:,} cells (fem_granular/budget.py)")


# Time steps of one `evolve` run: each costs a few residual and Jacobian assemblies and one
# LU of the small banded 1D system (milliseconds at the default resolution): 1e6 steps are
# hours. The history (one row of ~20 numbers per step) and the stored profiles are what
# grows with the run; both are capped here before the run starts.
MAX_EVOLVE_STEPS = 1_000_000
MAX_EVOLVE_BYTES = 2 * 2**30


def check_evolution(max_steps: int, dofs: int, frames: int, points: int):
    if not (isinstance(max_steps, int) and 1 <= max_steps <= MAX_EVOLVE_STEPS):
        raise InputError(f"--max-steps must be an integer from 1 to {MAX_EVOLVE_STEPS:,} "
                         f"(fem_granular/budget.py), got {max_steps!r}")
    nbytes = 8 * (max_steps * 20 + frames * 5 * points + 50 * dofs * dofs)
    if nbytes > MAX_EVOLVE_BYTES:
        raise InputError(f"the evolution would hold about {nbytes / 2**30:.3g} GiB (history, "
                         f"profiles, matrices), above the cap of "
                         f"{MAX_EVOLVE_BYTES / 2**30:.3g} GiB (fem_granular/budget.py)")


# The (X, Y) layer: cells of its box (nx in X times the 1D cells in s) and the memory of its
# LU factorisation, estimated from the dofs (five fields, degree p, on quadrilaterals) with a
# fill that grows like dofs^1.5 (nested dissection on a 2D mesh); measured factorisations
# stay below the estimate.
MAX_LAYER_CELLS = 200_000
MAX_LAYER_BYTES = 8 * 2**30


def layer_dofs(nx: int, cells: int, degree: int) -> int:
    """Unknowns of the layer: U, V, T*, h of degree p and v of degree p - 1 on nx x cells."""
    per = lambda p: (nx * p) * (cells * p + 1)          # noqa: E731  (periodic in X)
    return 4 * per(degree) + per(degree - 1)


def check_layer(nx: int, cells: int, degree: int, max_steps: int):
    n = int(nx) * int(cells)
    if n > MAX_LAYER_CELLS:
        raise InputError(f"the (X, Y) box has {nx} x {cells} = {n:,} cells, above the cap of "
                         f"{MAX_LAYER_CELLS:,} (fem_granular/core/budget.py)")
    dofs = layer_dofs(nx, cells, degree)
    nbytes = 8 * 40 * dofs**1.5
    if nbytes > MAX_LAYER_BYTES:
        raise InputError(f"the (X, Y) box would need about {nbytes / 2**30:.3g} GiB for its "
                         f"factorisation ({dofs:,} unknowns), above the cap of "
                         f"{MAX_LAYER_BYTES / 2**30:.3g} GiB (fem_granular/core/budget.py)")
    if not (isinstance(max_steps, int) and 1 <= max_steps <= MAX_EVOLVE_STEPS):
        raise InputError(f"--max-steps must be an integer from 1 to {MAX_EVOLVE_STEPS:,} "
                         f"(fem_granular/core/budget.py), got {max_steps!r}")
