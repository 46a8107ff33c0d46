"""Dispersion relations Omega(K_x), chief and dominant eigenvalues (paper section 4).

The leading eigenvalue (Spectrum.leading, the package's one policy) is scanned over a grid
of K_x. The chiefs are defined once, in fem_granular.chiefs.definitions: the L chief at K_x = 0 by the
curvature test, set S the interior local maxima of Omega_r (each located to `xtol` in K_x
by bounded Brent iteration inside its grid bracket, so a chief is not tied to a grid
point), the S chief the largest of them, the dominant eigenvalue the chief of largest real
part.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from fem_granular.chiefs.definitions import DELTA, Chief, L_is_chief, dominant, interior_maxima
from fem_granular.core import parse_grid
from fem_granular.eigen import Eigenvalue, Spectrum

XTOL = 1e-6


@dataclasses.dataclass
class Dispersion:
    K: np.ndarray
    leading: list[Eigenvalue]
    chiefs: list[Chief]            # the L chief (if any), then set S in increasing K
    notes: list[str]

    @property
    def dominant(self) -> Chief | None:
        return dominant(self.chiefs)

    def chief(self, which: str) -> Chief | None:
        """The L chief, or the S chief (the largest of set S); None if absent."""
        return dominant([c for c in self.chiefs if c.set == which])

    def as_dict(self) -> dict:
        dom = self.dominant
        return {"K": [float(k) for k in self.K],
                "leading": [{"re": e.re, "im": e.im, "error_estimate": e.error_estimate}
                            for e in self.leading],
                "chiefs": [c.as_dict(waves=True) for c in self.chiefs],
                "dominant": dom.as_dict(waves=True) if dom else None,
                "notes": self.notes}


def k_grid(text: str) -> np.ndarray:
    """Wavenumber grid from text (see fem_granular.core.grids), bounded in value and size before
    any solve (fem_granular.core.budget)."""
    from fem_granular.core.budget import MAX_GRID_K, MAX_WAVENUMBER

    return parse_grid(text, "K", maximum=MAX_WAVENUMBER, max_points=MAX_GRID_K)


def dispersion(spectrum: Spectrum, Ks, nev: int = 6, target: float = 1.0,
               xtol: float = XTOL, progress=None, delta: float = DELTA) -> Dispersion:
    """Leading eigenvalue on the grid Ks (at the operating point set on `spectrum`), then
    the chiefs (fem_granular.chiefs.definitions)."""
    Ks = np.asarray(Ks, dtype=float)
    cache: dict[float, Eigenvalue] = {}

    def lead(K) -> Eigenvalue:
        K = float(K)
        if K not in cache:
            cache[K] = spectrum.leading(K, nev=nev, target=target)
        return cache[K]

    leading = []
    for K in Ks:
        leading.append(lead(K))
        if progress is not None:
            progress.update(1)
    chiefs, notes = find_chiefs(lambda K: lead(K).re, lead, Ks, xtol, delta)
    return Dispersion(K=Ks, leading=leading, chiefs=chiefs, notes=notes)


def find_chiefs(re, lead, Ks, xtol, delta=DELTA):
    """The chiefs of re (Omega_r of the leading eigenvalue `lead`) bracketed on the grid Ks."""
    values = [re(K) for K in Ks]
    chiefs, notes = [], []
    L_chief = L_is_chief(re, delta) if Ks[0] == 0.0 else None
    if L_chief:
        chiefs.append(Chief.of("L", 0.0, lead(0.0)))
    if len(Ks) == 1:
        return chiefs, notes
    if Ks[0] > 0.0 and values[0] > values[1]:
        notes.append(f"Omega_r decreases from the first K = {Ks[0]:g}: a maximum may lie below the grid")
    for K in interior_maxima(re, list(Ks), values, xtol, L_chief, delta):
        chiefs.append(Chief.of("S", K, lead(K)))
    if values[-1] > values[-2]:
        notes.append(f"Omega_r still rises at the last K = {Ks[-1]:g}: a maximum may lie beyond the grid")
    return chiefs, notes
