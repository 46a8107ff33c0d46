"""Dispersion relations Omega(K_x), chief and dominant eigenvalues (paper section 4).

The leading eigenvalue (largest converged real part) is scanned over a grid of K_x. Its
real part has local maxima, the *chief* eigenvalues; each is located to `xtol` in K_x by
bounded Brent iteration between its grid neighbours (so a chief is not tied to a grid
point). A chief at K_x = 0 belongs to set L (layer mode; Omega is even in K_x, so K_x = 0
is always stationary), one at K_x > 0 to set S. A chief with Omega_i = 0 is a standing
wave, otherwise travelling with phase velocity |Omega_i| / K_x. The *dominant*
eigenvalue is the chief of largest real part.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import minimize_scalar

from .grids import parse_grid
from .spectrum import Eigenvalue, Spectrum

XTOL = 1e-6


@dataclasses.dataclass
class Chief:
    K: float
    eigenvalue: Eigenvalue

    @property
    def set(self) -> str:
        return "L" if self.K == 0.0 else "S"

    @property
    def kind(self) -> str:
        return "standing" if self.eigenvalue.im == 0.0 else "travelling"

    @property
    def phase_velocity(self):
        return None if self.K == 0.0 else abs(self.eigenvalue.im) / self.K

    def as_dict(self) -> dict:
        e = self.eigenvalue
        return {"K": self.K, "re": e.re, "im": e.im, "set": self.set, "kind": self.kind,
                "phase_velocity": self.phase_velocity, "error_estimate": e.error_estimate,
                "wavelength": None if self.K == 0.0 else 2 * np.pi / self.K}


@dataclasses.dataclass
class Dispersion:
    K: np.ndarray
    leading: list[Eigenvalue]
    chiefs: list[Chief]
    notes: list[str]

    @property
    def dominant(self) -> Chief | None:
        return max(self.chiefs, key=lambda c: c.eigenvalue.re) if self.chiefs else None

    def chief(self, which: str) -> Chief | None:
        """The largest chief of set 'L' or 'S' (None if the set is absent)."""
        found = [c for c in self.chiefs if c.set == which]
        return max(found, key=lambda c: c.eigenvalue.re) if found else None

    def as_dict(self) -> dict:
        dom = self.dominant
        return {"K": [float(k) for k in self.K],
                "leading": [{"re": e.re, "im": e.im, "error_estimate": e.error_estimate}
                            for e in self.leading],
                "chiefs": [c.as_dict() for c in self.chiefs],
                "dominant": dom.as_dict() if dom else None,
                "notes": self.notes}


def k_grid(text: str) -> np.ndarray:
    """Wavenumber grid from text (see fem_granular.grids)."""
    return parse_grid(text, "K")


def dispersion(spectrum: Spectrum, Ks, nev: int = 6, target: float = 1.0,
               xtol: float = XTOL, progress=None) -> Dispersion:
    """Leading eigenvalue on the grid Ks (at the operating point set on `spectrum`), then
    its local maxima."""
    Ks = np.asarray(Ks, dtype=float)
    leading = []
    for K in Ks:
        leading.append(spectrum.leading(float(K), nev=nev, target=target))
        if progress is not None:
            progress.update(1)
    chiefs, notes = find_chiefs(spectrum, Ks, leading, nev, target, xtol)
    return Dispersion(K=Ks, leading=leading, chiefs=chiefs, notes=notes)


def find_chiefs(spectrum, Ks, leading, nev, target, xtol):
    re = np.array([e.re for e in leading])
    chiefs, notes = [], []
    n = len(Ks)
    if n == 1:
        if Ks[0] == 0.0:
            chiefs.append(Chief(0.0, leading[0]))
        return chiefs, notes
    if Ks[0] == 0.0 and re[0] > re[1]:
        chiefs.append(Chief(0.0, leading[0]))
    elif Ks[0] > 0.0 and re[0] > re[1]:
        notes.append(f"Omega_r decreases from the first K = {Ks[0]:g}: a maximum may lie below the grid")
    for i in range(1, n - 1):
        if re[i] >= re[i - 1] and re[i] > re[i + 1]:
            chiefs.append(refine_maximum(spectrum, Ks[i - 1], Ks[i + 1], nev, target, xtol))
    if re[-1] > re[-2]:
        notes.append(f"Omega_r still rises at the last K = {Ks[-1]:g}: a maximum may lie beyond the grid")
    return chiefs, notes


def refine_maximum(spectrum, lo, hi, nev, target, xtol) -> Chief:
    cache = {}

    def lead(K):
        if K not in cache:
            cache[K] = spectrum.leading(float(K), nev=nev, target=target)
        return cache[K]

    res = minimize_scalar(lambda K: -lead(K).re, bounds=(lo, hi), method="bounded",
                          options={"xatol": xtol})
    K = float(res.x)
    return Chief(K, lead(K))
