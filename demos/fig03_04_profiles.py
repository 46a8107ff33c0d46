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
# $Q_t$ and slightly with $M_t$; the report states whether ours does.
#
# Run: `.venv/bin/python demos/fig03_04_profiles.py [--out results/]` (about 2 s, most of it
# loading dolfinx). Part of `fem-granular reproduce`.
#
# Each family is one continuation path (in $Q_t$ for (a), in $M_t$ for (b)). Temperature is
# plotted on a log axis: it falls by two orders of magnitude up the bed, and a linear axis
# would flatten the top half of every curve onto zero. Self-convergence: the same profiles on
# half as many cells; the report prints the largest relative change of $v$, $T^*$ and $Y_c$.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core import Resolution
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

MT_FIXED = 3.5
QT_VALUES = (23.32, 34.99, 46.65, 58.31, 69.97)
QT_FIXED = 34.99
MT_VALUES = (2.75, 3.5, 4.25, 4.75, 5.5)
Y_PLOT = np.linspace(0.0, 1.0, 201)
# -


# ## Computation
#
# A family is a list of curves; each curve carries its operating point, profiles and the
# position and value of its solids-fraction maximum.

def family(points, Y, cells, degree, session):
    curves = []
    for state in session.base_path(points, cells=cells, degree=degree):
        v, T = state.profiles(Y)
        Yc, vmax = state.v_max()
        curves.append({"Mt": state.Mt, "Qt": state.Qt, "v": v, "T": T, "Yc": Yc,
                       "v_max": vmax, "H_over_dp": state.H_over_dp, "grading": state.grading})
    return curves


def compute(Mt_fixed=MT_FIXED, Qt_values=QT_VALUES, Qt_fixed=QT_FIXED, Mt_values=MT_VALUES,
            Y=Y_PLOT, cells=Resolution().cells, degree=Resolution().degree, session=None):
    session = session or Session()
    t0 = time.perf_counter()
    a = family([(Mt_fixed, Qt) for Qt in Qt_values], Y, cells, degree, session)
    b = family([(Mt, Qt_fixed) for Mt in Mt_values], Y, cells, degree, session)
    return {"Y": np.asarray(Y), "a": a, "b": b, "Mt_fixed": Mt_fixed, "Qt_fixed": Qt_fixed,
            "cells": cells, "degree": degree, "grading": a[0]["grading"],
            "runtime_s": time.perf_counter() - t0}


def self_convergence(fine, coarse) -> dict:
    """Largest relative change of v, T* (over all heights and curves) and of Y_c."""
    pairs = [(f, c) for key in ("a", "b") for f, c in zip(fine[key], coarse[key])]
    return {
        "v": max(float(np.max(np.abs(c["v"] / f["v"] - 1))) for f, c in pairs),
        "T": max(float(np.max(np.abs(c["T"] / f["T"] - 1))) for f, c in pairs),
        "Yc": max(abs(c["Yc"] - f["Yc"]) for f, c in pairs),
    }


# ## Figures
#
# One figure per field, panel (a) the $Q_t$ family and panel (b) the $M_t$ family.

def _label(curve, varying):
    return f"$Q_t$ = {curve['Qt']:g}" if varying == "Qt" else f"$M_t$ = {curve['Mt']:g}"


def _panel(ax, Y, curves, field, varying, title, maxima):
    for c in curves:
        ax.plot(Y, c[field], label=_label(c, varying))
    if maxima:
        ax.plot([c["Yc"] for c in curves], [c["v_max"] for c in curves], "k--", lw=0.7,
                marker="o", ms=2.5, label="maxima of $v$")
    ax.set_xlabel("$Y$")
    ax.set_title(title)
    ax.legend()


def plot(data, path_v, path_T):
    Y = data["Y"]
    a_title = f"$M_t$ = {data['Mt_fixed']:g}"
    b_title = f"$Q_t$ = {data['Qt_fixed']:g}"
    fig, axes = figure(ncols=2, layout="constrained")
    _panel(axes[0, 0], Y, data["a"], "v", "Qt", f"(a) {a_title}", maxima=True)
    _panel(axes[0, 1], Y, data["b"], "v", "Mt", f"(b) {b_title}", maxima=True)
    for ax in axes[0]:
        ax.set_ylabel("solids fraction $v$")
    fig.suptitle("Figure 3: solids fraction up the bed (dashed: line of the maxima)")
    files.save_figure(fig, path_v)
    close(fig)
    fig, axes = figure(ncols=2, layout="constrained")
    _panel(axes[0, 0], Y, data["a"], "T", "Qt", f"(a) {a_title}", maxima=False)
    _panel(axes[0, 1], Y, data["b"], "T", "Mt", f"(b) {b_title}", maxima=False)
    for ax in axes[0]:
        ax.set_yscale("log")
        ax.set_ylabel("granular temperature $T^*$ (log scale)")
    fig.suptitle("Figure 4: granular temperature up the bed")
    files.save_figure(fig, path_T)
    close(fig)


# ## Scene
#
# Files, then the report section: the maxima, checked against the paper's description.

def write_csv(data, out):
    rows = [[panel, c["Mt"], c["Qt"], Y, v, T] for panel in ("a", "b") for c in data[panel]
            for Y, v, T in zip(data["Y"], c["v"], c["T"])]
    files.write_csv(out / "fig03_04_profiles.csv", ["panel", "Mt", "Qt", "Y", "v", "T"], rows)
    rows = [[panel, c["Mt"], c["Qt"], c["Yc"], c["v_max"], c["H_over_dp"]]
            for panel in ("a", "b") for c in data[panel]]
    files.write_csv(out / "fig03_maxima.csv", ["panel", "Mt", "Qt", "Y_c", "v_max", "H_over_dp"],
                 rows)


def trend(curves, key="Yc") -> str:
    """Whether Y_c (or another key) rises, falls or neither along a family, in order."""
    d = np.diff([c[key] for c in curves])
    if np.all(d > 0):
        return "rises monotonically"
    if np.all(d < 0):
        return "falls monotonically"
    return "is not monotonic"


def maxima_table(data) -> list[str]:
    lines = ["| panel | M_t | Q_t | Y_c | v_max | H/d_p |", "|---|---|---|---|---|---|"]
    for panel in ("a", "b"):
        for c in data[panel]:
            lines.append(f"| {panel} | {c['Mt']:g} | {c['Qt']:g} | {c['Yc']:.4f} | "
                         f"{c['v_max']:.4f} | {c['H_over_dp']:.3f} |")
    return lines


def _ordered(curves, field, sign) -> float:
    """Fraction of the heights at which `field` moves with the family's parameter in the
    direction `sign` (+1 rising, -1 falling) between every pair of neighbouring curves."""
    d = np.diff(np.array([c[field] for c in curves]), axis=0) * sign
    return float(np.mean(np.all(d > 0, axis=0)))


def _verdict(ok: bool) -> str:
    return "yes" if ok else "not"


def comparison(data) -> str:
    """The paper's statements on figures 3 and 4 (section 3), each with a verdict from data."""
    a, b = data["a"], data["b"]
    Yc = [c["Yc"] for c in a + b]
    inside = all(0.7 <= y <= 0.9 for y in Yc)
    peaked = all(c["v"][0] < c["v_max"] and c["v"][-1] < c["v_max"] for c in a + b)
    rise_a, rise_b = a[-1]["Yc"] - a[0]["Yc"], b[-1]["Yc"] - b[0]["Yc"]
    lower_v = _ordered(a, "v", -1)
    higher_v = _ordered(b, "v", +1)
    T_falls = all(np.all(np.diff(c["T"]) < 0) for c in a + b)
    hot_a = _ordered(a, "T", +1)
    cold_b = _ordered(b, "T", -1)
    qa = f"Q_t = {a[0]['Qt']:g} to {a[-1]['Qt']:g}"
    mb = f"M_t = {b[0]['Mt']:g} to {b[-1]['Mt']:g}"
    items = [
        ("v rises from the plate to a peak and falls towards the surface",
         _verdict(peaked) + " (every curve)" if peaked else "not on every curve"),
        ("the peak lies at Y_c = 0.7-0.9",
         f"{_verdict(inside)}: Y_c spans {min(Yc):.3f}-{max(Yc):.3f}"),
        ("(a) more energy lowers the solids fraction",
         f"{_verdict(lower_v == 1.0)}: v falls with Q_t at {100 * lower_v:.0f} % of the heights "
         f"(v_max {trend(a, 'v_max')}, {a[0]['v_max']:.4f} to {a[-1]['v_max']:.4f})"),
        ("(a) Y_c shifts to a higher value with Q_t",
         f"{_verdict(trend(a) == 'rises monotonically')}: Y_c {trend(a)} ({rise_a:+.3f} from {qa})"),
        ("(b) more mass raises the solids fraction",
         f"{_verdict(higher_v == 1.0)}: v rises with M_t at {100 * higher_v:.0f} % of the heights "
         f"(v_max {trend(b, 'v_max')}, {b[0]['v_max']:.4f} to {b[-1]['v_max']:.4f})"),
        ("(b) Y_c increases slightly with M_t",
         f"{_verdict(trend(b) == 'rises monotonically' and abs(rise_b) < abs(rise_a))}: Y_c "
         f"{trend(b)} ({rise_b:+.3f} from {mb}; "
         + ("smaller" if abs(rise_b) < abs(rise_a) else "not smaller") + " than along Q_t)"),
        ("figure 4: T* decreases from the bottom to the top",
         _verdict(T_falls) + (" (every curve, at every height)" if T_falls else
                              " on every curve")),
        ("figure 4(a): more energy raises T*",
         f"{_verdict(hot_a == 1.0)}: T* rises with Q_t at {100 * hot_a:.0f} % of the heights"),
        ("figure 4(b): more mass lowers T*",
         f"{_verdict(cold_b == 1.0)}: T* falls with M_t at {100 * cold_b:.0f} % of the heights"),
    ]
    rows = ["| paper (section 3) | ours |", "|---|---|"]
    rows += [f"| {claim} | {ours} |" for claim, ours in items]
    held = sum(ours.startswith("yes") for _, ours in items)
    return "\n".join(rows + ["", f"{held} of {len(items)} statements hold."])


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Y = Y_PLOT[::4] if quick else Y_PLOT
    data = compute(Y=Y, session=session)
    coarse = compute(Y=Y, cells=data["cells"] // 2, session=session)
    conv = self_convergence(data, coarse)
    plot(data, out / "fig03_solids_fraction.png", out / "fig04_temperature.png")
    write_csv(data, out)
    n = len(data["a"]) + len(data["b"])
    return "\n".join([
        "## Figures 3 and 4: solids fraction and temperature profiles",
        "",
        "![fig03](fig03_solids_fraction.png)",
        "",
        "![fig04](fig04_temperature.png)",
        "",
        f"Data: `fig03_04_profiles.csv` (profiles at {len(Y)} heights), `fig03_maxima.csv`. "
        f"{n} base states on two continuation paths, P{data['degree']} on {data['cells']} "
        f"cells (grading {data['grading']:g}), {data['runtime_s']:.2f} s including "
        "post-processing. Temperature is on a log axis.",
        f"Self-convergence against {data['cells'] // 2} cells: largest relative change "
        f"{conv['v']:.1e} in v, {conv['T']:.1e} in T*, largest change of Y_c {conv['Yc']:.1e}.",
        "",
        "Solids-fraction maxima (the dashed lines of figure 3):",
        "",
        *maxima_table(data),
        "",
        comparison(data),
    ])


if __name__ == "__main__":
    run_scene(scene)
