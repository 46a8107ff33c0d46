"""Which PETSc build this process runs on.

Debian ships a real and a complex PETSc/SLEPc; one process holds one, chosen by PETSC_DIR
and SLEPC_DIR before the interpreter starts. scripts/setup.sh puts a start-up hook in
.venv (00-fem-granular-petsc.pth) that sets both to the complex build, so every command run
with .venv/bin/python or .venv/bin/fem-granular is complex without anyone exporting
anything. FEM_GRANULAR_SCALAR=real selects the real build (dolfinx_mpc is built against it).
"""

import numpy as np

from fem_granular.core.errors import SolverError


def scalar_type():
    from petsc4py import PETSc

    return PETSc.ScalarType


def is_complex() -> bool:
    return np.dtype(scalar_type()).kind == "c"


def require_complex():
    if not is_complex():
        raise SolverError(
            "this process runs the real PETSc build, but fem-granular needs the complex one: "
            "run it with .venv/bin/python or .venv/bin/fem-granular (made by `make test`), "
            "whose start-up hook selects the complex build, and do not set "
            "FEM_GRANULAR_SCALAR=real")


# Set by mpirun (OpenMPI 4-5, PMIx, MPICH's Hydra) for its ranks. A serial child of a rank that
# inherits them tries to join the rank's job: OpenMPI 5 then waits forever for its peers.
_LAUNCHER_PREFIXES = ("OMPI_", "PMIX_", "PRTE_", "PMI_", "OPAL_", "HYDRA_", "MPI_LOCAL")
_KEPT = ("OMPI_ALLOW_RUN_AS_ROOT", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM")


def serial_environment(scalar: str) -> dict:
    """The environment of a fresh serial interpreter on the `scalar` ("real" or "complex")
    PETSc build, outside any MPI job this process may be a rank of."""
    import os

    if scalar not in ("real", "complex"):
        raise ValueError(f"scalar must be 'real' or 'complex', got {scalar!r}")
    env = {k: v for k, v in os.environ.items()
           if k in _KEPT or not k.startswith(_LAUNCHER_PREFIXES)}
    env.pop("FEM_GRANULAR_SCALAR", None)
    if scalar == "real":
        env["FEM_GRANULAR_SCALAR"] = "real"
    return env


def mpirun_environment() -> dict:
    """This process's environment for an `mpirun` child: Open MPI refuses to start as root
    without its two consent variables (the machine's batch jobs run as root)."""
    import os

    return {**os.environ, **{k: "1" for k in _KEPT}}


def run_child(argv: list[str], scalar: str, what: str, timeout: float) -> dict:
    """`argv` (a python -m command printing one JSON object) in a fresh serial interpreter
    on the `scalar` build; its JSON, or SolverError naming `what` and the child's last
    `error:` line (else its last line of stderr)."""
    import json
    import subprocess

    try:
        proc = subprocess.run(argv, env=serial_environment(scalar), capture_output=True,
                              text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise SolverError(f"{what} did not finish in {timeout:g} s") from None
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.strip().splitlines() if ln.startswith("error:")]
        cause = lines[-1] if lines else (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise SolverError(f"{what} failed ({scalar} PETSc subprocess): {cause}")
    return json.loads(proc.stdout)

