"""Output files are written whole or not at all: write to a temporary file in the target
directory, then rename over the target (atomic on POSIX)."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to `path`; on success rename it to `path`, on failure
    remove it. For writers that want a file name (matplotlib, pyvista)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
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


@contextlib.contextmanager
def atomic_directory(path):
    """Yield a temporary directory path next to `path` (e.g. for an ADIOS2 .bp directory);
    on success it replaces `path` whole, on failure it is removed."""
    import shutil

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=path.parent))
    try:
        tmp = scratch / path.name
        yield tmp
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

    path = Path(path)
    if path.suffix != ".xdmf":
        raise InputError(f"the XDMF file name must end in .xdmf, got {str(path)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    h5 = path.with_suffix(".h5")
    scratch = Path(tempfile.mkdtemp(prefix=f".{path.stem}.", dir=path.parent))
    try:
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
