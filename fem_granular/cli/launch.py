"""Handing a command to the real PETSc build, before anything starts MPI.

One process holds one PETSc build, chosen when the interpreter starts (core.petsc_build); the
(X, Y) layer (`evolve --dim 2`) needs the real one, the rest the complex one. The hand-over
is an exec of the same command line with FEM_GRANULAR_SCALAR=real, and it must come before
MPI starts: a rank of `mpirun` that has initialised MPI and then execs itself cannot
initialise it again (Open MPI: "orte_init failed"). So `main` looks at the raw command line
first, with the standard library only; this module imports nothing of the package.
"""

from __future__ import annotations

import os
import subprocess
import sys

REAL = "real"
# Set by mpirun for its ranks (Open MPI, PMIx, MPICH's Hydra).
_LAUNCHED = ("OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE")


def on_real_build() -> bool:
    return os.environ.get("FEM_GRANULAR_SCALAR") == REAL


def needs_real_build(argv: list[str]) -> bool:
    """`evolve ... --dim 2` (or `--dim=2`), read from the raw tokens."""
    if not argv or argv[0] != "evolve":
        return False
    for i, token in enumerate(argv):
        if token == "--dim" and i + 1 < len(argv):
            return argv[i + 1] == "2"
        if token.startswith("--dim="):
            return token.split("=", 1)[1] == "2"
    return False


def mpi_started() -> bool:
    return "mpi4py.MPI" in sys.modules


def under_launcher() -> bool:
    return any(k in os.environ for k in _LAUNCHED)


def rerun_on_real_build(argv: list[str], in_process: bool) -> int:
    """The same command line on the real PETSc build: exec (the console script, mpirun's
    ranks) or, in a running Python (tests), a subprocess whose output is passed through."""
    env = dict(os.environ, FEM_GRANULAR_SCALAR=REAL)
    cmd = [sys.executable, "-m", "fem_granular.cli", *argv]
    if not in_process:
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(sys.executable, cmd, env)
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    sys.stdout.write(proc.stdout)
    sys.stderr.write(proc.stderr)
    return proc.returncode
