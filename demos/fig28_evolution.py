# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Beyond the paper: the nonlinear evolution of the layer (K_x = 0)
#
# The paper stops at linear theory and conjectures that the unstable base state at
# $(M_t, Q_t) = (5.0, 80.0)$ evolves toward a profile whose solids fraction goes smoothly to
# zero at the surface. Here the full nonlinear, time-dependent 1D equations in the
# Lagrangian mass coordinate (`forms/lagrangian.py`: the surface is $s = 1$ for all time,
# so it moves and mass is conserved) are integrated by PETSc TS (ARKIMEX L2, adaptive)
# from the base state plus its leading $K_x = 0$ mode, at $(5.0, 80.0)$ and at point A
# $(3.0, 19.83)$, to the long-time state. The report puts beside each run the leading
# $K_x = 0$ eigenvalue with the moving surface (`ufl.derivative` of the same residual) and
# with the paper's flat lid, the fitted early rate, the outcome and the final surface
# solids fraction, measured against the conjecture. A second run at $(5.0, 80.0)$ starts
# from a large random perturbation. Last: error against run time of the integrator for a
# few tolerances, against a Richardson-extrapolated fixed-step reference.
#
# Run: `.venv/bin/python demos/fig28_evolution.py [--out results/]` (about 2 minutes on 2
# cores; `--quick` shortens the runs). Part of `fem-granular reproduce`.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.evolve import EvolveConfig, integrate, prepare
from fem_granular.evolve import evolve
from fem_granular.core import Resolution
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene

POINTS = {"B80": (5.0, 80.0), "A": (3.0, 19.83)}
RUNS = "fig28_evolution"
# Each run directory holds what `fem-granular evolve` writes (checkpoint, XDMF, GIF, the
# history); the report links the images and histories, the rest is there for ParaView.
HELPER_OUTPUTS = ("fig28_evolution/*/*",)
TOLERANCES = (1e-3, 1e-4, 1e-5, 1e-6)
# -


# ## Computation
#
# `compute` runs `fem_granular.evolve.run.evolve` (what the CLI runs) for each case and
# returns its JSON records; `work_precision` integrates t in [0, T] at point A on a coarse
# mesh (the time error does not depend on it) for each tolerance and compares the final
# state with the extrapolated reference.

def compute(out: Path, cases, session=None) -> dict:
    records = {}
    for name, cfg in cases.items():
        records[name] = evolve(cfg, out / RUNS / name)
    return records


def work_precision(tolerances=TOLERANCES, t_end=2.0, cells=16, amplitude=1e-2, n_ref=400):
    res = Resolution(cells=cells)
    base = EvolveConfig(*POINTS["A"], resolution=res, t_end=t_end, amplitude=amplitude)
    setup = prepare(base, flat=False)

    def final(cfg):
        t0 = time.perf_counter()
        r = integrate(setup, cfg, None)
        return np.real(r["run"].x), time.perf_counter() - t0, r["run"].step

    fixed = [final(EvolveConfig(**{**base.__dict__, "fixed_dt": t_end / (k * n_ref)}))[0]
             for k in (1, 2, 4)]
    # second order: Richardson on (n, 2n) and (2n, 4n); their difference bounds the error
    # of the finer extrapolation
    coarse_ref = fixed[1] + (fixed[1] - fixed[0]) / 3.0
    ref = fixed[2] + (fixed[2] - fixed[1]) / 3.0
    ref_err = float(np.abs(ref - coarse_ref).max() / amplitude)
    rows = []
    for tol in tolerances:
        x, secs, steps = final(EvolveConfig(**{**base.__dict__, "tol": tol}))
        rows.append({"tol": tol, "error": float(np.abs(x - ref).max() / amplitude),
                     "runtime_s": secs, "steps": steps})
    return {"rows": rows, "reference_error": ref_err, "t_end": t_end, "cells": cells,
            "n_ref": n_ref}


def plot_work_precision(wp, path):
    fig, axes = figure(width=5.0, height=3.8)
    ax = axes[0, 0]
    secs = [r["runtime_s"] for r in wp["rows"]]
    errs = [r["error"] for r in wp["rows"]]
    ax.loglog(secs, errs, "o-", label="ARKIMEX L2, adaptive")
    for r in wp["rows"]:
        ax.annotate(f"tol {r['tol']:.0e}", (r["runtime_s"], r["error"]), fontsize=7,
                    textcoords="offset points", xytext=(5, 3))
    # room on the right for the last point's label
    ax.set_xlim(min(secs) / 1.5, max(secs) * 2.5)
    ax.axhline(wp["reference_error"], color="0.5", ls=":", label="reference's own error")
    ax.set_xlabel("run time (s)")
    ax.set_ylabel("max error of the final state / amplitude")
    ax.set_title(f"work-precision at A, t in [0, {wp['t_end']:g}]")
    ax.legend(loc="lower left")
    files.save_figure(fig, path)
    close(fig)


def verdict(rec) -> str:
    """The paper's conjecture against a run, in words computed from the record."""
    v_top, base = rec["final_state"]["v_top"], rec["base_state"]["v_top"]
    text = ("the solids fraction at the surface goes to zero" if v_top < 1e-3 else
            f"the solids fraction at the surface does not go to zero (v(1) = {v_top:.4f} at "
            f"t = {rec['final_state']['t']:.4g}")
    if v_top >= 1e-3:
        text += (f", {'equal to' if abs(v_top - base) < 1e-6 else 'not equal to'} the base "
                 f"state's {base:.4f} to 1e-6)")
    return text


def scene(out: Path, session=None, quick: bool = False) -> str:
    t0 = time.perf_counter()
    # tol 1e-5: the long runs need the outcome, not the last digit of the rate (the tests
    # hold the rate to 1e-3 at tol 1e-6)
    cases = {"B80": EvolveConfig(*POINTS["B80"], t_end=12.0 if quick else None, tol=1e-5),
             "A": EvolveConfig(*POINTS["A"], t_end=8.0 if quick else None, tol=1e-5),
             "B80_random": EvolveConfig(*POINTS["B80"], perturb="random", amplitude=0.2,
                                        t_end=12.0 if quick else 40.0, tol=1e-5)}
    recs = compute(out, cases)
    wp = work_precision(TOLERANCES[:3] if quick else TOLERANCES)
    plot_work_precision(wp, out / "fig28_work_precision.png")
    lines = ["## Beyond the paper: nonlinear evolution of the layer at K_x = 0", ""]
    rows = ["| run | (M_t, Q_t) | start | Omega moving surface | Omega flat lid | fitted rate "
            "| rel. diff. | outcome | v(1) at end, base state | steps | energy residual | mass drift |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, rec in recs.items():
        m, f = rec["eigenvalue_moving_surface"], rec["eigenvalue_flat_surface"]
        cfg = cases[name]
        rate = rec["growth_rate_fit"] if cfg.perturb == "mode" else None
        rel = abs(rate - m["re"]) / abs(m["re"]) if rate is not None else float("nan")
        v0_top = rec["base_state"]["v_top"]
        rows.append(
            f"| {name} | ({cfg.Mt:g}, {cfg.Qt:g}) | {cfg.perturb} {cfg.amplitude:g} | "
            f"{m['re']:.6f} {m['im']:+.6f}i | {f['re']:.6f} {f['im']:+.6f}i | "
            + (f"{rate:.6f} | {rel:.1e}" if rate is not None else "- | -")
            + f" | {rec['outcome']}"
            + (f" ({rec.get('cause', '')})" if rec["outcome"] == "failed" else "")
            + f" | {rec['final_state']['v_top']:.4f}, {v0_top:.4f} | {rec['steps']} | "
            f"{rec['energy_residual_max']:.1e} | {rec['mass_drift']:.1e} |")
    lines += rows + [""]
    for name in recs:
        lines += [f"![{name} space-time]({RUNS}/{name}/space_time.png)",
                  f"![{name} growth]({RUNS}/{name}/growth.png)", ""]
    lines.append("Histories: " + ", ".join(f"`{RUNS}/{n}/history.csv`" for n in recs) + ".")
    b80 = recs["B80"]
    unstable_flat = b80["eigenvalue_flat_surface"]["re"] > 0
    stable_moving = b80["eigenvalue_moving_surface"]["re"] < 0
    lines += [
        "",
        "Paper's conjecture: the unstable base state at (5.0, 80.0) evolves toward a profile "
        "whose solids fraction goes smoothly to zero at the surface. "
        f"With the flat lid the leading K_x = 0 eigenvalue there is "
        f"{b80['eigenvalue_flat_surface']['re']:+.5f} ("
        + ("unstable" if unstable_flat else "not unstable")
        + f"); with the moving surface it is {b80['eigenvalue_moving_surface']['re']:+.5f} "
        f"{b80['eigenvalue_moving_surface']['im']:+.5f}i ("
        + ("a damped oscillation: the K_x = 0 instability does not survive when the surface "
           "moves and mass is conserved" if stable_moving else "unstable")
        + f"). Evolved from its leading mode the layer {b80['outcome']}; "
        + verdict(b80) + ". From a random perturbation of amplitude "
        f"{cases['B80_random'].amplitude:g} it {recs['B80_random']['outcome']}; "
        + verdict(recs["B80_random"]) + " (its absolute tolerance is "
        f"{recs['B80_random']['integrator']['atol']:.0e}: the tail of its growth curve below "
        "that is not resolved). At A the layer "
        + f"{recs['A']['outcome']}; " + verdict(recs["A"]) + ". "
        "The 1D runs answer only for K_x = 0; the conjecture for K_x > 0 modes is not tested "
        "here.",
        "",
        "![work-precision](fig28_work_precision.png)",
        "",
        "| tol | steps | run time (s) | error / amplitude |", "|---|---|---|---|",
        *[f"| {r['tol']:.0e} | {r['steps']} | {r['runtime_s']:.2f} | {r['error']:.2e} |"
          for r in wp["rows"]],
        "",
        f"Reference: fixed steps {wp['n_ref']}, {2 * wp['n_ref']} and {4 * wp['n_ref']} over t "
        f"in [0, {wp['t_end']:g}], Richardson-extrapolated from the two finer (its error, "
        f"against the extrapolation from the two coarser: {wp['reference_error']:.1e}); the "
        "fitted rate of random starts is not shown (many modes). P3 on "
        f"{wp['cells']} cells. Scene run time "
        f"{time.perf_counter() - t0:.0f} s.",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
