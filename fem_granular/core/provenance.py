"""What a stored result was computed with: the package version, the physics (a hash of the
sources of `forms/`) and the PETSc options that change results.

Caches and checkpoints key their entries with these, so a result computed with other
physics, another release of the package or other solver options is never served. Options
that only print (monitors, views, `-options_left`) are left out of the key: they cannot change
a number.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
from pathlib import Path

# Options whose name contains one of these only report (to stderr or a viewer); they do not
# change any computed number, so they stay out of cache and checkpoint keys.
REPORTING_OPTIONS = ("_view", "monitor", "options_left", "log_view", "help", "_draw")
# Whole option names that only steer how PETSc reports or handles signals, never a number
# (the CLI sets -no_signal_handler itself: a key must not depend on whether it ran first).
PROCESS_OPTIONS = frozenset({"no_signal_handler", "error_output_none", "error_output_stdout",
                             "malloc_dump", "memory_view", "info"})


def package_version() -> str:
    from fem_granular import __version__

    return __version__


def forms_directory() -> Path:
    spec = importlib.util.find_spec("forms")
    return Path(list(spec.submodule_search_locations)[0])


@functools.lru_cache(maxsize=None)
def _hash_directory(directory: Path) -> str:
    h = hashlib.sha256()
    for path in sorted(directory.rglob("*.py")):
        h.update(path.relative_to(directory).as_posix().encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def forms_hash(directory=None) -> str:
    """SHA-256 (16 hex digits) of the sources (*.py, by relative name) of the `forms`
    package, or of `directory`: the physics a stored number was computed with."""
    return _hash_directory(Path(directory) if directory is not None else forms_directory())


def result_options() -> dict[str, str]:
    """The PETSc options now in the database that can change a result (every option but
    the reporting ones of REPORTING_OPTIONS), sorted by name: part of every cache and
    checkpoint key, so a run with `-fem_granular_st_pc_type jacobi` never reads what a run
    without it stored, nor the other way round."""
    from petsc4py import PETSc

    opts = PETSc.Options().getAll()
    return {k: str(v) for k, v in sorted(opts.items())
            if k not in PROCESS_OPTIONS and not any(r in k for r in REPORTING_OPTIONS)}


def result_key(algorithm: str) -> dict:
    """Everything besides the inputs that shapes a stored result: the package version with
    the caller's `algorithm` version, the physics (forms_hash) and the PETSc options
    (result_options). Caches and checkpoints put it into their keys."""
    return {"version": f"fem-granular {package_version()} / {algorithm}",
            "physics": forms_hash(), "petsc": result_options()}
