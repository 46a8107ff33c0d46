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
# package's default node grading, plus degree 3 on uniform meshes (grading 0) to show what
# the grading buys, and compare with our finest (degree 4, 192 cells) and with the paper.
#
# Run: `.venv/bin/python demos/table05_06_eigen_resolution.py [--out results/]` (about
# 5 s). Part of `fem-granular reproduce`.
#
# The study: fem_granular.studies.resolution (`eigen_tables`, `eigen_verdicts`). Errors are
# $|\Omega - \Omega_\mathrm{finest}|$ with $|\Omega_i|$, of the eigenvalue of largest real
# part with no convergence filter (a coarse mesh that picks a wrong mode shows a large
# error). The paper gives no run times: its table enters the figure as two lines, its own
# last change and its $n = 300$ value's distance from ours.

# +
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import resolution as study
from fem_granular.studies.verdicts import markdown, table

CSV = {"A": "table05_eigen_A.csv", "B": "table06_eigen_B.csv"}
HEADER = ["point", "Mt", "Qt", "K", "method", "degree", "cells", "grading", "n_paper",
          "Omega_r", "abs_Omega_i", "abs_error_vs_finest", "rel_error_vs_finest",
          "warm_solve_ms", "note"]
# -


def csv_rows(name, pt):
    rows = []
    for K, sK in pt["K"].items():
        head = [name, pt["Mt"], pt["Qt"], K]
        rows += [head + ["FEM", r["degree"], r["cells"], r["grading"], "", r["value"].real,
                         r["value"].imag, r["error"], r["rel"], 1e3 * r["time_s"],
                         "finest (reference)" if r["is_reference"] else ""] for r in sK["rows"]]
        rows += [head + ["paper FD (table 5)", "", "", "", q["n"], q["omega"].real,
                         q["omega"].imag, q["error"], q["error"] / abs(sK["reference"]), "",
                         f"grid spacing {q['spacing']:g}"] for q in sK["paper"] or []]
        if sK["paper"] is None:
            rows.append(head + ["paper FD (table 6)"] + [""] * 9 + ["withheld"])
    return rows


def panel(ax, name, K, sK, data):
    """One (point, K_x) panel; a series whose run time does not grow with the cells gets its
    cell counts written beside the points (their order would not say which is which)."""
    ud = data["uniform_degree"]
    for j, (p, g) in enumerate([(p, study.GRADING) for p in data["degrees"]]
                               + ([(ud, 0.0)] if ud is not None else [])):
        ser = [r for r in study.series(sK["rows"], p, g) if r["error"] > 0]
        n, err, t = (np.array([r[k] for r in ser]) for k in ("cells", "error", "time_s"))
        color = f"C{j}" if g else "0.4"
        style = {"fmt": "o-"} if g else {"fmt": "s--", "mfc": "none"}
        ax.loglog(1e3 * t, err, style.pop("fmt"), color=color, **style,
                  label=f"P{p}/P{p - 1}, " + (f"grading {g:g}" if g else "uniform mesh"))
        if not np.all(np.diff(t) > 0):
            for ni, ti, ei in zip(n, t, err):
                ax.annotate(str(ni), (1e3 * ti, ei), textcoords="offset points",
                            xytext=(4, 3 - 12 * j), fontsize=7, color=color)
    ax.axhspan(ax.get_ylim()[0] * 1e-3, sK["reference_change"], color="0.85", lw=0, zorder=0,
               label="not resolved (below the finest's change on halving its cells)")
    hi = max(r["error"] for r in sK["rows"])
    if sK["paper"] is not None:
        last = sK["paper"][-1]
        ax.axhline(abs(last["omega"] - sK["paper"][-2]["omega"]), color="C3", ls=":",
                   label="paper's table 5, last change |n=300 - n=250|")
        ax.axhline(last["error"], color="C3", ls="-.",
                   label="paper's table 5, n=300 minus our finest")
        hi = max(hi, last["error"])
    else:
        ax.text(0.97, 0.97, "paper's table 6: withheld", transform=ax.transAxes, ha="right",
                va="top", fontsize=8, color="C3")
    ax.set_xlabel("warm solve CPU time (ms)")
    ax.set_ylabel(r"$|\Omega - \Omega_\mathrm{finest}|$")
    ax.set_title(f"point {name}, $K_x$ = {K:g}: $\\Omega_\\mathrm{{finest}}$ = "
                 f"{sK['reference'].real:.6f} + {sK['reference'].imag:.6f}i", fontsize=9)
    lo = min(sK["reference_change"], min(r["error"] for r in sK["rows"] if r["error"] > 0))
    ax.set_ylim(lo / 5.0, hi * 5.0)          # room above the paper's lines


def plot(data, path):
    panels = [(name, K, sK) for name, pt in data["points"].items() for K, sK in pt["K"].items()]
    fig, axes = figure(ncols=2, nrows=(len(panels) + 1) // 2, width=5.8, height=4.6)
    for ax, args in zip(axes.ravel(), panels):
        panel(ax, *args, data)
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    # One legend for all panels, below them: inside, it would cover the data.
    handles = {}
    for ax in axes.ravel()[:len(panels)]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    fig.tight_layout(rect=(0, 0.1, 1, 0.94))
    fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=2, fontsize=9,
               frameon=False)
    deg, cells = data["reference"]
    fig.suptitle(f"Tables 5 and 6: work-precision of the leading eigenvalue (finest = P{deg} on "
                 f"{cells} cells)\neach series, left to right: "
                 f"{', '.join(str(c) for c in data['cells'])} cells (P{deg} without its "
                 f"{cells}: the finest)")
    files.save_figure(fig, path)
    close(fig)


def K_section(name, K, sK, data) -> list[str]:
    ud, g = data["uniform_degree"], study.GRADING
    by = {(r["degree"], r["cells"], r["grading"]): r for r in sK["rows"]}

    def cell(r):
        return "finest" if r["is_reference"] else f"{r['error']:.1e} ({1e3 * r['time_s']:.1f})"

    rows = [[str(n), study.omega_text(by[3, n, g]["value"]) if (3, n, g) in by else "-"]
            + [cell(by[p, n, g]) if (p, n, g) in by else "-" for p in data["degrees"]]
            + ([cell(by[ud, n, 0.0])] if ud else []) for n in data["cells"]]
    cols = [f"P{p} err (ms)" for p in data["degrees"]] + ([f"P{ud} uniform err (ms)"] if ud else [])
    lines = [f"*Point {name}, K_x = {K:g}*: finest {study.omega_text(sK['reference'])} (its change "
             f"from {data['reference'][1] // 2} cells: {sK['reference_change']:.1e}).", "",
             table(["cells", "P3 Omega (graded)"] + cols, rows), ""]
    if sK["paper"] is None:
        return lines + ["Paper's table 6 (point B): withheld from our copy."]
    paper_rows = [[q["n"], f"{q['spacing']:g}", f"{q['omega'].real:+.5f}", f"{q['omega'].imag:.5f}",
                   f"{q['error']:.1e}"] for q in sK["paper"]]
    return lines + ["Paper's table 5 beside ours:", "",
                    table(["n", "grid spacing", "paper Omega_r", "paper |Omega_i|",
                           "paper - our finest"], paper_rows)]


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.eigen_tables(quick=quick)
    plot(data, out / "table05_convergence.png")
    for name, pt in data["points"].items():
        files.write_csv(out / CSV[name], HEADER, csv_rows(name, pt))
    deg, n = data["reference"]
    lines = [
        "## Tables 5 and 6: leading eigenvalue against resolution", "",
        "![table05](table05_convergence.png)", "",
        f"Data: {', '.join(f'`{CSV[p]}`' for p in data['points'])} (every resolution, our error "
        f"against our finest P{deg}/P{deg - 1} on {n} cells, warm solve times, and the paper's "
        "table 5). Cells are 'error against our finest (warm solve in ms)'; the solve time is "
        f"the fastest CPU time of {study.TIMED_REPEATS} warm solves after a warm-up. Errors at "
        "or below the finest's own change on halving its cells (printed per case) are not "
        f"resolved. Default node grading {study.GRADING:g}, plus P{data['uniform_degree']} on "
        f"uniform meshes. Whole study {data['runtime_s']:.1f} s.", "",
        markdown(study.eigen_verdicts(data)), ""]
    for name, pt in data["points"].items():
        lines += [f"**Point {name}** $(M_t, Q_t)$ = ({pt['Mt']:g}, {pt['Qt']:g}):", ""]
        for K, sK in pt["K"].items():
            lines += K_section(name, K, sK, data) + [""]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
