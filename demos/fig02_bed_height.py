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
# mass holdups $M_t$ (paper, section 3, figure 2). A higher holdup gives a taller bed at
# small $Q_t$; at large $Q_t$ the curves draw together.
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

from fem_granular import io
from fem_granular.parameters import Resolution
from fem_granular.plotting import close, figure
from fem_granular.reproduce import run_scene
from fem_granular.session import Session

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
    io.save_figure(fig, path)
    close(fig)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Qt_values = QT_VALUES[::3] if quick else QT_VALUES
    data = compute(Qt_values=Qt_values, session=session)
    coarse = compute(Qt_values=Qt_values, cells=data["cells"] // 2, session=session)
    err = float(np.max(np.abs(coarse["H_over_dp"] - data["H_over_dp"]) / data["H_over_dp"]))
    plot(data, out / "fig02_bed_height.png")
    rows = [[Mt, Qt, H] for Mt, Hs in zip(data["Mt"], data["H_over_dp"])
            for Qt, H in zip(data["Qt"], Hs)]
    io.write_csv(out / "fig02_bed_height.csv", ["Mt", "Qt", "H_over_dp"], rows)
    lo, hi = data["H_over_dp"][:, 0], data["H_over_dp"][:, -1]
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
        f"At Q_t = {data['Qt'][0]:g}, H/d_p ranges over {lo.min():.3f}-{lo.max():.3f} (higher M_t, "
        f"taller bed); at Q_t = {data['Qt'][-1]:g} over {hi.min():.2f}-{hi.max():.2f}. The paper "
        "shows the same trend (its figure gives no numbers to compare).",
    ])


if __name__ == "__main__":
    run_scene(scene)
