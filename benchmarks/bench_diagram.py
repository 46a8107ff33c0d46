"""Benchmark: the stability map of figure 8 on 15 x 27 points (M_t 2:5.5:0.25 x Q_t
10:140:5) with the chief eigenvalues to 1e-4 in Omega_r, serial against `mpirun -n 2`, in
the same run. Target: at most 3 minutes on the machine's 2 cores.

Run: `.venv/bin/python benchmarks/bench_diagram.py` (about 2-3 minutes) or `make bench`.

1. Resolution. On 25 points spread over the grid (every 4th-6th row and column, corners
   included) each candidate mesh is compared with P4 on 48 cells (grading 3; its own error
   estimates are ~1e-9): the largest |Delta Omega_r| of the L and S chiefs and the largest
   error estimate (against half the cells). The coarsest candidate meeting 1e-4 on both
   counts is used for the timing.
2. Serial: fem_granular.diagram.sweep in this process (one rank), no cache, no root finding.
3. Parallel: `mpirun -n 2 fem-granular diagram ... --no-cache --no-roots` in a child process;
   both its wall time (including MPI start-up and importing dolfinx on each rank) and the
   sweep's own time are reported. The parallel result is compared with the serial one.

Points per second = grid points / time. Exit status 1 if the accuracy or the 3-minute target
is missed.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path


from fem_granular.diagram import ACCURACY, grid, make_search, sweep
from fem_granular.parameters import SWEEP_RESOLUTION, Material, Resolution

MT, QT = "2:5.5:0.25", "10:140:5"
CANDIDATES = (Resolution(8, 4, 3.0), Resolution(12, 4, 3.0), Resolution(16, 4, 3.0),
              Resolution(24, 4, 3.0))
REFERENCE = Resolution(48, 4, 3.0)
BUDGET_S = 180.0


def sample_points(Mt, Qt):
    rows = sorted({0, 4, 8, 11, len(Mt) - 1})
    cols = sorted({0, 6, 13, 20, len(Qt) - 1})
    return [(float(Mt[i]), float(Qt[j])) for i in rows for j in cols]


def chiefs_along(resolution, points):
    search = make_search(resolution, Material())
    out, hint = [], None
    for Mt, Qt in points:
        c = search.at(Mt, Qt, K_hint=hint)
        hint = c.S.K if c.S else None
        out.append(c)
    return out


def accuracy(points):
    ref = chiefs_along(REFERENCE, points)
    table = []
    for res in CANDIDATES:
        t0 = time.perf_counter()
        ours = chiefs_along(res, points)
        dt = time.perf_counter() - t0
        diff, est, structure = 0.0, 0.0, True
        for a, b in zip(ours, ref):
            for x, y in ((a.L, b.L), (a.S, b.S)):
                if (x is None) != (y is None):
                    structure = False
                elif x is not None:
                    diff = max(diff, abs(x.re - y.re))
                    est = max(est, x.error_estimate)
        table.append((res, diff, est, structure, dt / len(points)))
    return table


def mpirun_sweep(resolution, out):
    env = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
    argv = ["mpirun", "-n", "2", sys.executable, "-m", "fem_granular.cli", "diagram",
            "--Mt", MT, "--Qt", QT, "--cells", str(resolution.cells), "--degree",
            str(resolution.degree), "--grading", repr(resolution.grading), "--out", str(out),
            "--no-cache", "--no-roots", "--no-progress", "--json"]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"mpirun failed: {proc.stderr.strip()[-500:]}")
    summary = json.loads(proc.stdout)
    return wall, summary, json.loads((Path(out) / "diagram.json").read_text())


def main() -> int:
    Mt, Qt = grid(MT, "M_t"), grid(QT, "Q_t")
    n = len(Mt) * len(Qt)
    print(f"grid: {len(Mt)} x {len(Qt)} = {n} points; target accuracy {ACCURACY:g} in "
          f"Omega_r, budget {BUDGET_S:g} s on 2 cores")

    points = sample_points(Mt, Qt)
    print(f"\n1. resolution: {len(points)} sample points against P{REFERENCE.degree} on "
          f"{REFERENCE.cells} cells (grading {REFERENCE.grading:g})")
    print("   mesh            max |dOmega_r|  max error est.  same chiefs  s/point")
    chosen = None
    for res, diff, est, same, per in accuracy(points):
        ok = diff <= ACCURACY and est <= ACCURACY and same
        print(f"   P{res.degree} {res.cells:3d} cells g{res.grading:g}   {diff:12.1e}  "
              f"{est:14.1e}  {'yes' if same else 'NO':>11}  {per:7.3f}"
              + ("   <- chosen" if ok and chosen is None else ""))
        if ok and chosen is None:
            chosen = res
    if chosen is None:
        print("   no candidate meets the accuracy target")
        return 1
    if chosen != SWEEP_RESOLUTION:
        print(f"   note: the chosen mesh differs from the diagram default {SWEEP_RESOLUTION}")

    print(f"\n2. serial sweep (P{chosen.degree} on {chosen.cells} cells, no cache, no roots)")
    t0 = time.perf_counter()
    serial = sweep(Mt, Qt, resolution=chosen, progress=False)
    t_serial = time.perf_counter() - t0
    print(f"   {t_serial:.1f} s, {n / t_serial:.2f} points/s; largest chief error estimate "
          f"{serial.max_error_estimate():.1e}; {serial.stats['eigen_solves']} eigen solves; "
          f"failed points: {serial.stats['failed']}")

    if shutil.which("mpirun") is None:
        print("\n3. mpirun not found: no parallel measurement")
        return 1
    print("\n3. parallel sweep: mpirun -n 2 fem-granular diagram")
    with tempfile.TemporaryDirectory() as tmp:
        wall, summary, par = mpirun_sweep(chosen, tmp)
    t_par = summary["stats"]["runtime_s"]
    print(f"   wall {wall:.1f} s ({n / wall:.2f} points/s) including MPI start-up; sweep "
          f"itself {t_par:.1f} s ({n / t_par:.2f} points/s); ranks' sweep times "
          + ", ".join(f"{x:.1f}" for x in summary["stats"]["rank_runtime_s"]) + " s, rows "
          + ", ".join(str(n) for n in summary["stats"].get("rank_rows", []))
          + " (contiguous blocks balanced by estimated cost: fem_granular.distribute)")
    diffs = [abs(p["K0"]["re"] - q["K0"]["re"]) for p, q in
             zip(serial.as_dict()["points"], par["points"])]
    diffs += [abs(p["S"]["re"] - q["S"]["re"]) for p, q in
              zip(serial.as_dict()["points"], par["points"]) if p["S"] and q["S"]]
    print(f"   parallel vs serial: largest |dOmega_r| {max(diffs):.1e}")

    print(f"\nratio parallel / serial (points per second): {t_serial / wall:.2f} by wall time, "
          f"{t_serial / t_par:.2f} by sweep time")
    within = wall <= BUDGET_S
    print(f"map on 2 cores in {wall:.1f} s: {'within' if within else 'OVER'} the "
          f"{BUDGET_S:g} s budget")
    return 0 if within else 1


if __name__ == "__main__":
    sys.exit(main())
