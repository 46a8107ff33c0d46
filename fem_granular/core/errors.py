"""Exceptions with a user-facing message. The CLI turns them into one `error:` line."""


class InputError(ValueError):
    """Bad user input (exit status 2)."""


class SolverError(RuntimeError):
    """A numerical failure or a state that does not exist (exit status 1). The message
    names the cause: which step diverged, close packing reached, no steady state, ..."""


class RendererMissing(SolverError):
    """pyvista/VTK cannot be imported (e.g. no binary VTK wheel for this Python yet): the
    off-screen images are skipped, with this reason, and nothing else is affected."""


class NoBaseStateError(SolverError):
    """The physics admits no steady base state for these parameters."""


class OutputError(SolverError):
    """An output could not be written (a full disk, a vanished directory, an I/O error of
    HDF5 or ADIOS2): the run's results are lost for that file (exit status 1). The message
    names the file and the cause."""


class InUseError(InputError):
    """An output directory is locked by another run (exit status 2, before any work)."""
