"""The stability diagram in the (M_t, Q_t) plane (paper fig 8): chief eigenvalues on a grid,
in parallel over MPI ranks, cached on disk point by point.

At every grid point: the base state, the leading eigenvalue at K_x = 0 (the L chief where
K_x = 0 is a local maximum) and the S chief (largest local maximum at K_x > 0), each with its
error estimate (neutral.ChiefSearch). Optionally, per M_t row, the crossings of zero and the
L/S mode changes located by root finding along Q_t (neutral.QtLine), bracketed by the row's
grid values so they cost only the root finder's own evaluations.

Order and continuation. Row i (one M_t) runs along Q_t ascending for even i and descending
for odd i (serpentine: consecutive rows join end to end), each base state continuing from
the previous one, and the S search of a point starts from the previous point's K_S in the
same row. A rank takes a contiguous block of whole rows. The K hint is reset at every row,
so a row's computation is the same whichever rank runs it: serial and parallel runs differ
only through the base-state start (Newton converges to ~1e-10 from either). Measured: 1e-12
in Omega_r and 5e-10 in K_S on the 15 x 27 map; tests/test_diagram.py asserts 1e-8 and 1e-5.

MPI. mpi4py's COMM_WORLD only splits rows, reports progress to rank 0 (tqdm on stderr) and
gathers the results; every solver lives on COMM_SELF. Run as `mpirun -n 2 fem-granular
diagram ...`; `sweep_mpirun` does that from a serial caller (e.g. `fem-granular reproduce`).
An exception on one rank is carried through the gather and raised on every rank, so no
rank is left waiting.

Cache. One small JSON per point, named by the SHA-256 of every input that determines it
(operating point, material, resolution, K-search settings, accuracy, code version) and
written atomically (fem_granular.io): an interrupted or repeated run finds the points
already done and computes only the rest; a file is never half-written. The inputs are
stored in the file too and checked on reading. Failed points are not cached (a failure
may depend on the continuation path), so a rerun retries them. A row's root finding is
cached the same way (kind "row"), once all its points succeeded.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__, io
from .errors import InputError, SolverError
from .grids import parse_grid
from .neutral import ChiefSearch, Chiefs, KSearch, QtLine
from .parameters import SWEEP_RESOLUTION, Material, Resolution

# Bump when a change alters any cached number (search algorithm, record layout).
ALGORITHM_VERSION = "chiefs-2"
# Chief eigenvalues are wanted to this absolute accuracy in Omega_r: the error estimate of
# every chief is compared with it (flag `converged`).
ACCURACY = 1e-4
PROGRESS_TAG = 77


def code_version() -> str:
    return f"fem-granular {__version__} / {ALGORITHM_VERSION}"


def make_search(resolution: Resolution, material: Material, search: KSearch = KSearch()):
    from .spectrum import Spectrum

    spectrum = Spectrum(resolution, material, atol=ACCURACY, rtol=0.0)
    return ChiefSearch(spectrum, search)


# ---- cache --------------------------------------------------------------------------------------
def cache_inputs(kind: str, material: Material, resolution: Resolution, search: KSearch, **point):
    return {"kind": kind, **{k: _exact(v) for k, v in point.items()},
            "material": {k: repr(float(v)) for k, v in material.as_dict().items()},
            "resolution": resolution.as_dict(), "search": search.as_dict(),
            "accuracy": ACCURACY, "version": code_version()}


def _exact(v):
    """Floats by repr (every bit counts in a key); lists elementwise."""
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_exact(x) for x in v]
    return repr(float(v))


class Cache:
    """One JSON per result under `directory`, named by the hash of its inputs."""

    def __init__(self, directory):
        self.directory = Path(directory)

    def _path(self, inputs: dict) -> Path:
        text = json.dumps(inputs, sort_keys=True)
        digest = hashlib.sha256(text.encode()).hexdigest()[:32]
        return self.directory / inputs["kind"] / f"{digest}.json"

    def load(self, inputs: dict) -> dict | None:
        path = self._path(inputs)
        try:
            record = json.loads(path.read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return None
        return record if record.get("inputs") == inputs else None

    def store(self, inputs: dict, record: dict):
        io.write_json(self._path(inputs), {**record, "inputs": inputs})


class _NoCache:
    def load(self, inputs):
        return None

    def store(self, inputs, record):
        pass


# ---- the sweep ----------------------------------------------------------------------------------
@dataclasses.dataclass
class Diagram:
    Mt: np.ndarray
    Qt: np.ndarray
    points: list[list[dict]]        # [row i (M_t)][column j (Q_t)]: a point record
    rows: list[dict | None]         # per row: crossings and mode changes (None without roots)
    material: Material
    resolution: Resolution
    search: KSearch
    stats: dict

    def chiefs(self, i, j) -> Chiefs | None:
        rec = self.points[i][j]
        return Chiefs.from_dict(rec) if rec["status"] == "ok" else None

    def field(self, what: str) -> np.ma.MaskedArray:
        """Grid array [i, j] of 'L' (Omega_r of the L chief), 'S', 'dominant', 'K0' (leading
        at K = 0 whether or not a chief), 'K_S'; masked where absent."""
        out = np.ma.masked_all((len(self.Mt), len(self.Qt)))
        for i in range(len(self.Mt)):
            for j in range(len(self.Qt)):
                c = self.chiefs(i, j)
                if c is None:
                    continue
                value = {"L": c.L.re if c.L else None, "S": c.S.re if c.S else None,
                         "dominant": c.dominant.re if c.dominant else None,
                         "K0": c.K0.re, "K_S": c.S.K if c.S else None}[what]
                if value is not None:
                    out[i, j] = value
        return out

    def max_error_estimate(self) -> float:
        errs = [e for row in self.points for r in row if r["status"] == "ok"
                for e in ([r["K0"]["error_estimate"]] if r["L_is_chief"] else [])
                + ([r["S"]["error_estimate"]] if r["S"] else [])]
        return max(errs) if errs else 0.0

    def failures(self) -> list[dict]:
        return [r for row in self.points for r in row if r["status"] != "ok"]

    def as_dict(self) -> dict:
        return {"Mt": [float(x) for x in self.Mt], "Qt": [float(x) for x in self.Qt],
                "material": self.material.as_dict(), "resolution": self.resolution.as_dict(),
                "search": self.search.as_dict(), "accuracy": ACCURACY,
                "version": code_version(), "stats": self.stats,
                "max_error_estimate": self.max_error_estimate(),
                "points": [r for row in self.points for r in row], "rows": self.rows}

    @classmethod
    def from_dict(cls, d: dict) -> "Diagram":
        """The Diagram of a diagram.json (e.g. written by `mpirun ... fem-granular diagram`)."""
        Mt, Qt = np.asarray(d["Mt"], dtype=float), np.asarray(d["Qt"], dtype=float)
        flat = d["points"]
        points = [flat[i * len(Qt):(i + 1) * len(Qt)] for i in range(len(Mt))]
        return cls(Mt=Mt, Qt=Qt, points=points, rows=d["rows"],
                   material=Material(**d["material"]), resolution=Resolution(**d["resolution"]),
                   search=KSearch(**d["search"]), stats=d["stats"])

    CSV_HEADER = ["Mt", "Qt", "status", "H_over_dp", "K0_re", "K0_im", "K0_error",
                  "L_is_chief", "S_K", "S_re", "S_im", "S_error", "S_kind", "dominant",
                  "dominant_re"]

    def csv_rows(self):
        for row in self.points:
            for r in row:
                if r["status"] != "ok":
                    yield [r["Mt"], r["Qt"], r["status"]] + [""] * (len(self.CSV_HEADER) - 3)
                    continue
                S, K0 = r["S"], r["K0"]
                dom = r["dominant"]
                dom_re = (K0["re"] if dom == "L" else S["re"]) if dom else ""
                yield [r["Mt"], r["Qt"], "ok", r["H_over_dp"], K0["re"], K0["im"],
                       K0["error_estimate"], int(r["L_is_chief"]),
                       S["K"] if S else "", S["re"] if S else "", S["im"] if S else "",
                       S["error_estimate"] if S else "", S["kind"] if S else "",
                       dom or "", dom_re]


def grid(text: str, name: str) -> np.ndarray:
    """Operating-point grid from text (positive values; see fem_granular.grids)."""
    return parse_grid(text, name, positive=True)


def row_blocks(n_rows: int, size: int) -> list[range]:
    """Contiguous blocks of rows, one per rank, as even as possible."""
    edges = [round(r * n_rows / size) for r in range(size + 1)]
    return [range(edges[r], edges[r + 1]) for r in range(size)]


def row_order(i: int, n_cols: int) -> list[int]:
    cols = list(range(n_cols))
    return cols if i % 2 == 0 else cols[::-1]


def sweep(Mt_values, Qt_values, material: Material = Material(),
          resolution: Resolution = SWEEP_RESOLUTION, search: KSearch = KSearch(),
          cache_dir=None, roots: bool = False, comm=None, progress: bool = True,
          xtol: float = 1e-3, only=None) -> Diagram:
    """The diagram on the grid Mt_values x Qt_values. Collective over `comm` (default
    COMM_WORLD); every rank returns the whole Diagram. `only`, a set of (i, j), restricts
    the computation to those points (the rest are taken from the cache if there, else
    marked 'skipped'): for tests of resumption."""
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    rank, size = comm.Get_rank(), comm.Get_size()
    Mt_values = np.asarray(Mt_values, dtype=float)
    Qt_values = np.asarray(Qt_values, dtype=float)
    cache = Cache(cache_dir) if cache_dir is not None else _NoCache()
    block = row_blocks(len(Mt_values), size)[rank]
    n_total = len(Mt_values) * len(Qt_values)
    t0 = time.perf_counter()

    bar = None
    if rank == 0 and progress:
        from tqdm import tqdm

        bar = tqdm(total=n_total, desc="diagram", unit="pt", file=sys.stderr, leave=False)
    pending_sends = []

    def tick(n=1):
        if bar is not None:
            bar.update(n)
            while comm.Iprobe(source=MPI.ANY_SOURCE, tag=PROGRESS_TAG):
                bar.update(comm.recv(source=MPI.ANY_SOURCE, tag=PROGRESS_TAG))
        elif rank != 0 and progress:
            pending_sends.append(comm.isend(n, dest=0, tag=PROGRESS_TAG))

    state = {"search": None}
    my_rows, stats = {}, {"computed": 0, "cached": 0, "failed": 0, "skipped": 0,
                          "eigen_solves": 0, "root_solves": 0}
    # An exception on one rank must not leave the others waiting in the gather: it is
    # carried through the gather and raised on every rank.
    error = None
    try:
        _sweep_rows(block, Mt_values, Qt_values, material, resolution, search, cache, roots,
                    xtol, only, state, my_rows, stats, tick)
    except Exception as exc:  # noqa: BLE001 (re-raised below on every rank)
        error = f"rank {rank}: {type(exc).__name__}: {exc}"
        if not isinstance(exc, (SolverError, InputError)):
            error += " (internal error)"
    if state["search"] is not None:
        stats["eigen_solves"] = state["search"].solves
    stats["runtime_s"] = time.perf_counter() - t0

    if bar is not None:
        # Every other rank sends one message per point; collect those not yet seen before
        # the gather, so no send waits on a receive that comes after it. A rank that failed
        # sends the count of the points it never reached.
        while bar.n < n_total:
            bar.update(comm.recv(source=MPI.ANY_SOURCE, tag=PROGRESS_TAG))
        bar.close()
    elif rank != 0 and progress:
        done = sum(1 for recs, _ in my_rows.values() for r in recs if r is not None)
        missing = len(block) * len(Qt_values) - done
        if missing:
            pending_sends.append(comm.isend(missing, dest=0, tag=PROGRESS_TAG))
    MPI.Request.Waitall(pending_sends)
    gathered = comm.gather((my_rows, stats, error), root=0)
    if rank == 0:
        errors = [e for _, _, e in gathered if e]
        rows_all, all_stats = {}, []
        for rows_r, stats_r, _ in gathered:
            rows_all.update(rows_r)
            all_stats.append(stats_r)
        total = {k: sum(s[k] for s in all_stats) for k in all_stats[0] if k != "runtime_s"}
        total["ranks"] = size
        total["runtime_s"] = time.perf_counter() - t0
        total["rank_runtime_s"] = [s["runtime_s"] for s in all_stats]
        result = (errors, None if errors else (
            [rows_all[i][0] for i in range(len(Mt_values))],
            [rows_all[i][1] for i in range(len(Mt_values))], total))
    else:
        result = None
    errors, payload = comm.bcast(result, root=0)
    if errors:
        raise SolverError("the sweep failed: " + "; ".join(errors))
    points, rows, total = payload
    return Diagram(Mt=Mt_values, Qt=Qt_values, points=points, rows=rows, material=material,
                   resolution=resolution, search=search, stats=total)


def _sweep_rows(block, Mt_values, Qt_values, material, resolution, search, cache, roots, xtol,
                only, state, my_rows, stats, tick):
    def chief_search():
        if state["search"] is None:
            state["search"] = make_search(resolution, material, search)
        return state["search"]

    for i in block:
        Mt = float(Mt_values[i])
        records = [None] * len(Qt_values)
        my_rows[i] = (records, None)
        hint = None
        for j in row_order(i, len(Qt_values)):
            Qt = float(Qt_values[j])
            inputs = cache_inputs("point", material, resolution, search, Mt=Mt, Qt=Qt)
            rec = cache.load(inputs)
            if rec is not None:
                stats["cached"] += 1
            elif only is not None and (i, j) not in only:
                rec = {"Mt": Mt, "Qt": Qt, "status": "skipped"}
                stats["skipped"] += 1
            else:
                rec = _compute_point(chief_search(), Mt, Qt, material, hint)
                if rec["status"] == "ok":
                    cache.store(inputs, rec)
                    stats["computed"] += 1
                else:
                    stats["failed"] += 1
            if rec["status"] == "ok" and rec["S"] is not None:
                hint = rec["S"]["K"]
            records[j] = {k: v for k, v in rec.items() if k != "inputs"}
            tick()
        row_roots = None
        if roots:
            inputs = cache_inputs("row", material, resolution, search, Mt=Mt, Qt=list(Qt_values),
                             xtol=xtol)
            row_roots = cache.load(inputs)
            if row_roots is None and all(r["status"] != "skipped" for r in records):
                before = chief_search().solves
                row_roots = _row_roots(chief_search(), Mt, records, material, xtol)
                stats["root_solves"] += chief_search().solves - before
                # A row with a failed point is retried next time, its roots too.
                if all(r["status"] == "ok" for r in records):
                    cache.store(inputs, row_roots)
            if row_roots is not None:
                row_roots = {k: v for k, v in row_roots.items() if k != "inputs"}
        my_rows[i] = (records, row_roots)


def sweep_mpirun(Mt_values, Qt_values, material: Material = Material(),
                 resolution: Resolution = SWEEP_RESOLUTION, cache_dir=None, ranks: int = 2,
                 workdir=None, roots: bool = True) -> Diagram | None:
    """The same sweep run by `mpirun -n ranks fem-granular diagram` in a child process (for
    callers that are themselves serial, e.g. `fem-granular reproduce`); the default K search
    only. None when mpirun is missing or the run fails, so the caller can fall back to
    `sweep`."""
    import os
    import shutil
    import subprocess

    from .cli import MATERIAL_FLAGS

    if ranks < 2 or shutil.which("mpirun") is None or workdir is None:
        return None
    # Open MPI refuses to start as root without these (the machine's batch jobs run as root).
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    argv = ["mpirun", "-n", str(int(ranks)), sys.executable, "-m", "fem_granular.cli", "diagram",
            "--Mt", ",".join(repr(float(x)) for x in Mt_values),
            "--Qt", ",".join(repr(float(x)) for x in Qt_values),
            "--cells", str(resolution.cells), "--degree", str(resolution.degree),
            "--grading", repr(resolution.grading), "--out", str(workdir), "--no-progress"]
    for flag, field, _ in MATERIAL_FLAGS:
        argv += [flag, repr(float(getattr(material, field)))]
    argv += ["--cache", str(cache_dir)] if cache_dir is not None else ["--no-cache"]
    if not roots:
        argv.append("--no-roots")
    proc = subprocess.run(argv, env=env, capture_output=True, text=True)
    path = Path(workdir) / "diagram.json"
    if proc.returncode != 0 or not path.exists():
        return None
    return Diagram.from_dict(json.loads(path.read_text()))


def _compute_point(chief_search: ChiefSearch, Mt, Qt, material, hint) -> dict:
    t0 = time.perf_counter()
    try:
        chiefs = chief_search.at(Mt, Qt, material, K_hint=hint)
    except SolverError as exc:
        return {"Mt": Mt, "Qt": Qt, "status": "failed", "error": str(exc),
                "runtime_s": time.perf_counter() - t0}
    return {**chiefs.as_dict(), "status": "ok", "runtime_s": time.perf_counter() - t0}


def _row_roots(chief_search: ChiefSearch, Mt, records, material, xtol) -> dict:
    """Crossings and mode changes along one row, bracketed by its grid points."""
    line = QtLine(chief_search, Mt, material)
    ok = [r for r in records if r["status"] == "ok"]
    for r in ok:
        line.points[float(r["Qt"])] = Chiefs.from_dict(r)
    Qts = [float(r["Qt"]) for r in ok]
    out = {"Mt": Mt, "crossings": [], "set_crossings": {"L": [], "S": []}, "mode_changes": [],
           "notes": []}
    if len(Qts) < 2:
        return out
    try:
        out["crossings"] = [c.as_dict() for c in line.crossings(Qts, "dominant", xtol)]
        out["set_crossings"] = {w: [c.as_dict() for c in line.crossings(Qts, w, xtol)]
                                for w in ("L", "S")}
        out["mode_changes"] = [m.as_dict() for m in line.mode_changes(Qts, xtol)]
    except SolverError as exc:
        out["notes"].append(f"root finding failed: {exc}")
    out["notes"] += line.notes
    return out


# ---- outputs ------------------------------------------------------------------------------------
POINT_A = (3.0, 19.83)
POINT_B = (4.75, 51.31)


def write_outputs(diagram: Diagram, out) -> list[Path]:
    out = Path(out)
    paths = [io.write_csv(out / "diagram.csv", Diagram.CSV_HEADER, diagram.csv_rows()),
             io.write_json(out / "diagram.json", diagram.as_dict())]
    paths.append(plot_fig08(diagram, out / "fig08.png"))
    return paths


def root_lines(diagram: Diagram):
    """(neutral points [(M_t, Q_t, set)], dividing points [(M_t, Q_t, from, to)]) from the
    rows' root finding."""
    neutral, dividing = [], []
    for row in diagram.rows:
        if not row:
            continue
        neutral += [(row["Mt"], c["Qt"], c["set"]) for c in row["crossings"]]
        dividing += [(row["Mt"], m["Qt"], m["from"], m["to"]) for m in row["mode_changes"]]
    return neutral, dividing


def _branch_segments(points, diagram: Diagram):
    """Join switch points of the same kind (L -> S or S -> L) on neighbouring M_t rows
    whose Q_t are close (a quarter of the Q_t range): the branches of the dividing line."""
    rows = {float(m): i for i, m in enumerate(diagram.Mt)}
    span = float(diagram.Qt[-1] - diagram.Qt[0])
    segs = []
    for a in points:
        for b in points:
            if (a[2], a[3]) != (b[2], b[3]) or rows[b[0]] != rows[a[0]] + 1:
                continue
            if abs(b[1] - a[1]) < 0.25 * span:
                segs.append((a, b))
    return segs


def plot_fig08(diagram: Diagram, path, title=None, extra=None):
    """Contours of Omega_r of the L chief (thick) and the S chief (thin) where each exists,
    the neutral contour of the dominant, the L/S dividing line (grid contour of
    Omega_L - Omega_S), root-found neutral and dividing points, and points A and B."""
    from .plotting import close, figure

    fig, axes = figure(width=7.5, height=6.0)
    ax = axes[0, 0]
    X, Y = np.meshgrid(diagram.Mt, diagram.Qt, indexing="ij")
    L, S, dom = diagram.field("L"), diagram.field("S"), diagram.field("dominant")
    levels = [-0.4, -0.2, -0.1, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4]
    if L.count() > 3:
        cl = ax.contour(X, Y, L, levels=levels, colors="0.45", linewidths=2.0,
                        linestyles="solid")
        ax.clabel(cl, fontsize=7, fmt="%g")
    if S.count() > 3:
        cs = ax.contour(X, Y, S, levels=levels, colors="C0", linewidths=0.8,
                        linestyles="solid")
        ax.clabel(cs, fontsize=7, fmt="%g")
    if dom.count() > 3:
        ax.contour(X, Y, dom, levels=[0.0], colors="k", linewidths=2.2)
    gap = L - S
    if gap.count() > 3:
        ax.contour(X, Y, gap, levels=[0.0], colors="C3", linewidths=1.0, linestyles="--")
    neutral, dividing = root_lines(diagram)
    if neutral:
        ax.plot([p[0] for p in neutral], [p[1] for p in neutral], "ko", ms=4, mfc="w",
                label=r"$\Omega_r = 0$ (root finding)")
    if dividing:
        ax.plot([p[0] for p in dividing], [p[1] for p in dividing], "s", color="C3", ms=4,
                mfc="w", label="L/S switch (root finding)")
        for a, b in _branch_segments(dividing, diagram):
            ax.plot([a[0], b[0]], [a[1], b[1]], color="C3", lw=1.0)
    for name, (m, q) in (("A", POINT_A), ("B", POINT_B)):
        ax.plot([m], [q], "k*", ms=10)
        ax.annotate(name, (m, q), textcoords="offset points", xytext=(5, 5), fontsize=11)
    if extra is not None:
        extra(ax)
    ax.plot([], [], color="0.45", lw=2.0, label=r"$\Omega_r$ of L-C")
    ax.plot([], [], color="C0", lw=0.8, label=r"$\Omega_r$ of S-C")
    ax.plot([], [], color="k", lw=2.2, label="neutral (dominant, grid)")
    ax.plot([], [], color="C3", lw=1.0, ls="--", label="L-C = S-C (grid)")
    ax.set_xlim(diagram.Mt[0], diagram.Mt[-1])
    ax.set_ylim(diagram.Qt[0], diagram.Qt[-1])
    ax.set_xlabel("$M_t$")
    ax.set_ylabel("$Q_t$")
    ax.set_title(title or f"Stability diagram ({len(diagram.Mt)} x {len(diagram.Qt)} points, "
                          f"P{diagram.resolution.degree} on {diagram.resolution.cells} cells)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    io.save_figure(fig, path)
    close(fig)
    return Path(path)
