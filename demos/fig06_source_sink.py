# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 6: a nearly elastic plate against a dissipative one
#
# At $M_t = 3.5$ the paper (section 3, figure 6) compares a nearly elastic plate,
# $e_w = 0.97$ at $Q_t = 23.32$, with a dissipative one, $e_w = 0.5$ at $Q_t = 69.97$, and
# says their solids-fraction and temperature profiles are "the same": the elastic plate needs
# less input for the same bed because it loses less of it. We plot both pairs of profiles
# and report how far apart they are, as computed; nothing is adjusted.
#
# Going beyond the paper: we also find, by root finding in $Q_t$ (`scipy.optimize.brentq`),
# the input at $e_w = 0.97$ whose bed height equals that of the $e_w = 0.5$ case, and report
# the profile difference there. If the two plates differed only in how much of the input
# they absorb, this matched pair would coincide.
#
# Run: `.venv/bin/python demos/fig06_source_sink.py [--out results/]` (about 2 s, most of it
# loading dolfinx). Part of `fem-granular reproduce`.
#
# Self-convergence: the same comparison on half as many cells.

# +
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from fem_granular.core import files
from fem_granular.core import Resolution
from fem_granular.core import Material
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

MT = 3.5
ELASTIC = (0.97, 23.32)       # (e_w, Q_t)
DISSIPATIVE = (0.5, 69.97)
Y_PLOT = np.linspace(0.0, 1.0, 201)
# H is smooth in Q_t and the states are converged to ~1e-10 in H: a tighter root is noise.
QT_XTOL = 1e-9
# -


# ## Computation

def case(state, Y):
    v, T = state.profiles(Y)
    bal = state.energy_balance()
    return {"e_w": state.material.e_w, "Qt": state.Qt, "v": v, "T": T,
            "H_over_dp": state.H_over_dp, "into_bed": bal["into_bed"]}


def difference(a, b) -> dict:
    return {"dv": float(np.max(np.abs(a["v"] - b["v"]))),
            "dT_rel": float(np.max(np.abs(a["T"] - b["T"]) / b["T"])),
            "dH_rel": abs(a["H_over_dp"] - b["H_over_dp"]) / b["H_over_dp"]}


def match_height(Mt, e_w, H_target, Qt_guess, material, solver):
    """Q_t at which the bed on a plate of restitution e_w is H_target high. H grows with
    Q_t, so the bracket is widened geometrically from Q_t_guess until it changes sign."""
    mat = material.replace(e_w=e_w)

    def gap(Qt):
        return solver.solve(Mt, Qt, mat).H_over_dp - H_target

    lo = hi = Qt_guess
    while gap(lo) > 0:
        lo /= 1.5
    while gap(hi) < 0:
        hi *= 1.5
    if lo == hi:
        return lo
    return brentq(gap, lo, hi, xtol=QT_XTOL)


def compute(Mt=MT, elastic=ELASTIC, dissipative=DISSIPATIVE, Y=Y_PLOT, material=Material(),
            cells=Resolution().cells, degree=Resolution().degree, session=None):
    session = session or Session()
    res = {"cells": cells, "degree": degree}
    Y = np.asarray(Y)
    t0 = time.perf_counter()
    sink_state = session.base(Mt, dissipative[1], material.replace(e_w=dissipative[0]), **res)
    sink = case(sink_state, Y)
    source = case(session.base(Mt, elastic[1], material.replace(e_w=elastic[0]), **res), Y)
    t_pair = time.perf_counter() - t0
    Qt_match = match_height(Mt, elastic[0], sink["H_over_dp"], elastic[1], material,
                            session.base_solver(**res))
    matched = case(session.base(Mt, Qt_match, material.replace(e_w=elastic[0]), **res), Y)
    return {"Y": Y, "Mt": Mt, "source": source, "sink": sink, "matched": matched,
            "paper_pair": difference(source, sink), "matched_pair": difference(matched, sink),
            "cells": cells, "degree": degree, "grading": sink_state.grading,
            "pair_runtime_s": t_pair,
            "runtime_s": time.perf_counter() - t0}


# ## Figure

def plot(data, path):
    Y = data["Y"]
    fig, axes = figure(ncols=2)
    styles = [("sink", "-", "C0"), ("source", "--", "C3"), ("matched", ":", "k")]
    for key, ls, color in styles:
        c = data[key]
        label = f"$e_w$ = {c['e_w']:g}, $Q_t$ = {c['Qt']:.6g}"
        if key == "matched":
            label += " (same H, beyond the paper)"
        axes[0, 0].plot(Y, c["v"], ls=ls, color=color, label=label)
        axes[0, 1].plot(Y, c["T"], ls=ls, color=color, label=label)
    axes[0, 0].set_ylabel("solids fraction $v$")
    axes[0, 1].set_ylabel("granular temperature $T^*$ (log scale)")
    axes[0, 1].set_yscale("log")
    axes[0, 0].set_title("(a) solids fraction")
    axes[0, 1].set_title("(b) granular temperature")
    for ax in axes[0]:
        ax.set_xlabel("$Y$")
    # The curves fill both panels; one legend below them hides nothing.
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="upper center", ncol=3,
               bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(f"Figure 6: nearly elastic against dissipative plate, $M_t$ = {data['Mt']:g}")
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def write_csv(data, out):
    keys = ("sink", "source", "matched")
    rows = [[key, data[key]["e_w"], data[key]["Qt"], Y, data[key]["v"][i], data[key]["T"][i]]
            for key in keys for i, Y in enumerate(data["Y"])]
    files.write_csv(out / "fig06_source_sink.csv", ["case", "e_w", "Qt", "Y", "v", "T"], rows)


def cases_table(data) -> list[str]:
    lines = ["| case | e_w | Q_t | H/d_p | flux into the bed (Q_t - wall loss) |",
             "|---|---|---|---|---|"]
    names = {"sink": "paper, dissipative plate", "source": "paper, nearly elastic plate",
             "matched": "same H (brentq), nearly elastic plate"}
    for key, name in names.items():
        c = data[key]
        lines.append(f"| {name} | {c['e_w']:g} | {c['Qt']:.6g} | {c['H_over_dp']:.5f} | "
                     f"{c['into_bed']:.4f} |")
    return lines


def self_convergence(fine, coarse) -> float:
    """Largest relative change of any profile of the three cases on the coarser mesh: the
    discretisation error against which the differences between cases are judged."""
    return max(float(np.max(np.abs(coarse[k][f] / fine[k][f] - 1)))
               for k in ("sink", "source", "matched") for f in ("v", "T"))


def verdict(diff, resolution) -> str:
    size = max(diff["dv"], diff["dT_rel"])
    if size < 10 * resolution:
        return (f"identical within the discretisation error ({resolution:.0e}): the "
                "profiles coincide")
    return (f"{size / resolution:.0e} times the discretisation error ({resolution:.0e}): a real "
            "difference, not a numerical one")


def paper_same(diff, resolution) -> str:
    """The paper's "the same" at its own pair of Q_t, as a verdict."""
    same = max(diff["dv"], diff["dT_rel"]) < 10 * resolution
    return ("so the paper's statement holds at its Q_t" if same else
            "so the profiles are not the same at the paper's Q_t")


def flux_note(data, resolution) -> str:
    """Whether the two plates that carry the same bed feed it the same flux (what the
    equations imply: e_w enters only the plate condition)."""
    a, b = data["matched"]["into_bed"], data["sink"]["into_bed"]
    rel = abs(a - b) / abs(b)
    if rel < 10 * resolution:
        return (f"The plates then feed {a:.6g} and {b:.6g} into the bed (relative difference "
                f"{rel:.0e}, within the discretisation error): as the equations imply, since "
                "e_w enters only the plate condition, the bed above the plate is fixed by the "
                "flux it receives, and plates that pass the same flux carry the same bed.")
    return (f"The plates then feed {a:.6g} and {b:.6g} into the bed (relative difference "
            f"{rel:.0e}): not the same flux, although e_w enters only the plate condition.")


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Y = Y_PLOT[::4] if quick else Y_PLOT
    data = compute(Y=Y, session=session)
    coarse = compute(Y=Y, cells=data["cells"] // 2, session=session)
    plot(data, out / "fig06_source_sink.png")
    write_csv(data, out)
    p, m = data["paper_pair"], data["matched_pair"]
    conv = self_convergence(data, coarse)
    Qm, Qs = data["matched"]["Qt"], data["source"]["Qt"]
    return "\n".join([
        "## Figure 6: nearly elastic against dissipative plate",
        "",
        "![fig06](fig06_source_sink.png)",
        "",
        f"Data: `fig06_source_sink.csv`. M_t = {data['Mt']:g}, P{data['degree']} on "
        f"{data['cells']} cells (grading {data['grading']:g}); the paper's pair took "
        f"{data['pair_runtime_s']:.3f} s, the whole comparison with root finding "
        f"{data['runtime_s']:.2f} s.",
        f"Self-convergence: largest relative change of any profile on {data['cells'] // 2} "
        f"cells {conv:.1e}; the matched Q_t there is {coarse['matched']['Qt']:.8g} "
        f"(here {Qm:.8g}).",
        "",
        *cases_table(data),
        "",
        f"The paper calls the two profiles the same. Measured: max |dv| = {p['dv']:.2e}, "
        f"max |dT*|/T* = {p['dT_rel']:.2e}, and their heights differ by "
        f"{100 * p['dH_rel']:.2f} %; that is {verdict(p, conv)}, {paper_same(p, conv)}.",
        "",
        f"Beyond the paper: the nearly elastic plate gives the same H as the dissipative one "
        f"at Q_t = {Qm:.6g} (brentq to {QT_XTOL:g} in Q_t); the paper's {Qs:g} lies "
        f"{100 * (Qs / Qm - 1):+.1f} % from it. There max |dv| = {m['dv']:.1e} and max |dT*|/T* = "
        f"{m['dT_rel']:.1e}: {verdict(m, conv)}. {flux_note(data, conv)}",
    ])


if __name__ == "__main__":
    run_scene(scene)
