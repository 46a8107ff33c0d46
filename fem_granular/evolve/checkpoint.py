"""`evolve`'s checkpoint (OUT/checkpoint.npz): the whole state of a run, and its key.

Key. Everything that shapes the trajectory: the configuration (operating point, material,
resolution, amplitude, perturbation, seed, tolerance, first and fixed steps; not t_end and
max_steps, which only say where to stop), the code version (package version and
EVOLVE_VERSION), the physics (forms_hash) and the PETSc options that can change a number
(result_options: `-fem_granular_evolve_ts_type bdf` counts, `..._ts_monitor` does not). The
checkpoint stores the key's inputs, so a refused `--resume` says what differs.

Trust. A checkpoint is written whole (built in memory, then written atomically). On
reading, anything but a regular file holding a zip of the expected arrays with consistent
shapes and finite values is damaged: InputError naming the file and the damage (exit 2),
never an internal error.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import stat
from pathlib import Path

import numpy as np

from fem_granular.core import InputError, files

# Bump when a change alters a trajectory (integrator set-up, residual, record layout).
EVOLVE_VERSION = "evolve-2"
FIELDS = ("key", "inputs", "t", "x", "dt", "step", "history", "frames", "scalars")


@dataclasses.dataclass
class Run:
    """Everything a run has produced so far (what a checkpoint holds)."""

    t: float
    x: np.ndarray
    dt: float
    step: int
    history: list
    frames: list          # (t, Y, V, v, T) arrays on PROFILE_POINTS mass coordinates
    energy0: float
    work: float           # time integral of the power so far
    input_total: float
    next_frame: float
    history_x0: np.ndarray | None = None     # the initial state (not checkpointed: rebuilt)


def save(path: Path, run: Run, key: str, inputs: dict):
    frames = np.array([np.concatenate([[f[0]], *f[1:]]) for f in run.frames])
    buf = io.BytesIO()
    np.savez(buf, key=key, inputs=json.dumps(inputs, sort_keys=True), t=run.t, x=run.x,
             dt=run.dt, step=run.step, history=np.array(run.history, dtype=float),
             frames=frames,
             scalars=np.array([run.energy0, run.work, run.input_total, run.next_frame]))
    files.write_bytes(path, buf.getvalue())


def differences(old: dict, new: dict, where: str = "") -> list[str]:
    """Where two key inputs differ, as `name: old -> new` (nested dicts by dotted name)."""
    out = []
    for k in sorted(set(old) | set(new)):
        a, b = old.get(k, "(absent)"), new.get(k, "(absent)")
        if isinstance(a, dict) and isinstance(b, dict):
            out += differences(a, b, f"{where}{k}.")
        elif a != b:
            out.append(f"{where}{k}: {a} -> {b}")
    return out


def _damaged(path, why: str):
    return InputError(f"{path} is damaged ({why}): delete it, or start without --resume")


def read(path: Path, key: str, inputs: dict, n_dofs: int | None, profile_points: int,
         columns: int) -> dict:
    """The arrays of the checkpoint at `path`, checked: InputError if it is damaged or
    belongs to another run (what differs named). `n_dofs` None skips the state's size check
    (before the problem is built)."""
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        raise _damaged(path, exc.strerror or str(exc)) from None
    if not stat.S_ISREG(mode):
        raise _damaged(path, "not a regular file")
    try:
        with np.load(path, allow_pickle=False) as d:
            missing = [f for f in FIELDS if f not in d.files]
            if "key" in d.files and "inputs" in missing:
                raise InputError(f"{path} was written by an older version of fem-granular (its "
                                 "key lacks the code version and PETSc options): start without "
                                 "--resume")
            if missing:
                raise _damaged(path, f"missing {', '.join(missing)}")
            arrays = {f: d[f] for f in FIELDS}
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 (BadZipFile, ValueError, EOFError, zlib.error...:
        # whatever numpy raises on broken bytes, the file is damaged)
        text = str(exc).strip().splitlines()
        raise _damaged(path, f"{type(exc).__name__}: {text[0] if text else 'unreadable'}") from None
    if str(arrays["key"]) != key:
        try:
            stored = json.loads(str(arrays["inputs"]))
        except ValueError:
            raise _damaged(path, "its key's inputs are not JSON") from None
        diff = differences(stored, json.loads(json.dumps(inputs, sort_keys=True)))
        raise InputError(f"{path} belongs to another run ("
                         + ("; ".join(diff[:4]) + ("; ..." if len(diff) > 4 else "")
                            if diff else "another key")
                         + "): resume with the same parameters and options, or start without "
                         "--resume")
    _check(path, arrays, n_dofs, profile_points, columns)
    return arrays


def load(path: Path, key: str, inputs: dict, n_dofs: int, profile_points: int,
         columns: int) -> Run:
    """The Run stored at `path` (checked as `read` does)."""
    from petsc4py import PETSc

    d = read(path, key, inputs, n_dofs, profile_points, columns)
    n = profile_points
    frames = [(f[0], *(f[1 + i * n:1 + (i + 1) * n] for i in range(4))) for f in d["frames"]]
    e0, work, inp, nxt = (float(v) for v in d["scalars"])
    return Run(t=float(d["t"]), x=d["x"].astype(PETSc.ScalarType), dt=float(d["dt"]),
               step=int(d["step"]), history=[list(r) for r in d["history"]], frames=frames,
               energy0=e0, work=work, input_total=inp, next_frame=nxt)


def _check(path, a, n_dofs, profile_points, columns):
    def need(cond, why):
        if not cond:
            raise _damaged(path, why)

    for name in ("t", "dt", "step"):
        need(a[name].shape == () and np.isfinite(a[name]), f"{name} is not a finite number")
    need(float(a["t"]) >= 0 and float(a["dt"]) > 0 and int(a["step"]) >= 0,
         "t, dt or step out of range")
    need(a["x"].ndim == 1 and (n_dofs is None or a["x"].size == n_dofs),
         "the state has the wrong size")
    need(np.all(np.isfinite(a["x"])), "the state is not finite")
    h = a["history"]
    need(h.ndim == 2 and h.shape[1] == columns and h.shape[0] >= 1, "the history has the "
                                                                     "wrong shape")
    need(np.all(np.isfinite(h)), "the history is not finite")
    need(math.isclose(float(h[-1, 0]), float(a["t"]), rel_tol=0, abs_tol=0)
         and int(h[-1, 1]) == int(a["step"]), "the history does not end at its time and step")
    f = a["frames"]
    need(f.size == 0 or (f.ndim == 2 and f.shape[1] == 1 + 4 * profile_points),
         "the profiles have the wrong shape")
    need(np.all(np.isfinite(f)), "the profiles are not finite")
    need(a["scalars"].shape == (4,) and np.all(np.isfinite(a["scalars"])),
         "the energy scalars are damaged")
