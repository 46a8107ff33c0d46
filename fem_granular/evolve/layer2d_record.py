"""One `fem-granular evolve --dim 2` run from start to record: the box, its base state and
linearisation, the Fourier route's eigenvalue for comparison, the integration, what the run
did (fem_granular.evolve.analysis: the same criteria as the 1D command) and its files.

The record's keys are those of the issue that asked for the command: eigenvalue_2d_linear
(the linearisation's eigenvalue nearest the Fourier one, with their distance), eigenvalue_fourier
(the moving-surface Fourier eigenvalue at the box's K_x, with its error estimate),
growth_rate_fit, fit_window, outcome (+ period or cause), saturated_amplitude (the surface
mode's amplitude |2 h_n| at the end, for a state that stopped changing), dominant_wavenumber,
mass_drift, energy_residual_max, steps, dofs, ranks, runtime_s.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from fem_granular.evolve.analysis import fit_growth, outcome
from fem_granular.evolve.layer2d import LayerProblem
from fem_granular.evolve.layer2d_output import write_history, write_series
from fem_granular.evolve.layer2d_run import HISTORY, LayerConfig, check_config, initial_state, integrate


def _col(history, name):
    return np.asarray(history, float)[:, HISTORY.index(name)]


def linear_modes(problem: LayerProblem, target_omega: complex | None, nev: int = 12):
    """(the 2D eigenvalue nearest target_omega, its real eigenvector, the leading one)."""
    modes = problem.eigenvalues(nev=nev, vectors=True)
    lead = modes[0]
    best = lead if target_omega is None else min(modes, key=lambda m: abs(m[0] - target_omega))
    return best[0], best[1], lead[0]


def evolve_layer(cfg: LayerConfig, out: Path | None, resume: bool = False, progress=None,
                 stop_after: int | None = None, fourier: dict | None = None,
                 series: bool = True) -> dict:
    """Run `cfg`; returns {"record", "frames", "sampler"} (frames: the sampled fields the
    images are drawn from). `fourier`: the Fourier route's eigenvalue at the box's K_x
    ({"re", "im", "error_estimate"}) if known (else None in the record)."""
    from mpi4py import MPI

    check_config(cfg)
    t0 = time.perf_counter()
    comm = MPI.COMM_WORLD
    problem = LayerProblem(cfg.length, cfg.nx, cfg.resolution, cfg.material, comm)
    problem.base(cfg.Mt, cfg.Qt)
    target = None if fourier is None else complex(fourier["re"], fourier["im"])
    omega2d, vector, leading2d = linear_modes(problem, target)
    x0 = initial_state(problem, cfg, vector)
    if progress is not None:
        progress.total = cfg.t_end
        progress.refresh()
    res = integrate(problem, cfg, x0, out, resume=resume, progress=progress,
                    stop_after=stop_after)
    run, sampler = res["run"], res["sampler"]
    H = run.history
    t, norm = _col(H, "t"), _col(H, "perturbation_norm")
    fit = fit_growth(t, norm)
    result = outcome(t, norm, _col(H, "h_1"), res["failure"])
    files = {}
    if out is not None:
        files["history"] = str(write_history(Path(out) / "history.csv", HISTORY, H, comm))
        if series and run.states:
            files["series"] = str(write_series(Path(out) / "evolution", problem, run.states))
    mass = _col(H, "mass")
    last = run.frames[-1][1]
    n_dom = sampler.dominant_mode(last)
    settled = result["outcome"] in ("steady", "periodic")
    record = {
        "Mt": cfg.Mt, "Qt": cfg.Qt, "dim": 2, "L": cfg.length, "nx": cfg.nx,
        "K_box": 2 * math.pi / cfg.length,
        "eigenvalue_2d_linear": {"re": omega2d.real, "im": omega2d.imag,
                                 "distance_to_fourier": None if target is None
                                 else abs(omega2d - target)},
        "eigenvalue_2d_leading": {"re": leading2d.real, "im": leading2d.imag},
        "eigenvalue_fourier": fourier,
        "growth_rate_fit": fit["rate"], "fit_window": fit["window"], "fit_method": fit["method"],
        **result,
        "saturated_amplitude": float(_col(H, f"h_{max(1, min(n_dom, 12))}")[-1]) if settled else None,
        "dominant_wavenumber": n_dom * 2 * math.pi / cfg.length if n_dom else 0.0,
        "mass_drift": float(np.max(np.abs(mass / mass[0] - 1.0))),
        "energy_residual_max": float(np.max(np.abs(_col(H, "energy_residual")))),
        "steps": int(run.step), "t_end": cfg.t_end, "t_final": run.t, "dofs": problem.dofs, "ranks": comm.size,
        "integrator": {**res["integrator"], "residual_evaluations": res["evaluations"],
                       "fixed_dt": cfg.fixed_dt},
        "files": files, "warnings": [],
        "runtime_s": time.perf_counter() - t0,
    }
    if result["outcome"] != "failed" and run.t < cfg.t_end * (1 - 1e-12):
        record["warnings"].append(f"stopped at t = {run.t:.6g} after --max-steps "
                                  f"{cfg.max_steps} steps, before t_end = {cfg.t_end:.6g}")
    return {"record": record, "frames": run.frames, "sampler": sampler}
