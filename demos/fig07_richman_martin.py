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
# The paper names three differences, checked from the data by
# fem_granular.studies.richman_martin (its docstring defines a "step"): the temperatures
# agree well; the solids fractions differ, mostly near the surface; and our model ends in a
# "step change" at both points, while Richman's profile has a step at (5.0, 27.7) and goes
# smoothly to zero at (3.0, 19.8). Zero normal stress empties the surface: that layer is an
# atmosphere without a top, resolved with grading 5.
#
# Run: `.venv/bin/python demos/fig07_richman_martin.py [--out results/]` (about 10 s on 2
# cores: loading dolfinx, compiling both forms, both resolutions). Part of
# `fem-granular reproduce`.
# Self-convergence: everything again on twice the cells (the root $Q_t$ too); the report
# prints the changes.

# +
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import richman_martin as study
from fem_granular.studies.verdicts import markdown, summary
# -


# ## Figure

def plot(data, path):
    fig, axes = figure(ncols=3, width=4.3, height=4.0)
    ax_v, ax_T, ax_z = axes[0]
    for i, c in enumerate(data["points"]):
        col, lab = f"C{i}", f"({c['Mt']:g}, {c['Qt']:g})"
        zs = f"zero stress, $Q_t$ = {c['Qt_zs']:.2f}"
        # our layer ends at y = H: the solids fraction drops to zero there (the step)
        y_o, v_o = np.append(c["y"], c["H_ours"]), np.append(c["v_ours"], 0.0)
        ax_v.plot(y_o, v_o, color=col, label=f"force balance {lab}")
        ax_v.plot(c["y_zs"], c["v_zs_full"], color=col, ls="--", label=zs)
        ax_T.semilogy(c["y"], c["T_ours"], color=col, label=f"force balance {lab}")
        ax_T.semilogy(c["y_zs"], c["T_zs_full"], color=col, ls="--", label=zs)
        ax_z.plot(y_o - c["H_ours"], v_o, color=col, label=f"force balance {lab}")
        ax_z.plot(c["y_zs"] - c["H_ours"], c["v_zs_full"], color=col, ls="--",
                  label="zero stress")
    for ax, title, ylabel, where in ((ax_v, "(a) solids fraction", "solids fraction $v$",
                                      "lower center"),
                                     (ax_T, "(b) temperature", "granular temperature $T^*$",
                                      "upper right")):
        ax.set_xlabel("height $y$ (particle diameters)")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        ax.legend(loc=where, fontsize=7)
    ax_z.set_xlim(-3.0, 2.0)
    ax_z.set_xlabel("$y - H$ (particle diameters; $H$: our surface)")
    ax_z.set_ylabel("solids fraction $v$")
    ax_z.set_title("(c) near the surface", fontsize=10)
    fig.suptitle("Figure 7: force balance (solid) and zero normal stress (dashed) at the "
                 "surface, same $M_t$ and $v(0)$", fontsize=10)
    fig.tight_layout()
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def write_csv(data, out):
    rows = []
    for c in data["points"]:
        for model, y, v, T in (("force-balance", c["y"], c["v_ours"], c["T_ours"]),
                               ("zero-stress", c["y_zs"], c["v_zs_full"], c["T_zs_full"])):
            rows += [[c["Mt"], c["Qt"], c["Qt_zs"], model, yi, vi, Ti]
                     for yi, vi, Ti in zip(y[::10], v[::10], T[::10])]
    files.write_csv(out / "fig07_richman_martin.csv",
                    ["Mt", "Qt", "Qt_zero_stress", "model", "y_over_dp", "v", "T"], rows)


def convergence_line(c, r, cells) -> str:
    fw = "" if r["fall_width"] is None else f", the 90-10 % fall width by {r['fall_width']:.1e} d_p"
    return (f"Self-convergence at ({c['Mt']:g}, {c['Qt']:g}) against {cells} cells: matched "
            f"Q_t changes by {r['Qt_zs']:.1e} (relative), zero-stress profiles by "
            f"{r['v_zs']:.1e} (v) and {r['T_zs']:.1e} (T), force-balance profiles by "
            f"{r['v_ours']:.1e} (v) and {r['T_ours']:.1e} (T), the largest temperature "
            f"difference by {r['T_rel_max']:.1e}{fw}.")


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.compute(session, quick=quick)
    fine = study.compute(session, cells=2 * data["cells"], quick=quick)
    conv = study.convergence(data, fine)
    plot(data, out / "fig07_richman_martin.png")
    write_csv(data, out)
    verdicts = study.verdicts(data)
    return "\n".join([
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
        *(f"At (M_t, Q_t) = ({c['Mt']:g}, {c['Qt']:g}) the zero-stress model has the same "
          f"v(0) = {c['v0']:.5f} at Q_t = {c['Qt_zs']:.4f}." for c in data["points"]),
        "",
        markdown(verdicts),
        "",
        summary(verdicts) + ".",
        "",
        *(convergence_line(c, r, 2 * data["cells"]) for c, r in zip(data["points"], conv)),
        "",
        "The paper gives no numbers for figure 7; the comparison is qualitative, and Richman "
        "& Martin's own closures are not ours (the zero-stress curve is our model with their "
        "top condition).",
    ])


if __name__ == "__main__":
    run_scene(scene)
