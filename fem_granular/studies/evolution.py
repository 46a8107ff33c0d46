"""The nonlinear evolution of the layer at K_x = 0 against the paper's conjecture (figure 28).

The paper (section 3) conjectures that the unstable base state at POINT_CONJECTURE
(5.0, 80.0) evolves toward a profile whose solids fraction goes smoothly to zero at the
surface. `compute` runs what `fem-granular evolve` runs (fem_granular.evolve.evolve: the 1D
Lagrangian equations, moving surface, PETSc TS) from the leading K_x = 0 mode there and at
point A, and from a large random perturbation at (5.0, 80.0); then the integrator's error
against run time for a few tolerances (`work_precision`), against a fixed-step reference
Richardson-extrapolated from its two finer step sizes. `verdicts` says what the runs find.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem_granular.core import Resolution, paper
from fem_granular.core.numerics import Stopwatch, richardson
from fem_granular.evolve import EvolveConfig, evolve, integrate, prepare
from fem_granular.studies.verdicts import Verdict

RUNS = "fig28_evolution"     # the runs' directory, under the scene's output
TOLERANCES = (1e-3, 1e-4, 1e-5, 1e-6)
ZERO_SURFACE = 1e-3          # v(1) below this: the solids fraction at the surface is zero
SAME_STATE = 1e-6            # |v(1) - v0(1)| below this: back at the base state
RATE_REL = 1e-2              # fitted early rate against the eigenvalue (the fit's window)


def cases(quick=False) -> dict:
    """The runs, tol 1e-5: the long runs need the outcome, not the last digit of the rate
    (the tests hold the rate to 1e-3 at tol 1e-6)."""
    B80, A = paper.POINT_CONJECTURE, paper.POINT_A
    return {"B80": EvolveConfig(*B80, t_end=12.0 if quick else None, tol=1e-5),
            "A": EvolveConfig(*A, t_end=8.0 if quick else None, tol=1e-5),
            "B80_random": EvolveConfig(*B80, perturb="random", amplitude=0.2,
                                       t_end=12.0 if quick else 40.0, tol=1e-5)}


def compute(out: Path, session=None, quick: bool = False) -> dict:
    """Every case's record (evolve's JSON record; its files in out/RUNS/<name>) and the
    work-precision study. The session is not used: each run sets up its own problem."""
    with Stopwatch() as clock:
        runs = cases(quick)
        records = {name: evolve(cfg, Path(out) / RUNS / name) for name, cfg in runs.items()}
        wp = work_precision(TOLERANCES[:3] if quick else TOLERANCES)
    return {"cases": runs, "records": records, "work_precision": wp, "runtime_s": clock.seconds}


def work_precision(tolerances=TOLERANCES, t_end=2.0, cells=16, amplitude=1e-2, n_ref=400):
    """t in [0, t_end] at point A on a coarse mesh (the time error does not depend on it):
    the final state's largest error over the amplitude at each tolerance, against fixed
    steps n_ref, 2 n_ref, 4 n_ref (second order) extrapolated from the two finer; the
    extrapolation from the two coarser bounds the reference's own error."""
    base = EvolveConfig(*paper.POINT_A, resolution=Resolution(cells=cells), t_end=t_end,
                        amplitude=amplitude)
    setup = prepare(base, flat=False)

    def final(**change):
        with Stopwatch() as clock:
            r = integrate(setup, EvolveConfig(**{**base.__dict__, **change}), None)
        return np.real(r["run"].x), clock.seconds, r["run"].step

    fixed = [final(fixed_dt=t_end / (k * n_ref))[0] for k in (1, 2, 4)]
    ref = richardson(fixed[1], fixed[2], ratio=2.0, order=2)
    ref_err = float(np.abs(ref - richardson(fixed[0], fixed[1], ratio=2.0, order=2)).max()
                    / amplitude)
    rows = []
    for tol in tolerances:
        x, secs, steps = final(tol=tol)
        rows.append({"tol": tol, "error": float(np.abs(x - ref).max() / amplitude),
                     "runtime_s": secs, "steps": steps})
    return {"rows": rows, "reference_error": ref_err, "t_end": t_end, "cells": cells,
            "n_ref": n_ref}


def rate_difference(rec, cfg):
    """|fitted rate - Omega_r| / |Omega_r| of a run from the leading mode (None otherwise:
    a random start excites many modes)."""
    m = rec["eigenvalue_moving_surface"]["re"]
    return None if cfg.perturb != "mode" else abs(rec["growth_rate_fit"] - m) / abs(m)


def surface_text(rec) -> str:
    v, base = rec["final_state"]["v_top"], rec["base_state"]["v_top"]
    return f"v(1) = {v:.4f} at t = {rec['final_state']['t']:.4g} (base state {base:.4f})"


def verdicts(data) -> list[Verdict]:
    recs, runs = data["records"], data["cases"]
    b80 = recs["B80"]
    flat, moving = b80["eigenvalue_flat_surface"], b80["eigenvalue_moving_surface"]
    out = [Verdict(claim="At (5.0, 80.0) the base state is unstable (K_x = 0, the paper's flat "
                         "lid)", paper="unstable (section 3)", ours=flat["re"],
                   holds=bool(flat["re"] > 0), rule="leading Omega_r > 0"),
           Verdict(claim="With the moving surface (mass conserved) that K_x = 0 instability "
                         "does not survive", ours=f"{moving['re']:+.5f} {moving['im']:+.5f}i",
                   holds=bool(moving["re"] < 0),
                   rule="leading Omega_r < 0 (with Omega_i != 0: a damped oscillation)")]
    for name, rec in recs.items():
        rel = rate_difference(rec, runs[name])
        if rel is not None:
            out.append(Verdict(claim=f"{name}: the fitted early growth rate is the moving "
                               "surface's leading Omega_r", ours=f"relative difference {rel:.1e}",
                               holds=bool(rel <= RATE_REL), rule=f"within {RATE_REL:g} relative"))
    for name, rec in recs.items():
        v = rec["final_state"]["v_top"]
        start = f"{runs[name].perturb} {runs[name].amplitude:g}"
        if (runs[name].Mt, runs[name].Qt) == paper.POINT_CONJECTURE:
            out.append(Verdict(
                claim=f"{name} (from {start}): the solids fraction at the surface goes to zero "
                      "(the paper's conjecture)", paper="v(1) -> 0 (section 3)",
                ours=f"{rec['outcome']}; {surface_text(rec)}", holds=bool(v < ZERO_SURFACE),
                rule=f"v(1) at the end below {ZERO_SURFACE:g}"))
        out.append(Verdict(claim=f"{name} (from {start}): the layer returns to its base state",
                           ours=f"{rec['outcome']}; {surface_text(rec)}",
                           holds=bool(abs(v - rec["base_state"]["v_top"]) < SAME_STATE),
                           rule=f"|v(1) - v0(1)| below {SAME_STATE:g}"))
    wp = data["work_precision"]
    out.append(Verdict(claim="Work-precision: the reference's own error lies below every run's",
                       ours=f"{wp['reference_error']:.1e} against at least "
                            f"{min(r['error'] for r in wp['rows']):.2e}",
                       holds=wp["reference_error"] < min(r["error"] for r in wp["rows"]),
                       rule="reference error below the smallest run error"))
    return out
