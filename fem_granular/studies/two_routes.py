"""Two routes to the moving-surface eigenvalues at K_x > 0, and their agreement.

Route 1, the Fourier route: the eigenproblem of fem_granular.eigen with `surface="moving"`, the
top conditions carried to the displaced surface to first order (forms.surface). Route 2: the
linearisation of the nonlinear (X, Y) layer (forms.layer2d, ufl.derivative at the base state)
on a periodic box of one wavelength L = 2 pi / K_x, with no Fourier ansatz and no boundary
transfer: the surface moves with the map Y = h(X, t) Y0(s) (forms.frames.ALEFrame).

Both routes use the same 1D resolution in s, so what their difference shows as the box is
refined in X is the X discretisation (falling at a rate) down to the difference of the two
s-discretisations of the same continuum problem. The box's matrices are assembled on the real
PETSc build (dolfinx_mpc), in a subprocess, and saved as CSR arrays; the eigenvalues nearest
each Fourier eigenvalue are found here, on the complex build, by shift-and-invert at that
(complex) eigenvalue.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from fem_granular.core import Material, Resolution, SolverError
from fem_granular.core.petsc_build import run_child

# The points: A at K_x = 0.5, B at 2.2, and two unstable stationary points at 2.5.
POINTS = (("A", 3.0, 19.83, 0.5), ("B", 4.75, 51.31, 2.2), ("C", 3.0, 51.31, 2.5),
          ("D", 4.75, 120.0, 2.5))
NX = (4, 8, 16, 32)
AGREEMENT = 1e-6
TWO_ROUTES_PREFIX = "fem_granular_two_routes_"


# ---- route 2 on the real build (subprocess) --------------------------------------------
def box_matrices(Mt, Qt, K, nx_values, resolution: Resolution, material: Material, folder) -> dict:
    """Assemble the box's linearisation for each nx into folder/box_NX.npz (real build)."""
    from fem_granular.evolve.layer2d import LayerProblem

    out, state = {}, None
    for nx in nx_values:
        t0 = time.perf_counter()
        P = LayerProblem(2 * math.pi / K, nx, resolution, material)
        # one 1D base state for every box: only the cells in X change
        if state is None:
            state = P.base(Mt, Qt)
        else:
            P.set_base(state)
        csr = P.linear_csr()
        path = Path(folder) / f"box_{nx}.npz"
        np.savez(path, **{f"{m}_{k}": v for m, arrays in csr.items()
                          for k, v in zip(("indptr", "indices", "data"), arrays)})
        out[str(nx)] = {"path": str(path), "dofs": P.dofs, "assembly_s": time.perf_counter() - t0}
    return out


def run_box_subprocess(Mt, Qt, K, nx_values, resolution, material, folder, timeout=3600) -> dict:
    argv = [sys.executable, "-m", "fem_granular.studies.two_routes", "--Mt", repr(Mt),
            "--Qt", repr(Qt), "--K", repr(K), "--nx", ",".join(map(str, nx_values)),
            "--cells", str(resolution.cells), "--degree", str(resolution.degree),
            "--grading", repr(resolution.grading), "--material", material.to_json(),
            "--folder", str(folder)]
    return run_child(argv, "real", "the (X, Y) box's linearisation", timeout)


# ---- the comparison on the complex build ----------------------------------------------------
def nearest_eigenvalues(path, targets, nev: int = 2) -> list[complex]:
    """For each complex target, the eigenvalue of the saved pencil (A, B) nearest it
    (SLEPc, shift-and-invert at the target)."""
    from petsc4py import PETSc
    from slepc4py import SLEPc

    from fem_granular.eigen.residual import true_residual, verified
    from fem_granular.eigen.eps import make_eps

    d = np.load(path)
    mats = []
    for m in ("A", "B"):
        n = d[f"{m}_indptr"].size - 1
        M = PETSc.Mat().createAIJ((n, n), csr=(d[f"{m}_indptr"].astype(PETSc.IntType),
                                               d[f"{m}_indices"].astype(PETSc.IntType),
                                               d[f"{m}_data"].astype(PETSc.ScalarType)),
                                  comm=PETSc.COMM_SELF)
        M.assemble()
        mats.append(M)
    out = []
    for w in targets:
        # one EPS per target: its shift-and-invert factorisation belongs to the target
        eps = make_eps(PETSc.COMM_SELF, TWO_ROUTES_PREFIX, max_it=1000)
        eps.setOperators(*mats)
        eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_MAGNITUDE)
        eps.setTarget(complex(w))
        eps.setDimensions(nev, max(4 * nev, 24))
        eps.solve()
        found = []
        x = mats[0].createVecRight()
        for i in range(eps.getConverged()):
            omega = complex(eps.getEigenpair(i, x))
            # only pairs that satisfy the saved pencil itself
            if verified(true_residual(*mats, omega, x)):
                found.append(omega)
        eps.destroy()
        if not found:
            raise SolverError(f"no verified eigenvalue of the box near {w:.6g}")
        out.append(min(found, key=lambda z: abs(z - w)))
    for M in mats:
        M.destroy()
    return out


def compare_point(name, Mt, Qt, K, nx_values=NX, resolution=Resolution(), material=Material(),
                  nev: int = 2, folder=None) -> dict:
    """The Fourier route's `nev` leading eigenvalues at K on `resolution` (its own mesh, no
    refinement), each against the nearest eigenvalue of the box for every nx."""
    import tempfile

    from fem_granular.eigen import Spectrum

    t0 = time.perf_counter()
    spectrum = Spectrum(resolution, material, surface="moving")
    spectrum.set_point(Mt, Qt, material)
    fourier = [e for e in spectrum.eigenvalues(K, nev=nev + 2)][:nev]
    own = folder is None
    folder = Path(tempfile.mkdtemp(prefix="two-routes-") if own else folder)
    boxes = run_box_subprocess(Mt, Qt, K, nx_values, resolution, material, folder)
    rows = []
    for nx in nx_values:
        box = boxes[str(nx)]
        near = nearest_eigenvalues(box["path"], [e.omega for e in fourier])
        rows.append({"nx": nx, "dofs": box["dofs"], "eigenvalues": near,
                     "differences": [abs(z - e.omega) for z, e in zip(near, fourier)]})
        if own:
            os.unlink(box["path"])
    if own:
        folder.rmdir()
    rates = []
    for a, b in zip(rows[:-1], rows[1:]):
        rates.append([math.log(x / y) / math.log(b["nx"] / a["nx"]) if x > 0 and y > 0 else None
                      for x, y in zip(a["differences"], b["differences"])])
    return {"name": name, "Mt": Mt, "Qt": Qt, "K": K, "resolution": resolution.as_dict(),
            "fourier": [{"omega": e.omega, "error_estimate": e.error_estimate} for e in fourier],
            "rows": rows, "rates": rates, "runtime_s": time.perf_counter() - t0}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m fem_granular.studies.two_routes")
    for name in ("--Mt", "--Qt", "--K", "--grading"):
        p.add_argument(name, type=float, required=True)
    p.add_argument("--nx", required=True)
    p.add_argument("--cells", type=int, required=True)
    p.add_argument("--degree", type=int, required=True)
    p.add_argument("--material", required=True)
    p.add_argument("--folder", required=True)
    a = p.parse_args(argv)
    out = box_matrices(a.Mt, a.Qt, a.K, [int(n) for n in a.nx.split(",")],
                       Resolution(a.cells, a.degree, a.grading), Material.from_json(a.material),
                       a.folder)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())


def compute(nx_values=NX, resolution=Resolution(), material=Material(), points=POINTS,
            quick: bool = False) -> dict:
    """compare_point at every point of `points` (quick: the two finest nx left out)."""
    nx_values = tuple(nx_values[:2] if quick else nx_values)
    t0 = time.perf_counter()
    rows = [compare_point(name, Mt, Qt, K, nx_values, resolution, material)
            for name, Mt, Qt, K in points]
    return {"points": rows, "nx": nx_values, "resolution": resolution.as_dict(),
            "runtime_s": time.perf_counter() - t0}


def verdicts(data) -> list:
    """Per point and Fourier eigenvalue: the routes agree to AGREEMENT on the finest box, and
    their difference fell with nx at a rate (the X discretisation) before it."""
    from fem_granular.studies.verdicts import Verdict

    out = []
    for pt in data["points"]:
        for j, f in enumerate(pt["fourier"]):
            diffs = [row["differences"][j] for row in pt["rows"]]
            rates = [r[j] for r in pt["rates"] if r[j] is not None]
            out.append(Verdict(
                f"{pt['name']} ({pt['Mt']:g}, {pt['Qt']:g}), K_x = {pt['K']:g}: Omega = "
                f"{f['omega'].real:+.8f} {f['omega'].imag:+.8f}i, the box's linearisation "
                f"on {pt['rows'][-1]['nx']} cells in X", AGREEMENT, diffs[-1],
                diffs[-1] <= AGREEMENT,
                f"|difference| <= {AGREEMENT:g} (first rates in X: "
                + ", ".join(f"{r:.2f}" for r in rates[:2]) + ")", "two routes"))
    return out
