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
# shared machine do not count. Marked for comparison: the paper's finite-difference results
# (tables 3 and 5: one line each for its finest grid, their distance from our converged
# values) and the resolution each CLI default sits at. Below the grey band an error is not
# resolved: the reference's own change on halving its cells. Every non-monotone series is
# explained from the data (fem_granular.studies.resolution: `work_precision`, its verdicts).
#
# Run: `.venv/bin/python demos/fig_work_precision.py [--out results/]` (about 30 s).

# +
from pathlib import Path

from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

from fem_granular.core import Resolution, files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import work_precision as study
from fem_granular.studies.verdicts import markdown, table

DEFAULT = Resolution()
LABELS = {"H": "relative error of $H$", "profile": "max relative error of $v$, $T^*$",
          "error": r"$|\Omega - \Omega_\mathrm{ref}|$"}
# -


def plot(data, path):
    fig, axes = figure(ncols=3, nrows=2, width=4.6, height=3.9, layout="constrained")
    paper_base, paper_eig = study.paper_distances(data)
    handles = {}
    for row, point in enumerate(("A", "B")):
        for col, (kind, key, _, what) in enumerate(study.WP_PANELS):
            ax, d = axes[row, col], data[kind][point]
            for degree in sorted({r["degree"] for r in d["rows"]}):
                sel = [r for r in study.series(d["rows"], degree) if r[key] > 0]
                # One colour per degree in every panel, so that one legend serves all.
                ax.loglog([1e3 * r["time_s"] for r in sel], [r[key] for r in sel], "o-", ms=3,
                          color=f"C{degree - 1}", label=f"P{degree}")
            for r in d["rows"]:
                if (r["degree"], r["cells"]) == (DEFAULT.degree, DEFAULT.cells) and r[key] > 0:
                    ax.plot(1e3 * r["time_s"], r[key], "*", ms=13, mfc="gold", mec="k", zorder=5,
                            label=f"CLI default (P{DEFAULT.degree}, {DEFAULT.cells} cells)")
            ax.axhspan(d["floor"][key] * 1e-6, d["floor"][key], color="0.85", lw=0, zorder=0,
                       label="not resolved (below the reference's change on halving its cells)")
            if point == "A" and key in ("H", "error"):
                n, e, t, ls = ((100, paper_base[100], 3, ":") if key == "H"
                               else (300, paper_eig[300], 5, "-."))
                ax.axhline(e, color="C3", lw=1.0, ls=ls,
                           label=f"paper's finest, n = {n} (table {t})")
            errs = [r[key] for r in d["rows"] if r[key] > 0]
            ax.set_ylim(min(min(errs), d["floor"][key]) / 5, max(errs) * 8)
            # Plain millisecond labels at 1, 2, 5 per decade (log labels collide on a short axis).
            ax.xaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.set_xlabel("warm solve CPU time (ms)")
            ax.set_ylabel(LABELS[key])
            K = f", $K_x$ = {d['K']:g}" if kind == "eigen" else ""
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


def csv_rows(data):
    return [[kind, point, r["degree"], r["cells"], r["time_s"], r["slowest_s"],
             r["H" if kind == "base" else "error"], r["H_signed" if kind == "base" else "signed"],
             r["profile"] if kind == "base" else ""]
            for kind in ("base", "eigen") for point, d in data[kind].items() for r in d["rows"]]


def at_default(data, kind, point):
    return next((r for r in data[kind][point]["rows"]
                 if (r["degree"], r["cells"]) == (DEFAULT.degree, DEFAULT.cells)), None)


def scene(out: Path, session=None, quick: bool = False) -> str:
    data = study.work_precision(quick=quick)
    plot(data, out / "fig_work_precision.png")
    files.write_csv(out / "fig_work_precision.csv",
                    ["problem", "point", "degree", "cells", "time_s", "slowest_s", "error",
                     "signed_error", "profile_error"], csv_rows(data))
    floors = ", ".join(f"{kind} {point} {data[kind][point]['floor'][key]:.0e}"
                       for kind, key in (("base", "H"), ("eigen", "error")) for point in ("A", "B"))
    lines = ["## Error against run time", "", "![work precision](fig_work_precision.png)", "",
             f"Data: `fig_work_precision.csv`; the whole study {data['runtime_s']:.1f} s. Errors "
             "against our finest solutions (base state P4 on 960 cells, relative; eigenvalue "
             "P5/P4 on 192 cells, absolute, with |Omega_i|); times are the CPU time of warm "
             f"solves, the fastest of {study.REPEATS}. Resolution floors (the reference's change "
             f"on halving its cells; grey bands): {floors}.", ""]
    for point in ("A", "B"):
        b, e = at_default(data, "base", point), at_default(data, "eigen", point)
        if b and e:
            lines.append(f"- Point {point}, CLI default (P{DEFAULT.degree}, {DEFAULT.cells} "
                         f"cells): H to {b['H']:.1e}, profiles to {b['profile']:.1e} in "
                         f"{1e3 * b['time_s']:.1f} ms; leading eigenvalue to {e['error']:.1e} "
                         f"(absolute) in {1e3 * e['time_s']:.1f} ms.")
    paper_base, paper_eig = study.paper_distances(data)
    rows = [[n, f"{paper_base[n]:.1e}" if n in paper_base else "-",
             f"{paper_eig[n]:.1e}" if n in paper_eig else "-"]
            for n in sorted(set(paper_base) | set(paper_eig))]
    lines += ["", "The paper's finite differences against our converged values (point A; the "
              "figure draws the finest of each):", "",
              table(["paper n", "H (table 3), relative", "Omega at K = 0.5 (table 5), absolute"],
                    rows), "",
              "Claims: the paper's accuracy matched, and every series that is not monotone (error "
              "rising, or time falling, on refinement) explained:", "",
              markdown(study.work_precision_verdicts(data))]
    equal = study.equal_times(data)
    if equal:
        lines += ["", "Equal run times (within 5 %; the near-vertical segments): "
                  + "; ".join(equal) + ": there the cost of a solve does not grow with the cells."]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
