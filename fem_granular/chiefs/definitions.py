"""Chief eigenvalues: the one definition of the L chief, the S chief and the dominant
eigenvalue (paper section 4), shared by `dispersion`, `neutral`, the diagram and the demos.

The leading eigenvalue Omega(K_x) is the one of fem_granular.eigen.spectrum (Spectrum.leading).
Its real part has local maxima in K_x, the *chief* eigenvalues:

- the *L chief* is the leading eigenvalue at K_x = 0 when K_x = 0 is a local maximum.
  Omega is even in K_x, so K_x = 0 is always stationary; it is a maximum iff
  Omega_r(delta) < Omega_r(0) for a small delta (the curvature test, `L_is_chief`).
- the maxima at K_x > 0 form set S; each is bracketed on a K grid (a grid point above
  both neighbours; when K_x = 0 is not a maximum and the grid falls from K = 0, also
  (delta, first step), where a maximum about to merge into K = 0 hides) and located by
  bounded Brent iteration. A maximum is accepted only if Brent ends inside its bracket
  above both ends (`interior_maxima`). The *S chief* is the largest of them; if there is
  none, the S chief does not exist (None, never a number). A grid whose values fall (or
  rise) through a shallow minimum and maximum inside one step shows no bracket: where the
  grid's slopes have an extremum that a model of them cannot tell from zero, the scan
  method samples between the grid points first (`resolve_turns`).
- the *dominant* eigenvalue is the chief of largest real part (`dominant`).

A chief with Omega_i = 0 is a standing wave, otherwise travelling with phase velocity
|Omega_i| / K_x. `ChiefSearch` finds the chiefs at any operating point (diagram, neutral
curves); `dispersion` lists them on a user's K grid.

Two ways to locate the same chiefs (KSearch.method): "scan" (the reference) scans and
refines by Brent at every point; "newton" (the default, fem_granular.chiefs.newton) solves
dOmega_r/dK = 0 by Newton with exact derivatives, continued from the neighbouring point of
a sweep, and scans only where no neighbour exists or Newton cannot continue (a chief
appears or vanishes, a step leaves its bracket, the eigenvalue followed is not the leading
one). Between them the definition does not change: the curvature test, the brackets
(`maximum_brackets`) and "the largest interior maximum" are these functions'.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import minimize_scalar

from fem_granular.core import InputError
from fem_granular.eigen import verdict

DELTA = 0.02    # curvature test at K = 0: L chief iff Omega_r(DELTA) < Omega_r(0)
METHODS = ("newton", "scan")


# ---- the definitions ---------------------------------------------------------------------------
def L_is_chief(re, delta: float = DELTA) -> bool:
    """The curvature test: K_x = 0 is a local maximum of re (a function of K_x)."""
    return bool(re(delta) < re(0.0))


def brent_max(re, a: float, b: float, xtol: float) -> float | None:
    """Bounded Brent for a maximum of re in (a, b); None unless it ends inside the bracket,
    above both ends (a maximum at an end belongs to a neighbouring bracket or to K = 0)."""
    res = minimize_scalar(lambda K: -re(K), bounds=(a, b), method="bounded",
                          options={"xatol": xtol})
    K = float(res.x)
    if a + 2 * xtol < K < b - 2 * xtol and re(K) >= max(re(a), re(b)):
        return K
    return None


def interior_maxima(re, grid, values, xtol: float, L_chief: bool | None,
                    delta: float = DELTA, hint: float | None = None,
                    hint_width: float = 0.0) -> list[float]:
    """The K_x > 0 of every local maximum of re bracketed on `grid` (re's `values` there),
    each located by `brent_max`, in increasing K. `L_chief`: the curvature test's result
    when grid[0] = 0 (None otherwise); `hint`: the previous point's maximum, bracketed by
    +- hint_width unless a grid bracket holds it already."""
    brackets = maximum_brackets(grid, values, L_chief, delta, hint, hint_width)
    found = {K for K in (brent_max(re, a, b, xtol) for a, b in brackets) if K is not None}
    return sorted(found)


def maximum_brackets(grid, values, L_chief: bool | None, delta: float = DELTA,
                     hint: float | None = None, hint_width: float = 0.0) -> list[tuple]:
    """The brackets (a, b) of `interior_maxima`: a grid point above both neighbours; when
    K_x = 0 is not a maximum and the grid falls from K = 0, (delta, first step); the hint
    +- hint_width unless a grid bracket holds it."""
    brackets = [(grid[i - 1], grid[i + 1]) for i in range(1, len(grid) - 1)
                if values[i] >= values[i - 1] and values[i] > values[i + 1]]
    if (L_chief is False and len(grid) > 1 and values[1] < values[0] and grid[0] == 0.0
            and delta < grid[1]):
        brackets.append((delta, grid[1]))
    if hint is not None and hint > 0 and not any(a < hint < b for a, b in brackets):
        brackets.append((max(delta, hint - hint_width), hint + hint_width))
    return brackets


# A slope extremum of the grid (below) is refined when its parabola's vertex lies within
# TURN_SAFETY times the parabola's own correction of zero: a secant slope is the mean of
# Omega_r' over its step, which misses Omega_r' at its extremum by about
# |d3 Omega_r / dK3| h^2 / 24, so a vertex that close to zero may hide a sign change.
TURN_SAFETY = 4.0
TURN_DEPTH = 6          # halvings of the scan step at most (a turn narrower is not resolved)


def turn_candidates(grid, values) -> list[int]:
    """The steps i (grid[i] to grid[i + 1]) around which Omega_r' may change sign twice
    unseen: the grid's secant slopes have a local maximum below zero (a shallow minimum and
    maximum in falling values) or a local minimum above zero (a maximum and minimum in
    rising ones), and the parabola through that slope and its neighbours' (at the steps'
    midpoints) has its vertex beyond zero or within TURN_SAFETY times its correction of it."""
    K = np.asarray(grid, dtype=float)
    v = np.asarray(values, dtype=float)
    h = np.diff(K)
    s = np.diff(v) / h
    m = 0.5 * (K[:-1] + K[1:])
    out = []
    for i in range(1, len(s) - 1):
        peak = s[i] > s[i - 1] and s[i] >= s[i + 1] and s[i] < 0
        trough = s[i] < s[i - 1] and s[i] <= s[i + 1] and s[i] > 0
        if not (peak or trough):
            continue
        # parabola s(x) ~ s_i + b (x - m_i) + c (x - m_i)^2 through the three slopes
        d0 = (s[i] - s[i - 1]) / (m[i] - m[i - 1])
        d1 = (s[i + 1] - s[i]) / (m[i + 1] - m[i])
        c = (d1 - d0) / (m[i + 1] - m[i - 1])
        if c == 0.0:
            continue
        b = d0 + c * (m[i] - m[i - 1])
        vertex = s[i] - b * b / (4.0 * c)
        width = float(np.max(h[i - 1:i + 2]))
        margin = TURN_SAFETY * abs(c) * width * width / 12.0
        # a vertex beyond zero predicts the sign change; within the margin it may hide one
        if (peak and vertex >= -margin) or (trough and vertex <= margin):
            out.append(i)
    return out


def resolve_turns(re, grid, values, min_step: float):
    """(grid, values) with points inserted, by halving, in the steps around every
    `turn_candidates` step and its neighbours, until none is left wider than `min_step`:
    a maximum the coarse grid straddles then shows as a grid point above both neighbours.
    re: Omega_r as a function of K (each new point is one evaluation)."""
    grid, values = [float(K) for K in grid], [float(v) for v in values]
    while True:
        new = set()
        for i in turn_candidates(grid, values):
            for j in (i - 1, i, i + 1):
                if grid[j + 1] - grid[j] > min_step * (1 + 1e-9):
                    new.add(0.5 * (grid[j] + grid[j + 1]))
        if not new:
            return grid, values
        for K in sorted(new):
            k = int(np.searchsorted(grid, K))
            grid.insert(k, K)
            values.insert(k, float(re(K)))


def dominant(chiefs):
    """The chief of largest real part (None if there is none)."""
    found = [c for c in chiefs if c is not None]
    return max(found, key=lambda c: c.re) if found else None


@dataclasses.dataclass
class Chief:
    """One chief eigenvalue: its set ("L" or "S"), wavenumber, Omega and error estimate (two
    meshes). `eigenvalue`: the spectrum.Eigenvalue it came from, when at hand (not stored)."""

    set: str
    K: float
    re: float
    im: float
    error_estimate: float
    converged: bool
    eigenvalue: object = dataclasses.field(default=None, repr=False, compare=False)

    @classmethod
    def of(cls, which: str, K: float, e) -> "Chief":
        return cls(set=which, K=float(K), re=float(e.re), im=float(e.im),
                   error_estimate=float(e.error_estimate), converged=bool(e.converged),
                   eigenvalue=e)

    @property
    def omega(self) -> complex:
        return complex(self.re, self.im)

    @property
    def kind(self) -> str:
        return "standing" if self.im == 0.0 else "travelling"

    @property
    def verdict(self) -> str:
        """"stable", "neutral" (|Omega_r| within the error estimate) or "unstable": the one
        rule of fem_granular.eigen.spectrum.verdict."""
        return verdict(self.omega, self.error_estimate)

    @property
    def phase_velocity(self) -> float | None:
        return None if self.K == 0.0 else abs(self.im) / self.K

    @property
    def wavelength(self) -> float | None:
        return None if self.K == 0.0 else 2 * np.pi / self.K

    def as_dict(self, waves: bool = False) -> dict:
        """The stored record; `waves` adds phase velocity and wavelength (dispersion)."""
        out = {"set": self.set, "K": self.K, "re": self.re, "im": self.im,
               "error_estimate": self.error_estimate, "converged": self.converged,
               "kind": self.kind, "verdict": self.verdict}
        if waves:
            out.update(phase_velocity=self.phase_velocity, wavelength=self.wavelength)
        return out

    @classmethod
    def from_dict(cls, d: dict | None) -> "Chief | None":
        if d is None:
            return None
        return cls(set=d["set"], K=d["K"], re=d["re"], im=d["im"],
                   error_estimate=d["error_estimate"], converged=d["converged"])


ChiefValue = Chief      # the name the diagram's records were written under


# ---- the search at any operating point ---------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class KSearch:
    """How chiefs are searched for in K_x (every field enters the diagram's cache key)."""

    K_max: float = 8.0          # scan [0, K_max] (the dilute corner (2, 140) peaks at K ~ 7.4)
    K_step: float = 0.25        # scan step: narrower than any maximum seen in the paper's range
    K_limit: float = 32.0       # extend the scan up to here while Omega_r still rises
    xtol: float = 1e-4          # Brent tolerance in K (Omega_r then errs by ~Omega'' xtol^2)
    delta: float = DELTA        # curvature test at K = 0 (L_is_chief)
    nev: int = 4                # eigenvalues per solve (the leading one is used)
    target: float = 2.0         # shift-and-invert target (moved right if unsafe, spectrum)
    method: str = "newton"      # "newton" (chief_newton: continuation) or "scan" (reference)

    def __post_init__(self):
        if self.method not in METHODS:
            raise InputError(f"K search: method must be one of {METHODS}, got {self.method!r}")
        if not (0 < self.K_step < self.K_max <= self.K_limit) or not all(
                math.isfinite(x) for x in (self.K_max, self.K_step, self.K_limit)):
            raise InputError(f"K search needs 0 < K_step < K_max <= K_limit, got "
                             f"{self.K_step:g}, {self.K_max:g}, {self.K_limit:g}")
        if not 0 < self.xtol < self.K_step or not 0 < self.delta < self.K_step:
            raise InputError("K search needs 0 < xtol, delta < K_step")
        from fem_granular.core.budget import MAX_SCAN_POINTS, MAX_WAVENUMBER, check_target

        if self.K_limit > MAX_WAVENUMBER:
            raise InputError(f"K search: K_max and K_limit must be at most {MAX_WAVENUMBER:g}, "
                             f"got {self.K_max:g}, {self.K_limit:g}")
        if self.K_limit / self.K_step > MAX_SCAN_POINTS:
            raise InputError(f"K search: a scan of up to {self.K_limit / self.K_step:.3g} points "
                             f"(K_limit / K_step) is above the cap of {MAX_SCAN_POINTS:,}")
        if isinstance(self.nev, bool) or not isinstance(self.nev, int) or not 1 <= self.nev <= 200:
            raise InputError(f"K search: nev must be an integer from 1 to 200, got {self.nev!r}")
        check_target(self.target)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass
class Chiefs:
    """The chiefs at one operating point. `K0` is the leading eigenvalue at K_x = 0 whether
    or not it is a chief (`L_is_chief`)."""

    Mt: float
    Qt: float
    H_over_dp: float
    K0: Chief
    L_is_chief: bool
    S: Chief | None
    notes: list[str] = dataclasses.field(default_factory=list)

    @property
    def L(self) -> Chief | None:
        return self.K0 if self.L_is_chief else None

    @property
    def dominant(self) -> Chief | None:
        return dominant((self.L, self.S))

    def as_dict(self) -> dict:
        dom = self.dominant
        return {"Mt": self.Mt, "Qt": self.Qt, "H_over_dp": self.H_over_dp,
                "K0": self.K0.as_dict(), "L_is_chief": self.L_is_chief,
                "S": self.S.as_dict() if self.S else None,
                "dominant": dom.set if dom else None,
                "verdict": dom.verdict if dom else None, "notes": list(self.notes)}

    def unconverged(self) -> list[str]:
        """The chiefs of this point ("L" if it is one, "S" if it exists) whose error
        estimate misses the search's accuracy."""
        return [c.set for c in (self.L, self.S) if c is not None and not c.converged]

    @classmethod
    def from_dict(cls, d: dict) -> "Chiefs":
        return cls(Mt=d["Mt"], Qt=d["Qt"], H_over_dp=d["H_over_dp"],
                   K0=Chief.from_dict(d["K0"]), L_is_chief=d["L_is_chief"],
                   S=Chief.from_dict(d["S"]), notes=list(d.get("notes", [])))
