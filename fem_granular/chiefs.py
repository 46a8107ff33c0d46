"""Chief eigenvalues: the one definition of the L chief, the S chief and the dominant
eigenvalue (paper section 4), shared by `dispersion`, `neutral`, the diagram and the demos.

The leading eigenvalue Omega(K_x) is the one of fem_granular.spectrum (Spectrum.leading).
Its real part has local maxima in K_x, the *chief* eigenvalues:

- the *L chief* is the leading eigenvalue at K_x = 0 when K_x = 0 is a local maximum.
  Omega is even in K_x, so K_x = 0 is always stationary; it is a maximum iff
  Omega_r(delta) < Omega_r(0) for a small delta (the curvature test, `L_is_chief`).
- the maxima at K_x > 0 form set S; each is bracketed on a K grid (a grid point above
  both neighbours; when K_x = 0 is not a maximum and the grid falls from K = 0, also
  (delta, first step), where a maximum about to merge into K = 0 hides) and located by
  bounded Brent iteration. A maximum is accepted only if Brent ends inside its bracket
  above both ends (`interior_maxima`). The *S chief* is the largest of them; if there is
  none, the S chief does not exist (None, never a number).
- the *dominant* eigenvalue is the chief of largest real part (`dominant`).

A chief with Omega_i = 0 is a standing wave, otherwise travelling with phase velocity
|Omega_i| / K_x. `ChiefSearch` finds the chiefs at any operating point (diagram, neutral
curves); `dispersion` lists them on a user's K grid.

Two ways to locate the same chiefs (KSearch.method): "scan" (the reference) scans and
refines by Brent at every point; "newton" (the default, fem_granular.chief_newton) solves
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

from .errors import InputError
from .parameters import Material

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
    def phase_velocity(self) -> float | None:
        return None if self.K == 0.0 else abs(self.im) / self.K

    @property
    def wavelength(self) -> float | None:
        return None if self.K == 0.0 else 2 * np.pi / self.K

    def as_dict(self, waves: bool = False) -> dict:
        """The stored record; `waves` adds phase velocity and wavelength (dispersion)."""
        out = {"set": self.set, "K": self.K, "re": self.re, "im": self.im,
               "error_estimate": self.error_estimate, "converged": self.converged,
               "kind": self.kind}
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
        from .budget import MAX_SCAN_POINTS, MAX_WAVENUMBER, check_target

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
                "dominant": dom.set if dom else None, "notes": list(self.notes)}

    @classmethod
    def from_dict(cls, d: dict) -> "Chiefs":
        return cls(Mt=d["Mt"], Qt=d["Qt"], H_over_dp=d["H_over_dp"],
                   K0=Chief.from_dict(d["K0"]), L_is_chief=d["L_is_chief"],
                   S=Chief.from_dict(d["S"]), notes=list(d.get("notes", [])))


class ChiefSearch:
    """L and S chiefs at any operating point, for one material and resolution. The scan and
    the Brent iterations use the leading eigenvalue's fine-mesh variant
    (Spectrum.leading(variant="fine")); each chief found is then solved on both meshes for
    its error estimate. The spectrum's base solvers continue from the last point solved.
    With KSearch(method="newton") the same chiefs are located by Newton iteration from the
    neighbouring point (fem_granular.chief_newton), the scan only where that cannot be done.
    `solves` counts eigen solves (fine or coarse mesh); `factorisations` the LU
    factorisations of Newton's bordered systems."""

    def __init__(self, spectrum, search: KSearch = KSearch()):
        self.spectrum = spectrum
        self.search = search
        self.solves = 0
        self.scans = 0
        self._newton = None

    @property
    def factorisations(self) -> int:
        nw = self._newton
        return 0 if nw is None else nw.branch.factorisations + nw.coarse_branch.factorisations

    def at(self, Mt: float, Qt: float, material: Material | None = None,
           K_hint: float | None = None, local: bool = False, search_S: bool = True,
           neighbour: "Chiefs | None" = None) -> Chiefs:
        """Chiefs at (M_t, Q_t). With `local` and a K_hint, the S chief is followed from the
        hint by Brent iteration alone (no scan; for tracing one chief along a path, e.g. a
        neutral curve): the maximum found is the one continuing the hint's, not
        necessarily the largest. If Brent does not end inside its bracket, the full scan
        runs after all. `search_S=False` skips the S chief (returned as None, with a note)
        for callers that follow the L chief alone. `neighbour`: the Chiefs of the
        neighbouring point of a sweep (newton method: its S chief, or its absence, is
        followed; K_hint defaults to its K_S)."""
        if self.search.method == "newton":
            if neighbour is not None:
                K_hint = neighbour.S.K if neighbour.S is not None else None
            from .chief_newton import NewtonChiefs

            if self._newton is None and NewtonChiefs.available(self):
                self._newton = NewtonChiefs(self)
            if self._newton is not None:
                return self._at_newton(Mt, Qt, material, K_hint, search_S, neighbour)
        return self._at_scan(Mt, Qt, material, K_hint, local, search_S)

    def sensitivity(self, chiefs: Chiefs, which: str, params=("Qt",)) -> dict | None:
        """{p: dOmega/dp} of the `which` ("L" or "S") chief of `chiefs` (newton search:
        the eigenpair Newton converged to, at the current base state; the point is solved
        again if it is not the last one). At a chief dOmega_r/dK = 0, so dOmega_r/dp is
        also the total derivative of the chief's growth rate. None if it does not exist."""
        from .errors import SolverError
        from .sensitivity import sensitivity

        if self.search.method != "newton" or self._newton is None:
            raise SolverError("chief sensitivities need the newton chief search")
        nw = self._newton
        key = (float(chiefs.Mt), float(chiefs.Qt), self.spectrum.material)
        if getattr(nw, "points", {}).get("key") != key:
            self.at(chiefs.Mt, chiefs.Qt, neighbour=chiefs)
        point = nw.points.get(which)
        if point is None:
            return None
        return sensitivity(self.spectrum.fine, point.K, params, mode=nw.branch.mode(point))

    def _at_scan(self, Mt, Qt, material, K_hint, local, search_S) -> Chiefs:
        state = self.spectrum.set_point(Mt, Qt, material)
        cfg = self.search
        re, lead = self._fine_function()
        notes: list[str] = []
        L_chief = L_is_chief(re, cfg.delta)
        K_S = None
        if not search_S:
            notes.append("S chief not searched")
        elif local and K_hint is not None and K_hint > 0:
            K_S = brent_max(re, max(cfg.delta, K_hint - cfg.K_step), K_hint + cfg.K_step, cfg.xtol)
            if K_S is not None:
                notes.append("S chief followed locally from the previous K_S")
        if K_S is None and search_S:
            K_S = self._scan_max(re, L_chief, K_hint, notes)
        S = None if K_S is None else self._with_error("S", K_S, lead(K_S))
        K0 = self._with_error("L", 0.0, lead(0.0))
        return Chiefs(Mt=float(Mt), Qt=float(Qt), H_over_dp=state.H_over_dp, K0=K0,
                      L_is_chief=L_chief, S=S, notes=notes)

    def _fine_function(self):
        """(re, lead): the fine leading eigenvalue as a memoised function of K."""
        cache: dict[float, complex] = {}

        def lead(K: float) -> complex:
            K = float(K)
            if K not in cache:
                cache[K] = self._fine_leading(K)
            return cache[K]

        return (lambda K: lead(K).real), lead

    def _at_newton(self, Mt, Qt, material, K_hint, search_S, neighbour) -> Chiefs:
        return self._newton.at(Mt, Qt, material, K_hint, search_S, neighbour)

    def _scan_grid(self, re, notes):
        cfg = self.search
        grid = list(np.arange(0.0, cfg.K_max + 0.5 * cfg.K_step, cfg.K_step))
        values = [re(K) for K in grid]
        while values[-1] > values[-2] and grid[-1] + cfg.K_step <= cfg.K_limit + 1e-12:
            grid.append(grid[-1] + cfg.K_step)
            values.append(re(grid[-1]))
        if values[-1] > values[-2]:
            notes.append(f"Omega_r still rises at K = {grid[-1]:g}: the S chief may lie beyond")
        return grid, values

    def _scan_max(self, re, L_chief, K_hint, notes) -> float | None:
        """The K of the S chief (largest interior maximum), or None."""
        cfg = self.search
        self.scans += 1
        grid, values = self._scan_grid(re, notes)
        found = interior_maxima(re, grid, values, cfg.xtol, L_chief, cfg.delta,
                                hint=K_hint, hint_width=cfg.K_step)
        return max(found, key=re) if found else None

    def curve(self, Mt: float, Qt: float, Ks, material: Material | None = None) -> dict:
        """The leading eigenvalue (fine-mesh variant) on the grid Ks, with its error estimate
        against half the cells: the Omega_r(K_x) curves of figs 10-11."""
        self.spectrum.set_point(Mt, Qt, material)
        re, im, err = [], [], []
        for K in Ks:
            e = self._with_error("S", float(K), self._fine_leading(float(K)))
            re.append(e.re)
            im.append(e.im)
            err.append(e.error_estimate)
        return {"K": np.asarray(Ks, dtype=float), "re": np.array(re), "im": np.array(im),
                "error_estimate": np.array(err)}

    # ---- eigenvalues -------------------------------------------------------------------------
    def _fine_leading(self, K: float) -> complex:
        cfg = self.search
        self.solves += 1
        return self.spectrum.leading(K, nev=cfg.nev, target=cfg.target, variant="fine").omega

    def _with_error(self, which: str, K: float, omega: complex) -> Chief:
        """The fine eigenvalue `omega` solved again on both meshes for its error estimate
        (an imaginary part below the estimate is set to 0 there)."""
        cfg = self.search
        target = max(cfg.target, omega.real + 1.0)
        vals = self.spectrum.eigenvalues(K, nev=cfg.nev, target=target)
        self.solves += 2
        best = min(vals, key=lambda e: abs(e.omega - omega))
        return Chief.of(which, K, best)
