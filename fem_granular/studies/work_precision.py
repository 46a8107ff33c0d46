"""Error against run time (the report's work-precision figure): warm solves of the base state
and of the leading eigenvalue at each resolution, on the harness of studies.resolution, their
errors against a finer reference, and the claims the figure makes about them."""

from __future__ import annotations

import time

import numpy as np

from fem_granular.base import BaseStateSolver
from fem_granular.core import Material, Resolution, paper
from fem_granular.eigen import StabilityProblem
from fem_granular.studies.resolution import (GRADING, base_errors, base_sample, eigen_errors,
                                             error_table, folded, rise_verdict, rises, series,
                                             time_solve)
from fem_granular.studies.verdicts import Verdict

__all__ = ["work_precision", "work_precision_verdicts", "paper_distances", "equal_times",
           "time_inversions", "series", "WP_PANELS", "REPEATS"]

WP_POINTS = {"A": paper.POINT_A, "B": paper.POINT_B}
WP_K = {"A": 0.5, "B": paper.K_DOMINANT_B}
WP_Y = np.linspace(0.0, 1.0, 201)
BASE_RUNS = {1: (10, 20, 40, 80, 160, 320, 640), 2: (10, 20, 40, 80, 160, 320),
             3: (6, 12, 24, 48, 96, 192)}
EIGEN_RUNS = {2: (12, 24, 48, 96, 192), 3: (6, 12, 24, 48, 96), 4: (6, 12, 24, 48)}
QUICK_RUNS = ({1: (10, 40), 3: (6, 24)}, {3: (6, 24)})
REPEATS = 5


def work_precision(points=WP_POINTS, base_runs=BASE_RUNS, eigen_runs=EIGEN_RUNS,
                   quick=False):
    """Warm solves (each after a move to a neighbouring state, so every timed solve does
    real work), fastest and slowest CPU time of REPEATS; errors against P4 on 960 cells
    (base state, relative) and P5 on 192 (eigenvalue, absolute, |Omega_i|)."""
    if quick:
        base_runs, eigen_runs = QUICK_RUNS
    t0 = time.perf_counter()
    out = {"base": {}, "eigen": {}}
    for name, (Mt, Qt) in points.items():
        ref, half = (base_sample(BaseStateSolver(Resolution(n, 4, GRADING)).solve(Mt, Qt), WP_Y)
                     for n in (960, 480))
        runs = []
        for res in (Resolution(n, p, GRADING) for p, ns in base_runs.items() for n in ns):
            solver = BaseStateSolver(res)
            t = time_solve(lambda: solver.solve(Mt, Qt), REPEATS,
                           before=lambda: solver.solve(Mt, 1.01 * Qt))
            runs.append((res, t, base_sample(t.result, WP_Y)))
        rows, floor = error_table(runs, ref, base_errors, half)
        out["base"][name] = {"rows": rows, "H_ref": ref["H"], "floor": floor}
        K = WP_K[name]
        ref, half = (_leading(Resolution(n, 5, GRADING), (Mt, Qt), K) for n in (192, 96))
        runs = []
        for res in (Resolution(n, p, GRADING) for p, ns in eigen_runs.items() for n in ns):
            problem = StabilityProblem(res)
            problem.base(Mt, Qt)
            t = time_solve(lambda: problem.solve(K), REPEATS,
                           before=lambda: problem.solve(1.01 * K + 0.01))
            runs.append((res, t, folded(t.result[0].omega)))
        rows, floor = error_table(runs, ref, eigen_errors, half)
        out["eigen"][name] = {"rows": rows, "ref": ref, "floor": floor, "K": K}
    out["runtime_s"] = time.perf_counter() - t0
    return out


def _leading(resolution, point, K):
    problem = StabilityProblem(resolution)
    problem.base(*point)
    return folded(problem.solve(K)[0].omega)


def paper_distances(data):
    """The paper's finite differences against our converged values at A: H of table 3
    (relative), Omega at K_x = 0.5 of table 5 (absolute)."""
    H_ref, ref = data["base"]["A"]["H_ref"], data["eigen"]["A"]["ref"]
    H_ref *= Material().d_p                            # table 3's H is in 1e-2 m
    base = {n: abs(row[0] * 1e-2 - H_ref) / H_ref for n, row in paper.TABLE3.items()}
    eig = {n: abs(complex(re, im) - ref) for n, _, re, im in paper.TABLE5[0.5]}
    return base, eig


WP_PANELS = (("base", "H", "H_signed", "H"), ("base", "profile", None, "profiles"),
             ("eigen", "error", "signed", "Omega"))


def work_precision_verdicts(data) -> list[Verdict]:
    out = []
    paper_base, paper_eig = paper_distances(data)
    for kind, key, target, what in (
            ("base", "H", paper_base[100], "H of table 3, n = 100"),
            ("eigen", "error", paper_eig[300], "Omega of table 5, n = 300")):
        good = [r for r in data[kind]["A"]["rows"] if r[key] <= target]
        best = min(good, key=lambda r: r["time_s"]) if good else None
        out.append(Verdict(
            claim=f"A run at point A is at least as accurate as the paper's {what} (its "
                  "distance from our converged value)", paper=f"{target:.1e}",
            ours=(f"cheapest: P{best['degree']} on {best['cells']} cells, error "
                  f"{best[key]:.1e}, {1e3 * best['time_s']:.2f} ms") if best else "none",
            holds=best is not None, rule="error at most the paper's"))
    for kind, key, signed, what in WP_PANELS:
        for name, d in data[kind].items():
            for p in sorted({r["degree"] for r in d["rows"]}):
                ser = series(d["rows"], p)
                out += [rise_verdict(f"{what} at {name}", r) for r in
                        rises(ser, key, signed, d["floor"][key])]
                if what != "profiles":          # the same solves as H
                    out += time_inversions(ser, "base state" if kind == "base" else "Omega", name)
    return out


def time_inversions(ser, what, name) -> list[Verdict]:
    """A run time that falls on refinement is timing noise when the spread of the repeats
    (slowest over fastest) there is at least the gap."""
    out = []
    for a, b in zip(ser[:-1], ser[1:]):
        if b["time_s"] < a["time_s"]:
            noise = max(r["slowest_s"] / r["time_s"] for r in (a, b))
            out.append(Verdict(
                claim=f"{what} at {name}, P{a['degree']}: the run time falling from "
                      f"{a['cells']} to {b['cells']} cells is timing noise",
                ours=f"{1e3 * a['time_s']:.2f} -> {1e3 * b['time_s']:.2f} ms; the slowest of "
                     f"the {REPEATS} repeats up to {noise:.1f} times the fastest",
                holds=bool(noise >= a["time_s"] / b["time_s"]),
                rule="slowest / fastest repeat at least the gap"))
    return out


def equal_times(data) -> list[str]:
    """Consecutive resolutions whose run times agree within 5 % (near-vertical segments)."""
    return [f"{'base state' if kind == 'base' else 'Omega'} at {name}, P{a['degree']}, "
            f"{a['cells']} and {b['cells']} cells ({1e3 * a['time_s']:.2f}, "
            f"{1e3 * b['time_s']:.2f} ms)"
            for kind in ("base", "eigen") for name, d in data[kind].items()
            for p in sorted({r["degree"] for r in d["rows"]})
            for a, b in zip(series(d["rows"], p)[:-1], series(d["rows"], p)[1:])
            if a["time_s"] <= b["time_s"] < 1.05 * a["time_s"]]
