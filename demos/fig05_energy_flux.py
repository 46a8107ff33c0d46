# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 5: pseudo-thermal energy flux up the bed
#
# Where the energy fed in by the plate goes (paper, section 3, figure 5). Part of the input
# $Q_t$ is lost at once in particle-plate collisions (a drop at $Y = 0$); the rest is carried
# upward and dissipated by particle-particle collisions until the flux vanishes at the free
# surface. (a) The flux at $(M_t, Q_t) = (4.25, 58.31)$ for a dissipative plate ($e_w = 0.5$)
# and a nearly elastic one ($e_w = 0.97$). (b) The fraction of the input carried upward at
# $M_t = 4.75$ for several $Q_t$. (c) The same at $Q_t = 104.96$ for several $M_t$. The paper
# concludes that the split between wall loss and transfer depends mainly on $e_p$ and $e_w$,
# not on $M_t$ and $Q_t$; the report gives the transferred fraction of every curve and
# checks the paper's statements (fem_granular.studies.base_state.energy_flux_verdicts).
#
# Run: `.venv/bin/python demos/fig05_energy_flux.py [--out results/]` (about 2 s, most of it
# loading dolfinx). Part of `fem-granular reproduce`.
#
# The flux at height $Y$ is the plate input minus the wall loss minus the dissipation below
# $Y$ (`BaseState.upward_flux`), so it vanishes at the top only if the discrete solution
# conserves energy; the report prints the energy-balance imbalance. Each curve is drawn as
# the point $(0, Q_t)$ (the input) followed by the flux just above the plate and up.
# Self-convergence: the same fluxes on half as many cells.

# +
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import base_state as study
from fem_granular.studies.verdicts import markdown, summary
# -


# ## Figure
#
# The input point at $Y = 0$ joined to the curve by a vertical segment shows the wall loss;
# panel (a) in units of $Q_t$'s scale, (b) and (c) as fractions of each curve's input.

PANELS = (("a", "e_w", "upward energy flux (units of $Q_t$: $\\rho_p (g d_p)^{3/2}$)"),
          ("b", "Qt", "fraction of the input transferred upward"),
          ("c", "Mt", "upward energy flux / $Q_t$"))
LABELS = {"e_w": "$e_w$", "Qt": "$Q_t$", "Mt": "$M_t$"}


def plot(data, path):
    fig, axes = figure(ncols=3, width=4.6)
    Mt, Qt = data["point"]
    titles = {"a": f"(a) $(M_t, Q_t)$ = ({Mt:g}, {Qt:g})",
              "b": f"(b) $M_t$ = {data['Mt_b']:g}, $e_w$ = {data['e_w']:g}",
              "c": f"(c) $Q_t$ = {data['Qt_c']:g}, $e_w$ = {data['e_w']:g}"}
    for ax, (panel, varying, ylabel) in zip(axes[0], PANELS):
        for c in data[panel]:
            scale = 1.0 if panel == "a" else c["Qt"]
            line, = ax.plot(data["Y"], c["flux"] / scale, label=f"{LABELS[varying]} = "
                            f"{c[varying]:g}")
            ax.plot([0.0, 0.0], [c["Qt"] / scale, c["flux"][0] / scale],
                    color=line.get_color(), lw=0.8, ls=":")
        # Curves of one panel often share their input, so one marker per distinct value.
        levels = sorted({c["Qt"] if panel == "a" else 1.0 for c in data[panel]})
        ax.plot(np.zeros(len(levels)), levels, "ko", ms=4, label="input $Q_t$")
        ax.set_title(titles[panel])
        ax.set_ylabel(ylabel)
        ax.set_xlabel("$Y$")
        ax.set_ylim(bottom=0.0)
        ax.legend()
    fig.suptitle("Figure 5: pseudo-thermal energy flux up the bed (dotted drop at Y = 0: "
                 "wall loss)")
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def budget_table(data) -> list[str]:
    lines = ["| panel | M_t | Q_t | e_w | wall loss / Q_t | transferred into the bed | "
             "energy imbalance |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {panel} | {c['Mt']:g} | {c['Qt']:g} | {c['e_w']:g} | "
              f"{c['wall_loss'] / c['Qt']:.4f} | {c['transferred']:.4f} | "
              f"{c['imbalance']:.1e} |" for panel, c in study.flux_curves(data)]
    return lines


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.energy_flux(session, quick=quick)
    coarse = study.energy_flux(session, cells=data["cells"] // 2, quick=quick)
    conv = study.energy_flux_convergence(data, coarse)
    plot(data, out / "fig05_energy_flux.png")
    rows = [[panel, c["Mt"], c["Qt"], c["e_w"], Yk, q, q / c["Qt"]]
            for panel, c in study.flux_curves(data) for Yk, q in zip(data["Y"], c["flux"])]
    files.write_csv(out / "fig05_energy_flux.csv",
                    ["panel", "Mt", "Qt", "e_w", "Y", "upward_flux", "flux_over_Qt"], rows)
    verdicts = study.energy_flux_verdicts(data)
    return "\n".join([
        "## Figure 5: pseudo-thermal energy flux up the bed",
        "",
        "![fig05](fig05_energy_flux.png)",
        "",
        f"Data: `fig05_energy_flux.csv`. {len(study.flux_curves(data))} base states, "
        f"P{data['degree']} on {data['cells']} cells (grading {data['grading']:g}), "
        f"{data['runtime_s']:.2f} s including post-processing.",
        f"Self-convergence against {data['cells'] // 2} cells: largest change of the flux "
        f"{conv:.1e} Q_t. Energy balance (input = wall loss + dissipation): largest relative "
        f"imbalance {data['worst_imbalance']:.1e}; largest flux left at the top "
        f"{data['top']:.1e} Q_t.",
        "",
        *budget_table(data),
        "",
        "Section 3 on figure 5:",
        "",
        markdown(verdicts),
        "",
        f"'Almost the same', 'little' and 'mainly' read as: less than {study.LITTLE:g} times "
        f"the change e_w makes in panel (a). {summary(verdicts)}.",
    ])


if __name__ == "__main__":
    run_scene(scene)
