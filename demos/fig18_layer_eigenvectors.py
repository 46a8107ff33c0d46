# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 18: the layer mode's solids fraction for several energy inputs
#
# The solids-fraction component $v_e(Y)$ of the eigenvector of the leading eigenvalue at
# $K_x = 0$ (the layer mode, dominant at $M_t = 3.0$) for $Q_t = 23.32, 29.15, 34.99,
# 46.65$, curves a' to d' (paper, section 5, figure 18). The paper: at low $Q_t$ (a') $v_e$
# rises with height and then changes little; with more energy it forms a peak in the middle
# of the bed (b', c', d'). The report gives, per curve, the eigenvalue with its error
# estimate, the height of the maximum of $|v_e|$ and how far $|v_e|$ falls from its maximum
# to the free surface (0 % = levels off, large = a mid-bed peak).
#
# Normalisation (fem_granular.eigen.problem.normalise): unit L2 norm of all fields together,
# $v_e$ real and positive at its largest modulus. As $Q_t$ grows, $T_e$ takes a larger share
# of the norm, so the panel (b) shows $v_e / \max|v_e|$ for the shapes alone.
#
# Run: `.venv/bin/python demos/fig18_layer_eigenvectors.py [--out results/]` (about 3 s).
# Part of `fem-granular reproduce`. Self-convergence: the same curves on half the cells.

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import eigenvectors as ev
from fem_granular.studies.verdicts import markdown
# -


# ## Figure

def plot(data, path):
    Y = data["Y"]
    fig, axes = figure(ncols=2, width=5.6, height=4.4)
    for i, c in enumerate(data["curves"]):
        lab = f"({c['name']}) $Q_t$ = {c['Qt']:g}, $\\Omega$ = {c['eigenvalue'].re:.4f}"
        axes[0, 0].plot(Y, c["v"].real, label=lab)
        line, = axes[0, 1].plot(Y, c["v"].real / c["v_max"], label=lab)
        # The maxima lie within a few hundredths in Y: rings of growing size keep each visible.
        axes[0, 1].plot([c["Y_max"]], [1.0], "o", color=line.get_color(), mfc="none", mew=1.2,
                        ms=4 + 3 * i)
    axes[0, 0].set_ylabel("$v_e$ (unit L2 norm over all fields)")
    axes[0, 0].set_title("(a) $v_e$ as normalised")
    axes[0, 1].set_ylabel(r"$v_e / \max|v_e|$")
    axes[0, 1].set_title(r"(b) scaled to its maximum (rings: $\max|v_e|$)")
    for ax in axes[0]:
        ax.set_xlabel("$Y$")
    # One legend for both panels, below them: inside either panel it would cover curves.
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9,
               frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(f"Figure 18: solids-fraction eigenvector of the layer mode ($K_x$ = 0), "
                 f"$M_t$ = {data['Mt']:g}")
    fig.tight_layout(rect=(0.0, 0.07, 1.0, 1.0))
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def write_csv(data, path):
    rows = [[c["name"], c["Mt"], c["Qt"], Y, v.real, v.imag]
            for c in data["curves"] for Y, v in zip(data["Y"], c["v"])]
    files.write_csv(path, ["curve", "Mt", "Qt", "Y", "Re_nu", "Im_nu"], rows)


def table(data) -> list[str]:
    lines = ["| curve | Q_t | Omega | error estimate | Y of max \\|v_e\\| "
             "| \\|v_e\\| plate / max / top | fall from max to top | shape |",
             "|---|---|---|---|---|---|---|---|"]
    for c in data["curves"]:
        e = c["eigenvalue"]
        lines.append(f"| {c['name']} | {c['Qt']:g} | {e.re:+.6f} | {e.error_estimate:.1e} | "
                     f"{c['Y_max']:.3f} | {c['v_plate']:.4f} / {c['v_max']:.4f} / "
                     f"{c['v_top']:.4f} | {100 * c['drop_to_top']:.1f} % | {ev.shape(c)} |")
    return lines


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Y = ev.Y_PLOT[::4] if quick else ev.Y_PLOT
    data = ev.fig18_compute(Y=Y, session=session)
    coarse = ev.fig18_compute(Y=Y, cells=data["cells"] // 2, session=session)
    conv = ev.fig18_convergence(data, coarse)
    plot(data, out / "fig18_layer_eigenvectors.png")
    write_csv(data, out / "fig18_layer_eigenvectors.csv")
    return "\n".join([
        "## Figure 18: layer-mode eigenvector v_e at M_t = 3.0 for several Q_t",
        "",
        "![fig18](fig18_layer_eigenvectors.png)",
        "",
        f"Data: `fig18_layer_eigenvectors.csv`. Leading eigenvalue at K_x = 0 and its "
        f"eigenvector, P3/P2 on {data['cells']} cells, {data['runtime_s']:.2f} s for the four "
        "points (base states included). Normalisation: unit L2 norm over all fields, v_e "
        "real and positive at its largest modulus.",
        f"Self-convergence against {data['cells'] // 2} cells: eigenvalues change by at most "
        f"{conv['omega']:.1e}, v_e by at most {conv['v']:.1e} of its maximum, the height of "
        f"the maximum by {conv['Y_max']:.1e}.",
        "",
        *table(data),
        "",
        "The paper's shapes (section 5), against ours:",
        "",
        markdown(ev.fig18_verdicts(data)),
    ])


if __name__ == "__main__":
    run_scene(scene)
