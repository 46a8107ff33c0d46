"""What every other part of fem-granular stands on: errors, the `Material` and `Resolution`
value objects, PETSc options, work budgets, grids, files, provenance; and, imported as modules
because they load dolfinx or matplotlib, `compat` (the one module that knows the dolfinx
release), `meshes`, `plotting`, `petsc_build`.

This package imports nothing else of fem_granular. Its package namespace loads neither
dolfinx nor matplotlib, so the command line can parse and refuse arguments at once.
"""

from fem_granular.core import argtypes, budget, errors, files, options, provenance
from fem_granular.core.errors import (InputError, InUseError, NoBaseStateError, OutputError,
                                      RendererMissing, SolverError)
from fem_granular.core.grids import parse_grid
from fem_granular.core.parameters import (EMPTYING_TOP_GRADING, OPERATING_POINT,
                                          SWEEP_RESOLUTION, Material, Resolution,
                                          check_dissipative, check_operating_point, parameter)

__all__ = [
    # modules
    "argtypes", "budget", "compat", "errors", "files", "meshes", "options", "paper",
    "petsc_build", "petsc_runtime", "plotting", "provenance", "streams",
    # errors
    "InUseError", "InputError", "NoBaseStateError", "OutputError", "RendererMissing",
    "SolverError",
    # value objects and checks
    "EMPTYING_TOP_GRADING", "OPERATING_POINT", "SWEEP_RESOLUTION", "Material", "Resolution",
    "check_dissipative", "check_operating_point", "parameter", "parse_grid",
]
