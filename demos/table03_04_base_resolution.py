# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Tables 3 and 4: base state against resolution
#
# The paper's appendix B (tables 3 and 4) lists the bed height $H$ and the profiles
# $v_0$, $T_0^*$ at $Y = 0, 0.2, \dots, 1$ for finite-difference grids of $n = 10$ to $100$
# intervals, at point A $(M_t, Q_t) = (3.0, 19.83)$ and point B $(4.75, 51.31)$. We compute
# the same numbers with Lagrange elements of degree 1, 2, 3 on 10 to 160 cells (degree 1 also
# 320 and 640), against a reference of degree 3 on 320 cells, and compare with the paper's
# table 3 ($n = 100$, and its other columns). All meshes have the solver's default node
# grading (the report says which); the paper's grid is uniform in $Y$. Table 4 (point B)
# is withheld from our copy of the paper, so point B is compared with our reference only.
#
# Run: `.venv/bin/python demos/table03_04_base_resolution.py [--out results/]` (about 3 s).
# Part of `fem-granular reproduce`.
#
# Run time of a resolution: `BaseState.runtime_s` of a solve from the solver's default
# initial guess on a freshly built `BaseStateSolver` (no continuation, so every resolution
# does the same Newton work), the minimum over a few fresh solvers. Building the solver
# (mesh, loading the compiled form) is not included.
#
# Convergence rates are measured, not assumed: least-squares slopes of log(error) against
# log(cells), over the resolutions whose error is at least ten times the reference's own
# change when its cells are halved (below that the "error" is the reference's) and above
# round-off. Expected:
# $O(h^{p+1})$ for the profiles in the max norm, and $O(h^{2p})$ superconvergence for $H$, an
# integral of the solution.

# +
import time
from pathlib import Path

import numpy as np
from matplotlib import ticker

from fem_granular.core import files
from fem_granular.base import BaseStateSolver
from fem_granular.core import Material, Resolution
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

POINTS = {"A": (3.0, 19.83), "B": (4.75, 51.31)}
DEGREES = (1, 2, 3)
CELLS = (10, 20, 40, 80, 160)
EXTRA_CELLS = {1: (320, 640)}
REFERENCE = (3, 320)           # (degree, cells)
Y_TABLE = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
Y_ERROR = np.linspace(0.0, 1.0, 101)
REPEATS = 3
FLOOR_FACTOR = 10.0
# H is a quadrature of the solution: relative differences below this are round-off.
ROUNDOFF = 1e-13

# Paper, table 3 (point A): n -> (H in 1e-2 m, v0 at Y_TABLE, T0* at Y_TABLE).
PAPER_TABLE3 = {
    10: (0.44016, (0.16762, 0.24738, 0.33773, 0.41033, 0.43415, 0.35048),
         (7.21457, 2.71386, 0.96097, 0.36451, 0.17094, 0.1203)),
    30: (0.43229, (0.16905, 0.2494, 0.34174, 0.4165, 0.44243, 0.36049),
         (7.11055, 2.66821, 0.93267, 0.34787, 0.16041, 0.11204)),
    50: (0.43166, (0.1693, 0.25, 0.34248, 0.41747, 0.44366, 0.3621),
         (7.09243, 2.65923, 0.92812, 0.34552, 0.15899, 0.11075)),
    70: (0.43146, (0.1692, 0.24972, 0.34217, 0.41718, 0.44343, 0.36198),
         (7.10043, 2.66401, 0.92998, 0.34619, 0.15924, 0.11085)),
    100: (0.43137, (0.16921, 0.24973, 0.3422, 0.41725, 0.44354, 0.36216),
          (7.09963, 2.66375, 0.92976, 0.34603, 0.15912, 0.11071)),
}
PAPER = {"A": PAPER_TABLE3, "B": None}   # table 4 is withheld from the copy
WITHHELD = "withheld"
# -


# ## Computation
#
# One record per resolution: the table's numbers, errors against the reference, run time.

def timed_solve(Mt, Qt, degree, cells, material, repeats):
    """A cold solve (default initial guess) on fresh solvers; the fastest run time."""
    runs = [BaseStateSolver(Resolution(cells, degree), material).solve(Mt, Qt) for _ in range(repeats)]
    return runs[-1], min(r.runtime_s for r in runs)


def record(state, runtime_s, Y, Y_error, ref=None):
    v, T = state.profiles(Y)
    v_dense, T_dense = state.profiles(Y_error)
    rec = {"degree": state.degree, "cells": state.cells, "grading": state.grading,
           "H_cm": 100 * state.H,
           "v": v, "T": T, "runtime_s": runtime_s, "v_dense": v_dense, "T_dense": T_dense}
    if ref is not None:
        rec["err_H"] = abs(rec["H_cm"] - ref["H_cm"]) / ref["H_cm"]
        rec["err_v"] = float(np.max(np.abs(rec["v_dense"] / ref["v_dense"] - 1)))
        rec["err_T"] = float(np.max(np.abs(rec["T_dense"] / ref["T_dense"] - 1)))
        rec["err_profile"] = max(rec["err_v"], rec["err_T"])
    return rec


def last_rate(cells, errors, floor):
    """Rate over the finest refinement above `floor` (closest to asymptotic)."""
    keep = [(n, e) for n, e in zip(cells, errors) if e > floor]
    if len(keep) < 2:
        return None
    (n1, e1), (n2, e2) = keep[-2:]
    return float(np.log(e1 / e2) / np.log(n2 / n1))


def fitted_rate(cells, errors, floor):
    """Slope of -log(error) against log(cells) over errors above `floor`; None when fewer
    than two resolutions are above it."""
    keep = [(n, e) for n, e in zip(cells, errors) if e > floor]
    if len(keep) < 2:
        return None
    n, e = np.array(keep).T
    return float(-np.polyfit(np.log(n), np.log(e), 1)[0])


def study(Mt, Qt, degrees, cells, extra_cells, reference, Y, Y_error, repeats, material):
    ref_deg, ref_cells = reference
    ref = record(*timed_solve(Mt, Qt, ref_deg, ref_cells, material, repeats), Y, Y_error)
    half = record(*timed_solve(Mt, Qt, ref_deg, ref_cells // 2, material, 1), Y, Y_error, ref)
    floors = {"H": max(FLOOR_FACTOR * half["err_H"], ROUNDOFF),
              "profile": max(FLOOR_FACTOR * half["err_profile"], ROUNDOFF)}
    runs, rates = [], {}
    for p in degrees:
        ns = tuple(cells) + tuple(extra_cells.get(p, ()))
        mine = [record(*timed_solve(Mt, Qt, p, n, material, repeats), Y, Y_error, ref)
                for n in ns]
        rates[p] = {}
        for key in ("H", "profile"):
            errors = [r[f"err_{key}"] for r in mine]
            rates[p][key] = fitted_rate(ns, errors, floors[key])
            rates[p][f"{key}_last"] = last_rate(ns, errors, floors[key])
        runs += mine
    return {"Mt": Mt, "Qt": Qt, "reference": ref, "reference_half": half, "floors": floors,
            "runs": runs, "rates": rates}


def compute(points=POINTS, degrees=DEGREES, cells=CELLS, extra_cells=EXTRA_CELLS,
            reference=REFERENCE, Y=Y_TABLE, Y_error=Y_ERROR, repeats=REPEATS,
            material=Material()):
    t0 = time.perf_counter()
    out = {name: study(Mt, Qt, degrees, cells, extra_cells, reference, np.asarray(Y),
                       np.asarray(Y_error), repeats, material)
           for name, (Mt, Qt) in points.items()}
    return {"points": out, "Y": tuple(Y), "reference": reference, "repeats": repeats,
            "runtime_s": time.perf_counter() - t0}


# ## Comparison with the paper

def quantities(rec):
    """(name, Y, value) of one column of the table: H, then v and T* at each height."""
    return ([("H_1e-2m", "", rec["H_cm"])]
            + [("v", y, v) for y, v in zip(Y_TABLE, rec["v"])]
            + [("T", y, t) for y, t in zip(Y_TABLE, rec["T"])])


def paper_column(paper, n=100):
    H, v, T = paper[n]
    return [H, *v, *T]


def rel(a, b):
    return (a - b) / b


def richardson(paper, n_lo=70, n_hi=100, order=2):
    """The paper's H extrapolated from two of its grids, assuming O(Delta^order): an
    indication only (its profiles do not converge monotonically between n = 50 and 100)."""
    H_lo, H_hi = paper[n_lo][0], paper[n_hi][0]
    return H_hi + (H_hi - H_lo) / ((n_hi / n_lo) ** order - 1)


# ## Files

def csv_rows(name, pt, paper):
    ref = pt["reference"]
    ref_vals = [q[2] for q in quantities(ref)]
    paper_vals = paper_column(paper) if paper else None
    rows = []
    for rec in pt["runs"] + [ref]:
        method = f"FEM P{rec['degree']}" + (" (reference)" if rec is ref else "")
        for k, (q, y, val) in enumerate(quantities(rec)):
            p = paper_vals[k] if paper else WITHHELD
            rows.append([method, rec["degree"], rec["cells"], 1e3 * rec["runtime_s"], q, y, val,
                         p, rel(val, p) if paper else WITHHELD, rel(val, ref_vals[k])])
    for n in (paper or {}):
        for k, (q, y, _) in enumerate(quantities(ref)):
            val = paper_column(paper, n)[k]
            rows.append(["paper FD", "", n, "", q, y, val, paper_vals[k],
                         rel(val, paper_vals[k]), rel(val, ref_vals[k])])
    return rows


def write_csvs(data, out):
    names = {"A": "table03_base_A.csv", "B": "table04_base_B.csv"}
    header = ["method", "degree", "cells_or_n", "runtime_ms", "quantity", "Y", "value",
              "paper_n100", "rel_diff_paper", "rel_diff_finest"]
    for name, pt in data["points"].items():
        files.write_csv(out / names.get(name, f"table_base_{name}.csv"), header,
                     csv_rows(name, pt, PAPER.get(name)))


def plot(data, path):
    points = data["points"]
    fig, axes = figure(ncols=2, nrows=len(points), width=5.6, height=4.4, layout="constrained")
    for row, (name, pt) in zip(axes, points.items()):
        for p in sorted(pt["rates"]):
            recs = [r for r in pt["runs"] if r["degree"] == p]
            n = np.array([r["cells"] for r in recs], dtype=float)
            t = np.array([1e3 * r["runtime_s"] for r in recs])
            # An error of exactly zero (round-off agreement) has no place on a log axis.
            eH = np.array([r["err_H"] if r["err_H"] > 0 else np.nan for r in recs])
            eP = np.array([r["err_profile"] for r in recs])
            rate = pt["rates"][p]
            label = (f"P{p}: H slope {_fmt_rate(rate['H'])}, "
                     f"profiles {_fmt_rate(rate['profile'])}")
            line, = row[0].loglog(n, eH, "o-", label=label)
            row[0].loglog(n, eP, "s--", color=line.get_color(), mfc="none")
            row[1].loglog(t, eH, "o-", color=line.get_color(), label=f"P{p}")
            row[1].loglog(t, eP, "s--", color=line.get_color(), mfc="none")
        title = f"point {name}, $(M_t, Q_t)$ = ({pt['Mt']:g}, {pt['Qt']:g})"
        row[0].set_xlabel("cells")
        row[1].set_xlabel("run time of a cold solve (ms)")
        # The run times span about one decade: label some minor ticks too.
        row[1].xaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
        row[1].xaxis.set_minor_formatter(ticker.FuncFormatter(_minor_label))
        for ax, where in zip(row, ("upper right", "lower left")):
            ax.set_ylabel("relative error vs P3/320")
            ax.set_title(title, fontsize=9)
            ax.legend(title="solid: H, dashed: max over profiles", title_fontsize=7, loc=where)
    fig.suptitle("Tables 3-4: convergence of the base state (error against the finest solution)")
    files.save_figure(fig, path)
    close(fig)


def _grading(data) -> str:
    values = {r["grading"] for pt in data["points"].values() for r in pt["runs"]}
    return ", ".join(f"{g:g}" for g in sorted(values)) + (" (uniform)" if values == {0.0} else "")


def _minor_label(x, _pos):
    lead = round(x / 10 ** np.floor(np.log10(x)))
    return f"{x:g}" if lead in (2, 3, 5) else ""


# ## Report

def _fmt_rate(r):
    return "n/a" if r is None else f"{r:.2f}"


def _fmt_paper(x, paper, fmt):
    return format(x, fmt) if paper else WITHHELD


def values_table(pt, paper) -> list[str]:
    ref = pt["reference"]
    paper_vals = paper_column(paper) if paper else [None] * 13
    lines = ["| quantity | Y | ours (P3, 320 cells) | paper, n = 100 | ours vs paper |",
             "|---|---|---|---|---|"]
    for (q, y, val), p in zip(quantities(ref), paper_vals):
        label = {"H_1e-2m": "H (1e-2 m)", "v": "v0", "T": "T0*"}[q]
        lines.append(f"| {label} | {y} | {val:.6g} | {_fmt_paper(p, paper, '.6g')} | "
                     f"{_fmt_paper(rel(val, p) if paper else 0.0, paper, '+.3%')} |")
    return lines


def resolution_table(pt, paper) -> list[str]:
    H_paper = paper[100][0] if paper else None
    lines = ["| element | cells | H (1e-2 m) | H vs finest | max v0 vs finest | "
             "max T0* vs finest | H vs paper n=100 | run time (ms) |",
             "|---|---|---|---|---|---|---|---|"]
    for r in pt["runs"]:
        lines.append(
            f"| P{r['degree']} | {r['cells']} | {r['H_cm']:.7f} | {r['err_H']:.1e} | "
            f"{r['err_v']:.1e} | {r['err_T']:.1e} | "
            f"{_fmt_paper(rel(r['H_cm'], H_paper) if paper else 0.0, paper, '+.3%')} | "
            f"{1e3 * r['runtime_s']:.1f} |")
    ref = pt["reference"]
    lines.append(f"| P{ref['degree']} (finest) | {ref['cells']} | {ref['H_cm']:.7f} | 0 | 0 | 0 | "
                 f"{_fmt_paper(rel(ref['H_cm'], H_paper) if paper else 0.0, paper, '+.3%')} | "
                 f"{1e3 * ref['runtime_s']:.1f} |")
    return lines


def paper_table(pt, paper) -> list[str]:
    ref = pt["reference"]
    lines = ["| paper n | H (1e-2 m) | vs our finest | max v0 vs our finest (6 heights) | "
             "max T0* vs our finest |", "|---|---|---|---|---|"]
    for n, (H, v, T) in paper.items():
        lines.append(f"| {n} | {H:.5f} | {rel(H, ref['H_cm']):+.3%} | "
                     f"{np.max(np.abs(rel(np.array(v), ref['v']))):.3%} | "
                     f"{np.max(np.abs(rel(np.array(T), ref['T']))):.3%} |")
    return lines


def rates_sentence(pt) -> str:
    parts = [f"P{p}: H {_fmt_rate(r['H'])} / {_fmt_rate(r['H_last'])} (expected {2 * p}), "
             f"profiles {_fmt_rate(r['profile'])} / {_fmt_rate(r['profile_last'])} (expected "
             f"{p + 1})" for p, r in pt["rates"].items()]
    return ("Observed convergence rates in cells, least-squares fit / finest refinement: "
            + "; ".join(parts) + ". Both use only errors above "
            f"{pt['floors']['H']:.0e} (H) and {pt['floors']['profile']:.0e} (profiles): ten "
            f"times the reference's own change on half its cells, and at least {ROUNDOFF:g} "
            "(round-off).")


def paper_sentence(pt, paper) -> str:
    ref = pt["reference"]
    dH = rel(paper[100][0], ref["H_cm"])
    dv = np.max(np.abs(rel(np.array(paper[100][1]), ref["v"])))
    dT = np.max(np.abs(rel(np.array(paper[100][2]), ref["T"])))
    H_rich = richardson(paper)
    d_rich = rel(H_rich, ref["H_cm"])
    explains = ("would explain most of the difference in H" if abs(d_rich) < 0.5 * abs(dH)
                else "would not explain most of the difference in H (its outer iteration on H, "
                "stopped when M_t is 'close enough', may contribute; the paper gives no "
                "tolerance)")
    return (f"Paper (n = 100) against our finest: H {dH:+.3%}, v0 up to {dv:.2%}, T0* up to "
            f"{dT:.2%} (MODEL.md expects about 0.2 %, 0.3 % and 1 %). The paper's own H "
            f"extrapolated from n = 70 and 100 assuming O(Delta^2) is {H_rich:.5f}, "
            f"{d_rich:+.3%} from ours: under that assumption the paper's grid error {explains}.")


def point_section(name, pt) -> list[str]:
    paper = PAPER.get(name)
    table = {"A": "table 3", "B": "table 4"}.get(name, "")
    lines = [f"### Point {name}: (M_t, Q_t) = ({pt['Mt']:g}, {pt['Qt']:g}), paper {table}"
             + ("" if paper else " (withheld from our copy)"), "", *values_table(pt, paper), "",
             *resolution_table(pt, paper), "", rates_sentence(pt)]
    if paper:
        lines += ["", "The paper's finite-difference columns against our finest:", "",
                  *paper_table(pt, paper), "", paper_sentence(pt, paper)]
    return lines


def scene(out: Path, session: Session, quick: bool = False) -> str:
    # A resolution study needs fresh solvers (the session's would continue from earlier
    # states and time a different amount of work), so the session is not used.
    data = compute(repeats=1 if quick else REPEATS)
    write_csvs(data, out)
    plot(data, out / "table03_convergence.png")
    lines = [
        "## Tables 3 and 4: base state against resolution",
        "",
        "![convergence](table03_convergence.png)",
        "",
        "Data: `table03_base_A.csv`, `table04_base_B.csv` (every quantity at every resolution, "
        "with the paper's value where published and relative differences from the paper and "
        f"from our finest solution, P{data['reference'][0]} on {data['reference'][1]} cells). "
        f"All meshes use the solver's default node grading ({_grading(data)}; "
        "`fem_granular.core.meshes.graded_nodes`). "
        f"Run time per resolution: a cold solve from the default initial guess on a fresh "
        f"solver, fastest of {data['repeats']}; whole study {data['runtime_s']:.1f} s. "
        "Errors of the profiles are maxima over 101 heights.",
        "",
    ]
    for name, pt in data["points"].items():
        lines += point_section(name, pt) + [""]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
