# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 2: bed height against energy input
#
# The expanded height $H$ of the layer as a function of the energy input $Q_t$ for several
# mass holdups $M_t$ (paper, section 3, figure 2). The paper: a higher holdup gives a taller
# bed at small $Q_t$, and at large $Q_t$ the heights are almost the same. The report measures
# both from the computed curves (`trends`): the order of the curves at the smallest $Q_t$,
# and their spread at the smallest and the largest $Q_t$ (converging or fanning out).
#
# Run: `.venv/bin/python demos/fig02_bed_height.py [--out results/]` (about 2 s; most of it
# is loading dolfinx). Part of `fem-granular reproduce`.
#
# Each curve is a continuation path in $Q_t$: every base state starts Newton from the
# previous one, and the compiled form is reused (only `fem.Constant` values change).
# Self-convergence: the same curves on half as many cells; the report prints the largest
# relative difference in $H$.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core import Resolution
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

MT_VALUES = (2.75, 3.5, 4.25, 4.75, 5.5)
QT_VALUES = tuple(np.round(np.linspace(5.0, 150.0, 30), 4))
# -


# ## Computation
#
# A pure function of the operating points and the resolution: $H/d_p$ for each $(M_t, Q_t)$.

def compute(Mt_values=MT_VALUES, Qt_values=QT_VALUES, cells=Resolution().cells,
            degree=Resolution().degree, session=None):
    session = session or Session()
    t0 = time.perf_counter()
    H = np.empty((len(Mt_values), len(Qt_values)))
    for i, Mt in enumerate(Mt_values):
        states = session.base_path([(Mt, Qt) for Qt in Qt_values], cells=cells, degree=degree)
        H[i] = [b.H_over_dp for b in states]
    return {"Mt": list(Mt_values), "Qt": list(Qt_values), "H_over_dp": H,
            "cells": cells, "degree": degree, "runtime_s": time.perf_counter() - t0}


def trends(data):
    """What the report says about the curves, measured: whether H grows with Q_t on every
    curve, whether the taller bed at the smallest Q_t is the one of larger M_t, and the
    relative spread (max - min) / min of H over the M_t values at each Q_t."""
    H = np.asarray(data["H_over_dp"], float)
    Mt, Qt = np.asarray(data["Mt"], float), np.asarray(data["Qt"], float)
    spread = (H.max(axis=0) - H.min(axis=0)) / H.min(axis=0)
    order = np.argsort(Mt)
    k = int(np.argmin(spread))
    return {
        "rising": bool(np.all(np.diff(H, axis=1) > 0)),
        "ordered_small": bool(np.all(np.diff(H[order, 0]) > 0)),
        "ordered_large": bool(np.all(np.diff(H[order, -1]) > 0)),
        "tallest_large_Mt": float(Mt[int(np.argmax(H[:, -1]))]),
        "Qt_small": float(Qt[0]), "Qt_large": float(Qt[-1]),
        "range_small": (float(H[:, 0].min()), float(H[:, 0].max())),
        "range_large": (float(H[:, -1].min()), float(H[:, -1].max())),
        "spread_small": float(spread[0]), "spread_large": float(spread[-1]),
        "Qt_closest": float(Qt[k]), "spread_closest": float(spread[k]),
    }


# The paper's "almost the same" heights, read as a relative spread below this.
ALMOST_SAME = 0.1


def claims(t) -> str:
    """The comparison with the paper's section 3, every verdict taken from `trends`."""
    converge = t["spread_large"] < t["spread_small"]
    same = t["spread_large"] < ALMOST_SAME
    s = [
        f"Paper: H rises with Q_t at every M_t. Ours: {'yes' if t['rising'] else 'not on every curve'}.",
        f"Paper: a higher M_t gives a taller bed at small Q_t. Ours at Q_t = {t['Qt_small']:g}: "
        f"{'yes' if t['ordered_small'] else 'not (the heights are not ordered by M_t)'} "
        f"(H/d_p {t['range_small'][0]:.3f}-{t['range_small'][1]:.3f}).",
        "Paper: at large Q_t the heights for different M_t are almost the same. Ours: "
        + ("yes" if same else "not")
        + f"; the relative spread (max - min) / min of H/d_p over M_t is "
        f"{100 * t['spread_small']:.0f} % at Q_t = {t['Qt_small']:g} and "
        f"{100 * t['spread_large']:.0f} % at Q_t = {t['Qt_large']:g} "
        f"(H/d_p {t['range_large'][0]:.2f}-{t['range_large'][1]:.2f}): the curves "
        + ("converge" if converge else "diverge (fan out)")
        + f" at large Q_t. They come closest at Q_t = {t['Qt_closest']:g} "
        f"(spread {100 * t['spread_closest']:.1f} %)",
    ]
    if t["ordered_large"]:
        s[-1] += f", and at Q_t = {t['Qt_large']:g} the larger M_t still gives the taller bed."
    else:
        s[-1] += (f"; at Q_t = {t['Qt_large']:g} the order is not that of small Q_t: the tallest "
                  f"bed is the one of M_t = {t['tallest_large_Mt']:g}.")
    return " ".join(s[:2]) + "\n" + s[2] + " The paper's figure gives no numbers to compare."


def plot(data, path, d_p=5e-4):
    fig, axes = figure()
    ax = axes[0, 0]
    for Mt, H in zip(data["Mt"], data["H_over_dp"]):
        ax.plot(data["Qt"], H, label=f"$M_t$ = {Mt:g}")
    ax.set_xlabel("$Q_t$")
    ax.set_ylabel("$H/d_p$")
    ax.set_title("Figure 2: bed height against energy input")
    ax.legend()
    right = ax.secondary_yaxis("right", functions=(lambda h: h * d_p * 100, lambda c: c / (d_p * 100)))
    right.set_ylabel("$H$ (cm) for $d_p$ = 0.5 mm")
    files.save_figure(fig, path)
    close(fig)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Qt_values = QT_VALUES[::3] if quick else QT_VALUES
    data = compute(Qt_values=Qt_values, session=session)
    coarse = compute(Qt_values=Qt_values, cells=data["cells"] // 2, session=session)
    err = float(np.max(np.abs(coarse["H_over_dp"] - data["H_over_dp"]) / data["H_over_dp"]))
    plot(data, out / "fig02_bed_height.png")
    rows = [[Mt, Qt, H] for Mt, Hs in zip(data["Mt"], data["H_over_dp"])
            for Qt, H in zip(data["Qt"], Hs)]
    files.write_csv(out / "fig02_bed_height.csv", ["Mt", "Qt", "H_over_dp"], rows)
    return "\n".join([
        "## Figure 2: bed height against energy input",
        "",
        "![fig02](fig02_bed_height.png)",
        "",
        f"Data: `fig02_bed_height.csv`. {len(data['Mt'])} continuation paths of "
        f"{len(data['Qt'])} points, P{data['degree']} on {data['cells']} cells, "
        f"{data['runtime_s']:.2f} s ({1e3 * data['runtime_s'] / data['H_over_dp'].size:.1f} ms "
        "per base state).",
        f"Self-convergence: largest relative change of H against {data['cells'] // 2} cells: "
        f"{err:.1e}.",
        "",
        claims(trends(data)),
    ])


if __name__ == "__main__":
    run_scene(scene)
