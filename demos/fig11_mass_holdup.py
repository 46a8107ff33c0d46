# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 11: mode evolution with the mass holdup at fixed energy input
#
# $\Omega_r$ of the leading eigenvalue against $K_x$ at $Q_t = 46.67$ for $M_t = 2.5$, 3.1,
# 3.32, 4.0, 4.56 and 5.0 (paper, section 4, figure 11), chiefs marked (circle: L, square:
# S). The paper: the layer mode alone at small $M_t$; the S chief is born at $M_t = 3.1$,
# dominates after $M_t = 3.32$ (stationary mode), and the dominant $\Omega_r$ falls to zero
# at $M_t = 4.56$; stable beyond. We locate the same three events ourselves along $M_t$ at
# this $Q_t$: the birth of the S chief by bisection on its existence, the L/S exchange by
# brentq on $\Omega_L - \Omega_S$, the neutral point by brentq on the dominant $\Omega_r$
# ($K_x$ maximised at every evaluation).
#
# Run: `.venv/bin/python demos/fig11_mass_holdup.py [--out results/]` (about 10 s).
# Part of `fem-granular reproduce`.
#
# Resolution: the diagram's (P4 on 16 cells, grading 3); self-convergence: the error
# estimates (against half the cells) of every plotted eigenvalue.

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
    fig, axes = figure(width=6.5, height=4.8)
    ax = axes[0, 0]
    for n, c in enumerate(data["curves"]):
        color = f"C{n}"
        ax.plot(c["K"], c["re"], color=color, label=f"{growth.letter(n)} $M_t$ = {c['Mt']:g}")
        ch = c["chiefs"]
        if ch.L is not None:
            # Shrinking sizes: circles of neighbouring curves at nearly the same Omega_r
            # (e', f') nest instead of hiding each other.
            ax.plot([0.0], [ch.L.re], "o", color=color, mfc="none", ms=11 - n)
        if ch.S is not None and ch.S.K <= c["K"][-1]:
            ax.plot([ch.S.K], [ch.S.re], "s", color=color, mfc="none", ms=8)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xlabel("$K_x$")
    ax.set_ylabel(r"$\Omega_r$")
    lo = min(float(np.min(c["re"])) for c in data["curves"])
    ax.set_ylim(max(lo, -1.0) - 0.05, None)
    ax.set_title(f"Figure 11: modes at $Q_t$ = {data['Qt']:g} as $M_t$ rises")
    ax.legend(fontsize=8, loc="best")
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def chiefs_row(n, c) -> str:
    ch = c["chiefs"]
    return (f"| {growth.letter(n)} | {c['Mt']:g} | "
            + (f"{ch.L.re:+.5f}" if ch.L else "absent") + " | "
            + (f"{ch.S.re:+.5f} ({ch.S.K:.3f})" if ch.S else "absent") + " | "
            + f"{ch.dominant.set} ({ch.dominant.re:+.5f}) |")


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = growth.fig11_compute(Ks=growth.K_QUICK if quick else growth.K_GRID,
                                Mt_scan=np.arange(2.5, 5.01, 0.25 if quick else 0.1))
    plot(data, out / "fig11_mass_holdup.png")
    rows = [[c["Mt"], data["Qt"], K, r, i, e] for c in data["curves"]
            for K, r, i, e in zip(c["K"], c["re"], c["im"], c["error_estimate"])]
    files.write_csv(out / "fig11_mass_holdup.csv",
                    ["Mt", "Qt", "K", "re", "im", "error_estimate"], rows)
    err = max(float(np.max(c["error_estimate"])) for c in data["curves"])
    said = growth.fig11_curve_verdicts(data)
    res = data["resolution"]
    lines = [
        "## Figure 11: mode evolution with the mass holdup",
        "",
        "![fig11](fig11_mass_holdup.png)",
        "",
        f"Data: `fig11_mass_holdup.csv`. Q_t = {data['Qt']:g}; P{res.degree} on {res.cells} "
        f"cells; {data['solves']} eigen solves in {data['runtime_s']:.1f} s. "
        f"Self-convergence (against {res.cells // 2} cells): largest error estimate "
        f"{err:.1e}.",
        "",
        "| curve | M_t | L-C Omega_r | S-C Omega_r (K_x) | dominant |",
        "|---|---|---|---|---|",
        *(chiefs_row(n, c) for n, c in enumerate(data["curves"])),
        "",
        "The paper's statement of each curve (section 4), at its M_t: " + summary(said) + ".",
        "",
        markdown(said),
        "",
        "The events themselves, located in ours along M_t at fixed Q_t (bisection on the S "
        "chief's existence, brentq on Omega_L - Omega_S and on the dominant Omega_r):",
        "",
        markdown(growth.fig11_event_verdicts(data), digits=6),
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
