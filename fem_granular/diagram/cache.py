"""The diagram's on-disk cache: one small JSON per result, named by the SHA-256 of every
input that determines it, validated on reading.

Key. The operating point, the whole Material (every dataclass field, whatever its class),
the resolution, the K-search settings (the method, newton or scan, among them), the
accuracy, the code version (package version and ALGORITHM_VERSION), the *physics* (a hash
of the sources of the `forms` package, so any edit of a weak form recomputes everything)
and the PETSc options that can change a number (fem_granular.core.provenance.result_options:
every option in the database but the reporting ones, so a run with `-st_pc_type jacobi`
never serves, nor is served, the defaults' entries). The inputs are stored in the file too.

Trust. A file is written atomically (fem_granular.core.files), so a run never leaves half a file;
but a file can still be damaged afterwards (edited, truncated by a full disk, replaced by a
directory or a FIFO). Every entry carries `checksum`, the SHA-256 of the canonical JSON
(sorted keys, no spaces) of the record without it. On reading, an entry is used only if it
is a regular file (never opened blocking: a FIFO at its path cannot hang the run) holding
valid JSON (UTF-8, finite numbers) whose checksum matches, whose inputs echo the key and
whose content passes its kind's schema: for a point, its own M_t and Q_t equal the
inputs', every Omega is finite and bounded (|Omega| <= OMEGA_BOUND), every K lies in the
search range, error estimates and run times are >= 0, the derived keys (`dominant`, `kind`)
agree with the values. Anything else is a damaged entry: it is removed, a one-line note
goes to stderr, and the caller recomputes it (and overwrites it atomically). The checksum
detects any edit of an entry that does not also recompute it (a changed digit, a flipped
sign, a deleted key); an edit that does recompute it passes, if the schema holds: the
cache protects against accidents, it is not a security boundary.
Failed points are never cached (a failure may depend on the continuation path).

Timings. Beside the results, `timing/` keeps the measured run time of every point and row of
earlier runs at the same resolution and search (whatever the physics or material): the
estimate fem_granular.diagram.distribute balances the ranks with.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import stat
import sys
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.provenance import forms_hash, result_options
from fem_granular.diagram.provenance import ACCURACY, code_version

# No eigenvalue of the diagram's range comes near this (|Omega| < 2 over the paper's map).
OMEGA_BOUND = 100.0


def surface_key(surface: str = "flat") -> dict:
    """The cache-key entry of the free surface: none for the flat one (so its keys, and
    every cache written before the moving surface existed, stay as they were)."""
    return {} if surface == "flat" else {"surface": surface}


def cache_inputs(kind: str, material, resolution, search, **point):
    return {"kind": kind, **{k: _exact(v) for k, v in point.items()},
            "material": {k: repr(float(v)) for k, v in material.as_dict().items()},
            "resolution": resolution.as_dict(), "search": search.as_dict(),
            "accuracy": ACCURACY, "version": code_version(), "physics": forms_hash(),
            "petsc": result_options()}


def _exact(v):
    """Floats by repr (every bit counts in a key); lists elementwise."""
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_exact(x) for x in v]
    if isinstance(v, str):      # a model choice (e.g. surface = "moving")
        return v
    return repr(float(v))


def _digest(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()[:32]


def checksum(record: dict) -> str:
    """SHA-256 of the canonical JSON of `record` without its `checksum` (sorted keys, no
    spaces, floats by repr: parsing and dumping again gives the same text)."""
    body = {k: v for k, v in record.items() if k != "checksum"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


# ---- validation ---------------------------------------------------------------------------------
class Damaged(Exception):
    """A cache entry that must not be used; the message says why."""


def read_regular(path: Path) -> bytes | None:
    """The bytes of the regular file at `path`, None if nothing is there; Damaged for
    anything else (a directory, a FIFO, a device, an unreadable file). Opened non-blocking
    and checked with fstat before reading, so a FIFO never blocks the reader."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        return None
    except IsADirectoryError:
        raise Damaged("a directory at its path") from None
    except OSError as exc:
        raise Damaged(f"unreadable: {exc.strerror}") from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise Damaged("a directory at its path")
        if not stat.S_ISREG(mode):
            raise Damaged("not a regular file (a FIFO, socket or device at its path)")
        with os.fdopen(fd, "rb") as fh:
            fd = None
            return fh.read()
    except OSError as exc:
        raise Damaged(f"unreadable: {exc.strerror}") from None
    finally:
        if fd is not None:
            os.close(fd)


def _finite_float(text):
    x = float(text)
    if not math.isfinite(x):
        raise Damaged(f"non-finite number {text}")
    return x


def _reject_constant(name):
    raise Damaged(f"non-finite number {name}")


def parse(raw: bytes):
    """JSON from bytes, refusing invalid UTF-8 and non-finite numbers (NaN, Infinity, 1e999)."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise Damaged(f"invalid UTF-8 at byte {exc.start}") from None
    try:
        return json.loads(text, parse_float=_finite_float, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise Damaged(f"invalid JSON: {exc.msg} at line {exc.lineno}") from None


def _need(cond, why):
    if not cond:
        raise Damaged(why)


def _number(d, key, lo=-math.inf, hi=math.inf, where=""):
    _need(isinstance(d, dict) and key in d, f"missing {where}{key}")
    x = d[key]
    _need(isinstance(x, (int, float)) and not isinstance(x, bool), f"{where}{key} is not a number")
    _need(math.isfinite(x) and lo <= x <= hi, f"{where}{key} = {x!r} outside [{lo:g}, {hi:g}]")
    return x


def _typed(d, key, types, where=""):
    _need(isinstance(d, dict) and key in d, f"missing {where}{key}")
    _need(isinstance(d[key], types), f"{where}{key} has the wrong type")
    return d[key]


def _chief(c, which, K_lo, K_hi, where):
    _need(isinstance(c, dict), f"{where} is not an object")
    _need(c.get("set") == which, f"{where}.set is not {which!r}")
    K = _number(c, "K", K_lo, K_hi, where + ".")
    re = _number(c, "re", -OMEGA_BOUND, OMEGA_BOUND, where + ".")
    im = _number(c, "im", -OMEGA_BOUND, OMEGA_BOUND, where + ".")
    _need(math.hypot(re, im) <= OMEGA_BOUND, f"|{where}| > {OMEGA_BOUND:g}")
    _number(c, "error_estimate", 0.0, math.inf, where + ".")
    _typed(c, "converged", bool, where + ".")
    _need(c.get("kind") == ("standing" if im == 0.0 else "travelling"), f"{where}.kind is wrong")
    return K, re


def _notes(d, key="notes"):
    notes = _typed(d, key, list)
    _need(all(isinstance(n, str) for n in notes), f"{key} are not strings")


def check_point(record: dict, inputs: dict):
    """Schema and content of a point record (status "ok")."""
    _need(record.get("status") == "ok", f"status {record.get('status')!r} is not 'ok'")
    for name in ("Mt", "Qt"):
        x = _number(record, name)
        _need(x == float(inputs[name]), f"{name} = {x!r} is not the key's {inputs[name]}")
    _number(record, "H_over_dp", 0.0, math.inf)
    _need(record["H_over_dp"] > 0, "H_over_dp <= 0")
    K_limit = float(inputs["search"]["K_limit"])
    _, re0 = _chief(record.get("K0"), "L", 0.0, 0.0, "K0")
    L_is_chief = _typed(record, "L_is_chief", bool)
    _need("S" in record, "missing S")
    found = {"L": re0} if L_is_chief else {}
    if record["S"] is not None:
        K_S, found["S"] = _chief(record["S"], "S", 0.0, K_limit, "S")
        _need(K_S > 0, "S.K = 0")
    dominant = max(found, key=found.get) if found else None
    _need("dominant" in record and record["dominant"] == dominant,
          f"dominant {record.get('dominant')!r} is not {dominant!r}")
    _notes(record)
    _number(record, "runtime_s", 0.0, math.inf)


def check_row(record: dict, inputs: dict):
    """Schema and content of a row's root finding."""
    Mt = _number(record, "Mt")
    _need(Mt == float(inputs["Mt"]), f"Mt = {Mt!r} is not the key's {inputs['Mt']}")
    Qts = [float(q) for q in inputs["Qt"]]
    lo, hi = min(Qts), max(Qts)
    K_limit = float(inputs["search"]["K_limit"])

    def crossing(c, where, sets=("L", "S")):
        _need(isinstance(c, dict), f"{where} is not an object")
        _number(c, "Qt", lo, hi, where + ".")
        _need(c.get("set") in sets, f"{where}.set is wrong")
        _number(c, "K", 0.0, K_limit, where + ".")
        _number(c, "residual", 0.0, OMEGA_BOUND, where + ".")
        _number(c, "error_estimate", 0.0, math.inf, where + ".")

    for k, c in enumerate(_typed(record, "crossings", list)):
        crossing(c, f"crossings[{k}]")
    sets = _typed(record, "set_crossings", dict)
    _need(set(sets) == {"L", "S"}, "set_crossings keys are not L, S")
    for w in ("L", "S"):
        _need(isinstance(sets[w], list), f"set_crossings.{w} is not a list")
        for k, c in enumerate(sets[w]):
            crossing(c, f"set_crossings.{w}[{k}]", (w,))
    for k, m in enumerate(_typed(record, "mode_changes", list)):
        where = f"mode_changes[{k}]"
        _need(isinstance(m, dict), f"{where} is not an object")
        _number(m, "Qt", lo, hi, where + ".")
        _need(m.get("from") in ("L", "S") and m.get("to") in ("L", "S"), f"{where} sets")
        _need(m.get("kind") in ("crossing", "merge"), f"{where}.kind is wrong")
        for key, a, b in (("re", -OMEGA_BOUND, OMEGA_BOUND), ("K_S", 0.0, K_limit)):
            _need(key in m, f"missing {where}.{key}")
            if m[key] is not None:
                _number(m, key, a, b, where + ".")
    _notes(record)


CHECKS = {"point": check_point, "row": check_row}


# ---- the store ----------------------------------------------------------------------------------
def note(message: str):
    print(f"note: {message}", file=sys.stderr, flush=True)


class Cache:
    """One JSON per result under `directory`, named by the hash of its inputs."""

    def __init__(self, directory):
        self.directory = Path(directory)

    def _path(self, inputs: dict) -> Path:
        return self.directory / inputs["kind"] / f"{_digest(inputs)}.json"

    def read(self, inputs: dict) -> dict | None:
        """The valid entry of `inputs`, None if there is none; raises Damaged for a file
        that is there but must not be used."""
        raw = read_regular(self._path(inputs))
        if raw is None:
            return None
        record = parse(raw)
        _need(isinstance(record, dict), f"not a JSON object but {type(record).__name__}")
        _need("checksum" in record, "no checksum")
        _need(record["checksum"] == checksum(record),
              "its checksum does not match its content (edited after it was written)")
        del record["checksum"]
        _need(record.get("inputs") == inputs, "its inputs are not the key's")
        check = CHECKS.get(inputs["kind"])
        if check is not None:
            check(record, inputs)
        return record

    def load(self, inputs: dict, quiet: bool = False) -> dict | None:
        """The valid entry of `inputs` or None. A damaged one is removed, with a note on
        stderr (unless `quiet`: then it is left for the loud reader to report)."""
        try:
            return self.read(inputs)
        except Damaged as exc:
            if not quiet:
                path = self._path(inputs)
                self._remove(path)
                note(f"cache entry {path} was damaged ({exc}): recomputed")
            return None

    @staticmethod
    def _remove(path: Path):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)

    def store(self, inputs: dict, record: dict):
        path = self._path(inputs)
        if path.is_dir() and not path.is_symlink():
            self._remove(path)
        entry = {k: v for k, v in record.items() if k != "checksum"}
        entry["inputs"] = inputs
        entry["checksum"] = checksum(entry)
        files.write_json(path, entry)

    # Timings (estimates only: a bad file is ignored, never an error).
    def _timing_path(self, resolution, search) -> Path:
        key = {"resolution": resolution.as_dict(), "search": search.as_dict(),
               "accuracy": ACCURACY}
        return self.directory / "timing" / f"{_digest(key)}.json"

    def load_timing(self, resolution, search) -> dict:
        """{repr(M_t): {"points": {repr(Q_t): seconds}, "roots": seconds}} of earlier runs."""
        try:
            raw = read_regular(self._timing_path(resolution, search))
            d = parse(raw) if raw is not None else {}
        except (OSError, Damaged):
            return {}
        if not isinstance(d, dict):
            return {}
        out = {}
        for Mt, row in d.items():
            if not isinstance(row, dict) or not isinstance(row.get("points"), dict):
                continue
            pts = {q: float(t) for q, t in row["points"].items()
                   if isinstance(t, (int, float)) and not isinstance(t, bool) and t >= 0}
            roots = row.get("roots")
            ok = isinstance(roots, (int, float)) and not isinstance(roots, bool) and roots >= 0
            out[Mt] = {"points": pts, "roots": float(roots) if ok else None}
        return out

    def store_timing(self, resolution, search, timing: dict):
        old = self.load_timing(resolution, search)
        for Mt, row in timing.items():
            merged = old.setdefault(Mt, {"points": {}, "roots": None})
            merged["points"].update(row["points"])
            if row.get("roots") is not None:
                merged["roots"] = row["roots"]
        files.write_json(self._timing_path(resolution, search), old)


class NoCache:
    def load(self, inputs, quiet=False):
        return None

    def store(self, inputs, record):
        pass

    def load_timing(self, resolution, search):
        return {}

    def store_timing(self, resolution, search, timing):
        pass
