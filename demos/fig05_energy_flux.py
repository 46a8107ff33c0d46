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
# not on $M_t$ and $Q_t$; the report gives the transferred fraction of every curve.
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
import time
from pathlib import Path

import numpy as np

from fem_granular import io
from fem_granular.parameters import Resolution
from fem_granular.parameters import Material
from fem_granular.plotting import close, figure
from fem_granular.reproduce import run_scene
from fem_granular.session import Session

POINT_A = (4.25, 58.31)
EW_VALUES = (0.5, 0.97)
MT_B = 4.75
QT_B_VALUES = (46.65, 58.31, 69.97, 81.63, 104.96)
QT_C = 104.96
MT_C_VALUES = (2.75, 3.5, 4.25, 4.75, 5.5)
Y_PLOT = np.linspace(0.0, 1.0, 101)
# -


# ## Computation
#
# A curve is one base state's flux profile and its energy budget.

def curve(state, Y):
    bal = state.energy_balance()
    return {"Mt": state.Mt, "Qt": state.Qt, "e_w": state.material.e_w,
            "flux": state.upward_flux(Y), "wall_loss": bal["wall_loss"],
            "transferred": bal["into_bed"] / bal["input_flux"],
            "imbalance": bal["relative_imbalance"]}


def compute(point_a=POINT_A, ew_values=EW_VALUES, Mt_b=MT_B, Qt_b_values=QT_B_VALUES,
            Qt_c=QT_C, Mt_c_values=MT_C_VALUES, Y=Y_PLOT, material=Material(),
            cells=Resolution().cells, degree=Resolution().degree, session=None):
    session = session or Session()
    res = {"cells": cells, "degree": degree}
    t0 = time.perf_counter()
    # e_w is continued like M_t and Q_t, so panel (a) is one short path in e_w.
    a = [session.base(*point_a, material.replace(e_w=e_w), **res) for e_w in ew_values]
    b = session.base_path([(Mt_b, Qt) for Qt in Qt_b_values], material, **res)
    c = session.base_path([(Mt, Qt_c) for Mt in Mt_c_values], material, **res)
    Y = np.asarray(Y)
    return {"Y": Y, "a": [curve(s, Y) for s in a], "b": [curve(s, Y) for s in b],
            "c": [curve(s, Y) for s in c], "point_a": point_a, "Mt_b": Mt_b, "Qt_c": Qt_c,
            "e_w": material.e_w, "cells": cells, "degree": degree, "grading": a[0].grading,
            "runtime_s": time.perf_counter() - t0}


def curves(data):
    return [(panel, c) for panel in ("a", "b", "c") for c in data[panel]]


def spread(panel_curves) -> float:
    """Largest difference between the curves of a panel in flux / Q_t, over all heights:
    how far "almost the same" (paper) is from the same."""
    q = np.array([c["flux"] / c["Qt"] for c in panel_curves])
    return float(np.max(q.max(axis=0) - q.min(axis=0)))


def half_height(c, Y) -> float:
    """Height at which the upward flux has fallen to half its value above the plate (the
    flux decreases monotonically, so interpolation of the reversed arrays is valid)."""
    q = c["flux"] / c["flux"][0]
    return float(np.interp(0.5, q[::-1], Y[::-1]))


def self_convergence(fine, coarse) -> float:
    """Largest change of the flux (over heights and curves) in units of each curve's Q_t."""
    return max(float(np.max(np.abs(c["flux"] - f["flux"]))) / f["Qt"]
               for (_, f), (_, c) in zip(curves(fine), curves(coarse)))


# ## Figure
#
# The input point at $Y = 0$ joined to the curve by a vertical segment shows the wall loss.

def _draw(ax, Y, c, label, scale):
    line, = ax.plot(Y, c["flux"] / scale, label=label)
    ax.plot([0.0, 0.0], [c["Qt"] / scale, c["flux"][0] / scale], color=line.get_color(),
            lw=0.8, ls=":")


def _inputs(ax, curves_, scaled):
    # Curves of one panel often share their input, so one marker per distinct value.
    levels = sorted({1.0 if scaled else c["Qt"] for c in curves_})
    ax.plot(np.zeros(len(levels)), levels, "ko", ms=4, label="input $Q_t$")


def plot(data, path):
    Y = data["Y"]
    fig, axes = figure(ncols=3, width=4.6)
    ax = axes[0, 0]
    for c in data["a"]:
        _draw(ax, Y, c, f"$e_w$ = {c['e_w']:g}", 1.0)
    Mt, Qt = data["point_a"]
    _inputs(ax, data["a"], scaled=False)
    ax.set_title(f"(a) $(M_t, Q_t)$ = ({Mt:g}, {Qt:g})")
    ax.set_ylabel("upward energy flux (units of $Q_t$: $\\rho_p (g d_p)^{3/2}$)")
    ax = axes[0, 1]
    for c in data["b"]:
        _draw(ax, Y, c, f"$Q_t$ = {c['Qt']:g}", c["Qt"])
    _inputs(ax, data["b"], scaled=True)
    ax.set_title(f"(b) $M_t$ = {data['Mt_b']:g}, $e_w$ = {data['e_w']:g}")
    ax.set_ylabel("fraction of the input transferred upward")
    ax = axes[0, 2]
    for c in data["c"]:
        _draw(ax, Y, c, f"$M_t$ = {c['Mt']:g}", c["Qt"])
    _inputs(ax, data["c"], scaled=True)
    ax.set_title(f"(c) $Q_t$ = {data['Qt_c']:g}, $e_w$ = {data['e_w']:g}")
    ax.set_ylabel("upward energy flux / $Q_t$")
    for ax in axes[0]:
        ax.set_xlabel("$Y$")
        ax.set_ylim(bottom=0.0)
        ax.legend()
    fig.suptitle("Figure 5: pseudo-thermal energy flux up the bed (dotted drop at Y = 0: "
                 "wall loss)")
    io.save_figure(fig, path)
    close(fig)


# ## Scene

def budget_table(data) -> list[str]:
    lines = ["| panel | M_t | Q_t | e_w | wall loss / Q_t | transferred into the bed | "
             "energy imbalance |", "|---|---|---|---|---|---|---|"]
    for panel, c in curves(data):
        lines.append(f"| {panel} | {c['Mt']:g} | {c['Qt']:g} | {c['e_w']:g} | "
                     f"{c['wall_loss'] / c['Qt']:.4f} | {c['transferred']:.4f} | "
                     f"{c['imbalance']:.1e} |")
    return lines


def summary(data) -> str:
    same_ew = [c for _, c in curves(data) if c["e_w"] == data["e_w"]]
    frac = [c["transferred"] for c in same_ew]
    Mt = [c["Mt"] for c in same_ew]
    Qt = [c["Qt"] for c in same_ew]
    a = {c["e_w"]: c["transferred"] for c in data["a"]}
    ew = sorted(a)
    by_ew = abs(a[ew[-1]] - a[ew[0]])
    # "Mainly" made testable: the operating conditions move the split by less than a
    # quarter of what the change of e_w does.
    mainly = max(frac) - min(frac) < 0.25 * by_ew
    verdict = ("depends mainly on the restitution coefficients, as the paper says, though "
               "not exactly independently of M_t and Q_t" if mainly else
               "depends on the operating conditions about as much as on e_w, contrary to the "
               "paper")
    return (f"At e_w = {data['e_w']:g} the fraction transferred into the bed stays within "
            f"{min(frac):.3f}-{max(frac):.3f} over all {len(frac)} operating points of "
            f"panels (a)-(c) (M_t from {min(Mt):g} to {max(Mt):g}, Q_t from {min(Qt):g} to "
            f"{max(Qt):g}), while changing e_w from {ew[0]:g} to {ew[-1]:g} at one point moves "
            f"it from {a[ew[0]]:.3f} to {a[ew[-1]]:.3f}: the split {verdict}. "
            f"The normalised flux profiles differ by at most {spread(data['b']):.3f} between the "
            f"curves of panel (b) and {spread(data['c']):.3f} between those of panel (c). In (c) "
            "the fraction at the plate barely moves with M_t, but the height at which the "
            "flux has halved does: " + ", ".join(
                f"Y = {half_height(c, data['Y']):.3f} at M_t = {c['Mt']:g}" for c in data["c"])
            + ".")


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Y = Y_PLOT[::2] if quick else Y_PLOT
    data = compute(Y=Y, session=session)
    coarse = compute(Y=Y, cells=data["cells"] // 2, session=session)
    conv = self_convergence(data, coarse)
    plot(data, out / "fig05_energy_flux.png")
    rows = [[panel, c["Mt"], c["Qt"], c["e_w"], Yk, q, q / c["Qt"]]
            for panel, c in curves(data) for Yk, q in zip(data["Y"], c["flux"])]
    io.write_csv(out / "fig05_energy_flux.csv",
                 ["panel", "Mt", "Qt", "e_w", "Y", "upward_flux", "flux_over_Qt"], rows)
    top = max(abs(c["flux"][-1]) / c["Qt"] for _, c in curves(data))
    worst = max(abs(c["imbalance"]) for _, c in curves(data))
    return "\n".join([
        "## Figure 5: pseudo-thermal energy flux up the bed",
        "",
        "![fig05](fig05_energy_flux.png)",
        "",
        f"Data: `fig05_energy_flux.csv`. {len(curves(data))} base states, P{data['degree']} on "
        f"{data['cells']} cells (grading {data['grading']:g}), {data['runtime_s']:.2f} s "
        "including post-processing.",
        f"Self-convergence against {data['cells'] // 2} cells: largest change of the flux "
        f"{conv:.1e} Q_t. Energy balance (input = wall loss + dissipation): largest relative "
        f"imbalance {worst:.1e}; largest flux left at the top {top:.1e} Q_t.",
        "",
        *budget_table(data),
        "",
        summary(data),
    ])


if __name__ == "__main__":
    run_scene(scene)
