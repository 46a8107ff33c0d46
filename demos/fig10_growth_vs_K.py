# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 10: growth rate against wavenumber as the energy input rises
#
# $\Omega_r$ of the leading eigenvalue against $K_x$ at fixed mass holdup, (a) $M_t = 2.75$,
# (b) $M_t = 3.35$, (c) $M_t = 4.75$, for the energy inputs of the paper's figure 10 caption
# (curves a', b', ...). Circles mark the L chief ($K_x = 0$ where that is a local maximum),
# squares the S chief (largest local maximum at $K_x > 0$, located by Brent iteration), both
# from fem_granular.chiefs.crossings.ChiefSearch as in the stability diagram. The paper's text
# describes each curve (which chief exists, which dominates, where one reaches zero); the
# report sets our chiefs beside those statements.
#
# Run: `.venv/bin/python demos/fig10_growth_vs_K.py [--out results/]` (about 25 s: 18 curves
# of 81 wavenumbers, and the events located along Q_t).
# Part of `fem-granular reproduce`.
#
# Resolution: the diagram's (P4 on 16 cells, grading 3). Self-convergence: every plotted
# eigenvalue carries its error estimate against half the cells; the report gives the
# largest along all curves, and the largest for the chiefs.

# +
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import growth
from fem_granular.studies.verdicts import markdown, summary
# -


# ## Figure

def plot(data, path):
    panels = data["panels"]
    fig, axes = figure(ncols=len(panels), width=4.8, height=5.0, layout="constrained")
    for j, (ax, (Mt, curves)) in enumerate(zip(axes[0], panels.items())):
        for n, c in enumerate(curves):
            color = f"C{n}"
            ax.plot(c["K"], c["re"], color=color,
                    label=f"{growth.letter(n)} $Q_t$ = {c['Qt']:g}")
            ch = c["chiefs"]
            if ch.L is not None:
                ax.plot([0.0], [ch.L.re], "o", color=color, mfc="none", ms=8)
            if ch.S is not None and ch.S.K <= c["K"][-1]:
                ax.plot([ch.S.K], [ch.S.re], "s", color=color, mfc="none", ms=8)
        ax.axhline(0.0, color="0.4", lw=0.8)
        ax.set_xlabel("$K_x$")
        ax.set_ylabel(r"$\Omega_r$")
        ax.set_title(f"({chr(ord('a') + j)}) $M_t$ = {Mt:g}")
        lo = min(np.min(c["re"]) for c in curves)
        hi = max(np.max(c["re"]) for c in curves)
        ax.set_ylim(max(lo, -1.0) - 0.05, hi + 0.1)
        ax.legend(fontsize=9, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
                  frameon=False)
    fig.suptitle("Figure 10: growth rate against $K_x$ (circles: L chief, squares: S chief)")
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def describe(ch) -> str:
    L = f"{ch.L.re:+.5f}" if ch.L else "absent"
    S = f"{ch.S.re:+.5f} at K = {ch.S.K:.3f}" if ch.S else "absent"
    return f"{L} | {S} | {ch.dominant.set}"


def write_csv(data, path):
    rows = [[Mt, c["Qt"], K, r, i, e] for Mt, curves in data["panels"].items() for c in curves
            for K, r, i, e in zip(c["K"], c["re"], c["im"], c["error_estimate"])]
    files.write_csv(path, ["Mt", "Qt", "K", "re", "im", "error_estimate"], rows)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = growth.fig10_compute(Ks=growth.K_QUICK if quick else growth.K_GRID)
    plot(data, out / "fig10_growth_vs_K.png")
    write_csv(data, out / "fig10_growth_vs_K.csv")
    curves = [c for cs in data["panels"].values() for c in cs]
    err_curves = max(float(np.max(c["error_estimate"])) for c in curves)
    err_chiefs = max(x.error_estimate for c in curves
                     for x in (c["chiefs"].L, c["chiefs"].S) if x is not None)
    said, events = growth.fig10_curve_verdicts(data)
    res = data["resolution"]
    lines = [
        "## Figure 10: growth rate against wavenumber",
        "",
        "![fig10](fig10_growth_vs_K.png)",
        "",
        f"Data: `fig10_growth_vs_K.csv`. P{res.degree} on {res.cells} cells (grading "
        f"{res.grading:g}); {len(curves[0]['K'])} wavenumbers per curve; "
        f"{data['solves']} eigen solves in {data['runtime_s']:.1f} s.",
        f"Self-convergence (against {res.cells // 2} cells): largest error estimate along "
        f"the curves {err_curves:.1e}, of the chiefs {err_chiefs:.1e}.",
        "",
        "| M_t | curve | Q_t | L-C Omega_r | S-C Omega_r | dominant |",
        "|---|---|---|---|---|---|",
    ]
    for Mt, cs in data["panels"].items():
        lines += [f"| {Mt:g} | {growth.letter(n)} | {c['Qt']:g} | "
                  f"{describe(c['chiefs'])} |" for n, c in enumerate(cs)]
    lines += ["", "The paper's statement of each curve (section 4), at its Q_t: "
              + summary(said) + ".", "", markdown(said), "",
              "The events those statements name, located in ours along Q_t:", "",
              markdown(events + growth.fig10_event_summary(data, events), digits=6), "",
              "Per panel:", "", markdown(growth.fig10_panel_verdicts(data))]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
