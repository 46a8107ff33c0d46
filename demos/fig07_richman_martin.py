# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 7: our top condition against Richman & Martin's
#
# The paper compares its base state with that of Richman & Martin (1992), whose top condition
# is zero normal stress at the surface instead of the force balance (eq 9). Their parameter
# (the plate's rms velocity) has no direct relation to $Q_t$, so the paper sets the holdup
# $M_t$ and the solids fraction at the plate $v(0)$ equal. We do the same with both top
# conditions in our own model (`--top force-balance|zero-stress`, forms/constitutive.py):
# at $(M_t, Q_t)$ = (5.0, 27.7) and (3.0, 19.8) of the force-balance model, Brent's method
# finds the $Q_t$ at which the zero-stress model has the same $M_t$ and $v(0)$. Both
# profiles are drawn against the height $y$ in particle diameters, (a) solids fraction,
# (b) temperature, (c) the solids fraction near the surface.
#
# The paper names three differences, checked here from the data (`findings`):
# the temperatures agree well (largest relative difference over the common height); the
# solids fractions differ, mostly near the surface; and our model ends in a "step change"
# (v at the surface finite, the layer ends at H) at both points, while Richman's profile
# has a step at (5.0, 27.7) and goes smoothly to zero at (3.0, 19.8). A "step" here is a
# fall from 90 % to 10 % of the profile's maximum within less than STEP_WIDTH particle
# diameters (one particle: the smallest length the continuum description resolves).
#
# Zero normal stress empties the surface (P = f1(v) T* = 0 forces v = 0): the layer is an
# atmosphere without a top whose solids fraction decays like exp(-y / T*(1)), so its true
# height is infinite. Its H/d_p is the height below which all but 1e-4 of the mass lies
# (fem_granular.base.state.MASS_ABOVE_H). The thin top layer is resolved with grading 5 (the
# default 3 leaves the top cells too wide for it: fem_granular.base.state, error estimates).
#
# Run: `.venv/bin/python demos/fig07_richman_martin.py [--out results/]` (about 10 s on 2
# cores: loading dolfinx, compiling both forms, both resolutions). Part of
# `fem-granular reproduce`.
# Self-convergence: everything again on twice the cells (the root $Q_t$ too); the report
# prints the changes.

# +
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from fem_granular.core import files
from fem_granular.core import Resolution
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

POINTS = ((5.0, 27.7), (3.0, 19.8))
# The paper: Richman's profile has a step at the first point, decays smoothly at the second.
PAPER_STEP = {(5.0, 27.7): True, (3.0, 19.8): False}
ZERO_STRESS_GRADING = 5.0
STEP_WIDTH = 1.0       # particle diameters (see the header)
# "Close" temperatures: a largest relative difference below this (the paper gives no number).
T_CLOSE = 0.2
HEIGHTS = 2001         # sampling of the profiles in y
# -


# ## Computation
#
# A pure function of the operating points and the resolution. For each point: our state,
# the matched zero-stress $Q_t$ (Brent on $v(0)$, bracketed by a scan in $Q_t$), both
# profiles on common heights, and the measures the findings use.

def matched_qt(solver, Mt, v0, Qt_guess, xtol=1e-12):
    """Q_t at which the zero-stress state at M_t has v(0) = v0 (v(0) falls as Q_t rises)."""
    def gap(Qt):
        return float(solver.solve(Mt, Qt).v_of_s(np.array([0.0]))[0]) - v0

    lo, hi = Qt_guess / 2, Qt_guess * 2
    while gap(lo) < 0:
        lo /= 2
    while gap(hi) > 0:
        hi *= 2
    return brentq(gap, lo, hi, xtol=xtol, rtol=1e-14)


def fall_width(y, v):
    """Heights where v, above its maximum, first falls below 90 % and 10 % of it (linear
    interpolation between samples), and the width between them; None for a profile that
    ends before falling to 10 %."""
    k = int(np.argmax(v))
    vm, ya, va = v[k], y[k:], v[k:]
    if not np.any(va < 0.1 * vm):
        return None

    def crossing(level):
        j = int(np.argmax(va < level))
        return ya[j - 1] + (ya[j] - ya[j - 1]) * (va[j - 1] - level) / (va[j - 1] - va[j])

    y90, y10 = crossing(0.9 * vm), crossing(0.1 * vm)
    return {"y90": float(y90), "y10": float(y10), "width": float(y10 - y90), "v_max": float(vm)}


def compare(ours, zs, heights=HEIGHTS):
    """Profiles of both states and the measures of the findings."""
    H = ours.H_over_dp
    y = np.linspace(0.0, H, heights)                      # the common height: our layer
    v_f, T_f = ours.profiles_y(y)
    v_z, T_z = zs.profiles_y(y)
    y_z = np.linspace(0.0, zs.H_over_dp + 10 * zs.height_record()["scale_height_over_dp"],
                      heights)
    v_zz, T_zz = zs.profiles_y(y_z)
    dv = np.abs(v_z - v_f)
    k = int(np.argmax(dv))
    v_top = float(ours.v_of_s(np.array([1.0]))[0])
    return {
        "y": y, "v_ours": v_f, "T_ours": T_f, "v_zs": v_z, "T_zs": T_z,
        "y_zs": y_z, "v_zs_full": v_zz, "T_zs_full": T_zz,
        "H_ours": H, "H_zs": zs.H_over_dp,
        "scale_height_zs": zs.height_record()["scale_height_over_dp"],
        "T_rel_max": float(np.max(np.abs(T_z - T_f) / T_f)),
        "T_rel_at": float(y[int(np.argmax(np.abs(T_z - T_f) / T_f))]),
        "v_abs_max": float(dv[k]), "v_abs_at": float(y[k]),
        "v_abs_lower_half": float(np.max(dv[y <= H / 2])),
        "v_top_ours": v_top, "v_max_ours": float(np.max(v_f)),
        "v_zs_at_H": float(v_z[-1]),
        "v_rel_at_H": float(abs(v_z[-1] - v_top) / v_top),
        "fall_zs": fall_width(y_z, v_zz),
    }


def compute(points=POINTS, cells=Resolution().cells, degree=Resolution().degree,
            grading=Resolution().grading, zs_grading=ZERO_STRESS_GRADING, session=None):
    session = session or Session()
    t0 = time.perf_counter()
    zs_solver = session.base_solver(cells, degree, zs_grading, top="zero-stress")
    out = []
    for Mt, Qt in points:
        ours = session.base(Mt, Qt, cells=cells, degree=degree, grading=grading)
        v0 = float(ours.v_of_s(np.array([0.0]))[0])
        Qt_zs = matched_qt(zs_solver, Mt, v0, Qt)
        zs = session.base(Mt, Qt_zs, cells=cells, degree=degree, grading=zs_grading,
                          top="zero-stress")
        out.append({"Mt": Mt, "Qt": Qt, "Qt_zs": Qt_zs, "v0": v0,
                    "v0_zs": float(zs.v_of_s(np.array([0.0]))[0]),
                    "ours": ours, "zs": zs, **compare(ours, zs)})
    return {"points": out, "cells": cells, "degree": degree, "grading": grading,
            "zs_grading": zs_grading, "runtime_s": time.perf_counter() - t0}


def convergence(data, fine):
    """Changes between `data` and `fine` (twice the cells): the root Q_t, the profiles of
    both models at common heights (largest relative change) and the measured findings."""
    rows = []
    for c, f in zip(data["points"], fine["points"]):
        y = c["y"]
        vz, Tz = f["zs"].profiles_y(y)
        vf, Tf = f["ours"].profiles_y(y)
        rows.append({
            "Qt_zs": abs(f["Qt_zs"] - c["Qt_zs"]) / f["Qt_zs"],
            "v_zs": float(np.max(np.abs(vz - c["v_zs"]) / vz)),
            "T_zs": float(np.max(np.abs(Tz - c["T_zs"]) / Tz)),
            "v_ours": float(np.max(np.abs(vf - c["v_ours"]) / vf)),
            "T_ours": float(np.max(np.abs(Tf - c["T_ours"]) / Tf)),
            "H_zs": abs(f["H_zs"] - c["H_zs"]) / f["H_zs"],
            "T_rel_max": abs(f["T_rel_max"] - c["T_rel_max"]),
            "fall_width": (abs(f["fall_zs"]["width"] - c["fall_zs"]["width"])
                           if c["fall_zs"] and f["fall_zs"] else None),
        })
    return rows


# ## The findings, from the data

def findings(data) -> list[str]:
    out = []
    for c in data["points"]:
        fall = c["fall_zs"]
        step_zs = fall is not None and fall["width"] < STEP_WIDTH
        paper = PAPER_STEP.get((c["Mt"], c["Qt"]))
        s = (f"At (M_t, Q_t) = ({c['Mt']:g}, {c['Qt']:g}) the zero-stress model has the same "
             f"v(0) = {c['v0']:.5f} at Q_t = {c['Qt_zs']:.4f}. Temperature: largest relative "
             f"difference over the common height (0 to our H/d_p = {c['H_ours']:.3f}) "
             f"{100 * c['T_rel_max']:.1f} % (at y = {c['T_rel_at']:.2f} d_p): "
             + ("close" if c["T_rel_max"] < T_CLOSE else "not close")
             + f" by the criterion (< {100 * T_CLOSE:.0f} %), as the paper says "
             "(\"agrees well\")" + ("" if c["T_rel_max"] < T_CLOSE else " is not borne out")
             + f". Solids fraction: largest difference {c['v_abs_max']:.3f} at y = "
             f"{c['v_abs_at']:.2f} d_p ("
             + ("near the surface" if c["v_abs_at"] > 0.75 * c["H_ours"] else
                "not near the surface")
             + f"; {c['v_abs_lower_half']:.3f} at most in the lower half; relative difference "
             f"at our surface {100 * c['v_rel_at_H']:.0f} %, so in relative terms the solids "
             "fractions differ "
             + ("more" if c["v_rel_at_H"] > c["T_rel_max"] else "not more")
             + " than the temperatures). Our profile ends in "
             f"a step change at y = H: v = {c['v_top_ours']:.3f} at the surface "
             f"({100 * c['v_top_ours'] / c['v_max_ours']:.0f} % of its maximum), nothing above; "
             f"the zero-stress profile at that height has v = {c['v_zs_at_H']:.3f} and decays "
             f"above it (scale height of its tail {c['scale_height_zs']:.3g} d_p; all but 1e-4 "
             f"of the mass lies below y = {c['H_zs']:.3f} d_p).")
        if fall is None:
            s += " Its fall to 10 % of its maximum is not within the sampled heights."
        else:
            s += (f" It falls from 90 % to 10 % of its maximum v = {fall['v_max']:.3f} between "
                  f"y = {fall['y90']:.2f} and {fall['y10']:.2f} d_p, over "
                  f"{fall['width']:.2f} d_p: " + ("a step" if step_zs else "not a step")
                  + f" by the criterion (< {STEP_WIDTH:g} d_p)")
            if paper is not None:
                s += ("; the paper: Richman's profile "
                      + ("has a step" if paper else "varies smoothly to zero") + " here ("
                      + ("agrees" if paper == step_zs else "does not agree") + ").")
            else:
                s += "."
        out.append(s)
    return out


# ## Figure

def plot(data, path):
    fig, axes = figure(ncols=3, width=4.3, height=4.0)
    ax_v, ax_T, ax_z = axes[0]
    for i, c in enumerate(data["points"]):
        col = f"C{i}"
        lab = f"({c['Mt']:g}, {c['Qt']:g})"
        # our layer ends at y = H: the solids fraction drops to zero there (the step)
        y_o = np.append(c["y"], c["H_ours"])
        v_o = np.append(c["v_ours"], 0.0)
        ax_v.plot(y_o, v_o, color=col, label=f"force balance {lab}")
        ax_v.plot(c["y_zs"], c["v_zs_full"], color=col, ls="--",
                  label=f"zero stress, $Q_t$ = {c['Qt_zs']:.2f}")
        ax_T.semilogy(c["y"], c["T_ours"], color=col, label=f"force balance {lab}")
        ax_T.semilogy(c["y_zs"], c["T_zs_full"], color=col, ls="--",
                      label=f"zero stress, $Q_t$ = {c['Qt_zs']:.2f}")
        ax_z.plot(y_o - c["H_ours"], v_o, color=col, label=f"force balance {lab}")
        ax_z.plot(c["y_zs"] - c["H_ours"], c["v_zs_full"], color=col, ls="--",
                  label="zero stress")
    ax_v.set_xlabel("height $y$ (particle diameters)")
    ax_v.set_ylabel("solids fraction $v$")
    ax_v.set_title("(a) solids fraction", fontsize=10)
    ax_v.legend(loc="lower center", fontsize=7)
    ax_T.set_xlabel("height $y$ (particle diameters)")
    ax_T.set_ylabel("granular temperature $T^*$")
    ax_T.set_title("(b) temperature", fontsize=10)
    ax_T.legend(loc="upper right", fontsize=7)
    ax_z.set_xlim(-3.0, 2.0)
    ax_z.set_xlabel("$y - H$ (particle diameters; $H$: our surface)")
    ax_z.set_ylabel("solids fraction $v$")
    ax_z.set_title("(c) near the surface", fontsize=10)
    fig.suptitle("Figure 7: force balance (solid) and zero normal stress (dashed) at the "
                 "surface, same $M_t$ and $v(0)$", fontsize=10)
    fig.tight_layout()
    files.save_figure(fig, path)
    close(fig)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = compute(session=session)
    fine = compute(cells=2 * data["cells"], session=session)
    conv = convergence(data, fine)
    plot(data, out / "fig07_richman_martin.png")
    rows = []
    for c in data["points"]:
        for model, y, v, T in (("force-balance", c["y"], c["v_ours"], c["T_ours"]),
                               ("zero-stress", c["y_zs"], c["v_zs_full"], c["T_zs_full"])):
            rows += [[c["Mt"], c["Qt"], c["Qt_zs"], model, yi, vi, Ti]
                     for yi, vi, Ti in zip(y[::10], v[::10], T[::10])]
    files.write_csv(out / "fig07_richman_martin.csv",
                 ["Mt", "Qt", "Qt_zero_stress", "model", "y_over_dp", "v", "T"], rows)
    lines = [
        "## Figure 7: comparison with Richman & Martin's top condition (zero normal stress)",
        "",
        "![fig07](fig07_richman_martin.png)",
        "",
        f"Data: `fig07_richman_martin.csv`. Both models are ours, with the top condition "
        f"switched (`--top`); force balance P{data['degree']} on {data['cells']} cells "
        f"(grading {data['grading']:g}), zero stress on {data['cells']} cells with grading "
        f"{data['zs_grading']:g}; Q_t of the zero-stress model by Brent's method on v(0); "
        f"{data['runtime_s']:.2f} s (both points, root finding included). Zero normal stress "
        "empties the surface: its layer is an atmosphere without a top (true height "
        "infinite); its H/d_p is the height with 1e-4 of the mass above it.",
        "",
    ]
    lines += findings(data)
    lines.append("")
    for c, r in zip(data["points"], conv):
        fw = ("" if r["fall_width"] is None else
              f", the 90-10 % fall width by {r['fall_width']:.1e} d_p")
        lines.append(
            f"Self-convergence at ({c['Mt']:g}, {c['Qt']:g}) against {2 * data['cells']} "
            f"cells: matched Q_t changes by {r['Qt_zs']:.1e} (relative), zero-stress profiles "
            f"by {r['v_zs']:.1e} (v) and {r['T_zs']:.1e} (T), force-balance profiles by "
            f"{r['v_ours']:.1e} (v) and {r['T_ours']:.1e} (T), the largest temperature "
            f"difference by {r['T_rel_max']:.1e}{fw}.")
    lines.append("")
    lines.append("The paper gives no numbers for figure 7; the comparison is qualitative, "
                 "and Richman & Martin's own closures are not ours (the zero-stress curve is "
                 "our model with their top condition).")
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
