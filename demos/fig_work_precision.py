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
# finest solution (relative for H and the profiles, absolute for Omega, which is near zero at
# B); times are the CPU time of warm solves (the fastest of five, each from a neighbouring
# state), so form compilation and the cold start are excluded, and other processes on a
# shared machine do not count. Marked for comparison: the paper's finite-difference results (tables 3 and 5: one
# line each for its finest grid, their distance from our converged values, which has no run
# time attached; every n is in the report's table) and the resolution each CLI default sits
# at. Below the grey band an error is not resolved: the reference's own change on halving
# its cells. The report explains every non-monotone series from the data: a signed error
# that changes sign (the modulus dips through zero), or run times that are not ordered.
#
# Run: `.venv/bin/python demos/fig_work_precision.py [--out results/]` (about 30 s).

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.base import BaseStateSolver
from fem_granular.core import Resolution
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.eigen import StabilityProblem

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


REPEATS = 5


def _fastest_time(fn, prepare, repeats=REPEATS):
    """Fastest CPU time of `fn` over `repeats` warm solves, each after `prepare` moved the
    solver to a neighbouring state (so every timed solve does real Newton work); also the
    slowest, to report the timing noise. CPU time of this process (time.process_time), not
    wall time: on a shared machine the wall time of a millisecond solve mostly measures the
    other processes (we saw 2 ms solves take 10-14 ms of wall time under load)."""
    times = []
    for _ in range(repeats):
        prepare()
        t0 = time.process_time()
        out = fn()
        times.append(time.process_time() - t0)
    return out, min(times), max(times)


# ## Computation

def base_work_precision(point, runs=BASE_RUNS, grading=Resolution().grading):
    Mt, Qt = point
    ref = BaseStateSolver(Resolution(960, 4, grading)).solve(Mt, Qt)
    half = BaseStateSolver(Resolution(480, 4, grading)).solve(Mt, Qt)
    v_ref, T_ref = ref.profiles(Y)
    v_half, T_half = half.profiles(Y)
    rows = []
    for degree, cells_list in runs.items():
        for cells in cells_list:
            solver = BaseStateSolver(Resolution(cells, degree, grading))
            state, dt, slow = _fastest_time(lambda: solver.solve(Mt, Qt),
                                            prepare=lambda: solver.solve(Mt, 1.01 * Qt))
            v, T = state.profiles(Y)
            rows.append({"degree": degree, "cells": cells, "time_s": dt, "slowest_s": slow,
                         "H_error": abs(state.H_over_dp - ref.H_over_dp) / ref.H_over_dp,
                         "H_signed": (state.H_over_dp - ref.H_over_dp) / ref.H_over_dp,
                         "profile_error": max(np.max(np.abs(v - v_ref) / v_ref),
                                              np.max(np.abs(T - T_ref) / T_ref))})
    floor = {"H_error": abs(half.H_over_dp - ref.H_over_dp) / ref.H_over_dp,
             "profile_error": max(np.max(np.abs(v_half - v_ref) / v_ref),
                                  np.max(np.abs(T_half - T_ref) / T_ref))}
    return {"rows": rows, "H_ref": ref.H_over_dp, "floor": floor}


def _leading(resolution, point, K):
    problem = StabilityProblem(resolution)
    problem.base(*point)
    return problem.solve(K)[0].omega


def _folded(omega) -> complex:
    """The conjugate pair's sign is arbitrary: compare with |Omega_i|."""
    return complex(omega.real, abs(omega.imag))


def eigen_work_precision(point, K, runs=EIGEN_RUNS, grading=Resolution().grading):
    ref = _folded(_leading(Resolution(192, 5, grading), point, K))
    floor = abs(_folded(_leading(Resolution(96, 5, grading), point, K)) - ref)
    rows = []
    for degree, cells_list in runs.items():
        for cells in cells_list:
            problem = StabilityProblem(Resolution(cells, degree, grading))
            problem.base(*point)
            modes, dt, slow = _fastest_time(lambda: problem.solve(K),
                                            prepare=lambda: problem.solve(1.01 * K + 0.01))
            omega = _folded(modes[0].omega)
            rows.append({"degree": degree, "cells": cells, "time_s": dt, "slowest_s": slow,
                         "error": abs(omega - ref), "signed": (omega - ref).real})
    return {"rows": rows, "ref": ref, "floor": {"error": floor}}


def compute(points=POINTS, base_runs=BASE_RUNS, eigen_runs=EIGEN_RUNS):
    t0 = time.perf_counter()
    out = {"base": {k: base_work_precision(p, base_runs) for k, p in points.items()},
           "eigen": {k: eigen_work_precision(p, EIGEN_K[k], eigen_runs) for k, p in points.items()}}
    out["runtime_s"] = time.perf_counter() - t0
    return out


def paper_distances(data):
    """Distance of the paper's FD values from our converged ones (point A): relative for H
    (table 3), absolute for Omega at K = 0.5 (table 5)."""
    H_ref = data["base"]["A"]["H_ref"] * 5e-4
    ref = data["eigen"]["A"]["ref"]
    base = {n: abs(H - H_ref) / H_ref for n, H in PAPER_H.items()}
    eig = {n: abs(w - ref) for n, w in PAPER_EIG.items()}
    return base, eig


# ## Reading the curves
#
# A series (one degree, cells rising) should fall in error and rise in time. Where it does
# not, the report says which and why, from these numbers.

def _series(rows, degree):
    return sorted((r for r in rows if r["degree"] == degree), key=lambda r: r["cells"])


def _flips(x, y, signed_key) -> bool:
    return bool(np.sign(x[signed_key]) != np.sign(y[signed_key]))


def irregularities(rows, key, signed_key, floor):
    """Per degree: the cells at which |error| rises on refinement, each with whether the
    signed error changed sign there (a dip through zero), or the error is at the resolution
    floor; and the cells at which the run time falls on refinement, with the spread of the
    timed repeats there."""
    out = []
    for degree in sorted({r["degree"] for r in rows}):
        ser = _series(rows, degree)
        for i, (a, b) in enumerate(zip(ser[:-1], ser[1:])):
            if b[key] > a[key]:
                prev = ser[i - 1] if i > 0 else None
                if max(a[key], b[key]) <= 10 * floor:
                    why = f"both within 10 times the resolution floor {floor:.0e}"
                elif not signed_key:
                    why = "a pre-asymptotic rise (no signed error is recorded for this quantity)"
                elif _flips(a, b, signed_key):
                    why = (f"the signed error changes sign ({a[signed_key]:+.1e} to "
                           f"{b[signed_key]:+.1e}): two error terms cancel between "
                           f"{a['cells']} and {b['cells']} cells, so the modulus dips and rises")
                elif prev is not None and _flips(prev, a, signed_key):
                    why = (f"the signed error changed sign just before ({prev['cells']} cells "
                           f"{prev[signed_key]:+.1e}, {a['cells']} cells {a[signed_key]:+.1e}): "
                           f"{a['cells']} cells sits near the zero crossing of two cancelling "
                           "error terms, so its error is unusually small and the next "
                           "refinement shows a rise")
                else:
                    why = (f"same sign throughout ({a[signed_key]:+.1e} to {b[signed_key]:+.1e}): "
                           "a pre-asymptotic rise")
                out.append({"kind": "error", "degree": degree, "cells": (a["cells"], b["cells"]),
                            "values": (a[key], b[key]), "why": why})
            if b["time_s"] < a["time_s"]:
                noise = max(r["slowest_s"] / r["time_s"] for r in (a, b))
                gap = a["time_s"] / b["time_s"]
                why = (f"the slowest of the {REPEATS} repeats is up to {noise:.1f} times the "
                       "fastest there, " + ("so the order is within the timing noise (a shared "
                                            "machine)" if noise >= gap else
                                            "less than the gap: not timing noise"))
                out.append({"kind": "time", "degree": degree, "cells": (a["cells"], b["cells"]),
                            "values": (a["time_s"], b["time_s"]), "why": why})
    return out


# ## Figure

PANELS = (("base", "H_error", "relative error of $H$", "H"),
          ("base", "profile_error", "max relative error of $v$, $T^*$", "profiles"),
          ("eigen", "error", r"$|\Omega - \Omega_\mathrm{ref}|$", "Omega"))


def _time_axis(ax):
    """Plain millisecond labels at 1, 2, 5 per decade, no labels on the minor ticks (the
    default log labels run into each other on a short axis)."""
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(NullFormatter())


def plot(data, path):
    fig, axes = figure(ncols=3, nrows=2, width=4.6, height=3.9, layout="constrained")
    paper_base, paper_eig = paper_distances(data)
    default = (Resolution().degree, Resolution().cells)
    handles = {}
    for row, point in enumerate(("A", "B")):
        for col, (kind, key, label, what) in enumerate(PANELS):
            ax = axes[row, col]
            d = data[kind][point]
            rows = d["rows"]
            for degree in sorted({r["degree"] for r in rows}):
                sel = [r for r in _series(rows, degree) if r[key] > 0]
                # One colour per degree in every panel, so that one legend serves all.
                ax.loglog([1e3 * r["time_s"] for r in sel], [r[key] for r in sel], "o-", ms=3,
                          color=f"C{degree - 1}", label=f"P{degree}")
            hits = [r for r in rows if (r["degree"], r["cells"]) == default and r[key] > 0]
            for r in hits:
                ax.plot(1e3 * r["time_s"], r[key], "*", ms=13, mfc="gold", mec="k", zorder=5,
                        label=f"CLI default (P{default[0]}, {default[1]} cells)")
            ax.axhspan(d["floor"][key] * 1e-6, d["floor"][key], color="0.85", lw=0, zorder=0,
                       label="not resolved (below the reference's change on halving its cells)")
            if point == "A" and key in ("H_error", "error"):
                n, e = (100, paper_base[100]) if key == "H_error" else (300, paper_eig[300])
                table = 3 if key == "H_error" else 5
                ax.axhline(e, color="C3", lw=1.0, ls=":" if table == 3 else "-.",
                           label=f"paper's finest, n = {n} (table {table})")
            errs = [r[key] for r in rows if r[key] > 0]
            ax.set_ylim(min(min(errs), d["floor"][key]) / 5, max(errs) * 8)
            _time_axis(ax)
            ax.set_xlabel("warm solve CPU time (ms)")
            ax.set_ylabel(label)
            K = f", $K_x$ = {EIGEN_K[point]:g}" if kind == "eigen" else ""
            ax.set_title(f"({'abcdef'[3 * row + col]}) point {point}: {what}{K}", fontsize=10)
            for h, lab in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(lab, h)
    order = sorted(handles, key=lambda lab: (not lab.startswith("P"), lab))
    # Below the panels (the saved image's tight bounding box takes it in): inside any panel
    # it would cover curves.
    fig.legend([handles[k] for k in order], order, loc="upper center",
               bbox_to_anchor=(0.5, 0.0), ncol=4, fontsize=9, frameon=False)
    fig.suptitle("Error against run time (base state: (a), (b), (d), (e); leading eigenvalue: "
                 "(c), (f))")
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def _explain(data) -> list[str]:
    lines, slow = [], []
    for kind, key, signed, what in (("base", "H_error", "H_signed", "H"),
                                    ("base", "profile_error", None, "profiles"),
                                    ("eigen", "error", "signed", "Omega")):
        for point in ("A", "B"):
            d = data[kind][point]
            for it in irregularities(d["rows"], key, signed, d["floor"][key]):
                a, b = it["cells"]
                if it["kind"] == "error":
                    lines.append(f"- {what} at {point}, P{it['degree']}: the error rises from "
                                 f"{it['values'][0]:.1e} ({a} cells) to {it['values'][1]:.1e} "
                                 f"({b} cells); {it['why']}.")
                elif what != "profiles":      # the same solves as H
                    slow.append(f"{'base state' if kind == 'base' else 'Omega'} at {point}, "
                                f"P{it['degree']}, {a} -> {b} cells "
                                f"({1e3 * it['values'][0]:.2f} -> {1e3 * it['values'][1]:.2f} "
                                f"ms; {it['why']})")
    if slow:
        lines.append("- Run time falling on refinement: " + "; ".join(slow) + ".")
    flat = [f"{'base state' if kind == 'base' else 'Omega'} at {point}, P{a['degree']}, "
            f"{a['cells']} and {b['cells']} cells ({1e3 * a['time_s']:.2f}, "
            f"{1e3 * b['time_s']:.2f} ms)"
            for kind in ("base", "eigen") for point in ("A", "B")
            for deg in sorted({r["degree"] for r in data[kind][point]["rows"]})
            for a, b in zip(_series(data[kind][point]["rows"], deg)[:-1],
                            _series(data[kind][point]["rows"], deg)[1:])
            if a["time_s"] <= b["time_s"] < 1.05 * a["time_s"]]
    if flat:
        lines.append("- Equal run times (within 5 %; the near-vertical segments): " + "; ".join(flat)
                     + ": there the cost of a solve does not grow with the cells.")
    if not lines:
        return ["Every series falls in error and rises in run time as the cells grow."]
    return ["Where a series is not monotone (error rising, or time falling, on refinement):",
            ""] + lines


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
                rows.append([kind, point, r["degree"], r["cells"], r["time_s"], r["slowest_s"],
                             r.get("H_error", r.get("error")),
                             r.get("H_signed", r.get("signed")), r.get("profile_error", "")])
    files.write_csv(out / "fig_work_precision.csv",
                 ["problem", "point", "degree", "cells", "time_s", "slowest_s", "error",
                  "signed_error", "profile_error"], rows)

    def at_default(kind, point, key):
        for r in data[kind][point]["rows"]:
            if r["degree"] == Resolution().degree and r["cells"] == Resolution().cells:
                return r[key], r["time_s"]
        return None

    floors = ", ".join(f"{kind} {point} {data[kind][point]['floor'][key]:.0e}"
                       for kind, key in (("base", "H_error"), ("eigen", "error"))
                       for point in ("A", "B"))
    lines = ["## Error against run time", "", "![work precision](fig_work_precision.png)", "",
             f"Data: `fig_work_precision.csv`; the whole study {data['runtime_s']:.1f} s. Errors "
             "against our finest solutions (base state P4 on 960 cells, relative; eigenvalue "
             "P5/P4 on 192 cells, absolute, with |Omega_i|); times are the CPU time of warm "
             f"solves, the fastest of {REPEATS}. Resolution floors (the reference's change on halving its "
             f"cells; grey bands): {floors}.", ""]
    for point in ("A", "B"):
        hb = at_default("base", point, "H_error")
        pb = at_default("base", point, "profile_error")
        eb = at_default("eigen", point, "error")
        if hb and pb and eb:
            lines.append(f"- Point {point}, CLI default (P{Resolution().degree}, {Resolution().cells} cells): "
                         f"H to {hb[0]:.1e}, profiles to {pb[0]:.1e} in {1e3 * hb[1]:.1f} ms; "
                         f"leading eigenvalue to {eb[0]:.1e} (absolute) in {1e3 * eb[1]:.1f} ms.")
    paper_base, paper_eig = paper_distances(data)
    lines += ["", "The paper's finite differences against our converged values (point A; the "
              "figure draws the finest of each):", "",
              "| paper n | H (table 3), relative | Omega at K = 0.5 (table 5), absolute |",
              "|---|---|---|"]
    for n in sorted(set(paper_base) | set(paper_eig)):
        hb = f"{paper_base[n]:.1e}" if n in paper_base else "-"
        eb = f"{paper_eig[n]:.1e}" if n in paper_eig else "-"
        lines.append(f"| {n} | {hb} | {eb} |")
    lines.append("")
    for kind, key, target, what in (("base", "H_error", paper_base[100], "H of table 3, n = 100"),
                                    ("eigen", "error", paper_eig[300], "Omega of table 5, n = 300")):
        good = [r for r in data[kind]["A"]["rows"] if r[key] <= target]
        if good:
            best = min(good, key=lambda r: r["time_s"])
            lines.append(f"- Cheapest run at least as accurate as the paper's {what} "
                         f"({target:.1e}): P{best['degree']} on {best['cells']} cells, error "
                         f"{best[key]:.1e}, {1e3 * best['time_s']:.2f} ms.")
        else:
            lines.append(f"- No run here is as accurate as the paper's {what} ({target:.1e}).")
    lines += [""] + _explain(data)
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
