"""Output files are written whole or not at all: write to a temporary file in the target
directory, then rename over the target (atomic on POSIX).

A write that fails (a full disk, an I/O error; also inside HDF5 or ADIOS2, whose C error
stacks are captured, not printed) raises OutputError naming the file and the cause, one
line. An output directory of a long run is held by `locked_directory` for the run, so two
runs never write into one directory.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import json
import os
import re
import tempfile
from pathlib import Path

from fem_granular.core.errors import InUseError, OutputError


def _cause(exc: BaseException, captured: str = "") -> str:
    """The reason of a failed write, in words: the errno's text, or what a C library's
    captured error stack says (HDF5 quotes the system's `error message = '...'`)."""
    if isinstance(exc, OSError) and exc.errno is not None:
        return os.strerror(exc.errno)
    found = re.search(r"error message = '([^']+)'", captured)
    if found:
        return found.group(1)
    found = re.search(r"errno = (\d+)", captured)
    if found:
        return os.strerror(int(found.group(1)))
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _write_failure(path, exc: BaseException, captured: str = "") -> OutputError:
    return OutputError(f"could not write {path}: {_cause(exc, captured)}")


@contextlib.contextmanager
def _translated(path, captured=None):
    """OSError (and the RuntimeError a C writer raises) in the body as one OutputError."""
    try:
        yield
    except OutputError:
        raise
    except OSError as exc:
        raise _write_failure(path, exc) from None
    except RuntimeError as exc:
        if captured is None:
            raise
        raise _write_failure(path, exc, captured.text) from None


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to `path`; on success rename it to `path`, on failure
    remove it. For writers that want a file name (matplotlib, pyvista)."""
    path = Path(path)
    with _translated(path):
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
        os.close(fd)
    try:
        with _translated(path):
            yield Path(tmp)
            # mkstemp creates 0600; results are meant to be shared like any other file.
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_bytes(path, data: bytes) -> Path:
    """`data` into `path`, whole or not at all (for a checkpoint built in memory first: a
    writer such as numpy's savez that fails half-way leaves a broken object behind, and its
    destructor prints a traceback)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


@contextlib.contextmanager
def atomic_directory(path):
    """Yield a temporary directory path next to `path` (e.g. for an ADIOS2 .bp directory);
    on success it replaces `path` whole, on failure it is removed."""
    import shutil

    from fem_granular.core.streams import Captured, captured_c_stderr

    path = Path(path)
    with _translated(path):
        path.parent.mkdir(parents=True, exist_ok=True)
        scratch = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=path.parent))
    try:
        tmp = scratch / path.name
        # ADIOS2 prints its own errors: captured, and turned into one line on failure
        captured = Captured()
        with _translated(path, captured), captured_c_stderr(captured):
            yield tmp
        with _translated(path):
            if path.is_dir():
                shutil.rmtree(path)
            os.replace(tmp, path)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


@contextlib.contextmanager
def atomic_xdmf(path):
    """Yield a path with `path`'s name in a temporary directory next to it, for an XDMF
    writer; on success its HDF5 side file (same stem, .h5) and then the .xdmf are each
    moved into place atomically, on failure neither is. The XDMF file refers to its HDF5
    file by name, so both are written under their final names; HDF5 first, so the new
    .xdmf never stands beside a missing or stale .h5."""
    import shutil

    from fem_granular.core.errors import InputError
    from fem_granular.core.streams import Captured, captured_c_stderr

    path = Path(path)
    if path.suffix != ".xdmf":
        raise InputError(f"the XDMF file name must end in .xdmf, got {str(path)!r}")
    h5 = path.with_suffix(".h5")
    with _translated(path):
        path.parent.mkdir(parents=True, exist_ok=True)
        scratch = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=path.parent))
    try:
        # HDF5 prints its error stack (40 lines on a full disk) to C's stderr before
        # dolfinx raises (or, with HDF5 2.x on closing, does not raise at all): captured,
        # and the failure reported as one line naming its cause.
        captured = Captured(fails_on="Error detected in HDF5")
        with _translated(path, captured), captured_c_stderr(captured):
            yield scratch / path.name
        with atomic_path(h5) as tmp_h5:
            os.replace(scratch / h5.name, tmp_h5)
        with atomic_path(path) as tmp:
            os.replace(scratch / path.name, tmp)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def write_text(path, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_json(path, obj) -> Path:
    return write_text(path, json.dumps(obj, indent=1, allow_nan=False) + "\n")


def write_csv(path, header, rows) -> Path:
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            for r in rows:
                w.writerow([f"{x:.10g}" if isinstance(x, float) else x for x in r])
    return Path(path)


def save_figure(fig, path, dpi=130) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    return Path(path)


def check_output(path, suffixes=None, what: str = "--out", directory: bool = False) -> Path:
    """Refuse, before any work, an output path that cannot be written: wrong extension, a
    directory where a file goes (or a file where a directory goes), a parent that is a file
    or is not writable. Creates nothing."""
    from fem_granular.core.errors import InputError

    if str(path).strip() == "":
        raise InputError(f"{what} must name a {'directory' if directory else 'file'}, got an "
                         "empty path")
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise InputError(f"{what} must name a {' or '.join(suffixes)} file, got {str(path)!r}")
    if directory:
        if path.exists() and not path.is_dir():
            raise InputError(f"{what} {str(path)!r} exists and is not a directory")
    elif path.is_dir():
        raise InputError(f"{what} {str(path)!r} is a directory, not a file")
    parent = path if directory and path.exists() else path.parent
    while not parent.exists():        # the nearest existing ancestor decides
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{what} {str(path)!r}: {str(parent)!r} is a file, not a directory")
    # A real probe (created and removed at once): permission bits say nothing to root, and
    # /proc or a read-only mount refuse only the write itself.
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-test.", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{what} {str(path)!r}: {str(parent)!r} is not writable "
                         f"({exc.strerror or exc})") from None
    return path


# ---- one run per output directory ---------------------------------------------------------
LOCK_NAME = ".fem-granular.lock"


@contextlib.contextmanager
def locked_directory(directory, what: str = "--out"):
    """Hold an exclusive lock on `directory` (created if missing) for the block: flock on
    LOCK_NAME inside it, which holds the holder's pid. A second run into the same directory
    raises InUseError at once, naming the other run's pid. The lock goes with the process
    (the kernel releases a flock when its holder dies, even by kill -9), so a stale lock
    file never blocks a later run; the file is removed when the block ends."""
    import fcntl

    directory = Path(directory)
    with _translated(directory):
        directory.mkdir(parents=True, exist_ok=True)
    path = directory / LOCK_NAME
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        except OSError as exc:
            raise InUseError(f"{what} {directory}: cannot create its lock file "
                             f"({os.strerror(exc.errno) if exc.errno else exc})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = _lock_holder(fd)
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                who = f"pid {holder}" if holder else "a process whose pid it does not say"
                raise InUseError(f"{what} {directory} is in use by another run ({who}): "
                                 "wait for it, or choose another directory") from None
            raise InUseError(f"{what} {directory}: cannot lock it "
                             f"({os.strerror(exc.errno) if exc.errno else exc})") from None
        # The file may have been removed (by its last holder) between open and flock: then
        # this lock is on a file nobody else sees; start again on the path's current file.
        try:
            same = os.stat(path, follow_symlinks=False).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield directory
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)      # while still locked: no one can hold the removed file
        os.close(fd)


def _lock_holder(fd) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode().strip()
        return int(text) if text else None
    except (OSError, ValueError):
        return None


@contextlib.contextmanager
def shared_scratch(path, comm):
    """For writers that run on every MPI rank of `comm` into one file or directory (dolfinx's
    XDMF and VTX writers): yield a scratch directory next to `path` that every rank sees
    (rank 0 makes it), then rank 0 moves the results into place (`path`, and for an .xdmf
    its .h5) after all ranks have written; on failure nothing is moved."""
    import shutil

    path = Path(path)
    scratch = None
    if comm.rank == 0:
        path.parent.mkdir(parents=True, exist_ok=True)
        scratch = tempfile.mkdtemp(prefix=f".{path.stem}.", dir=path.parent)
    scratch = Path(comm.bcast(scratch, root=0))
    ok = False
    try:
        yield scratch / path.name
        ok = True
    finally:
        ok = comm.allreduce(ok, op=_logical_and())
        if comm.rank == 0:
            try:
                if ok:
                    if path.suffix == ".xdmf":
                        with atomic_path(path.with_suffix(".h5")) as tmp:
                            os.replace(scratch / path.with_suffix(".h5").name, tmp)
                    if (scratch / path.name).is_dir():
                        if path.is_dir():
                            shutil.rmtree(path)
                        os.replace(scratch / path.name, path)
                    else:
                        with atomic_path(path) as tmp:
                            os.replace(scratch / path.name, tmp)
            finally:
                shutil.rmtree(scratch, ignore_errors=True)
        comm.barrier()


def _logical_and():
    from mpi4py import MPI

    return MPI.LAND
