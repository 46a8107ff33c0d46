"""One `fem-granular evolve` run from start to record: set-up, integration, analysis, files.

The JSON record (`evolve`) holds the leading K_x = 0 eigenvalue of the moving surface
(fem_granular.evolve.lagrangian) and of the flat one (fem_granular.eigen.spectrum, the paper's model),
the fitted early growth rate and its window, the outcome, the final state, the mass and
energy checks, the steps taken and the run time.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from fem_granular.evolve import output as out_files
from fem_granular.evolve.integrate import (HISTORY, EvolveConfig, default_t_end, energy_budget_check,
                                           integrate, prepare)
from fem_granular.evolve.analysis import OUTCOME_CRITERIA, fit_growth, outcome


def _col(history, name):
    return np.asarray(history, float)[:, HISTORY.index(name)]


def mass_drift(problem, states) -> float:
    """Largest |M/M_t - 1| over `states`, M = (1/C) \\int_0^{Y_s} v dY by Gauss quadrature in
    the height Y over the deformed cells, the map s -> Y inverted by Newton
    (fem_granular.base.profile): the Eulerian check of the Lagrangian bookkeeping (heights, the
    written profiles in Y), which the mass coordinate satisfies by construction."""
    from fem_granular.base import GAUSS_POINTS, MassCoordinateMap, legendre_gauss

    ev = problem.evaluator
    Mt = float(np.real(problem.Mt.value))
    xi, wt = legendre_gauss(GAUSS_POINTS)
    worst = 0.0
    for x in states:
        v_of_s = problem.density_of(x)
        m = MassCoordinateMap(ev, v_of_s, Mt)
        y = m.y(ev.nodes)
        a, b = y[:-1, None], y[1:, None]
        yg = 0.5 * (a + b) + 0.5 * (b - a) * xi[None, :]
        vals = v_of_s(m.s_of_Y(yg.ravel() / m.h)).reshape(yg.shape)
        mass = float(np.sum(0.5 * (b - a) * wt[None, :] * vals))   # \\int v dy, y in d_p
        worst = max(worst, abs(mass / Mt - 1.0))
    return float(worst)


def evolve(cfg: EvolveConfig, out: Path, resume: bool = False, progress=None,
           stop_after: int | None = None, images: bool = True) -> dict:
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    setup = prepare(cfg)
    if progress is not None:
        progress.total = cfg.t_end or default_t_end(setup.mode.omega)
        progress.refresh()
    res = integrate(setup, cfg, out, resume=resume, progress=progress, stop_after=stop_after)
    run = res["run"]
    t, norm = _col(run.history, "t"), _col(run.history, "perturbation_norm")
    fit = fit_growth(t, norm)
    result = outcome(t, norm, _col(run.history, "height"), res["failure"])
    files = {"history": str(out_files.write_history(out / "history.csv", HISTORY, run.history))}
    warnings = []
    omega = setup.mode.omega
    if images and len(run.frames) >= 2:
        files["xdmf"] = str(out_files.write_xdmf(out / "evolution.xdmf", run.frames))
        vtx = out_files.write_vtx(out / "evolution.bp", run.frames)
        if vtx is None:
            warnings.append("no VTX series: this dolfinx has no ADIOS2")
        else:
            files["vtx"] = str(vtx)
        title = f"M_t = {cfg.Mt:g}, Q_t = {cfg.Qt:g}"
        base = setup.problem.profiles(np.zeros_like(run.x), run.frames[0][1] * 0
                                      + np.linspace(0.0, 1.0, run.frames[0][1].size))
        norms = np.interp([f[0] for f in run.frames], t, norm)
        files["space_time"] = str(out_files.space_time(out / "space_time.png", run.frames,
                                                       base, norms, title))
        files["growth"] = str(out_files.growth_curve(out / "growth.png", t, norm, omega.real,
                                                     fit, title))
        gif = out_files.profiles_gif(out / "profiles.gif", run.frames)
        if gif is None:
            warnings.append("no GIF: pillow is not installed (matplotlib's PillowWriter needs it)")
        else:
            files["gif"] = gif
    base_sc = setup.problem.scalars(np.zeros_like(run.x))
    last = run.history[-1]
    final = {k: float(last[HISTORY.index(k)]) for k in
             ("t", "height", "v_plate", "T_plate", "v_top", "T_top", "perturbation_norm")}
    energy_max, energy_warning, energy_failure = energy_budget_check(
        _col(run.history, "energy_residual"), cfg.tol)
    if energy_warning:
        warnings.append(energy_warning)
    if energy_failure and result["outcome"] != "failed":
        result = {"outcome": "failed", "cause": energy_failure}
    flat = setup.flat
    record = {
        "Mt": cfg.Mt, "Qt": cfg.Qt, "surface": "moving",
        "eigenvalue_moving_surface": {"re": omega.real, "im": omega.imag,
                                      "error_estimate": _finite(setup.mode.error_estimate)},
        # the leading vertical (v' != 0) K_x = 0 mode of the flat lid, as the moving one is;
        # the U-shear modes, which do not move the bed, apart (fem_granular.eigen.layer_modes)
        "eigenvalue_flat_surface": None if flat is None else
        {"re": flat.re, "im": flat.im, "error_estimate": _finite(flat.error_estimate),
         "mode": "vertical"},
        "shear_modes_flat_surface": [
            {"re": e.re, "im": e.im, "error_estimate": _finite(e.error_estimate),
             "converged": e.converged, "mode": "U-shear"} for e in setup.flat_shear],
        "growth_rate_fit": fit["rate"],
        "fit_window": fit["window"], "fit_method": fit["method"],
        **result,
        "outcome_criteria": OUTCOME_CRITERIA,
        "final_state": final,
        "base_state": {k: base_sc[k] for k in ("height", "v_plate", "T_plate", "v_top",
                                                "T_top")},
        "mass_drift": mass_drift(setup.problem, [run.history_x0, run.x]),
        "energy_residual_max": energy_max,
        "steps": int(run.step), "t_end": res["t_end"],
        # as the TS used them (read back: the user's options win over --tol)
        "integrator": {**res["settings"],
                       "requested": {"rtol": cfg.tol, "atol": cfg.tol * max(cfg.amplitude, 1e-6)},
                       "residual_evaluations": res["evaluations"],
                       "fixed_dt": cfg.fixed_dt},
        "files": files, "warnings": warnings,
        "runtime_s": time.perf_counter() - t0,
    }
    if result["outcome"] != "failed" and run.t < res["t_end"] * (1 - 1e-12):
        record["warnings"].append(f"stopped at t = {run.t:.6g} after --max-steps "
                                  f"{cfg.max_steps} steps, before t_end = {res['t_end']:.6g}")
    return record


def _finite(x):
    return float(x) if x is not None and math.isfinite(x) else None
