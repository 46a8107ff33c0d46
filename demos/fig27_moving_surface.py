# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # The free surface that moves: figures 8, 9, the neutral curves and the dominant pattern
#
# The paper imposes the top conditions at the fixed height $Y = 1$ and has no kinematic
# condition, so a perturbation with $V(1) \ne 0$ carries mass $v_0(1) V(1)$ out through the
# surface as through a leaky lid. With a surface $Y = 1 + \eta$ that moves with the layer
# ($\eta_t = V(1)$, each top condition carried to the displaced surface: `--surface
# moving`, forms/surface.py, fem_granular/eigen/moving_surface.py) every mode conserves mass.
# This scene puts the two theories side by side, on the same operating points: the mass
# balance of the leading modes, figure 8 (the map of the chiefs), figure 9 at A and B, the
# neutral points along $M_t = 3$ and $4.75$, and the dominant mode's $(X, Y)$ pattern of
# $v'$ at B with the surface line. The study is fem_granular.studies.moving_surface (its
# docstring says how the moving surface's K search differs from the flat one's, and why).
#
# Run: `.venv/bin/python demos/fig27_moving_surface.py [--out results/] [--quick]`: about
# 3 minutes on 2 cores (the two diagrams about two thirds of it); less when the flat
# diagram's points are in OUT/cache from figure 8. `--quick`: about 1 minute (a 4 x 7 grid).
# Resolution: the diagram's (P4 on 16 cells, grading 3) with the error estimate of every
# chief against 8 cells, and a check of the moving chiefs against P4 on 48 cells at four
# points; the dispersion, mass balances and patterns use the CLI default (P3, 48 cells).

# +
from pathlib import Path

import numpy as np

from fem_granular.core import SWEEP_RESOLUTION, files
from fem_granular.core.paper import POINT_A, POINT_B
from fem_granular.core.plotting import close, figure
from fem_granular.diagram import label_contours
from fem_granular.studies import Session, run_scene
from fem_granular.studies import moving_surface as study
from fem_granular.studies.verdicts import markdown, table

SURFACES = study.SURFACES
POINTS = {"A": POINT_A, "B": POINT_B}
# -


def plot_diagrams(data, path):
    fig, axes = figure(ncols=2, width=5.2, height=4.6, constrained_layout=True)
    levels = [-0.4, -0.2, -0.1, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4]
    for ax, s in zip(axes[0], SURFACES):
        d = data["diagrams"][s]
        X, Y = np.meshgrid(d.Mt, d.Qt, indexing="ij")
        L, S, dom = d.field("L"), d.field("S"), d.field("dominant")
        labelled = [ax.contour(X, Y, f, levels=levels, colors=c, linewidths=w)
                    for f, c, w in ((L, "0.45", 2.0), (S, "C0", 0.8)) if f.count() > 3]
        if dom.count() > 3:
            ax.contour(X, Y, dom, levels=[0.0], colors="k", linewidths=2.2)
        avoid = [(Mt, c.Qt) for (s_, Mt), line in data["lines"].items() if s_ == s
                 for c in line.crossings]
        ax.plot([a[0] for a in avoid], [a[1] for a in avoid], "ko", ms=5, mfc="w")
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        for name, (Mt, Qt) in POINTS.items():
            ax.plot([Mt], [Qt], "k*", ms=10)
            ax.annotate(name, (Mt, Qt), xytext=(5, 4), textcoords="offset points")
            # the marker and its letter (up and right of it)
            avoid += [(Mt, Qt), (Mt + 0.03 * (x1 - x0), Qt + 0.03 * (y1 - y0))]
        label_contours(ax, labelled, avoid)
        ax.set(xlabel="$M_t$", ylabel="$Q_t$")
        ax.set_title(f"{s} surface: L (grey), S (blue), neutral (black)", fontsize=9)
    files.save_figure(fig, path)
    close(fig)


def plot_dispersion(data, path):
    fig, axes = figure(ncols=2, nrows=2, width=4.6, height=3.2, constrained_layout=True)
    style = {"flat": ("C0", "-"), "moving": ("C3", "--")}
    for col, (name, (Mt, Qt)) in enumerate(POINTS.items()):
        top, bottom = axes[0, col], axes[1, col]
        for s in SURFACES:
            d, (color, ls) = data["dispersion"][s, name], style[s]
            top.plot(d.K, [e.re for e in d.leading], color=color, ls=ls, label=s)
            bottom.plot(d.K, [abs(e.im) for e in d.leading], color=color, ls=ls, label=s)
            for c in d.chiefs:
                top.plot([c.K], [c.re], "o" if c.set == "L" else "s", mfc="none", mec=color, ms=7)
        top.axhline(0.0, color="0.5", lw=0.8)
        top.set_title(f"{name}: $M_t$ = {Mt:g}, $Q_t$ = {Qt:g}", fontsize=9)
        top.set_ylabel(r"$\Omega_r$ of the leading mode")
        bottom.set(ylabel=r"$|\Omega_i|$", xlabel="$K_x$")
        top.legend(title="chiefs: o L, [] S", fontsize=7, title_fontsize=7)
    files.save_figure(fig, path)
    close(fig)


def plot_patterns(data, path, lift=0.08):
    pats = data["patterns"]
    fig, axes = figure(ncols=len(pats), width=4.8, height=3.4, constrained_layout=True)
    for ax, (s, p) in zip(axes[0], pats.items()):
        lam = 2 * np.pi / p["K"]
        X = np.linspace(0.0, 2 * lam, 161)
        field = np.real(p["nu"][:, None] * np.exp(1j * p["K"] * X[None, :]))
        scale = np.max(np.abs(field))
        ax.grid(False)
        m = ax.pcolormesh(X / lam, p["Y"], field / scale, cmap="gray_r", vmin=-1, vmax=1,
                          shading="auto")
        if p["eta"] is not None:
            # the surface Y = 1 + eta(X), eta scaled with the same factor as v' and lifted
            surf = 1.0 + lift * np.real(p["eta"] * np.exp(1j * p["K"] * X)) / scale
            ax.plot(X / lam, surf, color="C3", lw=1.5, label=r"$1 + a\,\eta(X)$")
            ax.legend(loc="lower right", fontsize=7)
        ax.set(ylim=(0.0, 1.0 + 2 * lift), xlabel=r"$X / \lambda_x$", ylabel="$Y$")
        kind = "standing" if p["omega"].imag == 0 else "travelling"
        ax.set_title(f"{s}: {p['set']}, $K_x$ = {p['K']:.3f} ({kind})", fontsize=9)
        fig.colorbar(m, ax=ax, label=r"Re $v'$ (scaled; dark = dense)")
    files.save_figure(fig, path)
    close(fig)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.compute(session, quick=quick, cache_dir=out / "cache")
    plot_diagrams(data, out / "fig27_moving_surface_diagram.png")
    plot_dispersion(data, out / "fig27_moving_surface_dispersion.png")
    plot_patterns(data, out / "fig27_moving_surface_pattern.png")
    d = data["diagrams"]
    files.write_csv(out / "fig27_moving_surface.csv",
                    ["surface", "Mt", "Qt", "L_re", "S_re", "S_K", "dominant"], study.csv_rows(d))
    Mt, Qt = d["flat"].Mt, d["flat"].Qt
    counts = {s: study.grid_counts(d[s]) for s in SURFACES}
    lines = [
        "## The moving free surface: figures 8 and 9, neutral curves, dominant pattern", "",
        "The paper's linear theory (flat surface, top conditions at Y = 1, no kinematic "
        "condition) beside the mass-conserving one (`--surface moving`: eta_t = V(1), top "
        "conditions carried to Y = 1 + eta), on the same operating points.", "",
        "**Mass.** The column mass balance Omega (int v' dY + v0(1) eta) + i K_x int v0 U dY = 0 "
        "of the leading mode that has a solids fraction (P3, 48 cells; eta = 0 for the flat "
        "surface), at K_x = 0 and at each surface's dominant K_x: its defect is the modulus of "
        "the sum over the sum of the terms' moduli, 0 when mass is conserved and 1 when nothing "
        "balances the flux through the lid (at K_x = 0, |int v' + v0(1) eta| / (int |v'| + "
        "v0(1) |eta|); a flat mode with v' of one sign has 1). Eigenvectors have unit L2 "
        "norm, so |eta| compares with the fields.", "",
        table(study.MASS_HEADER, study.mass_rows(data)), "",
        "![fig27 diagram](fig27_moving_surface_diagram.png)", "",
        f"Figure 8, both surfaces ({len(Mt)} x {len(Qt)} points, M_t {Mt[0]:g}-{Mt[-1]:g}, Q_t "
        f"{Qt[0]:g}-{Qt[-1]:g}; " + ("figure 8's grid" if not quick else "the --quick grid")
        + f"); P{SWEEP_RESOLUTION.degree} on {SWEEP_RESOLUTION.cells} cells; black circles: "
        "neutral points found by root finding on the lines below. Set S is chief at "
        f"{counts['flat']['S']} (flat) and {counts['moving']['S']} (moving) points. Data: "
        "`fig27_moving_surface.csv`.", "",
        "![fig27 dispersion](fig27_moving_surface_dispersion.png)", "",
        *[f"- Figure 9 at {n}: {study.dispersion_text(data, n)}." for n in POINTS], "",
        "![fig27 pattern](fig27_moving_surface_pattern.png)", "",
        "Dominant mode at B, Re{v'(Y) exp(i K_x X)} over two wavelengths (each scaled to its "
        "largest |v'|); the red line is the moving surface 1 + a eta(X) with eta scaled by the "
        "same factor and a = 0.08 for visibility. "
        + " ".join(study.pattern_text(s, p) for s, p in data["patterns"].items()), "",
        "Resolution: largest error estimate of a chief over the grid (against "
        f"{SWEEP_RESOLUTION.cells // 2} cells) {d['flat'].max_error_estimate():.1e} (flat), "
        f"{d['moving'].max_error_estimate():.1e} (moving).", "",
        markdown(study.verdicts(data)), "",
        study.runtime_text(data)]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
