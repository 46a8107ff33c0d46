"""The process's standard streams at the file-descriptor level, where C libraries write.

PETSc's viewers and monitors (`-fem_granular_eps_view`, `..._snes_monitor`) print to C's
stdout, HDF5 prints its error stack to C's stderr: Python's sys.stdout and sys.stderr never
see either. Two context managers put them where the command-line contract wants them:

- `c_stdout_to_stderr`: for the duration, file descriptor 1 is the process's stderr, while
  Python's `sys.stdout` keeps writing to the real stdout; so a command's stdout holds exactly
  what the command prints (one JSON object with `--json`), whatever a C library prints.
- `captured_c_stderr`: for the duration, file descriptor 2 goes to a temporary file; the
  caller gets its text (to translate a failure into one line) and it is replayed to stderr
  when the block succeeds, so nothing is lost then.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import os
import sys
import tempfile


def _flush_c():
    """Flush C's stdio buffers (PETSc writes through them), so buffered text leaves by the
    descriptor it was meant for before the descriptor is switched back."""
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):
        pass


def _fileno(stream) -> int | None:
    try:
        return stream.fileno()
    except (AttributeError, ValueError, io.UnsupportedOperation):
        return None


@contextlib.contextmanager
def c_stdout_to_stderr():
    """File descriptor 1 points at stderr for the duration; `sys.stdout`, if it wrote to
    descriptor 1, is replaced by a stream on a duplicate of the real stdout (a test's
    captured sys.stdout is left alone: it never was descriptor 1)."""
    try:
        sys.stdout.flush()
    except (OSError, ValueError):
        pass
    _flush_c()
    try:
        saved = os.dup(1)
    except OSError:          # no stdout at all: nothing to protect
        yield
        return
    replaced = None
    try:
        os.dup2(2, 1)
        if _fileno(sys.stdout) == 1:
            replaced = sys.stdout
            sys.stdout = io.TextIOWrapper(os.fdopen(os.dup(saved), "wb", buffering=0),
                                          encoding=replaced.encoding, errors=replaced.errors,
                                          line_buffering=True, write_through=True)
        yield
    finally:
        _flush_c()
        if replaced is not None:
            try:
                sys.stdout.flush()
            except (OSError, ValueError):
                pass
            with contextlib.suppress(OSError, ValueError):
                sys.stdout.close()
            sys.stdout = replaced
        os.dup2(saved, 1)
        os.close(saved)


class Captured:
    """The text a C library wrote to stderr inside `captured_c_stderr` (set on exit).
    `fails_on`: a phrase that marks the text as a failure even when the block returned
    (HDF5 2.x reports a failed flush on close only on stderr, and dolfinx does not raise)."""

    text: str = ""

    def __init__(self, fails_on: str | None = None):
        self.fails_on = fails_on


@contextlib.contextmanager
def captured_c_stderr(captured: Captured | None = None):
    """Descriptor 2 goes to a temporary file for the duration (a file, not a pipe: a long
    error stack can never block the writer). Yields `captured` (a new Captured if None),
    whose `text` is set when the block ends; on success the text is written to stderr
    again, on an exception it is not (the caller translates the failure into one line and
    may quote the text: it handles the exception outside this block, where `text` is set)."""
    captured = Captured() if captured is None else captured
    try:
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
    _flush_c()
    try:
        saved = os.dup(2)
    except OSError:
        yield captured
        return
    ok = False
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 2)
            yield captured
            ok = True
        finally:
            _flush_c()
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            captured.text = sink.read().decode("utf-8", "replace")
            if ok and captured.fails_on and captured.fails_on in captured.text:
                ok = False
                raise RuntimeError(f"the C library reported an error ({captured.fails_on})")
            if ok and captured.text:
                sys.stderr.write(captured.text)
                sys.stderr.flush()
