"""The diagram over MPI ranks: which rank computes which rows, the per-row loop (cache,
continuation), progress, gathering, and `sweep_mpirun` for serial callers.

Order and continuation. Row i (one M_t) runs along Q_t ascending for even i and descending
for odd i (serpentine: consecutive rows join end to end), each base state continuing from
the previous one, and the S search of a point starts from the previous point's K_S in the
same row. The K hint is reset at every row, so a row's computation is the same whichever
rank runs it: serial and parallel runs differ only through the base-state start (Newton
converges to increments of 1e-10 from either; README gives the measured differences and
tests/test_diagram.py bounds them). With the newton chief search (the default) the
previous point's chiefs are followed instead (fem_granular.chiefs.newton), also from one row
to the next within a rank's block: only the block's first point starts from a scan, and
serial and parallel runs then also differ in where that is (the chiefs agree to Newton's
tolerance).

Balance. A rank takes a contiguous block of whole rows (so its continuation stays short),
and the blocks are chosen to minimise the largest block's *estimated cost* (an exact linear
partition by dynamic programming over the row costs), not its row count. A row's cost is
the sum over its points of: ~0 (CACHED_COST) for a point already validly cached, else its
run time measured by an earlier run at the same resolution and K search (the cache's
`timing/` table: every run records every point's and row's time, whatever the material or
physics, so a rerun after an edit of forms/ is balanced on the previous run's times), else
the mean measured time of the table, else 1 (no information: equal points, as a count).
Plus, with root finding, the row's root-finding time on the same terms. Rank 0 estimates
and broadcasts the blocks, so every rank agrees on them.

MPI. mpi4py's COMM_WORLD only splits rows, reports progress to rank 0 (tqdm on stderr) and
gathers the results; every solver lives on COMM_SELF. Run as `mpirun -n 2 fem-granular
diagram ...`; `sweep_mpirun` does that from a serial caller (e.g. `fem-granular reproduce`),
forwarding the whole Material (every field, its class too) as JSON and the PETSc options
that shape results (core.provenance.result_options: the children compute and key their cache
entries with this process's options). An exception on one rank is carried through the
gather and raised on every rank, so no rank is left waiting.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from fem_granular.diagram.cache import Cache, NoCache, cache_inputs, surface_key
from fem_granular.core import InputError, SolverError
from fem_granular.chiefs import KSearch
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution
from fem_granular.diagram.sweep import Diagram, compute_point, make_search, row_order, row_roots, search_for

PROGRESS_TAG = 77
CACHED_COST = 1e-3      # seconds to read and check one cached entry (measured: ~0.3 ms)


# ---- balance ------------------------------------------------------------------------------------
def row_blocks(n_rows: int, size: int) -> list[range]:
    """Contiguous blocks of rows, one per rank, as even as possible in count."""
    edges = [round(r * n_rows / size) for r in range(size + 1)]
    return [range(edges[r], edges[r + 1]) for r in range(size)]


def balanced_blocks(costs, size: int) -> list[range]:
    """Contiguous blocks of rows, one per rank, minimising the largest block's total cost
    (linear partition, exact: dynamic programming over the prefix sums). Ties go to the
    earliest split, so the result depends on the costs alone."""
    c = [max(0.0, float(x)) for x in costs]
    n = len(c)
    prefix = np.concatenate([[0.0], np.cumsum(c)])
    # best[k][i]: the smallest largest-block cost of rows [0, i) on k ranks; cut: its last edge
    best = [[0.0] * (n + 1)] + [[np.inf] * (n + 1) for _ in range(size)]
    cut = [[0] * (n + 1) for _ in range(size + 1)]
    best[0][1:] = [np.inf] * n
    for k in range(1, size + 1):
        for i in range(n + 1):
            for j in range(i + 1):
                v = max(best[k - 1][j], prefix[i] - prefix[j])
                if v < best[k][i] - 1e-12 * max(1.0, prefix[-1]):
                    best[k][i], cut[k][i] = v, j
    edges, i = [n], n
    for k in range(size, 0, -1):
        i = cut[k][i]
        edges.append(i)
    edges = edges[::-1]
    return [range(edges[r], edges[r + 1]) for r in range(size)]


def row_costs(Mt_values, Qt_values, material, resolution, search, cache, roots, xtol,
              surface="flat"):
    """Estimated seconds per row (see the module docstring)."""
    timing = cache.load_timing(resolution, search)
    known = [t for row in timing.values() for t in row["points"].values()]
    known_roots = [row["roots"] for row in timing.values() if row["roots"] is not None]
    mean = float(np.mean(known)) if known else 1.0
    mean_roots = float(np.mean(known_roots)) if known_roots else mean * len(Qt_values) / 4
    costs = []
    for Mt in Mt_values:
        row = timing.get(repr(float(Mt)), {"points": {}, "roots": None})
        cost = 0.0
        for Qt in Qt_values:
            inputs = cache_inputs("point", material, resolution, search, Mt=Mt, Qt=Qt,
                                  **surface_key(surface))
            cached = cache.load(inputs, quiet=True) is not None
            cost += CACHED_COST if cached else row["points"].get(repr(float(Qt)), mean)
        if roots:
            inputs = cache_inputs("row", material, resolution, search, Mt=Mt,
                                  Qt=list(Qt_values), xtol=xtol, **surface_key(surface))
            if cache.load(inputs, quiet=True) is None:
                cost += row["roots"] if row["roots"] is not None else mean_roots
        costs.append(cost)
    return costs


# ---- the sweep ----------------------------------------------------------------------------------
def sweep(Mt_values, Qt_values, material: Material = Material(),
          resolution: Resolution = SWEEP_RESOLUTION, search: KSearch = KSearch(),
          cache_dir=None, roots: bool = False, comm=None, progress: bool = True,
          xtol: float = 1e-3, only=None, surface: str = "flat",
          top: str = "force-balance") -> Diagram:
    """The diagram on the grid Mt_values x Qt_values. Collective over `comm` (default
    COMM_WORLD); every rank returns the whole Diagram. `only`, a set of (i, j), restricts
    the computation to those points (the rest are taken from the cache if there, else
    marked 'skipped'): for tests of resumption."""
    from mpi4py import MPI

    from fem_granular.base import check_stability_top

    # Stability results exist for the force balance only (an emptying top is refused here,
    # before any cache is read, so the cache keys need no top entry).
    check_stability_top(top)
    comm = comm or MPI.COMM_WORLD
    search = search_for(search, surface)     # the search the points are computed (and keyed) with
    rank, size = comm.Get_rank(), comm.Get_size()
    Mt_values = np.asarray(Mt_values, dtype=float)
    Qt_values = np.asarray(Qt_values, dtype=float)
    cache = Cache(cache_dir) if cache_dir is not None else NoCache()
    n_total = len(Mt_values) * len(Qt_values)
    t0 = time.perf_counter()
    blocks = None
    if rank == 0:
        costs = (row_costs(Mt_values, Qt_values, material, resolution, search, cache, roots,
                           xtol, surface) if size > 1 else [1.0] * len(Mt_values))
        blocks = [(b.start, b.stop) for b in balanced_blocks(costs, size)]
    block = range(*comm.bcast(blocks, root=0)[rank])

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
    my_rows, timing = {}, {}
    # summed over the ranks at the gather ("points": this rank's; "factorisations": the
    # newton search's bordered LUs)
    stats = {"points": 0, "computed": 0, "cached": 0, "failed": 0, "skipped": 0,
             "eigen_solves": 0, "factorisations": 0, "root_solves": 0}
    # An exception on one rank must not leave the others waiting in the gather: it is
    # carried through the gather and raised on every rank.
    error = None
    try:
        _sweep_rows(block, Mt_values, Qt_values, material, resolution, search, cache, roots,
                    xtol, only, state, my_rows, stats, tick, timing, surface)
    except Exception as exc:  # noqa: BLE001 (re-raised below on every rank)
        error = f"rank {rank}: {type(exc).__name__}: {exc}"
        if not isinstance(exc, (SolverError, InputError)):
            error += " (internal error)"
    if state["search"] is not None:
        stats["eigen_solves"] = state["search"].solves
        stats["factorisations"] = state["search"].factorisations   # newton's bordered LUs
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
    gathered = comm.gather((my_rows, stats, error, timing), root=0)
    if rank == 0:
        errors = [e for _, _, e, _ in gathered if e]
        rows_all, all_stats, all_timing = {}, [], {}
        for rows_r, stats_r, _, timing_r in gathered:
            rows_all.update(rows_r)
            all_stats.append(stats_r)
            all_timing.update(timing_r)
        total = {k: sum(s[k] for s in all_stats) for k in all_stats[0] if k != "runtime_s"}
        total["ranks"] = size
        total["runtime_s"] = time.perf_counter() - t0
        total["rank_runtime_s"] = [s["runtime_s"] for s in all_stats]
        total["rank_rows"] = [len(range(*b)) for b in blocks]
        if all_timing:
            try:
                cache.store_timing(resolution, search, all_timing)
            except OSError:
                pass     # an estimate for the next run only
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
                   resolution=resolution, search=search, stats=total, surface=surface)


def _sweep_rows(block, Mt_values, Qt_values, material, resolution, search, cache, roots, xtol,
                only, state, my_rows, stats, tick, timing, surface="flat"):
    def chief_search():
        if state["search"] is None:
            state["search"] = make_search(resolution, material, search, surface=surface)
        return state["search"]

    previous = None     # the last point's record (newton: followed across the block's rows)
    for i in block:
        Mt = float(Mt_values[i])
        records = [None] * len(Qt_values)
        my_rows[i] = (records, None)
        times = timing.setdefault(repr(Mt), {"points": {}, "roots": None})
        hint = None
        for j in row_order(i, len(Qt_values)):
            Qt = float(Qt_values[j])
            inputs = cache_inputs("point", material, resolution, search, Mt=Mt, Qt=Qt,
                                  **surface_key(surface))
            rec = cache.load(inputs)
            if rec is not None:
                stats["cached"] += 1
            elif only is not None and (i, j) not in only:
                rec = {"Mt": Mt, "Qt": Qt, "status": "skipped"}
                stats["skipped"] += 1
            else:
                rec = compute_point(chief_search(), Mt, Qt, material, hint, previous)
                if rec["status"] == "ok":
                    cache.store(inputs, rec)
                    stats["computed"] += 1
                else:
                    stats["failed"] += 1
            if "runtime_s" in rec:
                times["points"][repr(Qt)] = rec["runtime_s"]
            if rec["status"] == "ok" and rec["S"] is not None:
                hint = rec["S"]["K"]
            if rec["status"] in ("ok", "failed"):
                previous = rec
            records[j] = {k: v for k, v in rec.items() if k != "inputs"}
            stats["points"] += 1
            tick()
        found = None
        if roots:
            inputs = cache_inputs("row", material, resolution, search, Mt=Mt, Qt=list(Qt_values),
                                  xtol=xtol, **surface_key(surface))
            found = cache.load(inputs)
            if found is None and all(r["status"] != "skipped" for r in records):
                before, t0 = chief_search().solves, time.perf_counter()
                found = row_roots(chief_search(), Mt, records, material, xtol)
                times["roots"] = time.perf_counter() - t0
                stats["root_solves"] += chief_search().solves - before
                # A row with a failed point is retried next time, its roots too.
                if all(r["status"] == "ok" for r in records):
                    cache.store(inputs, found)
            if found is not None:
                found = {k: v for k, v in found.items() if k != "inputs"}
        my_rows[i] = (records, found)


def sweep_mpirun(Mt_values, Qt_values, material: Material = Material(),
                 resolution: Resolution = SWEEP_RESOLUTION, cache_dir=None, ranks: int = 2,
                 workdir=None, roots: bool = True, surface: str = "flat",
                 top: str = "force-balance", curves: bool = False) -> Diagram | None:
    """The same sweep run by `mpirun -n ranks fem-granular diagram` in a child process (for
    callers that are themselves serial, e.g. `fem-granular reproduce`); the default K search
    only. The child writes WORKDIR/diagram.json alone (no CSV, no figure); `curves`: it
    also locates the curves of fig 8 (fem_granular.diagram.curves), in parallel. The whole Material is forwarded (--material-json: every field, flag or not, and
    its class, which the child must be able to import). None when mpirun is missing or the
    run fails, so the caller can fall back to `sweep`."""
    import shutil
    import subprocess

    if ranks < 2 or shutil.which("mpirun") is None or workdir is None:
        return None
    if type(material).__module__ == "__main__":
        return None     # a class the child cannot import
    from fem_granular.core.petsc_build import mpirun_environment

    env = mpirun_environment()
    argv = ["mpirun", "-n", str(int(ranks)), sys.executable, "-m", "fem_granular.cli.main", "diagram",
            "--Mt", ",".join(repr(float(x)) for x in Mt_values),
            "--Qt", ",".join(repr(float(x)) for x in Qt_values),
            "--cells", str(resolution.cells), "--degree", str(resolution.degree),
            "--grading", repr(resolution.grading), "--out", str(workdir), "--no-progress",
            "--material-json", material.to_json()]
    argv += ["--cache", str(cache_dir)] if cache_dir is not None else ["--no-cache"]
    # The PETSc options that shape results go with the Material: the children compute, and
    # key their cache entries, with the options this process has.
    from fem_granular.core.provenance import result_options

    argv += [f"--petsc-option=-{k}" + (f"={v}" if v else "") for k, v in result_options().items()]
    if not roots:
        argv.append("--no-roots")
    argv += ["--files", "json"] + ([] if curves else ["--no-curves"])
    if surface != "flat":
        argv += ["--surface", surface]
    if top != "force-balance":
        argv += ["--top", top]      # the child refuses it as sweep does (exit 2)
    path = Path(workdir) / "diagram.json"
    path.unlink(missing_ok=True)        # the child's, of this run, or none
    proc = subprocess.run(argv, env=env, capture_output=True, text=True)
    if proc.returncode not in (0, 1) or not path.exists():
        return None
    diagram = Diagram.from_dict(json.loads(path.read_text()), material=material)
    # Exit 1 after writing: failed points (None: the caller's serial sweep tries them), or
    # chiefs that miss the accuracy, flagged in the data as `sweep` returns them.
    if proc.returncode == 1 and diagram.failures():
        return None
    return diagram
