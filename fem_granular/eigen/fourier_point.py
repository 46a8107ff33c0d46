"""The Fourier route's eigenvalues at one point, for processes on the real PETSc build.

The (X, Y) layer (fem_granular.evolve.layer2d) runs on the real build (dolfinx_mpc), the
Fourier eigenproblem on the complex one, and one process holds one build: `fourier_spectrum`
runs `python -m fem_granular.eigen.fourier_point` on the complex build and reads its JSON, the
moving-surface eigenvalues at K_x with their error estimates (fem_granular.eigen.spectrum).
"""

from __future__ import annotations

import argparse
import json
import sys

from fem_granular.core import Material, Resolution, SolverError
from fem_granular.core.petsc_build import run_child


def compute(Mt, Qt, K, resolution: Resolution, material: Material, surface="moving", nev=6):
    """[(re, im, error_estimate, converged)] of the Spectrum at (M_t, Q_t), K_x = K."""
    from fem_granular.eigen.spectrum import Spectrum

    spectrum = Spectrum(resolution, material, surface=surface)
    spectrum.set_point(Mt, Qt, material)
    vals = spectrum.eigenvalues(K, nev=nev)
    lead = spectrum.leading(K, nev=nev)
    return {"eigenvalues": [[e.re, e.im, e.error_estimate, e.converged] for e in vals],
            "leading": [lead.re, lead.im, lead.error_estimate], "cells": lead.cells}


def fourier_spectrum(Mt, Qt, K, resolution: Resolution, material: Material, surface="moving",
                     nev=6, timeout=600) -> dict:
    """`compute` in a fresh interpreter on the complex PETSc build (this one may be real)."""
    argv = [sys.executable, "-m", "fem_granular.eigen.fourier_point", "--Mt", repr(Mt),
            "--Qt", repr(Qt), "--K", repr(K), "--cells", str(resolution.cells),
            "--degree", str(resolution.degree), "--grading", repr(resolution.grading),
            "--surface", surface, "--nev", str(nev), "--material", material.to_json()]
    return run_child(argv, "complex", "the Fourier eigenproblem", timeout)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m fem_granular.eigen.fourier_point")
    for name in ("--Mt", "--Qt", "--K", "--grading"):
        p.add_argument(name, type=float, required=True)
    p.add_argument("--cells", type=int, required=True)
    p.add_argument("--degree", type=int, required=True)
    p.add_argument("--surface", default="moving")
    p.add_argument("--nev", type=int, default=6)
    p.add_argument("--material", required=True)
    a = p.parse_args(argv)
    try:
        out = compute(a.Mt, a.Qt, a.K, Resolution(a.cells, a.degree, a.grading),
                      Material.from_json(a.material), a.surface, a.nev)
    except (SolverError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
