# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 15: eigenvectors of the layer mode at point A
#
# The eigenvector $(V_e, v_e, T_e)(Y)$ of the dominant eigenvalue at point A
# $(M_t, Q_t) = (3.0, 19.83)$, $K_x = 0$ (paper, section 5, figure 15): the vertical
# velocity, solids fraction and granular temperature of the perturbation against height.
# Solid lines are real parts, dashed lines moduli (at $K_x = 0$ the eigenvalue is real and
# the phase convention makes the vector real, so they coincide up to sign).
#
# The paper's statements, each checked on our vector with numbers in the report: $T_e$ is
# larger than $v_e$ and $V_e$ is the smallest; $|T_e|$ decreases from bottom to top and
# $|v_e|$ increases with height; $V_e$ is zero at the plate and largest at the free
# surface; the real part of $U_e$ is zero.
#
# Magnitudes depend on the normalisation. Ours (fem_granular.eigen.problem.normalise): unit L2
# norm over the layer of all fields together, $\int_0^1 (|U_e|^2 + |V_e|^2 + |v_e|^2 +
# |T_e|^2)\,dY = 1$, phase chosen so that $v_e$ is real and positive where its modulus is
# largest. The paper does not state its normalisation, so only ratios and shapes compare.
#
# Run: `.venv/bin/python demos/fig15_eigenvectors.py [--out results/]` (about 3 s). Part
# of `fem-granular reproduce`. Self-convergence: the same vector on half the cells (same
# normalisation), largest difference per field relative to that field's maximum.

# +
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import eigenvectors as ev
from fem_granular.studies.verdicts import markdown

FIELDS = ("V", "nu", "T")
LABELS = {"U": "$U_e$", "V": "$V_e$", "nu": "$v_e$", "T": "$T_e$"}
NAMES = {"U": "horizontal velocity", "V": "vertical velocity", "nu": "solids fraction",
         "T": "granular temperature"}
# -


# ## Figure
#
# One panel per field: the three differ by orders of magnitude, a common axis would show
# only $T_e$.

def plot(data, path):
    Y, f = data["Y"], data["fields"]
    fig, axes = figure(ncols=3, width=4.2, height=4.2)
    for ax, k in zip(axes[0], FIELDS):
        ax.plot(Y, f[k].real, color="C0", label=f"Re {LABELS[k]}")
        ax.plot(Y, np.abs(f[k]), color="C3", ls="--", label=f"|{LABELS[k]}|")
        ax.set_xlabel("$Y$")
        ax.set_ylabel(f"{LABELS[k]} (normalised eigenvector)")
        ax.set_title(f"{LABELS[k]}: {NAMES[k]}")
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 3))
        ax.legend()
    e = data["eigenvalue"]
    fig.suptitle(f"Figure 15: eigenvector of the dominant eigenvalue at point A, "
                 f"$(M_t, Q_t)$ = ({data['Mt']:g}, {data['Qt']:g}), $K_x$ = {data['K']:g}, "
                 f"$\\Omega$ = {e.re:.5f}\n(unit L2 norm over all fields, $v_e$ real "
                 "positive at its maximum)", fontsize=10)
    fig.tight_layout()
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def write_csv(data, path):
    f = data["fields"]
    rows = [[Y] + [x for k in ("U", "V", "nu", "T") for x in (f[k][i].real, f[k][i].imag)]
            for i, Y in enumerate(data["Y"])]
    files.write_csv(path, ["Y", "Re_U", "Im_U", "Re_V", "Im_V", "Re_nu", "Im_nu", "Re_T",
                           "Im_T"], rows)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Y = ev.Y_PLOT[::4] if quick else ev.Y_PLOT
    data = ev.fig15_compute(Y=Y, session=session)
    coarse = ev.fig15_compute(Y=Y, cells=data["cells"] // 2, session=session)
    conv = ev.fig15_convergence(data, coarse)
    plot(data, out / "fig15_eigenvectors.png")
    write_csv(data, out / "fig15_eigenvectors.csv")
    e = data["eigenvalue"]
    return "\n".join([
        "## Figure 15: eigenvectors at point A, K_x = 0",
        "",
        "![fig15](fig15_eigenvectors.png)",
        "",
        f"Data: `fig15_eigenvectors.csv` (real and imaginary parts of U_e, V_e, v_e, T_e at "
        f"{len(Y)} heights). Dominant eigenvalue Omega = {e.re:.6f} "
        f"(error estimate {e.error_estimate:.1e}), P3/P2 on {data['cells']} cells, "
        f"{data['runtime_s']:.2f} s. Normalisation: unit L2 norm over the layer of all four "
        "fields together, v_e real and positive at its largest modulus; the paper does not "
        "give its normalisation, so only orderings and shapes are compared.",
        f"Self-convergence against {data['cells'] // 2} cells: Omega changes by "
        f"{conv['omega']:.1e}; largest change relative to the field's maximum "
        f"{conv['V']:.1e} (V_e), {conv['nu']:.1e} (v_e), {conv['T']:.1e} (T_e).",
        "",
        "The paper's statements on figure 15 (section 5):",
        "",
        markdown(ev.fig15_verdicts(data)),
    ])


if __name__ == "__main__":
    run_scene(scene)
