"""Validate the Fourier reduction: the eigenproblem on a 2D mesh periodic in X against the 1D one.

The 1D problem assumes perturbations proportional to exp(i K_x X). On a 2D (X, s) mesh
that is periodic over one wavelength lambda_x = 2 pi / K_x no such assumption is made
(fem_granular.eigen.periodic); its spectrum is the union of the 1D spectra at
K = n K_x, n = 0, 1, 2, ..., each eigenvalue at n >= 1 twice (cos and sin, or the two
travelling directions). So

* the 2D eigenvalue nearest the 1D leading eigenvalue at K_x must equal it, and
* the 2D leading eigenvalue must be the largest of the 1D leading ones over n,

up to the discretisation error. The 2D mesh has the 1D mesh's s-nodes and degree, so the
only difference between the two discrete problems is the X discretisation (Q_p in X instead
of the exact exp(i K_x X)): 2D - 1D is the X-discretisation error, which must shrink with
the X resolution at the element's rate. We quote two error estimates: the 1D
s-discretisation estimate (fem_granular.eigen.spectrum: cells vs cells / 2) and the X estimate
|Omega_2D(nx) - Omega_2D(2 nx)|.

The 2D part needs dolfinx_mpc, which Debian links against real PETSc, while the 1D solver
needs complex PETSc; one process holds one build, so `check` runs the 2D part in a
subprocess (FEM_GRANULAR_SCALAR=real, `python -m fem_granular.studies.periodic_check --plane`).

Run: `.venv/bin/python -m fem_granular.studies.periodic_check --Mt 4.75 --Qt 51.31 --K 2.2`
(point B at its dominant wavenumber, cells 24, nx 8 and 16).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time

import numpy as np

from fem_granular.core import InputError, SolverError
from fem_granular.core import Material, Resolution
from fem_granular.core.petsc_build import run_child

DEFAULT_CELLS = 24
DEFAULT_DEGREE = Resolution().degree
DEFAULT_GRADING = Resolution().grading
DEFAULT_NX = 8
HARMONICS = 3  # 1D spectra at K = n K_x for n = 0 .. HARMONICS


# ---- the 2D part (real PETSc process) ------------------------------------------------------
def solve_plane(Mt, Qt, K, nx_values, cells, degree, grading, material: Material, nev=12) -> dict:
    """Eigenvalues of the periodic 2D problem for each X resolution in nx_values."""
    from fem_granular.eigen.periodic import PeriodicPlaneProblem

    out = {"Mt": Mt, "Qt": Qt, "K": K, "cells": cells, "degree": degree, "grading": grading,
           "runs": []}
    for nx in nx_values:
        t0 = time.perf_counter()
        problem = PeriodicPlaneProblem(K, nx, cells, degree, grading, material)
        state = problem.base(Mt, Qt)
        omegas = problem.solve(nev=nev)
        out["H_over_dp"] = state.H_over_dp
        out["runs"].append({"nx": int(nx), "dofs": problem.dofs,
                            "eigenvalues": [[w.real, w.imag] for w in omegas],
                            "runtime_s": time.perf_counter() - t0})
    return out


def run_plane_subprocess(Mt, Qt, K, nx_values, cells, degree, grading, material: Material,
                         nev=12, timeout=600) -> dict:
    """solve_plane in a fresh interpreter on the real PETSc build; returns its JSON."""
    argv = [sys.executable, "-m", "fem_granular.studies.periodic_check", "--plane",
            "--Mt", repr(Mt), "--Qt", repr(Qt), "--K", repr(K),
            "--nx", ",".join(str(int(n)) for n in nx_values), "--cells", str(cells),
            "--degree", str(degree), "--grading", repr(grading), "--nev", str(nev),
            "--material", json.dumps(material.as_dict())]
    return run_child(argv, "real", "the periodic 2D eigenproblem", timeout)


# ---- the comparison (complex PETSc process) ------------------------------------------------
@dataclasses.dataclass
class PeriodicCheck:
    Mt: float
    Qt: float
    K: float
    cells: int
    degree: int
    nx: list[int]
    one_d: dict             # n -> {"omega", "error_estimate"} of the 1D leading at n K_x
    omega_1d: complex       # 1D leading at K_x
    error_1d: float         # its s-discretisation estimate
    nearest_2d: list[complex]   # per nx: the 2D eigenvalue nearest omega_1d
    multiplicity: list[int]     # per nx: 2D eigenvalues within 1e-6 of nearest_2d
    leading_2d: list[complex]   # per nx: the 2D eigenvalue of largest real part
    best_n: int             # argmax over n of the 1D leading real part
    error_x: float          # |nearest_2d[-2] - nearest_2d[-1]|: X estimate of the coarser
    H_2d: float
    H_1d: float
    dofs: list[int]
    runtime_s: float

    @property
    def difference(self) -> list[float]:
        return [abs(w - self.omega_1d) for w in self.nearest_2d]

    @property
    def leading_difference(self) -> list[float]:
        best = self.one_d[self.best_n]["omega"]
        return [abs(w - best) for w in self.leading_2d]

    @property
    def x_order(self) -> float | None:
        d = self.difference
        if len(d) < 2 or d[-1] <= 0 or d[-2] <= 0:
            return None
        return math.log(d[-2] / d[-1]) / math.log(self.nx[-1] / self.nx[-2])

    @property
    def agrees(self) -> bool:
        """The finest 2D eigenvalue equals the 1D one within the two error estimates, and
        the 2D leading eigenvalue is the largest 1D one over the harmonics."""
        tol = self.error_1d + self.error_x + 1e-9
        tol_lead = self.one_d[self.best_n]["error_estimate"] + self.error_x + 1e-9
        return self.difference[-1] <= tol and self.leading_difference[-1] <= tol_lead

    def as_dict(self) -> dict:
        def c(w):
            return {"re": w.real, "im": w.imag}

        return {"Mt": self.Mt, "Qt": self.Qt, "K": self.K, "cells": self.cells,
                "degree": self.degree, "nx": self.nx, "dofs": self.dofs,
                "omega_1d": c(self.omega_1d), "error_estimate_1d": self.error_1d,
                "nearest_2d": [c(w) for w in self.nearest_2d],
                "difference": self.difference, "multiplicity": self.multiplicity,
                "error_estimate_x": self.error_x, "x_order": self.x_order,
                "leading_2d": [c(w) for w in self.leading_2d],
                "leading_difference": self.leading_difference,
                "harmonics": {str(n): {**c(v["omega"]), "error_estimate": v["error_estimate"],
                                       "converged": v["converged"]}
                              for n, v in self.one_d.items()},
                "best_harmonic": self.best_n, "H_over_dp_2d": self.H_2d,
                "H_over_dp_1d": self.H_1d, "agrees": self.agrees, "runtime_s": self.runtime_s}

    def summary(self) -> str:
        d = self.difference
        parts = [f"1D leading at K_x = {self.K:g}: {_fmt(self.omega_1d)} (s-error estimate "
                 f"{self.error_1d:.1e}, {self.cells} cells P{self.degree})"]
        for nx, w, dd, m in zip(self.nx, self.nearest_2d, d, self.multiplicity):
            parts.append(f"2D periodic, {nx} cells in X: nearest {_fmt(w)}, |2D - 1D| = {dd:.1e}"
                         f" (multiplicity {m})")
        order = self.x_order
        parts.append(f"X-error estimate {self.error_x:.1e}"
                     + (f", observed X order {order:.1f}" if order is not None else ""))
        parts.append(f"2D leading {_fmt(self.leading_2d[-1])} = 1D leading at n = {self.best_n} "
                     f"(n K_x = {self.best_n * self.K:g}) to {self.leading_difference[-1]:.1e}")
        parts.append("agrees within the discretisation error" if self.agrees
                     else "DOES NOT agree within the discretisation error")
        return "; ".join(parts)


def _fmt(w: complex) -> str:
    return f"{w.real:.9f} {w.imag:+.9f}i"


def check(Mt=4.75, Qt=51.31, K=2.2, cells=DEFAULT_CELLS, degree=DEFAULT_DEGREE, nx=DEFAULT_NX,
          grading=DEFAULT_GRADING, material: Material = Material(), harmonics=HARMONICS,
          session=None) -> PeriodicCheck:
    """The 2D periodic eigenvalues at nx and 2 nx cells in X against the 1D spectra at
    K = n K_x (n = 0 .. harmonics) on the same s-mesh. With a `session` the 1D eigenvalues
    come from (and stay in) its memo."""
    from fem_granular.studies.session import Session

    if not (math.isfinite(K) and K > 0):
        raise InputError(f"the periodic check needs K_x > 0, got {K!r}")
    t0 = time.perf_counter()
    plane = run_plane_subprocess(Mt, Qt, K, [nx, 2 * nx], cells, degree, grading, material)
    session = session or Session()
    state = session.base(Mt, Qt, material, cells=cells, degree=degree, grading=grading)
    one_d = {}
    for n in range(harmonics + 1):
        # The leading eigenvalue on this very s-mesh (the 2D one's), converged or not: the
        # "this_mesh" variant of Spectrum.leading; its error estimate is quoted either way.
        e = session.leading(Mt, Qt, n * K, material=material, variant="this_mesh",
                            cells=cells, degree=degree, grading=grading)
        one_d[n] = {"omega": e.omega, "error_estimate": e.error_estimate,
                    "converged": e.converged}
    omega_1d, error_1d = one_d[1]["omega"], one_d[1]["error_estimate"]
    best_n = max(one_d, key=lambda n: one_d[n]["omega"].real)
    nearest, mult, leading = [], [], []
    for run in plane["runs"]:
        w = np.array([complex(re, im) for re, im in run["eigenvalues"]])
        k = int(np.argmin(np.abs(w - omega_1d)))
        nearest.append(complex(w[k]))
        mult.append(int(np.sum(np.abs(w - w[k]) < 1e-6)))
        leading.append(complex(w[0]))
    return PeriodicCheck(Mt=Mt, Qt=Qt, K=K, cells=cells, degree=degree,
                         nx=[r["nx"] for r in plane["runs"]], one_d=one_d, omega_1d=omega_1d,
                         error_1d=error_1d, nearest_2d=nearest, multiplicity=mult,
                         leading_2d=leading, best_n=best_n,
                         error_x=abs(nearest[-2] - nearest[-1]), H_2d=plane["H_over_dp"],
                         H_1d=state.H_over_dp, dofs=[r["dofs"] for r in plane["runs"]],
                         runtime_s=time.perf_counter() - t0)


# ---- command line ----------------------------------------------------------------------
def main(argv=None) -> int:
    from fem_granular.core.argtypes import finite_float, positive_int

    p = argparse.ArgumentParser(prog="python -m fem_granular.studies.periodic_check",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--Mt", type=finite_float, default=4.75)
    p.add_argument("--Qt", type=finite_float, default=51.31)
    p.add_argument("--K", type=finite_float, default=2.2)
    p.add_argument("--cells", type=positive_int, default=DEFAULT_CELLS)
    p.add_argument("--degree", type=positive_int, default=DEFAULT_DEGREE)
    p.add_argument("--grading", type=finite_float, default=DEFAULT_GRADING)
    p.add_argument("--nx", default=str(DEFAULT_NX),
                   help="cells in X (the check also uses twice as many); with --plane a list")
    p.add_argument("--nev", type=positive_int, default=12)
    p.add_argument("--material", default=None, help="JSON of the Material fields")
    p.add_argument("--plane", action="store_true",
                   help="internal: solve only the 2D problem (real PETSc) and print JSON")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    try:
        material = Material(**json.loads(args.material)) if args.material else Material()
        nx = [int(n) for n in args.nx.split(",")]
        if args.plane:
            print(json.dumps(solve_plane(args.Mt, args.Qt, args.K, nx, args.cells, args.degree,
                                         args.grading, material, args.nev)))
            return 0
        result = check(args.Mt, args.Qt, args.K, args.cells, args.degree, nx[0], args.grading,
                       material)
    except (InputError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SolverError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(result.as_dict(), allow_nan=False))
    else:
        print(result.summary().replace("; ", "\n"))
    return 0 if result.agrees else 1


if __name__ == "__main__":
    sys.exit(main())
