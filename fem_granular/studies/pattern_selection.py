"""Which pattern near onset (figure 30): the amplitude equations at the moving-surface onset
(fem_granular.amplitude) against the nonlinear (X, Y) layer (the runs of figure 29).

* The coefficient table along M_t = 3 and 4.75 (`fem-granular wnl`'s record, converged).
* The stripes' Landau coefficient in the layer's own measure, d ln h_1/dt = sigma + g_h h_1^2
  (+ g5 h_1^4: the fit keeps the next order, so g_h does not depend on the window), fitted on
  every run of one critical wavelength above onset; against it the expansion with the growth
  kept (fem_granular.amplitude.growth) at each run's Q_t, on the layer's 1D mesh, and its limit
  at the onset, the amplitude equations' g / 4 (h_1 = 2 |A|).
* The stripes' branch: A^2 = -sigma1 (Q_t - Q_tc) / g of the amplitude equations against the
  layer's, from the fitted rates and coefficients extrapolated to the onset; below onset the
  branch is the threshold between the starts that decay and those that grow (figure 29a).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fem_granular.amplitude import RESOLUTION, Expansion, compute as wnl
from fem_granular.amplitude.growth import growing_landau
from fem_granular.chiefs import KSearch
from fem_granular.core import Material, Resolution
from fem_granular.studies import layer_onset
from fem_granular.studies.verdicts import Verdict, compare

MTS = {3.0: np.arange(40.0, 50.01, 1.0), 4.75: np.arange(95.0, 115.01, 5.0)}
# the coefficients on `wnl`'s default mesh (RESOLUTION); the layer's 1D mesh
LAYER_MESH = Resolution(cells=layer_onset.CELLS, degree=3)
NEAR_QT = 45.4                # one more run, nearer the onset than figure 29's
FIT_WINDOW = (3e-3, 0.03)     # h_1 range of the fit with the quintic term
NEAREST = 3                   # runs nearest the onset used for the extrapolation to it
SLOPE_TOL = 0.10              # the mark: the same slope to 10 %


def extra_cases(K_c: float) -> dict:
    common = layer_onset.common_argv(K_c)
    nx = str(layer_onset.NX_PER_WAVE)
    return {f"above_{NEAR_QT:g}": common + ["--nx", nx, "--Qt", repr(NEAR_QT), "--amplitude",
                                            "1e-2", "--t-end", "2000"],
            "above_46_nx16": common + ["--nx", str(2 * layer_onset.NX_PER_WAVE), "--Qt", "46.0",
                                       "--amplitude", "1e-3", "--t-end", "400"]}


def quintic_fit(history: dict, window=FIT_WINDOW) -> dict | None:
    """sigma, g_h, g5 of d ln h_1/dt = sigma + g_h h_1^2 + g5 h_1^4 over the window (least
    squares on central differences of ln h_1, as layer_onset.landau_fit), with the standard
    error of g_h."""
    t, h = history["t"], history["h_1"]
    idx = np.flatnonzero((h > window[0]) & (h < window[1]))
    idx = idx[(idx > 0) & (idx < t.size - 1)]
    if idx.size < 12:
        return None
    rate = (np.log(h[idx + 1]) - np.log(h[idx - 1])) / (t[idx + 1] - t[idx - 1])
    X = np.vstack([np.ones(idx.size), h[idx] ** 2, h[idx] ** 4]).T
    coef, *_ = np.linalg.lstsq(X, rate, rcond=None)
    s2 = float(np.sum((X @ coef - rate) ** 2)) / max(idx.size - 3, 1)
    cov = s2 * np.linalg.inv(X.T @ X)
    return {"sigma": float(coef[0]), "g": float(coef[1]), "g5": float(coef[2]),
            "g_err": float(math.sqrt(cov[1, 1])), "samples": int(idx.size)}


def compute(root: Path, Qt_c: float, K_c: float, material: Material = Material(),
            quick: bool = False) -> dict:
    """The coefficient tables, the layer's runs above onset with their fits, the growing
    stripes' coefficients at their Q_t and the threshold runs of figure 29 (`quick`: figure
    29's quick runs and the one near the onset, no finer mesh)."""
    tables = {Mt: wnl(Mt, "moving", RESOLUTION, material, list(Qts), KSearch(K_max=9.0, K_limit=9.0))
              for Mt, Qts in MTS.items()}
    fig29 = layer_onset.compute(root, Qt_c, K_c, quick=quick)
    runs = {k: r for k, r in fig29["runs"].items() if k.startswith("above")}
    for name, argv in extra_cases(K_c).items():
        if quick and name.endswith("nx16"):
            continue
        runs[name] = layer_onset.run_case(argv, Path(root) / name)
    for r in runs.values():
        r["quintic"] = quintic_fit(r["history"])
    E = Expansion("moving", LAYER_MESH, material)
    growing = {Qt: growing_landau(E, layer_onset.MT, Qt, K_c, material)
               for Qt in sorted({r["record"]["Qt"] for r in runs.values()} | {Qt_c})}
    curve_Q = np.linspace(Qt_c - 1.0, 56.0, 24)
    curve = [growing_landau(E, layer_onset.MT, Qt, K_c, material) for Qt in curve_Q]
    return {"tables": tables, "runs": runs, "fig29": fig29, "growing": growing,
            "curve": {"Qt": curve_Q, "sigma": np.array([c["sigma"] for c in curve]),
                      "g_h": np.array([c["g_h"] for c in curve])},
            "Qt_c": Qt_c, "K_c": K_c}


def layer_fits(data: dict) -> list[tuple]:
    """(Q_t, fit) of the runs of one critical wavelength on the layer's X mesh, by Q_t."""
    return sorted((r["record"]["Qt"], r["quintic"]) for k, r in data["runs"].items()
                  if r.get("quintic") and not k.endswith("nx16"))


def layer_onset_values(data: dict) -> dict:
    """The layer's sigma1 (slope of the fitted rate in eps = Q_t - Q_tc) and g_h at the onset
    (straight line through the NEAREST runs' fitted g_h, evaluated at eps = 0)."""
    fits = layer_fits(data)[:NEAREST]
    eps = np.array([q - data["Qt_c"] for q, _ in fits])
    g = np.array([f["g"] for _, f in fits])
    s = np.array([f["sigma"] for _, f in fits])
    g0 = float(np.polyval(np.polyfit(eps, g, 1), 0.0))
    sigma1 = float(np.polyfit(eps, s, 1)[0])
    return {"g_h": g0, "sigma1": sigma1, "eps": eps.tolist(), "slope_h1": -sigma1 / g0}


def verdicts(data: dict) -> list[Verdict]:
    out = []
    t3 = data["tables"][3.0]
    g_h = t3["landau_stripes"] / 4
    layer = layer_onset_values(data)
    out.append(compare(f"the Landau coefficient of stripes at the onset, g / 4 in h_1 units "
                       f"(amplitude equations), against the layer's fitted g_h (the reference column) extrapolated to "
                       f"the onset from its {NEAREST} runs nearest it", g_h, layer["g_h"],
                       rel=SLOPE_TOL, figure="30a"))
    worst = 0.0
    for Qt, fit in layer_fits(data):
        theory = data["growing"][Qt]["g_h"]
        worst = max(worst, abs(theory - fit["g"]) / abs(fit["g"]))
    out.append(Verdict("the growing stripe's g_h (the expansion with its growth rate kept, on "
                       "the layer's 1D mesh) against the layer's fitted g_h at every Q_t above "
                       "onset", None, f"largest difference {worst:.2%}", worst <= 0.02,
                       "within 2 % at every run", "30a"))
    slope = 4 * t3["amplitude_slope"]          # h_1^2 per unit eps
    out.append(compare("the stripes' branch h_1^2 = 4 A^2 per unit Q_t - Q_tc: the amplitude "
                       "equations' -4 sigma1 / g against the layer's (its fitted sigma1 over "
                       "its g_h at the onset)", slope, layer["slope_h1"], rel=SLOPE_TOL,
                       figure="30b"))
    sub_theory = t3["landau_stripes"] > 0
    sub_layer = all(f["g"] > 3 * f["g_err"] for _, f in layer_fits(data))
    out.append(Verdict("both call the stripes' bifurcation subcritical (g > 0)", None,
                       f"amplitude equations: {t3['bifurcation']}; layer: g_h > 0 at every run",
                       sub_theory and sub_layer, "g > 0, and the layer's g_h above 3 standard "
                       "errors", "30a"))
    th = layer_onset.landau_threshold(data["fig29"])
    if th is not None:
        below = data["fig29"]["runs"][data["fig29"]["below"][0]]["record"]["Qt"]
        h = math.sqrt(max(slope * (below - data["Qt_c"]), 0.0))
        out.append(compare(f"the unstable branch at Q_t = {below:g}: h_1* of the amplitude "
                           "equations against the layer's threshold (figure 29)", h, th["h"],
                           rel=SLOPE_TOL, figure="30b"))
    for Mt, t in data["tables"].items():
        conv = t["convergence"]
        rel = max(conv["landau_stripes"] / abs(t["landau_stripes"]),
                  conv["quadratic_hexagons"] / abs(t["quadratic_hexagons"]),
                  max(e / abs(g) for (_, e), (_, g) in zip(conv["cross_coupling"],
                                                           t["cross_coupling"])))
        out.append(Verdict(f"M_t = {Mt:g}: every coefficient converged (P{RESOLUTION.degree}, "
                           f"{RESOLUTION.cells} against {conv['coarse_cells']} cells)", None,
                           f"largest relative difference {rel:.1e}", rel <= 1e-3,
                           "below 1e-3 relative", "table 30"))
    return out
