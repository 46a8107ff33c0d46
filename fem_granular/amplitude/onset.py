"""`fem-granular wnl`: the amplitude equations at the stationary onset along one M_t, with
each coefficient's mesh-convergence estimate.

The onset (Q_tc, K_c) is the first zero crossing of the S chief (the stationary mode) that
the project's one neutral search finds along M_t (fem_granular.chiefs.neutral on a
fem_granular.chiefs.ChiefSearch); sigma1 = dOmega/dQ_t there is the exact derivative of
fem_granular.eigen.sensitivity (right and left eigenvectors, base state's response included).
The cubic and quadratic coefficients are those of fem_granular.amplitude.landau on the
expansion of forms.harmonics. Everything is computed on the resolution asked for and on half
its cells at the same (Q_tc, K_c): the difference is each number's convergence estimate.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from fem_granular.chiefs import ChiefSearch, KSearch, neutral, search_for
from fem_granular.core import Material, Resolution, SolverError
from fem_granular.eigen import Spectrum, sensitivity

from fem_granular.amplitude.expansion import Expansion
from fem_granular.amplitude.landau import Landau
from fem_granular.amplitude.selection import amplitude_slope, predict

THETAS = tuple(range(15, 180, 15))          # degrees: the cross-coupling table
# the command's default mesh: the onset search and the coefficients; the estimates come from
# half its cells, which must still resolve the layer (16 cells of P4 do, 8 do not)
RESOLUTION = Resolution(cells=32, degree=4)
# a harmonic solve's relative residual, or the rows' sum of the mean flow's right-hand
# side, above this fails the coefficients' own check
CHECK_TOL = 1e-8
# imaginary parts of the coefficients of a stationary onset above this (relative): an error
IMAG_TOL = 1e-6


@dataclasses.dataclass
class MeshCoefficients:
    cells: int
    sigma1: float
    landau_stripes: float
    quadratic_hexagons: float
    cross_coupling: list           # [[theta (deg), g(theta)], ...]
    omega: complex                 # the expansion's eigenvalue at the onset
    checks: dict                   # harmonic residuals and the mean flow's rows' sum
    runtime_s: float


def _real(name: str, z: complex) -> float:
    if abs(z.imag) > IMAG_TOL * max(abs(z), 1e-300):
        raise SolverError(f"{name} = {z.real:.6g}{z.imag:+.3g}i has an imaginary part: the "
                          f"onset is not a stationary one of this discretisation")
    return float(z.real)


def sigma_at(problem, Mt: float, Qt: float, K: float, material) -> float:
    """dOmega/dQ_t of the eigenvalue nearest zero at K (the critical one), exact."""
    problem.base(Mt, Qt, material)
    modes = problem.solve(K, nev=4, target=0.5, left=True)
    mode = min(modes, key=lambda m: abs(m.omega))
    return _real("sigma1", sensitivity(problem, K, params=("Qt",), mode=mode)["Qt"])


def coefficients(expansion: Expansion, Mt: float, Qt_c: float, K_c: float, sigma1: float,
                 thetas=THETAS, material=None, state=None) -> MeshCoefficients:
    """`state`: the base state at (Mt, Qt_c) on the expansion's mesh, if solved already."""
    t0 = time.perf_counter()
    L = Landau(expansion, Mt, Qt_c, K_c, material, state=state)
    g = _real("g", L.stripes())
    mu = _real("mu", L.hexagons())
    cross = [[float(th), _real(f"g({th:g})", L.cross(math.radians(th)))] for th in thetas]
    bad = {k: v for k, v in L.residuals.items() if not v <= CHECK_TOL}
    if bad:
        raise SolverError(f"the harmonics fail their check on {expansion.resolution.cells} cells "
                          f"(relative residual or rows' sum above {CHECK_TOL:g}): {bad}")
    return MeshCoefficients(cells=expansion.resolution.cells, sigma1=sigma1, landau_stripes=g,
                            quadratic_hexagons=mu, cross_coupling=cross, omega=L.crit.omega,
                            checks=dict(L.residuals), runtime_s=time.perf_counter() - t0)


def find_onset(resolution: Resolution, material: Material, surface: str, Mt: float, Qts,
               search: KSearch, xtol: float, atol: float):
    """(the S crossing, the spectrum, notes) along M_t: the first zero of the S chief, by the
    search `neutral` uses (eigenvalue accuracy atol)."""
    spectrum = Spectrum(resolution, material, atol=atol, rtol=0.0, surface=surface)
    chief_search = ChiefSearch(spectrum, search_for(search, surface))
    result = neutral(chief_search, Mt, Qts, material, xtol=xtol)
    notes = list(result.notes)
    stationary = result.set_crossings.get("S", [])
    if not stationary:
        raise SolverError(f"the S chief (stationary mode) does not cross zero along M_t = {Mt:g} "
                          f"for Q_t in [{Qts[0]:g}, {Qts[-1]:g}]: no stationary onset here")
    c = stationary[0]
    if not c.converged:
        raise SolverError(f"the S crossing at Q_t = {c.Qt:.6g} is not converged in resolution "
                          f"(raise --cells)")
    first = min(result.crossings, key=lambda x: x.Qt) if result.crossings else None
    if first is not None and first.set != "S" and first.Qt < c.Qt:
        notes.append(f"the layer is unstable before this onset: the {first.set} chief crosses "
                     f"zero at Q_t = {first.Qt:.6g}")
    return c, spectrum, notes


def compute(Mt: float, surface: str, resolution: Resolution, material: Material, Qts,
            search: KSearch = KSearch(), xtol: float = 1e-7, thetas=THETAS,
            atol: float = 1e-4) -> dict:
    """The record of `fem-granular wnl` (its JSON keys are the issue's contract); atol: the
    eigenvalue accuracy of the onset search (the diagram's and `neutral`'s)."""
    t0 = time.perf_counter()
    c, spectrum, notes = find_onset(resolution, material, surface, Mt, Qts, search, xtol, atol)
    Qt_c, K_c = float(c.Qt), float(c.K)
    meshes = []
    for problem in (spectrum.fine, spectrum.coarse):
        r = problem.resolution
        s1 = sigma_at(problem, Mt, Qt_c, K_c, material)
        # the eigenproblem's base state at the onset serves the expansion (the same mesh)
        meshes.append(coefficients(Expansion(surface, r, material), Mt, Qt_c, K_c, s1, thetas,
                                   material, state=problem.state))
    fine, coarse = meshes
    slope = amplitude_slope(fine.sigma1, fine.landau_stripes)
    slope_coarse = amplitude_slope(coarse.sigma1, coarse.landau_stripes)
    g90 = dict((th, g) for th, g in fine.cross_coupling).get(90.0)
    g120 = dict((th, g) for th, g in fine.cross_coupling).get(120.0)
    if g90 is None or g120 is None:
        raise SolverError("the prediction needs theta = 90 and 120 degrees in the table")
    prediction = predict(fine.sigma1, fine.landau_stripes, g90, g120, fine.quadratic_hexagons)
    convergence = {
        "sigma1": abs(fine.sigma1 - coarse.sigma1),
        "landau_stripes": abs(fine.landau_stripes - coarse.landau_stripes),
        "quadratic_hexagons": abs(fine.quadratic_hexagons - coarse.quadratic_hexagons),
        "cross_coupling": [[th, abs(a - b)] for (th, a), (_, b)
                           in zip(fine.cross_coupling, coarse.cross_coupling)],
        "amplitude_slope": (abs(slope - slope_coarse) if slope is not None
                            and slope_coarse is not None else None),
        "coarse_cells": coarse.cells,
    }
    record = {
        "Mt": float(Mt), "Qt_c": Qt_c, "K_c": K_c, "surface": surface,
        "sigma1": fine.sigma1, "landau_stripes": fine.landau_stripes,
        "quadratic_hexagons": fine.quadratic_hexagons, "cross_coupling": fine.cross_coupling,
        "prediction": prediction["pattern"], "bifurcation": prediction["bifurcation"],
        "reasons": prediction["reasons"],
        "amplitude_slope": slope,
        "convergence": convergence,
        "normalisation": ("A: the surface h = 1 + A exp(i K_c X) + c.c. (h_1 = 2 |A|)"
                          if surface == "moving" else
                          "A: the solids fraction's largest amplitude, v' = A phi exp(i K_c X) "
                          "+ c.c. with max |phi_v| = 1"),
        "onset": {"crossing_error_estimate": c.error_estimate,
                  "omega_expansion": [fine.omega.real, fine.omega.imag]},
        "checks": fine.checks,
        "notes": notes,
        "parameters": material.as_dict(), "resolution": resolution.as_dict(),
        "runtime_s": time.perf_counter() - t0,
    }
    for key in ("hexagons_from", "hexagons_stable_to", "stripes_stable_from"):
        if key in prediction:
            record[key] = prediction[key]
    if surface == "moving" and slope is not None:
        record["amplitude_slope_h1"] = 4 * slope        # h_1^2 per unit eps
    if surface == "flat":
        notes.append("flat lid: the layer's mass is not conserved at K = 0 (the lid lets V(1) "
                     "pass), so the mean-flow harmonic is that of a layer under a porous lid; "
                     "the moving surface is the closed layer")
    return record
