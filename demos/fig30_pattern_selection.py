# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Beyond the paper: which pattern near onset
#
# The paper leaves "the principles for pattern selection" open. At the stationary onset of the
# layer with its surface moving, `fem-granular wnl` derives the amplitude equations of the
# critical modes from the residual of `forms/` (its second and third derivatives in waves of
# several wave vectors, solvability with the adjoint): the Landau coefficient of stripes, the
# quadratic coefficient of hexagons (the layer has no up-down symmetry) and the coupling of two
# modes at an angle. Here they are tabulated along $M_t = 3$ and $4.75$ and checked against the
# nonlinear $(X, Y)$ layer of figure 29: (a) the stripes' Landau coefficient as the layer
# measures it, $d \ln h_1/dt = \sigma + g_h h_1^2$, at every run above onset, with the expansion
# that keeps the growth rate, and its limit at the onset; (b) the stripes' branch $h_1^2$
# against $Q_t$; (c) the coupling $g(\theta)$ of two modes at angle $\theta$.
#
# Run: `.venv/bin/python demos/fig30_pattern_selection.py [--out results/]`. It reuses the
# layer runs of figure 29 (`OUT/cache/layer/`, hours the first time) and adds two (about ten
# minutes; `--quick`: figure 29's quick runs); the coefficients take under a minute. Part of
# `fem-granular reproduce`.

# +
import math
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import layer_onset
from fem_granular.studies import pattern_selection as study
from fem_granular.studies import run_scene
from fem_granular.studies.verdicts import claims, table
# -


def plot(data, path):
    fig, ax = figure(ncols=3, width=2.45, height=2.7)
    a, b, c = ax[0]
    Qt_c = data["Qt_c"]
    t3 = data["tables"][3.0]
    curve = data["curve"]
    up = curve["Qt"] >= Qt_c
    a.plot(curve["Qt"][up], curve["g_h"][up], "k-", lw=0.9, label="growing stripe")
    fits = study.layer_fits(data)
    a.errorbar([q for q, _ in fits], [f["g"] for _, f in fits], yerr=[f["g_err"] for _, f in fits],
               fmt="o", ms=3.5, color="C0", label="layer, nx 8")
    fine = data["runs"].get("above_46_nx16", {}).get("quintic")
    if fine:
        a.plot([46.0], [fine["g"]], "s", mfc="none", ms=6, color="C1", label="layer, nx 16")
    a.plot([Qt_c], [t3["landau_stripes"] / 4], "*", ms=9, color="C3",
           label="onset: g / 4")
    a.set_xlabel("$Q_t$")
    a.set_ylabel("$g_h$ in $d\\ln h_1/dt = \\sigma + g_h h_1^2$")
    # the curve falls from the upper left: the lower left is empty
    a.legend(fontsize=5.5, loc="lower left")
    # (b) the stripes' branch: below onset the threshold, above none (subcritical)
    slope = 4 * t3["amplitude_slope"]
    q = np.linspace(Qt_c - 1.0, Qt_c, 40)
    b.plot(q, slope * (q - Qt_c), "k-", lw=0.9, label="amplitude equations")
    below = curve["Qt"] < Qt_c
    b.plot(curve["Qt"][below], -curve["sigma"][below] / curve["g_h"][below], "k--", lw=0.8,
           label="growing-stripe theory")
    runs29 = data["fig29"]["runs"]
    for name, r in runs29.items():
        if name.startswith(("below", "edge")) and not name.endswith("_fine"):
            h0 = r["history"]["h_1"][0]
            grows = layer_onset.rises(r["history"])
            b.plot([r["record"]["Qt"]], [h0 ** 2], "o", ms=4, color="C3" if grows else "C0",
                   mfc="C3" if grows else "none")
    b.plot([], [], "o", ms=4, color="C3", label="layer start that grows")
    b.plot([], [], "o", ms=4, color="C0", mfc="none", label="layer start that decays")
    b.axvline(Qt_c, color="0.6", lw=0.5, ls=":")
    b.text(Qt_c, 0.0005, " $Q_{tc}$", fontsize=6, color="0.4")
    b.set_xlabel("$Q_t$")
    b.set_ylabel("$h_1^2$ on the unstable branch")
    # room above the starts (the largest near 0.012) for the legend
    b.set_ylim(0, 0.024)
    b.legend(fontsize=5.5, loc="upper right")
    for Mt, t in data["tables"].items():
        th = np.array([x for x, _ in t["cross_coupling"]])
        g = np.array([y for _, y in t["cross_coupling"]]) / t["landau_stripes"]
        c.semilogy(th, g, "o-", ms=3, lw=0.8, label=f"$M_t$ = {Mt:g}")
    c.axvline(90, color="0.6", lw=0.5)
    c.set_xlabel("angle $\\theta$ (degrees)")
    c.set_ylabel("$g(\\theta) / g$")
    c.set_xticks([0, 60, 120, 180])
    # between the dips at 60 and 120 degrees and below the peak at 90 the panel is empty
    c.legend(fontsize=5.5, loc="center", bbox_to_anchor=(0.5, 0.33))
    fig.suptitle("Figure 30: pattern selection at the moving-surface onset", fontsize=8)
    fig.tight_layout()
    files.save_figure(fig, path)
    close(fig)


def scene(out: Path, session=None, quick: bool = False) -> str:
    Qt_c, K_c = layer_onset.onset()
    data = study.compute(out / "cache" / "layer", Qt_c, K_c, quick=quick)
    plot(data, out / "fig30_pattern_selection.png")
    header = ["M_t", "Q_tc", "K_c", "sigma1", "g (stripes)", "mu (hexagons)", "g(90)", "g(120)",
              "prediction", "A^2 / (Q_t - Q_tc)", "wnl s"]
    rows = []
    for Mt, t in data["tables"].items():
        cc = dict((th, g) for th, g in t["cross_coupling"])
        cv = t["convergence"]
        ccv = dict((th, e) for th, e in cv["cross_coupling"])
        rows.append([f"{Mt:g}", f"{t['Qt_c']:.6f}", f"{t['K_c']:.6f}",
                     f"{t['sigma1']:.6g} +- {cv['sigma1']:.1g}",
                     f"{t['landau_stripes']:.6g} +- {cv['landau_stripes']:.1g}",
                     f"{t['quadratic_hexagons']:.6g} +- {cv['quadratic_hexagons']:.1g}",
                     f"{cc[90.0]:.6g} +- {ccv[90.0]:.1g}", f"{cc[120.0]:.6g} +- {ccv[120.0]:.1g}",
                     f"{t['prediction']}, {t['bifurcation']}", t["amplitude_slope"],
                     t["runtime_s"]])
    files.write_csv(out / "fig30_pattern_selection.csv", header, rows)
    layer = study.layer_onset_values(data)
    fit_rows = [[f"{q:g}", f"{f['sigma']:.5g}", f"{f['g']:.4g} +- {f['g_err']:.1g}",
                 f"{data['growing'][q]['g_h']:.4g}", f"{f['g5']:.4g}"]
                for q, f in study.layer_fits(data)]
    return "\n".join([
        "## Beyond the paper: which pattern near onset", "",
        "![fig30](fig30_pattern_selection.png)", "",
        f"Amplitude equations at the stationary onset, surface moving (`fem-granular wnl`, "
        f"P{study.RESOLUTION.degree} on {study.RESOLUTION.cells} cells, each number +- its "
        f"difference to {study.RESOLUTION.cells // 2} cells; A is the surface's first harmonic, "
        f"h_1 = 2 |A|; data: `fig30_pattern_selection.csv`):", "",
        table(header, rows), "",
        f"The layer's Landau fits above onset (window h_1 in {study.FIT_WINDOW}, with the h_1^4 "
        f"term) against the growing stripe on the layer's 1D mesh (P{study.LAYER_MESH.degree}, "
        f"{study.LAYER_MESH.cells} cells); extrapolated to the onset the layer gives g_h = "
        f"{layer['g_h']:.4g} and sigma1 = {layer['sigma1']:.5g}:", "",
        table(["Q_t", "fitted sigma", "fitted g_h", "growing stripe g_h", "fitted g5"], fit_rows),
        "",
        *claims("Checked from the coefficients and the runs:", study.verdicts(data)), "",
        figures_22_24(data["tables"])])


def figures_22_24(tables) -> str:
    """What the coefficients say of the paper's stripes, squares and hexagons (figures 22-24),
    from the predictions of this run."""
    parts = [f"at M_t = {Mt:g}: {t['prediction']}, {t['bifurcation']} ("
             + "; ".join(t["reasons"]) + ")" for Mt, t in tables.items()]
    return ("What this says about figures 22-24, where the paper superposes the dominant mode in "
            "one, two and three directions without choosing among them: " + "; ".join(parts)
            + ".")


if __name__ == "__main__":
    run_scene(scene)
