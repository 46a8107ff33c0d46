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
# grading; the paper's grid is uniform in $Y$. Table 4 (point B) is withheld from our copy
# of the paper, so point B is compared with our reference only.
#
# Run: `.venv/bin/python demos/table03_04_base_resolution.py [--out results/]` (about 3 s).
# Part of `fem-granular reproduce`.
#
# The study: fem_granular.studies.resolution (`base_tables`, `base_verdicts`). Convergence
# rates are measured, not assumed; expected: $O(h^{p+1})$ for the profiles in the max norm,
# $O(h^{2p})$ for $H$.

# +
from pathlib import Path

import numpy as np
from matplotlib import ticker

from fem_granular.core import files, paper
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import resolution as study
from fem_granular.studies.verdicts import markdown, table

CSV = {"A": "table03_base_A.csv", "B": "table04_base_B.csv"}
WITHHELD = "withheld"
# -


def quantities(value):
    """(name, Y, value) of one column of the table: H (1e-2 m), then v0 and T0* per height."""
    t = value["table"]
    return ([("H_1e-2m", "", t["H"])] + [("v", y, v) for y, v in zip(paper.TABLE3_Y, t["v"])]
            + [("T", y, T) for y, T in zip(paper.TABLE3_Y, t["T"])])


def paper_column(tab, n=100):
    return [tab[n][0], *tab[n][1], *tab[n][2]]


def csv_rows(pt):
    tab, ref = pt["paper"], [q[2] for q in quantities(pt["reference"]["value"])]
    col = paper_column(tab) if tab else [WITHHELD] * len(ref)
    rows = []
    for r in pt["rows"]:
        method = f"FEM P{r['degree']}" + (" (reference)" if r.get("is_reference") else "")
        for k, (q, y, val) in enumerate(quantities(r["value"])):
            rows.append([method, r["degree"], r["cells"], 1e3 * r["time_s"], q, y, val, col[k],
                         (val - col[k]) / col[k] if tab else WITHHELD, (val - ref[k]) / ref[k]])
    for n in tab or {}:
        for k, ((q, y, _), val) in enumerate(zip(quantities(pt["reference"]["value"]),
                                                 paper_column(tab, n))):
            rows.append(["paper FD", "", n, "", q, y, val, col[k], (val - col[k]) / col[k],
                         (val - ref[k]) / ref[k]])
    return rows


def plot(data, path):
    points = data["points"]
    fig, axes = figure(ncols=2, nrows=len(points), width=5.6, height=4.4, layout="constrained")
    for row, (name, pt) in zip(axes, points.items()):
        for p, rate in pt["rates"].items():
            recs = study.series(pt["rows"], p)
            n, t = [r["cells"] for r in recs], [1e3 * r["time_s"] for r in recs]
            # An error of exactly zero (round-off agreement) has no place on a log axis.
            eH = [r["H"] if r["H"] > 0 else np.nan for r in recs]
            eP = [r["profile"] for r in recs]
            label = (f"P{p}: H slope {study.rate_text(rate['H'])}, profiles "
                     f"{study.rate_text(rate['profile'])}")
            line, = row[0].loglog(n, eH, "o-", label=label)
            row[0].loglog(n, eP, "s--", color=line.get_color(), mfc="none")
            row[1].loglog(t, eH, "o-", color=line.get_color(), label=f"P{p}")
            row[1].loglog(t, eP, "s--", color=line.get_color(), mfc="none")
        row[0].set_xlabel("cells")
        row[1].set_xlabel("run time of a cold solve (ms)")
        # The run times span about one decade: label some minor ticks too.
        row[1].xaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
        row[1].xaxis.set_minor_formatter(ticker.FuncFormatter(
            lambda x, _: f"{x:g}" if round(x / 10 ** np.floor(np.log10(x))) in (2, 3, 5) else ""))
        for ax, where in zip(row, ("upper right", "lower left")):
            ax.set_ylabel("relative error vs P3/320")
            ax.set_title(f"point {name}, $(M_t, Q_t)$ = ({pt['Mt']:g}, {pt['Qt']:g})", fontsize=9)
            ax.legend(title="solid: H, dashed: max over profiles", title_fontsize=7, loc=where)
    fig.suptitle("Tables 3-4: convergence of the base state (error against the finest solution)")
    files.save_figure(fig, path)
    close(fig)


def point_section(name, pt) -> list[str]:
    tab, ref = pt["paper"], pt["reference"]
    col = paper_column(tab) if tab else [None] * 13

    def vs_paper(val, p):
        return f"{(val - p) / p:+.3%}" if tab else WITHHELD

    label = {"H_1e-2m": "H (1e-2 m)", "v": "v0", "T": "T0*"}
    values = [[label[q], str(y), f"{val:.6g}", f"{p:.6g}" if tab else WITHHELD, vs_paper(val, p)]
              for (q, y, val), p in zip(quantities(ref["value"]), col)]
    runs = [[f"P{r['degree']}" + (" (finest)" if r.get("is_reference") else ""), r["cells"],
             f"{r['value']['table']['H']:.7f}"]
            + (["0"] * 3 if r.get("is_reference") else [f"{r[k]:.1e}" for k in ("H", "v", "T")])
            + [vs_paper(r["value"]["table"]["H"], col[0]), f"{1e3 * r['time_s']:.1f}"]
            for r in pt["rows"]]
    head = f"### Point {name}: (M_t, Q_t) = ({pt['Mt']:g}, {pt['Qt']:g}), paper table "
    lines = [head + {"A": "3", "B": "4"}[name] + ("" if tab else " (withheld from our copy)"), "",
             table(["quantity", "Y", f"ours (P{ref['degree']}, {ref['cells']} cells)",
                    "paper, n = 100", "ours vs paper"], values), "",
             table(["element", "cells", "H (1e-2 m)", "H vs finest", "max v0 vs finest",
                    "max T0* vs finest", "H vs paper n=100", "run time (ms)"], runs), "",
             f"Rates use only errors above {pt['floors']['H']:.0e} (H) and "
             f"{pt['floors']['profile']:.0e} (profiles): ten times the reference's own change on "
             f"half its cells, and at least {study.ROUNDOFF:g} (round-off)."]
    if tab:
        H_ref = ref["value"]["table"]["H"]
        v_ref, T_ref = ref["value"]["table"]["v"], ref["value"]["table"]["T"]
        rows = [[n, f"{H:.5f}", f"{(H - H_ref) / H_ref:+.3%}",
                 f"{np.max(np.abs(np.array(v) / v_ref - 1)):.3%}",
                 f"{np.max(np.abs(np.array(T) / T_ref - 1)):.3%}"] for n, (H, v, T) in tab.items()]
        lines += ["", "The paper's finite-difference columns against our finest:", "",
                  table(["paper n", "H (1e-2 m)", "vs our finest",
                         "max v0 vs our finest (6 heights)", "max T0* vs our finest"], rows)]
    return lines


def scene(out: Path, session: Session, quick: bool = False) -> str:
    # A resolution study needs fresh solvers (the session's would continue from earlier
    # states and time a different amount of work), so the session is not used.
    data = study.base_tables(quick=quick)
    for name, pt in data["points"].items():
        files.write_csv(out / CSV[name], ["method", "degree", "cells_or_n", "runtime_ms",
                                          "quantity", "Y", "value", "paper_n100",
                                          "rel_diff_paper", "rel_diff_finest"], csv_rows(pt))
    plot(data, out / "table03_convergence.png")
    deg, cells = data["reference"]
    lines = [
        "## Tables 3 and 4: base state against resolution", "",
        "![convergence](table03_convergence.png)", "",
        "Data: `table03_base_A.csv`, `table04_base_B.csv` (every quantity at every resolution, "
        "with the paper's value where published and relative differences from the paper and "
        f"from our finest solution, P{deg} on {cells} cells). All meshes use the solver's "
        f"default node grading ({study.GRADING:g}; `fem_granular.core.meshes.graded_nodes`). "
        "Run time per resolution: a cold solve from the default initial guess on a fresh "
        f"solver, fastest of {data['repeats']}; whole study {data['runtime_s']:.1f} s. Errors "
        "of the profiles are maxima over 101 heights.", ""]
    for name, pt in data["points"].items():
        lines += point_section(name, pt) + [""]
    lines += ["Claims (convergence rates: least-squares fit / finest refinement; the paper's "
              "table 3 against our finest):", "", markdown(study.base_verdicts(data))]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
