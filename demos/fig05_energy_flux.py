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

from fem_granular.core import files
from fem_granular.core import Resolution
from fem_granular.core import Material
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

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
    files.save_figure(fig, path)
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


# "Almost the same" / "varies little" / "mainly" made testable: the operating conditions move
# a quantity by less than this fraction of what the change of e_w in panel (a) does.
LITTLE = 0.25
# The flux "vanishes at the top": below this fraction of Q_t.
TOP_ZERO = 1e-8


def _yes(ok: bool) -> str:
    return "yes" if ok else "not"


def summary(data) -> str:
    """The paper's statements on figure 5 (section 3), each with a verdict from the data."""
    same_ew = [c for _, c in curves(data) if c["e_w"] == data["e_w"]]
    frac = [c["transferred"] for c in same_ew]
    a = {c["e_w"]: c for c in data["a"]}
    ew = sorted(a)
    lo_ew, hi_ew = a[ew[0]], a[ew[-1]]
    by_ew = abs(hi_ew["transferred"] - lo_ew["transferred"])
    prof_ew = spread(data["a"])
    fb = [c["transferred"] for c in data["b"]]
    fc = [c["transferred"] for c in data["c"]]
    falls = all(np.all(np.diff(c["flux"]) <= 1e-12 * c["Qt"]) for _, c in curves(data))
    top = max(abs(c["flux"][-1]) / c["Qt"] for _, c in curves(data))
    mainly = max(frac) - min(frac) < LITTLE * by_ew
    halves = [half_height(c, data["Y"]) for c in data["c"]]
    items = [
        ("(a) part of the input is lost at the plate (a drop at Y = 0), less for a larger e_w",
         f"{_yes(lo_ew['wall_loss'] > hi_ew['wall_loss'] > 0)}: wall loss "
         f"{lo_ew['wall_loss'] / lo_ew['Qt']:.3f} Q_t at e_w = {ew[0]:g}, "
         f"{hi_ew['wall_loss'] / hi_ew['Qt']:.3f} Q_t at e_w = {ew[-1]:g}"),
        ("the upward flux decreases up the bed and vanishes at the top",
         f"{_yes(falls and top < TOP_ZERO)}: non-increasing on "
         f"{'every' if falls else 'not every'} curve; largest flux left at the top {top:.1e} Q_t"),
        ("(b) the fraction transferred upward is almost the same at different Q_t",
         f"{_yes(max(fb) - min(fb) < LITTLE * by_ew)}: {min(fb):.3f}-{max(fb):.3f} (changing "
         f"e_w in (a) moves it by {by_ew:.3f}); the normalised profiles differ by at most "
         f"{spread(data['b']):.3f} (by {prof_ew:.3f} between the e_w of (a))"),
        ("(c) the energy distribution varies little with M_t",
         f"{_yes(spread(data['c']) < LITTLE * prof_ew)}: fraction at the plate "
         f"{min(fc):.3f}-{max(fc):.3f}; the normalised profiles differ by at most "
         f"{spread(data['c']):.3f} (by {prof_ew:.3f} between the e_w of (a)); the flux has "
         "halved at " + ", ".join(f"Y = {h:.3f} (M_t = {c['Mt']:g})"
                                   for h, c in zip(halves, data["c"]))),
        ("the split between wall loss and transfer depends mainly on e_p, e_w, not on M_t, Q_t",
         f"{_yes(mainly)}: at e_w = {data['e_w']:g} the fraction stays within "
         f"{min(frac):.3f}-{max(frac):.3f} over all {len(frac)} operating points (spread "
         f"{max(frac) - min(frac):.3f}), while e_w from {ew[0]:g} to {ew[-1]:g} moves it from "
         f"{lo_ew['transferred']:.3f} to {hi_ew['transferred']:.3f}"),
    ]
    rows = ["| paper (section 3) | ours |", "|---|---|"]
    rows += [f"| {claim} | {ours} |" for claim, ours in items]
    return "\n".join(rows + ["", f"'Almost the same', 'little' and 'mainly' read as: less than "
                              f"{LITTLE:g} times the change e_w makes in panel (a). "
                              f"{sum(o.startswith('yes') for _, o in items)} of {len(items)} "
                              "statements hold."])


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Y = Y_PLOT[::2] if quick else Y_PLOT
    data = compute(Y=Y, session=session)
    coarse = compute(Y=Y, cells=data["cells"] // 2, session=session)
    conv = self_convergence(data, coarse)
    plot(data, out / "fig05_energy_flux.png")
    rows = [[panel, c["Mt"], c["Qt"], c["e_w"], Yk, q, q / c["Qt"]]
            for panel, c in curves(data) for Yk, q in zip(data["Y"], c["flux"])]
    files.write_csv(out / "fig05_energy_flux.csv",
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
