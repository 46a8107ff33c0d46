# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 2: bed height against energy input
#
# The expanded height $H$ of the layer as a function of the energy input $Q_t$ for several
# mass holdups $M_t$ (paper, section 3, figure 2). The paper: a higher holdup gives a taller
# bed at small $Q_t$, and at large $Q_t$ the heights are almost the same. The report measures
# both from the computed curves (fem_granular.studies.base_state.bed_height_verdicts): the
# order of the curves at the smallest $Q_t$, and their spread at the smallest and the
# largest $Q_t$ (converging or fanning out).
#
# Run: `.venv/bin/python demos/fig02_bed_height.py [--out results/]` (about 2 s; most of it
# is loading dolfinx). Part of `fem-granular reproduce`.
#
# Each curve is a continuation path in $Q_t$: every base state starts Newton from the
# previous one, and the compiled form is reused (only `fem.Constant` values change).
# Self-convergence: the same curves on half as many cells; the report prints the largest
# relative difference in $H$.

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import base_state as study
from fem_granular.studies.verdicts import claims

D_P = 5e-4      # the particle diameter of the secondary axis (m)
# -


# ## Figure

def plot(data, path, d_p=D_P):
    fig, axes = figure()
    ax = axes[0, 0]
    for Mt, H in zip(data["Mt"], data["H_over_dp"]):
        ax.plot(data["Qt"], H, label=f"$M_t$ = {Mt:g}")
    ax.set_xlabel("$Q_t$")
    ax.set_ylabel("$H/d_p$")
    ax.set_title("Figure 2: bed height against energy input")
    ax.legend()
    right = ax.secondary_yaxis("right", functions=(lambda h: h * d_p * 100,
                                                   lambda c: c / (d_p * 100)))
    right.set_ylabel("$H$ (cm) for $d_p$ = 0.5 mm")
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.bed_height(session, quick=quick)
    coarse = study.bed_height(session, cells=data["cells"] // 2, quick=quick)
    err = study.bed_height_convergence(data, coarse)
    plot(data, out / "fig02_bed_height.png")
    rows = [[Mt, Qt, H] for Mt, Hs in zip(data["Mt"], data["H_over_dp"])
            for Qt, H in zip(data["Qt"], Hs)]
    files.write_csv(out / "fig02_bed_height.csv", ["Mt", "Qt", "H_over_dp"], rows)
    verdicts = study.bed_height_verdicts(data)
    per_state = 1e3 * data["runtime_s"] / data["H_over_dp"].size
    return "\n".join([
        "## Figure 2: bed height against energy input",
        "",
        "![fig02](fig02_bed_height.png)",
        "",
        f"Data: `fig02_bed_height.csv`. {len(data['Mt'])} continuation paths of "
        f"{len(data['Qt'])} points, P{data['degree']} on {data['cells']} cells, "
        f"{data['runtime_s']:.2f} s ({per_state:.1f} ms per base state).",
        f"Self-convergence: largest relative change of H against {data['cells'] // 2} cells: "
        f"{err:.1e}.",
        "",
        *claims("Section 3 on figure 2 (the spread of H over M_t is (max - min) / min; the "
                "paper's figure gives no numbers to compare):", verdicts),
    ])


if __name__ == "__main__":
    run_scene(scene)
