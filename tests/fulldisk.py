"""A full disk for tests of the write-error paths: a tiny tmpfs mounted on a test's own
directory (root only: elsewhere the test is skipped with the reason), unmounted afterwards.
Also the command-line helpers the trust tests share (run the installed CLI as a user does,
so C-level output and PETSc's finalize are seen too)."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

CLI = str(Path(sys.executable).parent / "fem-granular")
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


@contextlib.contextmanager
def full_disk(directory: Path, size: str = "8k"):
    """A tmpfs of `size` mounted on `directory` for the block."""
    directory.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root (the full-disk tests run as root in CI)")
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(directory)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip() or proc.returncode}")
    try:
        yield directory
    finally:
        subprocess.run(["umount", "-l", str(directory)], capture_output=True)


def cli(*argv, timeout=300, **kw):
    """The installed command line in a child process: (exit status, stdout, stderr)."""
    proc = subprocess.run([CLI, *map(str, argv)], env=ENV, capture_output=True, text=True,
                          timeout=timeout, **kw)
    return proc.returncode, proc.stdout, proc.stderr


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]
