# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Error against run time (work-precision)
#
# Not a figure of the paper: how much accuracy each second of computing buys, for the base
# state (H and the profiles) and for the leading eigenvalue, at the paper's points A and B.
# Element degrees 1-3 (base state) and 2-4 (eigenproblem: the solids fraction is one degree
# lower, so degree 1 does not exist there) over a range of cells. Errors are against our
# finest solution; times are warm solves (the median of three, each from a neighbouring state),
# so form compilation and the cold start are excluded. Marked for comparison: the paper's finite-difference
# results (tables 3 and 5: their distance from our converged values, which has no run time
# attached) and the resolution each CLI default sits at.
#
# Run: `.venv/bin/python demos/fig_work_precision.py [--out results/]` (about 30 s).

# +
import statistics
import time
from pathlib import Path

import numpy as np

from fem_granular import io
from fem_granular.basestate import BaseStateSolver
from fem_granular.parameters import Resolution
from fem_granular.plotting import close, figure
from fem_granular.reproduce import run_scene
from fem_granular.stability import StabilityProblem

POINTS = {"A": (3.0, 19.83), "B": (4.75, 51.31)}
EIGEN_K = {"A": 0.5, "B": 2.2}
Y = np.linspace(0.0, 1.0, 201)
BASE_RUNS = {1: (10, 20, 40, 80, 160, 320, 640), 2: (10, 20, 40, 80, 160, 320), 3: (6, 12, 24, 48, 96, 192)}
EIGEN_RUNS = {2: (12, 24, 48, 96, 192), 3: (6, 12, 24, 48, 96), 4: (6, 12, 24, 48)}
# Paper: table 3 (point A, H in 1e-2 m, by FD grid points n) and table 5 (A, K_x = 0.5).
PAPER_H = {10: 0.44016e-2, 30: 0.43229e-2, 50: 0.43166e-2, 70: 0.43146e-2, 100: 0.43137e-2}
PAPER_EIG = {50: -0.12439 + 0.07187j, 100: -0.12401 + 0.07408j, 150: -0.12392 + 0.07457j,
             200: -0.12389 + 0.07475j, 250: -0.12387 + 0.07484j, 300: -0.12386 + 0.07488j}
# -


def _median_time(fn, prepare, repeats=3):
    """Median time of `fn` over `repeats` warm solves, each after `prepare` moved the
    solver to a neighbouring state (so every timed solve does real Newton work)."""
    times = []
    for _ in range(repeats):
        prepare()
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, statistics.median(times)


# ## Computation

def base_work_precision(point, runs=BASE_RUNS, grading=Resolution().grading):
    Mt, Qt = point
    ref = BaseStateSolver(Resolution(960, 4, grading)).solve(Mt, Qt)
    v_ref, T_ref = ref.profiles(Y)
    rows = []
    for degree, cells_list in runs.items():
        for cells in cells_list:
            solver = BaseStateSolver(Resolution(cells, degree, grading))
            state, dt = _median_time(lambda: solver.solve(Mt, Qt),
                                     prepare=lambda: solver.solve(Mt, 1.01 * Qt))
            v, T = state.profiles(Y)
            rows.append({"degree": degree, "cells": cells, "time_s": dt,
                         "H_error": abs(state.H_over_dp - ref.H_over_dp) / ref.H_over_dp,
                         "profile_error": max(np.max(np.abs(v - v_ref) / v_ref),
                                              np.max(np.abs(T - T_ref) / T_ref))})
    return {"rows": rows, "H_ref": ref.H_over_dp}


def eigen_work_precision(point, K, runs=EIGEN_RUNS, grading=Resolution().grading):
    ref_problem = StabilityProblem(Resolution(192, 5, grading))
    ref_problem.base(*point)
    ref = ref_problem.solve(K)[0].omega
    rows = []
    for degree, cells_list in runs.items():
        for cells in cells_list:
            problem = StabilityProblem(Resolution(cells, degree, grading))
            problem.base(*point)
            modes, dt = _median_time(lambda: problem.solve(K),
                                     prepare=lambda: problem.solve(1.01 * K + 0.01))
            omega = modes[0].omega
            rows.append({"degree": degree, "cells": cells, "time_s": dt,
                         "error": abs(complex(omega.real, abs(omega.imag))
                                      - complex(ref.real, abs(ref.imag))) / abs(ref)})
    return {"rows": rows, "ref": ref}


def compute(points=POINTS, base_runs=BASE_RUNS, eigen_runs=EIGEN_RUNS):
    t0 = time.perf_counter()
    out = {"base": {k: base_work_precision(p, base_runs) for k, p in points.items()},
           "eigen": {k: eigen_work_precision(p, EIGEN_K[k], eigen_runs) for k, p in points.items()}}
    out["runtime_s"] = time.perf_counter() - t0
    return out


def _paper_lines(data):
    """Relative distance of the paper's FD values from our converged ones (point A)."""
    H_ref = data["base"]["A"]["H_ref"] * 5e-4
    ref = data["eigen"]["A"]["ref"]
    base = {n: abs(H - H_ref) / H_ref for n, H in PAPER_H.items()}
    eig = {n: abs(w - complex(ref.real, abs(ref.imag))) / abs(ref) for n, w in PAPER_EIG.items()}
    return base, eig


def plot(data, path):
    fig, axes = figure(ncols=3, nrows=2, width=4.6, height=3.8)
    paper_base, paper_eig = _paper_lines(data)
    for row, point in enumerate(("A", "B")):
        panels = [(axes[row, 0], data["base"][point]["rows"], "H_error", "relative error of H"),
                  (axes[row, 1], data["base"][point]["rows"], "profile_error", "max relative error of v, T*"),
                  (axes[row, 2], data["eigen"][point]["rows"], "error",
                   f"relative error of Omega (K = {EIGEN_K[point]:g})")]
        for ax, rows, key, label in panels:
            for degree in sorted({r["degree"] for r in rows}):
                sel = [r for r in rows if r["degree"] == degree and r[key] > 0]
                ax.loglog([r["time_s"] for r in sel], [r[key] for r in sel], "o-", ms=3,
                          label=f"P{degree}")
                default = [r for r in sel if r["cells"] == Resolution().cells and r["degree"] == Resolution().degree]
                for r in default:
                    ax.plot(r["time_s"], r[key], "*", ms=14, mfc="gold", mec="k", zorder=5,
                            label="CLI default")
            if point == "A" and key in ("H_error", "error"):
                marks = paper_base if key == "H_error" else paper_eig
                for n, e in marks.items():
                    ax.axhline(e, color="0.6", lw=0.7, ls=":")
                    ax.annotate(f"paper n={n}", (ax.get_xlim()[0], e), fontsize=6, color="0.4",
                                va="bottom")
            ax.set_xlabel("warm solve time (s)")
            ax.set_ylabel(label)
            ax.set_title(f"point {point}", fontsize=9)
            ax.legend(fontsize=6, loc="upper right")
    fig.suptitle("Error against run time (base state: left, middle; leading eigenvalue: right)")
    io.save_figure(fig, path)
    close(fig)


def scene(out: Path, session=None, quick: bool = False) -> str:
    if quick:
        data = compute(base_runs={1: (10, 40), 3: (6, 24)}, eigen_runs={3: (6, 24)})
    else:
        data = compute()
    plot(data, out / "fig_work_precision.png")
    rows = []
    for kind in ("base", "eigen"):
        for point, d in data[kind].items():
            for r in d["rows"]:
                rows.append([kind, point, r["degree"], r["cells"], r["time_s"],
                             r.get("H_error", r.get("error")), r.get("profile_error", "")])
    io.write_csv(out / "fig_work_precision.csv",
                 ["problem", "point", "degree", "cells", "time_s", "error", "profile_error"], rows)

    def at_default(kind, point, key):
        for r in data[kind][point]["rows"]:
            if r["degree"] == Resolution().degree and r["cells"] == Resolution().cells:
                return r[key], r["time_s"]
        return None

    lines = ["## Error against run time", "", "![work precision](fig_work_precision.png)", "",
             f"Data: `fig_work_precision.csv`; the whole study {data['runtime_s']:.1f} s. Errors "
             "against our finest solutions (base state P4 on 960 cells; eigenvalue P5/P4 on "
             "192 cells); times are warm solves, median of three.", ""]
    for point in ("A", "B"):
        hb = at_default("base", point, "H_error")
        pb = at_default("base", point, "profile_error")
        eb = at_default("eigen", point, "error")
        if hb and pb and eb:
            lines.append(f"- Point {point}, CLI default (P{Resolution().degree}, {Resolution().cells} cells): "
                         f"H to {hb[0]:.1e}, profiles to {pb[0]:.1e} in {1e3 * hb[1]:.1f} ms; "
                         f"leading eigenvalue to {eb[0]:.1e} in {1e3 * eb[1]:.1f} ms.")
    paper_base, paper_eig = _paper_lines(data)
    lines += ["", "The paper's finite differences, measured against our converged values (point A):",
              "", "| paper n | H (table 3) | Omega at K = 0.5 (table 5) |", "|---|---|---|"]
    for n in sorted(set(paper_base) | set(paper_eig)):
        hb = f"{paper_base[n]:.1e}" if n in paper_base else "-"
        eb = f"{paper_eig[n]:.1e}" if n in paper_eig else "-"
        lines.append(f"| {n} | {hb} | {eb} |")
    for kind, key, target, what in (("base", "H_error", paper_base[100], "H of table 3, n = 100"),
                                    ("eigen", "error", paper_eig[300], "Omega of table 5, n = 300")):
        good = [r for r in data[kind]["A"]["rows"] if r[key] <= target]
        if good:
            best = min(good, key=lambda r: r["time_s"])
            lines.append(f"- Cheapest run at least as accurate as the paper's {what} "
                         f"({target:.1e}): P{best['degree']} on {best['cells']} cells, error "
                         f"{best[key]:.1e}, {1e3 * best['time_s']:.2f} ms.")
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
