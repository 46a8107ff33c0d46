# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 6: a nearly elastic plate against a dissipative one
#
# At $M_t = 3.5$ the paper (section 3, figure 6) compares a nearly elastic plate,
# $e_w = 0.97$ at $Q_t = 23.32$, with a dissipative one, $e_w = 0.5$ at $Q_t = 69.97$, and
# says their solids-fraction and temperature profiles are "the same": the elastic plate needs
# less input for the same bed because it loses less of it. We plot both pairs of profiles
# and report how far apart they are, as computed; nothing is adjusted.
#
# Going beyond the paper: we also find, by root finding in $Q_t$ (`scipy.optimize.brentq`),
# the input at $e_w = 0.97$ whose bed height equals that of the $e_w = 0.5$ case, and report
# the profile difference there. If the two plates differed only in how much of the input
# they absorb, this matched pair would coincide. The verdicts (profiles the same, fluxes the
# same) are fem_granular.studies.base_state.source_sink_verdicts, judged against the
# discretisation error.
#
# Run: `.venv/bin/python demos/fig06_source_sink.py [--out results/]` (about 2 s, most of it
# loading dolfinx). Part of `fem-granular reproduce`.
#
# Self-convergence: the same comparison on half as many cells.

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import base_state as study
from fem_granular.studies.verdicts import markdown, summary

CASES = {"sink": "paper, dissipative plate", "source": "paper, nearly elastic plate",
         "matched": "same H (brentq), nearly elastic plate"}
# -


# ## Figure

def plot(data, path):
    Y = data["Y"]
    fig, axes = figure(ncols=2)
    styles = [("sink", "-", "C0"), ("source", "--", "C3"), ("matched", ":", "k")]
    for key, ls, color in styles:
        c = data[key]
        label = f"$e_w$ = {c['e_w']:g}, $Q_t$ = {c['Qt']:.6g}"
        if key == "matched":
            label += " (same H, beyond the paper)"
        axes[0, 0].plot(Y, c["v"], ls=ls, color=color, label=label)
        axes[0, 1].plot(Y, c["T"], ls=ls, color=color, label=label)
    axes[0, 0].set_ylabel("solids fraction $v$")
    axes[0, 1].set_ylabel("granular temperature $T^*$ (log scale)")
    axes[0, 1].set_yscale("log")
    axes[0, 0].set_title("(a) solids fraction")
    axes[0, 1].set_title("(b) granular temperature")
    for ax in axes[0]:
        ax.set_xlabel("$Y$")
    # The curves fill both panels; one legend below them hides nothing.
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="upper center", ncol=3,
               bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(f"Figure 6: nearly elastic against dissipative plate, $M_t$ = {data['Mt']:g}")
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def write_csv(data, out):
    rows = [[key, data[key]["e_w"], data[key]["Qt"], Y, data[key]["v"][i], data[key]["T"][i]]
            for key in CASES for i, Y in enumerate(data["Y"])]
    files.write_csv(out / "fig06_source_sink.csv", ["case", "e_w", "Qt", "Y", "v", "T"], rows)


def cases_table(data) -> list[str]:
    lines = ["| case | e_w | Q_t | H/d_p | flux into the bed (Q_t - wall loss) |",
             "|---|---|---|---|---|"]
    lines += [f"| {name} | {data[key]['e_w']:g} | {data[key]['Qt']:.6g} | "
              f"{data[key]['H_over_dp']:.5f} | {data[key]['into_bed']:.4f} |"
              for key, name in CASES.items()]
    return lines


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.source_sink(session, quick=quick)
    coarse = study.source_sink(session, cells=data["cells"] // 2, quick=quick)
    conv = study.source_sink_convergence(data, coarse)
    plot(data, out / "fig06_source_sink.png")
    write_csv(data, out)
    verdicts = study.source_sink_verdicts(data, conv)
    return "\n".join([
        "## Figure 6: nearly elastic against dissipative plate",
        "",
        "![fig06](fig06_source_sink.png)",
        "",
        f"Data: `fig06_source_sink.csv`. M_t = {data['Mt']:g}, P{data['degree']} on "
        f"{data['cells']} cells (grading {data['grading']:g}); the paper's pair took "
        f"{data['pair_runtime_s']:.3f} s, the whole comparison with root finding "
        f"{data['runtime_s']:.2f} s.",
        f"Self-convergence: largest relative change of any profile on {data['cells'] // 2} "
        f"cells {conv:.1e}; the matched Q_t there is {coarse['matched']['Qt']:.8g} "
        f"(here {data['matched']['Qt']:.8g}).",
        "",
        *cases_table(data),
        "",
        "Section 3 on figure 6, and beyond the paper the nearly elastic plate at the Q_t of "
        "equal bed height (the discretisation error is the self-convergence above):",
        "",
        markdown(verdicts, digits=6),
        "",
        summary(verdicts) + ".",
    ])


if __name__ == "__main__":
    run_scene(scene)
