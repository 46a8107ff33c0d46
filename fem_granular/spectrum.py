"""Eigenvalues with error estimates: every eigenvalue is computed on two meshes.

Like eigentools for spectral codes, an eigenvalue of the discrete problem counts as an
eigenvalue of the continuum problem only if it does not move when the resolution changes.
We solve on `cells` and on `cells // 2` (same degree, same compiled kernels), match each
fine eigenvalue to the nearest coarse one, and call their distance the drift. The drift
is the error of the coarse value; the fine value's error is estimated as
drift / (2^p - 1), p the element degree (the observed order of the leading eigenvalues,
tests/test_stability.py). An eigenvalue is converged when that estimate is below
atol + rtol |Omega|; unconverged ones are reported with the flag and never chosen as
leading.

When an unconverged eigenvalue lies above every converged one (a mode the coarse mesh does
not resolve, e.g. in the thin top layer of a very dilute bed), `leading` repeats the solve
on twice the cells, up to MAX_REFINEMENTS times. Whatever still lies unconverged above the
leading eigenvalue then (spurious or unresolved) is counted in `unconverged_above`.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from .errors import InputError, SolverError
from .parameters import Material, Resolution
from .stability import DEFAULT_TARGET, HasOmega, Mode, StabilityProblem

DEFAULT_ATOL = 1e-5
DEFAULT_RTOL = 1e-4
MAX_REFINEMENTS = 2


@dataclasses.dataclass
class Eigenvalue(HasOmega):
    omega: complex
    drift: float
    error_estimate: float
    converged: bool
    residual: float
    mode: Mode | None = None
    cells: int = 0                 # mesh of the fine solve
    unconverged_above: int = 0     # set by Spectrum.leading

    def as_dict(self) -> dict:
        return {"re": self.re, "im": self.im, "error_estimate": self.error_estimate,
                "drift": self.drift, "converged": self.converged, "residual": self.residual,
                "cells": self.cells}


class Spectrum:
    """Eigenvalues of one operating point at any wavenumber, each with its error estimate."""

    def __init__(self, resolution: Resolution = Resolution(), material: Material = Material(),
                 three_d: bool = False, linearisation: str = "automatic",
                 atol: float = DEFAULT_ATOL, rtol: float = DEFAULT_RTOL,
                 density_degree: int | None = None, refinements_left: int = MAX_REFINEMENTS):
        if not isinstance(resolution, Resolution):
            raise InputError(f"resolution must be a Resolution, got {resolution!r}")
        if resolution.cells < 4:
            raise InputError(f"the eigenproblem needs at least 4 cells (it also solves on "
                             f"cells/2 for the error estimate), got {resolution.cells}")
        kw = dict(material=material, three_d=three_d, linearisation=linearisation,
                  density_degree=density_degree)
        self._kw = dict(kw, atol=atol, rtol=rtol)
        self.resolution = resolution
        self.fine = StabilityProblem(resolution, **kw)
        self.coarse = StabilityProblem(resolution.with_cells(resolution.cells // 2), **kw)
        self.cells, self.degree = resolution.cells, resolution.degree
        self.refinements_left = refinements_left
        self._refined = None
        self.atol, self.rtol = atol, rtol
        self.material = material
        self.point = None

    @property
    def state(self):
        return self.fine.state

    def set_point(self, Mt: float, Qt: float, material: Material | None = None):
        """Base states on both meshes (continuation from the previous point)."""
        material = material or self.material
        self.material = material
        self.fine.base(Mt, Qt, material)
        self.coarse.base(Mt, Qt, material)
        self.point = (float(Mt), float(Qt), material)
        return self.fine.state

    def eigenvalues(self, K: float, Kz: float = 0.0, nev: int = 6,
                    target: float = DEFAULT_TARGET, vectors: bool = False) -> list[Eigenvalue]:
        if self.point is None:
            raise SolverError("no operating point set: call set_point(Mt, Qt) first")
        if not np.isfinite(K) or K < 0 or not np.isfinite(Kz) or Kz < 0:
            raise InputError(f"wavenumbers must be finite and non-negative, got K = {K}, Kz = {Kz}")
        fine = self.fine.solve(K, Kz, nev=nev, target=target, vectors=vectors)
        coarse = np.array([m.omega for m in self.coarse.solve(K, Kz, nev=nev + 4, target=target)])
        out = []
        factor = 2.0**self.degree - 1.0
        for m in fine:
            drift = float(np.min(np.abs(coarse - m.omega)))
            est = drift / factor
            ok = est <= self.atol + self.rtol * abs(m.omega)
            if 0.0 < abs(m.omega.imag) <= est:
                # An imaginary part below the discretisation error cannot be told from zero.
                m.omega = complex(m.omega.real, 0.0)
            out.append(Eigenvalue(omega=m.omega, drift=drift, error_estimate=est, converged=bool(ok),
                                  residual=m.residual, mode=m, cells=self.cells))
        return out

    def refined(self) -> "Spectrum":
        """The same problem on twice the cells (built once), at the same operating point."""
        if self._refined is None:
            self._refined = Spectrum(self.resolution.with_cells(2 * self.cells),
                                     refinements_left=self.refinements_left - 1, **self._kw)
        if self._refined.point != self.point:
            self._refined.set_point(*self.point)
        return self._refined

    def leading(self, K: float, Kz: float = 0.0, nev: int = 6, target: float = DEFAULT_TARGET,
                vectors: bool = False, vals: list[Eigenvalue] | None = None) -> Eigenvalue:
        """The converged eigenvalue of largest real part (refining the mesh while an
        unconverged one lies above it, see the module docstring). `vals`: this
        resolution's eigenvalues if already computed."""
        if vals is None:
            vals = self.eigenvalues(K, Kz, nev=nev, target=target, vectors=vectors)
        good = [e for e in vals if e.converged]
        above = [e for e in vals if not e.converged and (not good or e.re > good[0].re)]
        if above and self.refinements_left > 0:
            return self.refined().leading(K, Kz, nev=nev, target=target, vectors=vectors)
        if not good:
            raise SolverError(f"no converged eigenvalue among the {len(vals)} computed at K = {K:g}"
                              f" on {self.cells} cells (smallest error estimate "
                              f"{min(e.error_estimate for e in vals):.1e}): raise --cells or --nev")
        best = good[0]
        best.unconverged_above = len(above)
        return best

def timed(fn, *args, **kw):
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return out, time.perf_counter() - t0
