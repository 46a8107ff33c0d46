"""The two families of modes at K_x = 0, told apart.

At K_x = K_z = 0 the perturbation equations split exactly: the horizontal velocity U appears
in no other equation (it couples to V, v', T' only through i K_x), and none of them appears
in the x-momentum equation. So every eigenvector is either a *vertical* mode (v', V, T' and,
with a moving surface, eta; U = 0: the layer modes of the paper, which move the bed up and
down) or a *U-shear* mode (U alone; v' = V = T' = 0: horizontal shearing of a layer that
does not move vertically). `Spectrum.leading` ranks both together, and at some points a
shear mode leads (e.g. (5.0, 27.7)); whoever means "the layer mode" wants the leading
vertical one (`leading_layer_mode`), with the shear modes reported apart.
"""

from __future__ import annotations

import numpy as np

from fem_granular.core import SolverError
from fem_granular.eigen.problem import DEFAULT_TARGET
from fem_granular.eigen.solver import order_by_real_part

# An eigenvector is a shear mode if its vertical part (the largest of |v'|, |V|, |T'| over
# the layer) is below this fraction of its largest field: the split is exact, so the other
# part of either family is round-off (about 1e-12 of the mode).
SPLIT_TOL = 1e-6
SHEAR = "U-shear (v' = V' = T' = 0, U only)"
VERTICAL = "vertical (v' != 0, U = 0)"


def family(mode) -> str:
    """"vertical" or "shear" for a K_x = 0 Mode with its eigenvector."""
    problem = mode.problem
    Y = np.linspace(0.0, 1.0, 8 * problem.cells * problem.degree + 1)   # normalise()'s grid
    vals = mode.fields(Y)
    vertical = max(float(np.max(np.abs(vals[f]))) for f in vals if f != "U")
    shear = float(np.max(np.abs(vals["U"])))
    return "shear" if vertical <= SPLIT_TOL * max(vertical, shear, 1e-300) else "vertical"


def _spectrum_of(spectrum, cells: int):
    """`spectrum`, or its refinement on `cells` (where the leading policy refined)."""
    while spectrum.cells < cells:
        spectrum = spectrum.refined()
    return spectrum


def leading_layer_mode(spectrum, nev: int = 6, target: float = DEFAULT_TARGET):
    """(the leading vertical mode at K_x = 0, the U-shear modes among those computed), both
    Eigenvalues with their eigenvectors. The target and mesh are those the leading-eigenvalue
    policy (Spectrum.leading) chooses; among the modes computed there the vertical ones are
    ranked by the same rule (converged, largest real part; `unconverged_above` counts the
    unconverged vertical ones above it). More modes are asked for (twice, four times) while
    none of the computed ones is a converged vertical mode."""
    first = spectrum.leading(0.0, nev=nev, target=target)
    sp = _spectrum_of(spectrum, first.cells)
    n = nev
    for _ in range(3):
        vals = sp.eigenvalues(0.0, nev=n, target=first.target, vectors=True)
        kinds = [family(e.mode) for e in vals]
        vertical = [e for e, k in zip(vals, kinds) if k == "vertical"]
        shear = [e for e, k in zip(vals, kinds) if k == "shear"]
        good = [e for _, e in order_by_real_part([(e.omega, e) for e in vertical if e.converged])]
        if good:
            best = good[0]
            best.unconverged_above = sum(1 for e in vertical
                                         if not e.converged and e.re > best.re)
            best.target = first.target
            shear = [e for _, e in order_by_real_part([(e.omega, e) for e in shear])]
            return best, shear
        n = min(2 * n, 200)
    raise SolverError(f"no converged vertical (v' != 0) mode among the {n} eigenvalues computed "
                      f"at K_x = 0 on {sp.cells} cells: raise --cells or --nev")
