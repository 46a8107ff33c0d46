# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figures 20 and 21: three-dimensional perturbations at point A
#
# With the perturbation of eq (20), proportional to $e^{i K_x X + i K_z Z}$ and carrying the
# third velocity component $W_e$, the leading growth rate $\Omega_r$ at point A,
# $(M_t, Q_t) = (3.0, 19.83)$, is plotted against $K_x$ for several $K_z$ (paper figure 20)
# and as contours in the $(K_x, K_z)$ plane (figure 21). The paper: $K_z$ changes the shape of
# the $\Omega_r$-$K_x$ curves, but the contours are circles about the origin: $\Omega$ depends
# on $|K|$ only, as it must for a layer that is unbounded and isotropic in $(X, Z)$. The
# report measures that isotropy directly, eigenvalues along rays at several angles against
# the in-plane eigenvalue at the same $|K|$, and the dotted lines of figure 20 are the
# $K_z = 0$ eigenvalue computed at $|K| = \sqrt{K_x^2 + K_z^2}$ for every point of the
# curves, so the largest difference between a curve and its dotted line is measured. The
# paper's conclusion that $K_z$ "does not change the nature of the stability diagram" is
# checked at A: the largest $\Omega_r$ over every computed $K_z > 0$ against the largest
# over $K_z = 0$, and the sign of each (fem_granular.studies.three_d).
#
# Run: `.venv/bin/python demos/fig20_21_three_d.py [--out results/]` (about 35 s: some 1600
# eigenproblems with five fields on two meshes). Part of `fem-granular reproduce`; the
# $K_z = 0$ curve is the dispersion scan of figure 9 at A, reused from the session.

# +
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import three_d as study
from fem_granular.studies.verdicts import claims
# -


def _re(vals):
    return np.array([np.nan if e is None else e.re for e in vals])


# ## Figures

def plot(data, path20, path21):
    Kx = data["Kx"]
    fig, axes = figure(height=4.6)
    ax = axes[0, 0]
    ax.plot(Kx, _re(data["in_plane"]), color="0.6", lw=3.0, alpha=0.5,
            label="in-plane problem (fig. 9), $K_z$ = 0")
    for i, (kz, vals) in enumerate(data["curves"].items()):
        ax.plot(Kx, _re(vals), color=f"C{i}", label=f"$K_z$ = {kz:g}")
        if kz > 0:
            ax.plot(Kx, _re(data["at_radius"][kz]), ":", color="k", lw=0.9,
                    label=r"$K_z = 0$ at $|K| = (K_x^2 + K_z^2)^{1/2}$" if i == 1 else None)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("$K_x$")
    ax.set_ylabel(r"leading $\Omega_r$")
    ax.set_title(f"Figure 20: effect of $K_z$, $(M_t, Q_t)$ = ({data['Mt']:g}, {data['Qt']:g})")
    ax.legend()
    files.save_figure(fig, path20)
    close(fig)

    P = data["plane"]
    Z = np.array([_re(row) for row in data["grid"]])
    fig, axes = figure(width=5.6, height=5.0)
    ax = axes[0, 0]
    cf = ax.contourf(P, P, Z, levels=20, cmap="viridis")
    t = np.linspace(0.0, np.pi / 2, 100)
    # The |K| circles first, dotted near-white, so the contours (circles themselves) stay
    # visible on top; contours all solid (matplotlib would dash the negative ones).
    for r in (1.0, 2.0, 3.0):
        ax.plot(r * np.cos(t), r * np.sin(t), ls=(0, (1, 2)), color="0.92", lw=1.3, zorder=2)
    cs = ax.contour(P, P, Z, levels=10, colors="k", linewidths=0.6, linestyles="solid",
                    zorder=3)
    ax.clabel(cs, fmt="%.2f", fontsize=7)
    ax.set_aspect("equal")
    ax.set_xlim(P[0], P[-1])
    ax.set_ylim(P[0], P[-1])
    ax.set_xlabel("$K_x$")
    ax.set_ylabel("$K_z$")
    ax.grid(False)
    fig.colorbar(cf, ax=ax, label=r"leading $\Omega_r$", shrink=0.85)
    ax.set_title("Figure 21: $\\Omega_r$ in the $(K_x, K_z)$ plane at A\n(black: contours of "
                 "$\\Omega_r$; dotted white: circles $|K|$ = 1, 2, 3)", fontsize=10)
    files.save_figure(fig, path21)
    close(fig)


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.compute(session, quick=quick)
    plot(data, out / "fig20_kz_curves.png", out / "fig21_kx_kz_contours.png")
    rows = [[kz, kx, e.re, e.im, e.error_estimate] for kz, vals in data["curves"].items()
            for kx, e in zip(data["Kx"], vals) if e is not None]
    files.write_csv(out / "fig20_kz_curves.csv", ["Kz", "Kx", "re", "im", "error_estimate"], rows)
    rows = [[kx, kz, e.re, e.im, e.error_estimate] for kz, row in zip(data["plane"], data["grid"])
            for kx, e in zip(data["plane"], row) if e is not None]
    files.write_csv(out / "fig21_plane.csv", ["Kx", "Kz", "re", "im", "error_estimate"], rows)
    n, t = study.summary_numbers(data), data["times"]
    verdicts = study.verdicts(data)
    maxima = "; ".join(f"K_z = {kz:g}: max Omega_r = {re:.5f} at K_x = {kx:g}"
                       for kz, (re, kx) in n["maxima"].items())
    return "\n".join([
        "## Figures 20 and 21: three-dimensional perturbations at point A",
        "",
        "![fig20](fig20_kz_curves.png)",
        "",
        "![fig21](fig21_kx_kz_contours.png)",
        "",
        f"Leading eigenvalue of the five-field problem (U, V, W, v', T') at (M_t, Q_t) = "
        f"({data['Mt']:g}, {data['Qt']:g}), K_z = 0 included; the grey band is the in-plane "
        f"problem's (figure 9). P3/P2 on {data['cells']} cells; error estimates against "
        f"{data['cells'] // 2} cells (largest {n['worst_estimate']:.1e}); {n['unconverged']} of "
        f"the points had no converged eigenvalue (left blank). Run time: curves "
        f"{t['curves']:.1f} s ({len(data['Kx'])} K_x x {len(data['curves'])} K_z), plane "
        f"{t['plane']:.1f} s ({len(data['plane']) ** 2} points, shared ones reused), rays "
        f"{t['rays']:.1f} s. Data: `fig20_kz_curves.csv`, `fig21_plane.csv`.",
        "",
        *claims(f"Maxima of figure 20's curves: {maxima}.", verdicts),
    ])


if __name__ == "__main__":
    run_scene(scene)
