# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Tables 5 and 6: the leading eigenvalue against resolution
#
# The paper's appendix B (tables 5 and 6) lists the leading eigenvalue for finite-difference
# grids of $n = 50$ to $300$ intervals at point A $(M_t, Q_t) = (3.0, 19.83)$, $K_x = 0$ and
# $0.5$ (table 5), and at point B $(4.75, 51.31)$ (table 6, withheld from our copy). We
# compute the leading eigenvalue at A ($K_x = 0, 0.5$) and B ($K_x = 1.0, 2.2$) with
# elements of degree 2, 3, 4 (solids fraction one degree lower) on 12 to 192 cells with the
# package's default node grading (`fem_granular.basestate.DEFAULT_GRADING`, nodes clustered
# at plate and free surface by `meshes.graded_nodes`; the report prints its value), plus
# degree 3 on uniform meshes (grading 0) to show what the grading buys, and compare with
# our finest (degree 4, 192 cells, default grading) and with the paper.
#
# Run: `.venv/bin/python demos/table05_06_eigen_resolution.py [--out results/]` (about
# 4 s). Part of `fem-granular reproduce`.
#
# Each resolution is one `fem_granular.stability.StabilityProblem` (base state solved on the
# same mesh). Run time of a resolution: a warm solve at the same $K_x$ (assembly, LU
# factorisation and Krylov-Schur iterations) after one discarded warm-up solve, the
# fastest of three (single millisecond measurements on a shared machine are noisy). Errors are
# $|\Omega - \Omega_\mathrm{finest}|$ with $|\Omega_i|$ (the conjugate pair's sign is
# arbitrary). The leading eigenvalue is the one of largest real part that SLEPc returns,
# with no convergence filter: a coarse mesh that picks a wrong mode shows a large error.
#
# The work-precision figure plots error against run time per degree; the paper gives no run
# times, so its table enters as two horizontal lines: its own last change
# $|\Omega(n{=}300) - \Omega(n{=}250)|$ (what its sequence claims as accuracy) and its
# $n = 300$ value's distance from our finest.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular import io
from fem_granular.parameters import Material, Resolution
from fem_granular.plotting import close, figure
from fem_granular.reproduce import run_scene
from fem_granular.session import Session
from fem_granular.stability import StabilityProblem

POINTS = {"A": ((3.0, 19.83), (0.0, 0.5)), "B": ((4.75, 51.31), (1.0, 2.2))}
DEGREES = (2, 3, 4)
CELLS = (12, 24, 48, 96, 192)
UNIFORM_DEGREE = 3
REFERENCE = (4, 192)          # (degree, cells), default grading
WITHHELD = "withheld"
# Warm solves timed after one warm-up; the fastest of these is kept (the machine is shared,
# so single millisecond measurements pick up other processes' load).
TIMED_REPEATS = 3

# Paper, table 5 (point A): K -> rows (n, grid spacing, Omega_r, |Omega_i|).
PAPER_TABLE5 = {
    0.0: [(50, 0.02, 0.00161, 0.0), (100, 0.01, 0.00234, 0.0), (150, 0.0067, 0.00252, 0.0),
          (200, 0.005, 0.00260, 0.0), (250, 0.004, 0.00263, 0.0), (300, 0.0033, 0.00265, 0.0)],
    0.5: [(50, 0.02, -0.12439, 0.07187), (100, 0.01, -0.12401, 0.07408),
          (150, 0.0067, -0.12392, 0.07457), (200, 0.005, -0.12389, 0.07475),
          (250, 0.004, -0.12387, 0.07484), (300, 0.0033, -0.12386, 0.07488)],
}
PAPER = {"A": PAPER_TABLE5, "B": None}     # table 6 is withheld from the copy
# -


# ## Computation
#
# One record per (resolution, point, K_x).

def _folded(omega) -> complex:
    return complex(omega.real, abs(omega.imag))


def configurations(degrees, cells, uniform_degree, reference):
    configs = [(p, n, Resolution().grading) for p in degrees for n in cells]
    if uniform_degree is not None:
        configs += [(uniform_degree, n, 0.0) for n in cells]
    ref = (reference[0], reference[1], Resolution().grading)
    half = (reference[0], reference[1] // 2, Resolution().grading)
    return configs + [c for c in (ref, half) if c not in configs]


def measure(problem, K, repeats=TIMED_REPEATS):
    problem.solve(K)                          # warm-up: same K, same matrices
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        modes = problem.solve(K)
        best = min(best, time.perf_counter() - t0)
    return _folded(modes[0].omega), best


def compute(points=POINTS, degrees=DEGREES, cells=CELLS, uniform_degree=UNIFORM_DEGREE,
            reference=REFERENCE, material=None):
    material = material or Material()
    t0 = time.perf_counter()
    raw = {}
    for p, n, grading in configurations(degrees, cells, uniform_degree, reference):
        problem = StabilityProblem(Resolution(n, p, grading), material)
        for name, ((Mt, Qt), Ks) in points.items():
            problem.base(Mt, Qt, material)
            for K in Ks:
                raw[(p, n, grading, name, K)] = measure(problem, K)
    ref_key = (reference[0], reference[1], Resolution().grading)
    half_key = (reference[0], reference[1] // 2, Resolution().grading)
    out = {}
    for name, ((Mt, Qt), Ks) in points.items():
        per_K = {}
        for K in Ks:
            ref = raw[ref_key + (name, K)][0]
            runs = []
            for p, n, grading in configurations(degrees, cells, uniform_degree, reference):
                omega, dt = raw[(p, n, grading, name, K)]
                runs.append({"degree": p, "cells": n, "grading": grading, "omega": omega,
                             "solve_s": dt, "error": abs(omega - ref),
                             "rel_error": abs(omega - ref) / abs(ref),
                             "is_reference": (p, n, grading) == ref_key})
            paper = None
            if PAPER.get(name) is not None and K in PAPER[name]:
                paper = [{"n": n_, "spacing": h, "omega": complex(re, im),
                          "error": abs(complex(re, im) - ref)}
                         for n_, h, re, im in PAPER[name][K]]
            per_K[K] = {"reference": ref, "reference_change": abs(ref - raw[half_key + (name, K)][0]),
                        "runs": runs, "paper": paper}
        out[name] = {"Mt": Mt, "Qt": Qt, "K": per_K}
    return {"points": out, "degrees": tuple(degrees), "cells": tuple(cells),
            "uniform_degree": uniform_degree, "reference": tuple(reference),
            "runtime_s": time.perf_counter() - t0}


def series(study_K, degree, grading):
    """(cells, errors, run times) of one degree and grading, in order of cells."""
    rs = sorted((r for r in study_K["runs"] if r["degree"] == degree and r["grading"] == grading
                 and not r["is_reference"]), key=lambda r: r["cells"])
    return ([r["cells"] for r in rs], np.array([r["error"] for r in rs]),
            np.array([r["solve_s"] for r in rs]))


def paper_last_change(paper):
    """|Omega(n_last) - Omega(n_previous)| of the paper's own sequence."""
    return abs(paper[-1]["omega"] - paper[-2]["omega"])


# ## Work-precision figure

def _panel(ax, name, K, sK, data):
    for j, p in enumerate(data["degrees"]):
        n, err, t = series(sK, p, Resolution().grading)
        keep = err > 0
        ax.loglog(1e3 * t[keep], err[keep], "o-", color=f"C{j}",
                  label=f"P{p}/P{p - 1}, grading {Resolution().grading:g}")
        for ni, ti, ei in zip(np.array(n)[keep], t[keep], err[keep]):
            ax.annotate(str(ni), (1e3 * ti, ei), textcoords="offset points", xytext=(4, 3),
                        fontsize=7, color=f"C{j}")
    if data["uniform_degree"] is not None:
        p = data["uniform_degree"]
        n, err, t = series(sK, p, 0.0)
        keep = err > 0
        ax.loglog(1e3 * t[keep], err[keep], "s--", color="0.4", mfc="none",
                  label=f"P{p}/P{p - 1}, uniform mesh")
    if sK["paper"] is not None:
        ax.axhline(paper_last_change(sK["paper"]), color="C3", ls=":",
                   label="paper's table 5, last change |n=300 - n=250|")
        ax.axhline(sK["paper"][-1]["error"], color="C3", ls="-.",
                   label="paper's table 5, n=300 minus our finest")
    else:
        ax.text(0.97, 0.97, "paper's table 6: withheld", transform=ax.transAxes, ha="right",
                va="top", fontsize=8, color="C3")
    ax.set_xlabel("warm solve time (ms)")
    ax.set_ylabel(r"$|\Omega - \Omega_\mathrm{finest}|$")
    ax.set_title(f"point {name}, $K_x$ = {K:g}: $\\Omega_\\mathrm{{finest}}$ = "
                 f"{sK['reference'].real:.6f} + {sK['reference'].imag:.6f}i", fontsize=9)
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi * 3.0)              # room above the paper's lines


def plot(data, path):
    panels = [(name, K, sK) for name, pt in data["points"].items() for K, sK in pt["K"].items()]
    ncols = 2
    nrows = (len(panels) + 1) // 2
    fig, axes = figure(ncols=ncols, nrows=nrows, width=5.6, height=4.4)
    for ax, (name, K, sK) in zip(axes.ravel(), panels):
        _panel(ax, name, K, sK, data)
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    # One legend for all panels, below them: inside, it would cover the data.
    handles = {}
    for ax in axes.ravel()[:len(panels)]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    fig.legend(list(handles.values()), list(handles.keys()), loc="lower center", ncol=3,
               fontsize=8, frameon=False)
    deg, cells = data["reference"]
    fig.suptitle(f"Tables 5 and 6: work-precision of the leading eigenvalue (numbers: cells; "
                 f"finest = P{deg} on {cells} cells)")
    io.save_figure(fig, path)
    close(fig)


# ## Scene

HEADER = ["point", "Mt", "Qt", "K", "method", "degree", "cells", "grading", "n_paper",
          "Omega_r", "abs_Omega_i", "abs_error_vs_finest", "rel_error_vs_finest",
          "warm_solve_ms", "note"]


def csv_rows(name, pt):
    rows = []
    for K, sK in pt["K"].items():
        for r in sK["runs"]:
            rows.append([name, pt["Mt"], pt["Qt"], K, "FEM", r["degree"], r["cells"],
                         r["grading"], "", r["omega"].real, r["omega"].imag, r["error"],
                         r["rel_error"], 1e3 * r["solve_s"],
                         "finest (reference)" if r["is_reference"] else ""])
        if sK["paper"] is not None:
            for q in sK["paper"]:
                rows.append([name, pt["Mt"], pt["Qt"], K, "paper FD (table 5)", "", "", "",
                             q["n"], q["omega"].real, q["omega"].imag, q["error"],
                             q["error"] / abs(sK["reference"]), "", f"grid spacing {q['spacing']:g}"])
        else:
            rows.append([name, pt["Mt"], pt["Qt"], K, "paper FD (table 6)", "", "", "", "", "",
                         "", "", "", "", WITHHELD])
    return rows


def write_csvs(data, out):
    files = {"A": "table05_eigen_A.csv", "B": "table06_eigen_B.csv"}
    written = []
    for name, pt in data["points"].items():
        fname = files.get(name, f"table_eigen_{name}.csv")
        io.write_csv(out / fname, HEADER, csv_rows(name, pt))
        written.append(fname)
    return written


def _cell(r):
    return f"{r['error']:.1e} ({1e3 * r['solve_s']:.1f})"


def _omega(w):
    return f"{w.real:+.7f} {'+' if w.imag >= 0 else '-'} {abs(w.imag):.7f}i"


def K_section(name, K, sK, data) -> list[str]:
    degs = data["degrees"]
    ud = data["uniform_degree"]
    cols = [f"P{p} err (ms)" for p in degs] + ([f"P{ud} uniform err (ms)"] if ud else [])
    lines = [(f"*Point {name}, K_x = {K:g}*: finest {_omega(sK['reference'])} (its change from "
             f"{data['reference'][1] // 2} cells: {sK['reference_change']:.1e})."), "",
             "| cells | P3 Omega (graded) | " + " | ".join(cols) + " |",
             "|---|---|" + "---|" * len(cols)]
    by = {(r["degree"], r["cells"], r["grading"]): r for r in sK["runs"]}
    for n in data["cells"]:
        r3 = by.get((3, n, Resolution().grading))
        row = [str(n), _omega(r3["omega"]) if r3 else "-"]
        for p in degs:
            r = by.get((p, n, Resolution().grading))
            row.append("finest" if r and r["is_reference"] else (_cell(r) if r else "-"))
        if ud:
            r = by.get((ud, n, 0.0))
            row.append(_cell(r) if r else "-")
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    if sK["paper"] is not None:
        lines += ["Paper's table 5 beside ours:", "",
                  "| n | grid spacing | paper Omega_r | paper \\|Omega_i\\| | paper - our finest |",
                  "|---|---|---|---|---|"]
        for q in sK["paper"]:
            lines.append(f"| {q['n']} | {q['spacing']:g} | {q['omega'].real:+.5f} | "
                         f"{q['omega'].imag:.5f} | {q['error']:.1e} |")
        ref, last = sK["reference"], sK["paper"][-1]["omega"]
        dre = (last.real - ref.real) / abs(ref.real)
        dim = (last.imag - ref.imag) / abs(ref.imag) if ref.imag else None
        lines += ["", f"The paper's last change (n = 250 to 300) is "
                  f"{paper_last_change(sK['paper']):.1e}; its n = 300 value differs from our "
                  f"finest by {100 * dre:+.1f} % in Omega_r"
                  + (f" and {100 * dim:+.2f} % in \\|Omega_i\\|." if dim is not None else ".")]
    else:
        lines.append(f"Paper's table 6 (point B): {WITHHELD} from our copy.")
    return lines


def comparison_note(data) -> list[str]:
    A = data["points"].get("A")
    if A is None or 0.0 not in A["K"] or 0.5 not in A["K"]:
        return []
    r0, r5 = A["K"][0.0]["reference"], A["K"][0.5]["reference"]
    p0 = [q["omega"].real for q in A["K"][0.0]["paper"]]
    p5 = A["K"][0.5]["paper"][-1]["omega"]
    return [(f"At A, K_x = 0 our converged leading eigenvalue is {r0.real:.5f} while the paper's "
            f"column rises from {p0[0]:.5f} (n = 50) to {p0[-1]:.5f} (n = 300) and has not "
            f"converged (it still changes by {abs(p0[-1] - p0[-2]):.0e} per step); at K_x = 0.5 "
            f"we agree with its n = 300 value within {100 * abs(p5.real / r5.real - 1):.2f} % "
            f"(Omega_r) and {100 * abs(p5.imag / r5.imag - 1):.2f} % (\\|Omega_i\\|), and its "
            "sequence moves toward ours as n grows."), ""]


def scene(out: Path, session: Session, quick: bool = False) -> str:
    cells = CELLS[:4] if quick else CELLS
    reference = (4, 96) if quick else REFERENCE
    data = compute(cells=cells, reference=reference)
    plot(data, out / "table05_convergence.png")
    files = write_csvs(data, out)
    deg, n = data["reference"]
    lines = [
        "## Tables 5 and 6: leading eigenvalue against resolution",
        "",
        "![table05](table05_convergence.png)",
        "",
        (f"Data: {', '.join(f'`{f}`' for f in files)} (every resolution, our error against our "
        f"finest P{deg}/P{deg - 1} on {n} cells, warm solve times, and the paper's table 5). "
        f"Cells are 'error against our finest (warm solve in ms)'; the solve time is the fastest "
        f"of {TIMED_REPEATS} warm solves after a warm-up. Errors at or below the finest's own "
        "change on halving its cells (printed per case) are not resolved. "
        f"Default node grading {Resolution().grading:g}, "
        f"plus P{data['uniform_degree']} on uniform meshes. Whole study {data['runtime_s']:.1f} s."),
        "",
    ]
    lines += comparison_note(data)
    for name, pt in data["points"].items():
        lines.append(f"**Point {name}** $(M_t, Q_t)$ = ({pt['Mt']:g}, {pt['Qt']:g}):")
        lines.append("")
        for K, sK in pt["K"].items():
            lines += K_section(name, K, sK, data) + [""]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
