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
# package's default node grading (`fem_granular.base.solver.DEFAULT_GRADING`, nodes clustered
# at plate and free surface by `meshes.graded_nodes`; the report prints its value), plus
# degree 3 on uniform meshes (grading 0) to show what the grading buys, and compare with
# our finest (degree 4, 192 cells, default grading) and with the paper.
#
# Run: `.venv/bin/python demos/table05_06_eigen_resolution.py [--out results/]` (about
# 4 s). Part of `fem-granular reproduce`.
#
# Each resolution is one `fem_granular.eigen.problem.StabilityProblem` (base state solved on the
# same mesh). Run time of a resolution: a warm solve at the same $K_x$ (assembly, LU
# factorisation and Krylov-Schur iterations) after one discarded warm-up solve, the
# fastest CPU time of three (wall times of millisecond solves on a shared machine measure
# the other processes). Errors are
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

from fem_granular.core import files
from fem_granular.core import Material, Resolution
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session
from fem_granular.eigen import StabilityProblem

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
    """Leading eigenvalue and the fastest CPU time of a warm solve. CPU time of this
    process, not wall time: on a shared machine the wall time of a millisecond solve is
    mostly the other processes' load."""
    problem.solve(K)                          # warm-up: same K, same matrices
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        modes = problem.solve(K)
        best = min(best, time.process_time() - t0)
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
    """One (point, K_x) panel. Along a series the points are in order of cells (the caption
    lists them); a series whose run time does not grow with the cells gets its cell counts
    written beside the points instead, since the order would not say which is which."""
    ud = data["uniform_degree"]
    for j, (p, grading) in enumerate([(p, Resolution().grading) for p in data["degrees"]]
                                     + ([(ud, 0.0)] if ud is not None else [])):
        n, err, t = series(sK, p, grading)
        keep, color = err > 0, (f"C{j}" if grading else "0.4")
        if grading:
            ax.loglog(1e3 * t[keep], err[keep], "o-", color=color,
                      label=f"P{p}/P{p - 1}, grading {grading:g}")
        else:
            ax.loglog(1e3 * t[keep], err[keep], "s--", color=color, mfc="none",
                      label=f"P{p}/P{p - 1}, uniform mesh")
        if not np.all(np.diff(t[keep]) > 0):
            for ni, ti, ei in zip(np.array(n)[keep], t[keep], err[keep]):
                ax.annotate(str(ni), (1e3 * ti, ei), textcoords="offset points",
                            xytext=(4, 3 - 12 * j), fontsize=7, color=color)
    # Below this an error is not resolved: the finest's own change on halving its cells.
    ax.axhspan(ax.get_ylim()[0] * 1e-3, sK["reference_change"], color="0.85", lw=0, zorder=0,
               label="not resolved (below the finest's change on halving its cells)")
    if sK["paper"] is not None:
        ax.axhline(paper_last_change(sK["paper"]), color="C3", ls=":",
                   label="paper's table 5, last change |n=300 - n=250|")
        ax.axhline(sK["paper"][-1]["error"], color="C3", ls="-.",
                   label="paper's table 5, n=300 minus our finest")
    else:
        ax.text(0.97, 0.97, "paper's table 6: withheld", transform=ax.transAxes, ha="right",
                va="top", fontsize=8, color="C3")
    ax.set_xlabel("warm solve CPU time (ms)")
    ax.set_ylabel(r"$|\Omega - \Omega_\mathrm{finest}|$")
    ax.set_title(f"point {name}, $K_x$ = {K:g}: $\\Omega_\\mathrm{{finest}}$ = "
                 f"{sK['reference'].real:.6f} + {sK['reference'].imag:.6f}i", fontsize=9)
    lo = min(sK["reference_change"], min(r["error"] for r in sK["runs"] if r["error"] > 0))
    hi = max(r["error"] for r in sK["runs"])
    if sK["paper"] is not None:
        hi = max(hi, sK["paper"][-1]["error"])
    ax.set_ylim(lo / 5.0, hi * 5.0)          # room above the paper's lines


def plot(data, path):
    panels = [(name, K, sK) for name, pt in data["points"].items() for K, sK in pt["K"].items()]
    ncols = 2
    nrows = (len(panels) + 1) // 2
    fig, axes = figure(ncols=ncols, nrows=nrows, width=5.8, height=4.6)
    for ax, (name, K, sK) in zip(axes.ravel(), panels):
        _panel(ax, name, K, sK, data)
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    # One legend for all panels, below them: inside, it would cover the data.
    handles = {}
    for ax in axes.ravel()[:len(panels)]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.tight_layout(rect=(0, 0.1, 1, 0.94))
    fig.legend(list(handles.values()), list(handles.keys()), loc="lower center", ncol=2,
               fontsize=9, frameon=False)
    deg, cells = data["reference"]
    cl = ", ".join(str(c) for c in data["cells"])
    fig.suptitle(f"Tables 5 and 6: work-precision of the leading eigenvalue (finest = P{deg} on "
                 f"{cells} cells)\neach series, left to right: {cl} cells (P{deg} without its "
                 f"{cells}: the finest)")
    files.save_figure(fig, path)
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
    names = {"A": "table05_eigen_A.csv", "B": "table06_eigen_B.csv"}
    written = []
    for name, pt in data["points"].items():
        fname = names.get(name, f"table_eigen_{name}.csv")
        files.write_csv(out / fname, HEADER, csv_rows(name, pt))
        written.append(fname)
    return written


def _cell(r):
    return f"{r['error']:.1e} ({1e3 * r['solve_s']:.1f})"


def _omega(w):
    return f"{w.real:+.7f} {'+' if w.imag >= 0 else '-'} {abs(w.imag):.7f}i"


def rises(sK, degrees, grading=None) -> list[str]:
    """Where a series' error grows on refinement (above 10 times the finest's own change),
    with the signed error of Omega_r that shows why: a sign change at or just before the
    rise means two error terms cancel there and the modulus dips through zero."""
    grading = Resolution().grading if grading is None else grading
    floor = 10 * sK["reference_change"]
    out = []
    for p in degrees:
        rs = sorted((r for r in sK["runs"] if r["degree"] == p and r["grading"] == grading
                     and not r["is_reference"]), key=lambda r: r["cells"])
        signed = [(r["omega"] - sK["reference"]).real for r in rs]
        for i in range(1, len(rs)):
            if rs[i]["error"] <= rs[i - 1]["error"] or rs[i]["error"] <= floor:
                continue
            flips = [j for j in (i, i - 1) if j > 0 and np.sign(signed[j]) != np.sign(signed[j - 1])]
            seq = ", ".join(f"{signed[j]:+.1e} ({rs[j]['cells']})" for j in range(max(0, i - 2), i + 1))
            why = (f"the signed error changes sign between {rs[flips[0] - 1]['cells']} and "
                   f"{rs[flips[0]]['cells']} cells: two error terms cancel there, so the modulus "
                   "dips and then rises" if flips else "no sign change: a pre-asymptotic rise")
            out.append(f"P{p}: the error rises from {rs[i - 1]['cells']} to {rs[i]['cells']} "
                       f"cells; signed Omega_r error {seq}; {why}.")
    return out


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
    notes = rises(sK, degs)
    if notes:
        lines += ["Not monotone: " + " ".join(notes), ""]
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


def paper_direction(paper) -> str:
    """How the paper's |Omega(n) - our finest| moves as its grid is refined: "toward" (falls
    at every step), "away" (rises at every step) or "neither"."""
    d = np.diff([q["error"] for q in paper])
    return "toward" if np.all(d < 0) else "away" if np.all(d > 0) else "neither"


def richardson2(paper) -> complex:
    """The paper's last two values extrapolated to zero grid spacing assuming an error
    proportional to the spacing squared (its scheme's order is not stated)."""
    (h1, w1), (h2, w2) = [(1.0 / q["n"], q["omega"]) for q in paper[-2:]]
    return w2 + (w2 - w1) * h2 ** 2 / (h1 ** 2 - h2 ** 2)


def comparison_note(data) -> list[str]:
    """Per K_x of table 5: whether the paper's sequence approaches our finest as its grid is
    refined, its last change, and its second-order extrapolation, against the difference
    from ours. A difference the paper's grid error explains shrinks with n, and its
    extrapolation lands within the last change of ours."""
    A = data["points"].get("A")
    if A is None:
        return []
    out = []
    for K, sK in A["K"].items():
        if not sK["paper"]:
            continue
        paper, ref = sK["paper"], sK["reference"]
        way = paper_direction(paper)
        ext = richardson2(paper)
        first, last = paper[0], paper[-1]
        last_change = paper_last_change(paper)
        gap = abs(ext - ref)
        moves = {"toward": "moves toward ours at every step",
                 "away": "does not move toward ours: it moves away at every step",
                 "neither": "does not move toward ours at every step"}[way]
        text = (f"At A, K_x = {K:g}: |paper - our finest| goes from {first['error']:.1e} "
                f"(n = {first['n']}) to {last['error']:.1e} (n = {last['n']}); as n grows the "
                f"paper's sequence {moves}. Its last change is {last_change:.1e}; extrapolated "
                f"to zero spacing assuming second order it gives {_omega(ext)}, {gap:.1e} from "
                f"ours ({gap / last_change:.0f} times its last change).")
        if way == "toward" and gap <= last_change:
            text += " The paper's grid error accounts for the difference from ours."
        else:
            text += (" The paper's grid error does not account for the difference from ours; "
                     "the cause is not identified here.")
        out += [text, ""]
    return out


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
        f"CPU time of {TIMED_REPEATS} warm solves after a warm-up. Errors at or below the finest's own "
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
