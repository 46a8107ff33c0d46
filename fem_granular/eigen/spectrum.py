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

THE LEADING-EIGENVALUE POLICY (`Spectrum.leading`, the only definition in the package:
dispersion, chiefs, neutral, diagram, patterns, the session and every demo call it):

1. Safe target. Shift-and-invert returns the eigenvalues nearest the target, so the largest
   real part among them is the leading one only if the target lies to its right. Every
   eigenvalue computed (converged or not) must lie at least SAFE_MARGIN left of the
   target; otherwise the target moves right, to max(Re Omega, target) + step (step 1, 2,
   4, ...), and the solve is repeated, at most MAX_RETARGETS times, after which
   SolverError names the cause. A target on which the shifted operator is singular (zero
   pivot) is moved right the same way.
2. The leading eigenvalue is the converged one of largest real part.
3. While an unconverged eigenvalue lies above it (a mode the coarse mesh does not
   resolve, e.g. in the thin top layer of a very dilute bed), the solve is repeated on
   twice the cells, up to MAX_REFINEMENTS times. Whatever still lies unconverged above
   the leading eigenvalue then (spurious or unresolved) is counted in `unconverged_above`.

Every step counts only *verified* pairs (fem_granular.eigen.solver: the true residual
||A x - Omega B x|| / (||A||_F ||x||) against the assembled pencil at most
TRUE_RESIDUAL_BOUND): an unverified pair is never converged and never leading, in every
variant; the solver raises when the pair of largest real part is not verified.

Two explicit variants of the same rule (`variant=`) drop steps 2-3 and keep step 1:
"this_mesh" (the largest real part on this mesh, converged or not, with its error
estimate: comparisons that need this very mesh, e.g. periodic_check) and "fine" (the
fine mesh alone, no coarse solve, error estimate NaN: the fast variant for the K scans
and Brent iterations of the chief search, whose chiefs are then re-solved on both meshes).

THE STABILITY VERDICT (`verdict`, the only definition: eig, dispersion, neutral, diagram,
pattern and surface call it): a leading Omega_r with |Omega_r| at most its error estimate
plus the solver's round-off floor (SOLVER_FLOOR max(1, |Omega|)) is "neutral", since its sign
is not determined; otherwise "unstable" (Omega_r > 0) or "stable".
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

from fem_granular.core import InputError, SolverError
from fem_granular.core import Material, Resolution
from fem_granular.eigen.mode import HasOmega, Mode
from fem_granular.eigen.problem import DEFAULT_TARGET, StabilityProblem
from fem_granular.eigen.residual import TRUE_RESIDUAL_BOUND, verified
from fem_granular.eigen.solver import order_by_real_part

DEFAULT_ATOL = 1e-5
DEFAULT_RTOL = 1e-4
MAX_REFINEMENTS = 2
# Extra coarse eigenvalues per solve for the error estimates. Few: left of the first few
# eigenvalues the discrete spectrum crowds (a cluster near Re Omega ~ -4 at the paper's
# points), and every eigenvalue asked for inside it multiplies Krylov-Schur's restarts; a
# fine eigenvalue whose counterpart is not among them gets a larger (conservative) estimate.
COARSE_EXTRA = 1
SAFE_MARGIN = 0.5      # every computed eigenvalue must lie this far left of the target
MAX_RETARGETS = 6      # target moves right at most this often (steps 1, 2, 4, ... )
VARIANTS = ("resolved", "this_mesh", "fine")
# The solver's own error in Omega, relative to max(1, |Omega|): SLEPc's tolerance is 1e-12
# relative to the transformed problem, and the fast and the reference path agree to about
# that; ten times it is the floor below which no eigenvalue's sign is determined.
SOLVER_FLOOR = 1e-11
VERDICTS = ("stable", "neutral", "unstable")


def verdict(omega, error_estimate: float = math.nan) -> str:
    """THE stability verdict of a leading (or chief) eigenvalue `omega` with its error
    estimate (NaN: none, the floor alone): "neutral" if |Omega_r| <= error estimate +
    SOLVER_FLOOR max(1, |Omega|), else "unstable" (Omega_r > 0) or "stable"."""
    omega = complex(omega)
    err = float(error_estimate) if math.isfinite(error_estimate) else 0.0
    if abs(omega.real) <= err + SOLVER_FLOOR * max(1.0, abs(omega)):
        return "neutral"
    return "unstable" if omega.real > 0 else "stable"


def check_request(K, Kz, nev, target):
    """The arguments of one eigen solve, validated before PETSc sees them."""
    from fem_granular.core.budget import check_target, check_wavenumber

    for name, x in (("K", K), ("Kz", Kz), ("target", target)):
        if isinstance(x, bool) or not isinstance(x, numbers.Real) or not math.isfinite(x):
            raise InputError(f"{name} must be a finite number, got {x!r}")
    check_wavenumber(float(K), "K")
    check_wavenumber(float(Kz), "Kz")
    check_target(float(target))
    if isinstance(nev, bool) or not isinstance(nev, numbers.Integral) or not 1 <= nev <= 200:
        raise InputError(f"nev must be an integer from 1 to 200, got {nev!r}")


class ShiftError(SolverError):
    """Shift-and-invert could not be set up or kept safely right of the spectrum."""


def _solve(problem, K, Kz, nev, target, vectors=False):
    """problem.solve with a singular shifted operator (zero pivot) as ShiftError."""
    from petsc4py import PETSc

    from fem_granular.eigen.solver import SolverFailure

    try:
        return problem.solve(K, Kz, nev=nev, target=target, vectors=vectors)
    except (PETSc.Error, SolverFailure) as exc:
        raise ShiftError(f"shift-and-invert at target {target:g} failed (K = {K:g}): the "
                         f"shifted operator is singular or cannot be factored "
                         f"(PETSc error {getattr(exc, 'ierr', exc)}; a zero pivot means the "
                         "target is an eigenvalue)") from None


def unsafe(values, target: float) -> bool:
    """True if an eigenvalue computed near `target` lies less than SAFE_MARGIN left of it,
    so that larger ones may be missing from the set (see the module docstring)."""
    return max(complex(w).real for w in values) > target - SAFE_MARGIN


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
    target: float = math.nan       # shift-and-invert target of the solve (Spectrum.leading)
    # ||A x - Omega B x|| / (||A||_F ||x||) against the assembled pencil (solver.true_residual)
    true_residual: float = math.nan

    @property
    def verified(self) -> bool:
        """The pair satisfies the assembled pencil (true residual within the bound)."""
        return verified(self.true_residual)

    @property
    def verdict(self) -> str:
        return verdict(self.omega, self.error_estimate)

    def as_dict(self) -> dict:
        return {"re": self.re, "im": self.im, "error_estimate": self.error_estimate,
                "drift": self.drift, "converged": self.converged, "residual": self.residual,
                "cells": self.cells, "true_residual": self.true_residual}


class Spectrum:
    """Eigenvalues of one operating point at any wavenumber, each with its error estimate."""

    def __init__(self, resolution: Resolution = Resolution(), material: Material = Material(),
                 three_d: bool = False, linearisation: str = "automatic",
                 atol: float = DEFAULT_ATOL, rtol: float = DEFAULT_RTOL,
                 density_degree: int | None = None, refinements_left: int = MAX_REFINEMENTS,
                 surface: str = "flat", top: str = "force-balance"):
        from fem_granular.base import check_stability_top

        # The eigenproblem has the paper's flat top at Y = 1: refused for an emptying top.
        self.top = check_stability_top(top)
        if not isinstance(resolution, Resolution):
            raise InputError(f"resolution must be a Resolution, got {resolution!r}")
        if resolution.cells < 4:
            raise InputError(f"the eigenproblem needs at least 4 cells (it also solves on "
                             f"cells/2 for the error estimate), got {resolution.cells}")
        if not isinstance(material, Material):
            raise InputError(f"material must be a Material, got {material!r}")
        for name, x in (("atol", atol), ("rtol", rtol)):
            if isinstance(x, bool) or not isinstance(x, numbers.Real) or not 0 <= x <= 1 \
                    or not math.isfinite(x):
                raise InputError(f"{name} must be a number in [0, 1], got {x!r}")
        if atol + rtol <= 0:
            raise InputError("atol + rtol must be positive: nothing could count as converged")
        kw = dict(material=material, three_d=three_d, linearisation=linearisation,
                  density_degree=density_degree, surface=surface)
        self._kw = dict(kw, atol=atol, rtol=rtol, top=top)
        self.resolution = resolution
        self.fine = StabilityProblem(resolution, **kw)
        self.coarse = StabilityProblem(resolution.with_cells(resolution.cells // 2), **kw)
        self.cells, self.degree = resolution.cells, resolution.degree
        self.refinements_left = refinements_left
        self._refined = None
        self.atol, self.rtol = atol, rtol
        self.material = material
        self.surface = surface     # "flat" (the paper's fixed lid) or "moving"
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
        check_request(K, Kz, nev, target)
        if Kz > 0 and "W" not in self.fine.fields:
            raise InputError(f"K_z = {Kz:g} > 0 needs the three-dimensional problem "
                             "(Spectrum(..., three_d=True))")
        fine = _solve(self.fine, K, Kz, nev, target, vectors)
        coarse = self.coarse_eigenvalues(K, Kz, nev, target)
        return [self.estimated(m, coarse, target) for m in fine]

    def coarse_eigenvalues(self, K: float, Kz: float, nev: int, target: float) -> np.ndarray:
        """The coarse mesh's eigenvalues for the error estimates of `nev` fine ones
        (nev + COARSE_EXTRA of them, so that the last fine one finds its counterpart when a
        conjugate pair straddles the end of the list)."""
        return np.array([m.omega for m in _solve(self.coarse, K, Kz, nev + COARSE_EXTRA, target)
                         if verified(m.true_residual)])

    def estimated(self, m: Mode, coarse, target: float) -> Eigenvalue:
        """The fine mode m as an Eigenvalue with its error estimate: the drift to the
        nearest of the coarse eigenvalues `coarse`, over 2^degree - 1 (Richardson)."""
        drift = float(np.min(np.abs(np.asarray(coarse, dtype=complex) - m.omega)))
        est = drift / (2.0**self.degree - 1.0)
        # converged: within the accuracy, and an eigenpair of the assembled pencil at all
        ok = est <= self.atol + self.rtol * abs(m.omega) and verified(m.true_residual)
        if 0.0 < abs(m.omega.imag) <= est:
            # An imaginary part below the discretisation error cannot be told from zero.
            m.omega = complex(m.omega.real, 0.0)
        return Eigenvalue(omega=m.omega, drift=drift, error_estimate=est, converged=bool(ok),
                          residual=m.residual, mode=m, cells=self.cells, target=target,
                          true_residual=m.true_residual)

    def refined(self) -> "Spectrum":
        """The same problem on twice the cells (built once), at the same operating point."""
        if self._refined is None:
            self._refined = Spectrum(self.resolution.with_cells(2 * self.cells),
                                     refinements_left=self.refinements_left - 1, **self._kw)
        if self._refined.point != self.point:
            self._refined.set_point(*self.point)
        return self._refined

    def leading(self, K: float, Kz: float = 0.0, nev: int = 6, target: float = DEFAULT_TARGET,
                vectors: bool = False, vals: list[Eigenvalue] | None = None,
                variant: str = "resolved") -> Eigenvalue:
        """The leading eigenvalue at (K, Kz) by THE policy of the module docstring: a safe
        target, then the converged eigenvalue of largest real part, refining the mesh
        while an unconverged one lies above it. `vals`: this resolution's eigenvalues at
        `target` if already computed (solved again if the target must move). `variant`:
        "resolved" (the policy), "this_mesh" or "fine" (the explicit variants of the
        module docstring). The result's `target` is the target it was solved at."""
        if variant not in VARIANTS:
            raise InputError(f"variant must be one of {VARIANTS}, got {variant!r}")
        vals, target = self._safe(K, Kz, nev, target, vectors, vals, variant)
        checked = [e for e in vals if e.verified]
        if not checked:
            # (the solver raises first; kept for values passed in by the caller)
            raise SolverError(f"no eigenpair among the {len(vals)} computed at K = {K:g} "
                              f"satisfies A x = Omega B x (true residual above "
                              f"{TRUE_RESIDUAL_BOUND:g}): a PETSc option may have made the "
                              "spectral transformation inexact")
        if variant != "resolved":
            # largest real part (Im >= 0 of a pair) among the verified pairs
            return order_by_real_part([(e.omega, e) for e in checked])[0][1]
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

    def _safe(self, K, Kz, nev, target, vectors, vals, variant):
        """Eigenvalues solved at a target safely right of all of them (policy step 1)."""
        target, step, cause = float(target), 1.0, None
        for _ in range(MAX_RETARGETS + 1):
            if vals is None:
                try:
                    vals = self._solve_variant(K, Kz, nev, target, vectors, variant)
                except ShiftError as exc:
                    cause = str(exc)
                    target, step = target + step, 2 * step
                    continue
            if not unsafe([e.omega for e in vals], target):
                return vals, target
            top = max(e.re for e in vals)
            cause = (f"an eigenvalue at Re Omega = {top:g} lies less than {SAFE_MARGIN:g} left "
                     f"of the target {target:g}, so larger ones may be missing")
            target, step, vals = max(top, target) + step, 2 * step, None
        raise SolverError(f"no safe shift-and-invert target for the leading eigenvalue at "
                          f"K = {K:g} after {MAX_RETARGETS} moves to the right (last target "
                          f"{target:g}): {cause}")

    def _solve_variant(self, K, Kz, nev, target, vectors, variant):
        if variant != "fine":
            return self.eigenvalues(K, Kz, nev=nev, target=target, vectors=vectors)
        if self.point is None:
            raise SolverError("no operating point set: call set_point(Mt, Qt) first")
        return [Eigenvalue(omega=m.omega, drift=math.nan, error_estimate=math.nan,
                           converged=False, residual=m.residual, mode=m, cells=self.cells,
                           target=target, true_residual=m.true_residual)
                for m in _solve(self.fine, K, Kz, nev, target, vectors)]
