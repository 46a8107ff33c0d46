# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figures 3 and 4: solids fraction and temperature profiles
#
# The base-state solids fraction $v(Y)$ (paper figure 3) and granular temperature $T^*(Y)$
# (figure 4), (a) at $M_t = 3.5$ for several energy inputs $Q_t$ and (b) at $Q_t = 34.99$
# for several holdups $M_t$ (paper, section 3). The solids fraction rises from the plate to
# a maximum at $Y_c$ and falls towards the free surface; the thin dashed line joins the
# maxima of each family, as in the paper. The paper reads $Y_c = 0.7$-$0.9$, rising with
# $Q_t$ and slightly with $M_t$; the report states whether ours does
# (fem_granular.studies.base_state.profiles_verdicts).
#
# Run: `.venv/bin/python demos/fig03_04_profiles.py [--out results/]` (about 2 s, most of it
# loading dolfinx). Part of `fem-granular reproduce`.
#
# Each family is one continuation path (in $Q_t$ for (a), in $M_t$ for (b)). Temperature is
# plotted on a log axis: it falls by two orders of magnitude up the bed, and a linear axis
# would flatten the top half of every curve onto zero. Self-convergence: the same profiles on
# half as many cells; the report prints the largest relative change of $v$, $T^*$ and $Y_c$.

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import base_state as study
from fem_granular.studies.verdicts import claims
# -


# ## Figures
#
# One figure per field, panel (a) the $Q_t$ family and panel (b) the $M_t$ family.

def _panel(ax, Y, curves, field, varying, title, maxima):
    for c in curves:
        ax.plot(Y, c[field], label=f"${varying[0]}_t$ = {c[varying]:g}")
    if maxima:
        ax.plot([c["Yc"] for c in curves], [c["v_max"] for c in curves], "k--", lw=0.7,
                marker="o", ms=2.5, label="maxima of $v$")
    ax.set_xlabel("$Y$")
    ax.set_title(title)
    ax.legend()


def _figure(data, field, path, ylabel, title):
    fig, axes = figure(ncols=2, layout="constrained")
    _panel(axes[0, 0], data["Y"], data["a"], field, "Qt", f"(a) $M_t$ = {data['Mt_fixed']:g}",
           maxima=field == "v")
    _panel(axes[0, 1], data["Y"], data["b"], field, "Mt", f"(b) $Q_t$ = {data['Qt_fixed']:g}",
           maxima=field == "v")
    for ax in axes[0]:
        if field == "T":
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
    fig.suptitle(title)
    files.save_figure(fig, path)
    close(fig)


def plot(data, path_v, path_T):
    _figure(data, "v", path_v, "solids fraction $v$",
            "Figure 3: solids fraction up the bed (dashed: line of the maxima)")
    _figure(data, "T", path_T, "granular temperature $T^*$ (log scale)",
            "Figure 4: granular temperature up the bed")


# ## Scene
#
# Files, then the report section: the maxima, and the paper's statements checked.

def write_csv(data, out):
    rows = [[panel, c["Mt"], c["Qt"], Y, v, T] for panel in ("a", "b") for c in data[panel]
            for Y, v, T in zip(data["Y"], c["v"], c["T"])]
    files.write_csv(out / "fig03_04_profiles.csv", ["panel", "Mt", "Qt", "Y", "v", "T"], rows)
    rows = [[panel, c["Mt"], c["Qt"], c["Yc"], c["v_max"], c["H_over_dp"]]
            for panel in ("a", "b") for c in data[panel]]
    files.write_csv(out / "fig03_maxima.csv",
                    ["panel", "Mt", "Qt", "Y_c", "v_max", "H_over_dp"], rows)


def maxima_table(data) -> list[str]:
    lines = ["| panel | M_t | Q_t | Y_c | v_max | H/d_p |", "|---|---|---|---|---|---|"]
    lines += [f"| {panel} | {c['Mt']:g} | {c['Qt']:g} | {c['Yc']:.4f} | {c['v_max']:.4f} | "
              f"{c['H_over_dp']:.3f} |" for panel in ("a", "b") for c in data[panel]]
    return lines


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.profiles(session, quick=quick)
    coarse = study.profiles(session, cells=data["cells"] // 2, quick=quick)
    conv = study.profiles_convergence(data, coarse)
    plot(data, out / "fig03_solids_fraction.png", out / "fig04_temperature.png")
    write_csv(data, out)
    verdicts = study.profiles_verdicts(data)
    n = len(data["a"]) + len(data["b"])
    return "\n".join([
        "## Figures 3 and 4: solids fraction and temperature profiles",
        "",
        "![fig03](fig03_solids_fraction.png)",
        "",
        "![fig04](fig04_temperature.png)",
        "",
        f"Data: `fig03_04_profiles.csv` (profiles at {len(data['Y'])} heights), "
        f"`fig03_maxima.csv`. {n} base states on two continuation paths, P{data['degree']} on "
        f"{data['cells']} cells (grading {data['grading']:g}), {data['runtime_s']:.2f} s "
        "including post-processing. Temperature is on a log axis.",
        f"Self-convergence against {data['cells'] // 2} cells: largest relative change "
        f"{conv['v']:.1e} in v, {conv['T']:.1e} in T*, largest change of Y_c {conv['Yc']:.1e}.",
        "",
        "Solids-fraction maxima (the dashed lines of figure 3):",
        "",
        *maxima_table(data),
        "",
        *claims("Section 3 on figures 3 and 4:", verdicts),
    ])


if __name__ == "__main__":
    run_scene(scene)
