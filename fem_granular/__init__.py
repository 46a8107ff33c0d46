"""fem-granular: FEniCSx base state and linear stability of a uniformly driven granular layer.

The physics (coefficient functions, stress, heat flux, weak forms) is in the top-level
package `forms`, which never imports dolfinx; this package holds meshes, solvers,
continuation, I/O, the command line and rendering.
"""

import logging


def _quiet_form_compiler():
    """FFCx compiles forms through cffi/distutils, which lowers the root logger to INFO and
    prints every compiler command on first use; results go to stdout, so keep stderr to
    warnings."""
    import ffcx  # noqa: F401  (its import calls logging.basicConfig)

    class _WarningsOnly(logging.Filter):
        def filter(self, record):
            return record.levelno >= logging.WARNING

    for handler in logging.getLogger().handlers:
        if not any(isinstance(f, _WarningsOnly) for f in handler.filters):
            handler.addFilter(_WarningsOnly())


_quiet_form_compiler()

__version__ = "0.1.0"
