"""Chief eigenvalues as functions of the operating point, and where they cross zero or
exchange dominance along Q_t at fixed M_t (paper section 4, figs 8, 10, 12-14).

At one operating point (`ChiefSearch.at`):

- the *L chief* is the leading eigenvalue at K_x = 0 when K_x = 0 is a local maximum of the
  leading Omega_r(K_x). Omega is even in K_x, so K_x = 0 is always stationary; it is a
  maximum iff Omega_r(delta) < Omega_r(0) for a small delta (the curvature test).
- the *S chief* is the largest local maximum at K_x > 0: a scan of the leading eigenvalue on
  a K grid brackets every interior maximum, each is located by bounded Brent iteration (as
  dispersion.refine_maximum does), and the previous point's K_S adds one more bracket so a
  maximum that has moved between grid points is still followed. When K_x = 0 is not a
  maximum and the scan falls from K = 0, the maximum hides below the first grid step (the
  S chief about to merge into K = 0): (delta, step) is bracketed too. A maximum is accepted
  only if Brent ends inside its bracket above both ends; if none is, the S chief does not
  exist (returned as None, never as a number).
- the scan and the Brent iterations use the fine eigenproblem only (its largest real part);
  each chief found is then solved on both meshes (spectrum.Spectrum) for its error estimate.

Along Q_t at fixed M_t (`QtLine`): the base state is continued from the previous Q_t, the S
search starts from the nearest evaluated K_S, and on a coarse Q_t scan we bracket
- *crossings*: sign changes of the dominant Omega_r (brentq), and of each set's chief
  where it exists at both ends (`set_crossings`);
- *mode changes*: the dominant set switches. The bracket is bisected on which set
  dominates until both chiefs exist at both of its ends; then the switch is the root of
  Omega_L - Omega_S (brentq, kind "crossing"). If a chief is born or vanishes right at the
  switch (the S maximum merging into K_x = 0), bisection runs to the end (kind "merge");
  at a merge the two values meet, so the dominant Omega_r stays continuous.
- *existence changes*: where a chief appears or vanishes, by bisection.

Across M_t (`follow_zero`, `neutral_curve`, fig 13): the zero of one chief is followed
from the previous M_t's (doubling steps from the guess, then brentq), the S chief traced
locally from the previous K_S (`ChiefSearch.at(local=True)`, Brent only, falling back to
the scan); the dividing point of the neutral contour, where the L and S zeros coincide, is
a root along M_t.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from .errors import InputError, SolverError
from .parameters import Material
from .spectrum import Spectrum


@dataclasses.dataclass(frozen=True)
class KSearch:
    """How chiefs are searched for in K_x (every field enters the diagram's cache key)."""

    K_max: float = 8.0          # scan [0, K_max] (the dilute corner (2, 140) peaks at K ~ 7.4)
    K_step: float = 0.25        # scan step: narrower than any maximum seen in the paper's range
    K_limit: float = 32.0       # extend the scan up to here while Omega_r still rises
    xtol: float = 1e-4          # Brent tolerance in K (Omega_r then errs by ~Omega'' xtol^2)
    delta: float = 0.02         # curvature test at K = 0: L chief iff Omega_r(delta) < Omega_r(0)
    nev: int = 4                # eigenvalues per solve (the leading one is used)
    target: float = 2.0         # shift-and-invert target, right of every Omega_r in the range

    def __post_init__(self):
        if not (0 < self.K_step < self.K_max <= self.K_limit) or not all(
                math.isfinite(x) for x in (self.K_max, self.K_step, self.K_limit)):
            raise InputError(f"K search needs 0 < K_step < K_max <= K_limit, got "
                             f"{self.K_step:g}, {self.K_max:g}, {self.K_limit:g}")
        if not 0 < self.xtol < self.K_step or not 0 < self.delta < self.K_step:
            raise InputError("K search needs 0 < xtol, delta < K_step")

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass
class ChiefValue:
    """One chief eigenvalue: its set, wavenumber, Omega and error estimate (two meshes)."""

    set: str
    K: float
    re: float
    im: float
    error_estimate: float
    converged: bool

    @property
    def kind(self) -> str:
        return "standing" if self.im == 0.0 else "travelling"

    def as_dict(self) -> dict:
        return {"set": self.set, "K": self.K, "re": self.re, "im": self.im,
                "error_estimate": self.error_estimate, "converged": self.converged,
                "kind": self.kind}

    @classmethod
    def from_dict(cls, d: dict | None) -> "ChiefValue | None":
        if d is None:
            return None
        return cls(set=d["set"], K=d["K"], re=d["re"], im=d["im"],
                   error_estimate=d["error_estimate"], converged=d["converged"])


@dataclasses.dataclass
class Chiefs:
    """The chiefs at one operating point. `K0` is the leading eigenvalue at K_x = 0 whether
    or not it is a chief (`L_is_chief`)."""

    Mt: float
    Qt: float
    H_over_dp: float
    K0: ChiefValue
    L_is_chief: bool
    S: ChiefValue | None
    notes: list[str] = dataclasses.field(default_factory=list)

    @property
    def L(self) -> ChiefValue | None:
        return self.K0 if self.L_is_chief else None

    @property
    def dominant(self) -> ChiefValue | None:
        found = [c for c in (self.L, self.S) if c is not None]
        return max(found, key=lambda c: c.re) if found else None

    def as_dict(self) -> dict:
        dom = self.dominant
        return {"Mt": self.Mt, "Qt": self.Qt, "H_over_dp": self.H_over_dp,
                "K0": self.K0.as_dict(), "L_is_chief": self.L_is_chief,
                "S": self.S.as_dict() if self.S else None,
                "dominant": dom.set if dom else None, "notes": list(self.notes)}

    @classmethod
    def from_dict(cls, d: dict) -> "Chiefs":
        return cls(Mt=d["Mt"], Qt=d["Qt"], H_over_dp=d["H_over_dp"],
                   K0=ChiefValue.from_dict(d["K0"]), L_is_chief=d["L_is_chief"],
                   S=ChiefValue.from_dict(d["S"]), notes=list(d.get("notes", [])))


class ChiefSearch:
    """L and S chiefs at any operating point, for one material and resolution. The
    spectrum's base solvers continue from the last point solved."""

    def __init__(self, spectrum: Spectrum, search: KSearch = KSearch()):
        self.spectrum = spectrum
        self.search = search
        self.solves = 0

    def at(self, Mt: float, Qt: float, material: Material | None = None,
           K_hint: float | None = None, local: bool = False, search_S: bool = True) -> Chiefs:
        """Chiefs at (M_t, Q_t). With `local` and a K_hint, the S chief is followed from the
        hint by Brent iteration alone (no scan; for tracing one chief along a path, e.g. a
        neutral curve): the maximum found is the one continuing the hint's, not
        necessarily the largest. If Brent does not end inside its bracket, the full scan
        runs after all. `search_S=False` skips the S chief (returned as None, with a note)
        for callers that follow the L chief alone."""
        sp = self.spectrum
        state = sp.set_point(Mt, Qt, material)
        cfg = self.search
        cache: dict[float, complex] = {}

        def lead(K: float) -> complex:
            K = float(K)
            if K not in cache:
                cache[K] = self._fine_leading(K)
            return cache[K]

        def re(K):
            return lead(K).real

        notes: list[str] = []
        L_is_chief = re(cfg.delta) < re(0.0)
        K_S = None
        if not search_S:
            notes.append("S chief not searched")
        elif local and K_hint is not None and K_hint > 0:
            K_S = self._brent_max(re, max(cfg.delta, K_hint - cfg.K_step), K_hint + cfg.K_step)
            if K_S is not None:
                notes.append("S chief followed locally from the previous K_S")
        if K_S is None and search_S:
            K_S = self._scan_max(re, L_is_chief, K_hint, notes)
        S = None if K_S is None else self._with_error("S", K_S, lead(K_S))
        K0 = self._with_error("L", 0.0, lead(0.0))
        return Chiefs(Mt=float(Mt), Qt=float(Qt), H_over_dp=state.H_over_dp, K0=K0,
                      L_is_chief=bool(L_is_chief), S=S, notes=notes)

    def _scan_max(self, re, L_is_chief, K_hint, notes) -> float | None:
        """The K of the largest local maximum at K > 0, or None: scan, then Brent per bracket."""
        cfg = self.search
        grid = list(np.arange(0.0, cfg.K_max + 0.5 * cfg.K_step, cfg.K_step))
        values = [re(K) for K in grid]
        while values[-1] > values[-2] and grid[-1] + cfg.K_step <= cfg.K_limit + 1e-12:
            grid.append(grid[-1] + cfg.K_step)
            values.append(re(grid[-1]))
        if values[-1] > values[-2]:
            notes.append(f"Omega_r still rises at K = {grid[-1]:g}: the S chief may lie beyond")
        brackets = [(grid[i - 1], grid[i + 1]) for i in range(1, len(grid) - 1)
                    if values[i] >= values[i - 1] and values[i] > values[i + 1]]
        if not L_is_chief and values[1] < values[0]:
            brackets.append((cfg.delta, grid[1]))
        if K_hint is not None and K_hint > 0 and not any(a < K_hint < b for a, b in brackets):
            brackets.append((max(cfg.delta, K_hint - cfg.K_step), K_hint + cfg.K_step))
        found = [K for K in (self._brent_max(re, a, b) for a, b in brackets) if K is not None]
        return max(found, key=re) if found else None

    def _brent_max(self, re, a, b) -> float | None:
        """Bounded Brent for a maximum of re in (a, b); None unless it ends inside the
        bracket, above both ends (a maximum at an end belongs to a neighbouring bracket or
        to K = 0)."""
        xtol = self.search.xtol
        res = minimize_scalar(lambda K: -re(K), bounds=(a, b), method="bounded",
                              options={"xatol": xtol})
        K = float(res.x)
        if a + 2 * xtol < K < b - 2 * xtol and re(K) >= max(re(a), re(b)):
            return K
        return None

    def curve(self, Mt: float, Qt: float, Ks, material: Material | None = None) -> dict:
        """The leading eigenvalue (largest real part on the fine mesh) on the grid Ks, with
        its error estimate against half the cells: the Omega_r(K_x) curves of figs 10-11."""
        self.spectrum.set_point(Mt, Qt, material)
        re, im, err = [], [], []
        for K in Ks:
            omega = self._fine_leading(float(K))
            e = self._with_error("S", float(K), omega)
            re.append(e.re)
            im.append(e.im)
            err.append(e.error_estimate)
        return {"K": np.asarray(Ks, dtype=float), "re": np.array(re), "im": np.array(im),
                "error_estimate": np.array(err)}

    # ---- eigenvalues -------------------------------------------------------------------------
    def _fine_leading(self, K: float) -> complex:
        cfg = self.search
        target = cfg.target
        for _ in range(4):
            modes = self.spectrum.fine.solve(K, nev=cfg.nev, target=target)
            self.solves += 1
            top = modes[0].omega
            # Shift-and-invert finds the eigenvalues nearest the target: the largest real part
            # is only guaranteed among them if the target lies to its right.
            if top.real < target - 0.5:
                return top
            target = top.real + 2.0
        raise SolverError(f"leading eigenvalue at K = {K:g} keeps moving right of the "
                          f"shift-and-invert target ({top.real:g})")

    def _with_error(self, which: str, K: float, omega: complex) -> ChiefValue:
        cfg = self.search
        target = max(cfg.target, omega.real + 1.0)
        vals = self.spectrum.eigenvalues(K, nev=cfg.nev, target=target)
        self.solves += 2
        best = min(vals, key=lambda e: abs(e.omega - omega))
        # The same fine eigenvalue, with an imaginary part below its error estimate set to 0.
        omega = best.omega
        return ChiefValue(set=which, K=float(K), re=float(omega.real), im=float(omega.imag),
                          error_estimate=float(best.error_estimate),
                          converged=bool(best.converged))


# ---- along Q_t at fixed M_t --------------------------------------------------------------------
@dataclasses.dataclass
class Crossing:
    Qt: float
    set: str
    K: float
    residual: float         # |Omega_r| of the chief at the root (round-off unless a jump)
    error_estimate: float = 0.0   # of the chief's Omega_r there (against half the cells)

    def as_dict(self) -> dict:
        return {"Qt": self.Qt, "set": self.set, "K": self.K, "residual": self.residual,
                "error_estimate": self.error_estimate}


@dataclasses.dataclass
class ModeChange:
    Qt: float
    from_set: str
    to_set: str
    kind: str               # "crossing" (Omega_L = Omega_S) or "merge" (a chief is born/vanishes)
    re: float | None        # Omega_r of the dominant there
    K_S: float | None       # K of the S chief at the switch (near 0 at a merge)

    def as_dict(self) -> dict:
        return {"Qt": self.Qt, "from": self.from_set, "to": self.to_set, "kind": self.kind,
                "re": self.re, "K_S": self.K_S}


class QtLine:
    """Chiefs along Q_t at fixed M_t with continuation, memoised per Q_t."""

    def __init__(self, search: ChiefSearch, Mt: float, material: Material | None = None):
        self.search = search
        self.Mt = float(Mt)
        self.material = material or search.spectrum.material
        self.points: dict[float, Chiefs] = {}
        self.notes: list[str] = []

    def at(self, Qt: float) -> Chiefs:
        Qt = float(Qt)
        if Qt not in self.points:
            self.points[Qt] = self.search.at(self.Mt, Qt, self.material, K_hint=self._hint(Qt))
        return self.points[Qt]

    def _hint(self, Qt):
        known = [(abs(q - Qt), c.S.K) for q, c in self.points.items() if c.S is not None]
        return min(known)[1] if known else None

    # ---- scalar functions of Q_t for the root finders -------------------------------------
    def omega(self, Qt: float, which: str) -> float | None:
        c = self.at(Qt)
        chief = {"L": c.L, "S": c.S, "dominant": c.dominant}[which]
        return None if chief is None else chief.re

    def scan(self, Qt_values) -> list[Chiefs]:
        return [self.at(q) for q in Qt_values]

    def crossings(self, Qt_values, which: str = "dominant", xtol: float = 1e-4) -> list[Crossing]:
        """Zeros of Omega_r of `which` ("dominant", "L" or "S") bracketed on Qt_values: a
        sign change between neighbours where the chief exists at both ends."""
        scan = self.scan(Qt_values)
        out = []
        for a, b in zip(scan[:-1], scan[1:]):
            fa, fb = self.omega(a.Qt, which), self.omega(b.Qt, which)
            if fa is None or fb is None or (fa > 0) == (fb > 0):
                continue

            def f(q):
                v = self.omega(q, which)
                if v is None:
                    raise _Vanished
                return v

            try:
                root = a.Qt if fa == 0.0 else b.Qt if fb == 0.0 else brentq(f, a.Qt, b.Qt, xtol=xtol)
            except _Vanished:
                self.notes.append(f"the {which} chief vanishes between Q_t = {a.Qt:g} and "
                                  f"{b.Qt:g} (M_t = {self.Mt:g}) although it changes sign there:"
                                  " no crossing located; refine the Q_t scan")
                continue
            c = self.at(root)
            chief = {"L": c.L, "S": c.S, "dominant": c.dominant}[which]
            out.append(Crossing(Qt=float(root), set=chief.set, K=chief.K, residual=abs(chief.re),
                                error_estimate=chief.error_estimate))
        return out

    def mode_changes(self, Qt_values, xtol: float = 1e-4) -> list[ModeChange]:
        scan = self.scan(Qt_values)
        out = []
        for a, b in zip(scan[:-1], scan[1:]):
            da, db = a.dominant, b.dominant
            if da is None or db is None or da.set == db.set:
                continue
            root, kind = self._bisect_dominance(a, b, xtol)
            c = self.at(root)
            dom = c.dominant
            out.append(ModeChange(Qt=float(root), from_set=da.set, to_set=db.set, kind=kind,
                                  re=dom.re if dom else None,
                                  K_S=c.S.K if c.S else None))
        return out

    def existence_changes(self, Qt_values, which: str, xtol: float = 1e-3) -> list[dict]:
        """Where the `which` ("L" or "S") chief appears or vanishes between neighbours of
        Qt_values, by bisection to xtol: [{"Qt", "set", "event": "appears"|"vanishes"}]."""
        scan = self.scan(Qt_values)

        def exists(c):
            return (c.L if which == "L" else c.S) is not None

        out = []
        for a, b in zip(scan[:-1], scan[1:]):
            if exists(a) == exists(b):
                continue
            lo, hi = a, b
            while hi.Qt - lo.Qt > xtol:
                mid = self.at(0.5 * (lo.Qt + hi.Qt))
                lo, hi = (mid, hi) if exists(mid) == exists(a) else (lo, mid)
            out.append({"Qt": 0.5 * (lo.Qt + hi.Qt), "set": which,
                        "event": "vanishes" if exists(a) else "appears"})
        return out

    def _bisect_dominance(self, a: Chiefs, b: Chiefs, xtol: float) -> tuple[float, str]:
        """Bisection on which set dominates; as soon as both chiefs exist at both ends of
        the bracket, the switch is a crossing and brentq finishes it."""
        lo, hi = a, b
        start = a.dominant.set
        while hi.Qt - lo.Qt > xtol:
            if all(c.L is not None and c.S is not None for c in (lo, hi)):
                try:
                    return brentq(self._gap, lo.Qt, hi.Qt, xtol=xtol), "crossing"
                except _Vanished:
                    pass
            mid = self.at(0.5 * (lo.Qt + hi.Qt))
            if mid.dominant is not None and mid.dominant.set == start:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo.Qt + hi.Qt), "merge"

    def _gap(self, q):
        c = self.at(q)
        if c.L is None or c.S is None:
            raise _Vanished
        return c.L.re - c.S.re


class _Vanished(Exception):
    """A chief vanished inside a bracket of the Omega_L - Omega_S root finder."""


@dataclasses.dataclass
class NeutralResult:
    Mt: float
    scan: list[Chiefs]
    crossings: list[Crossing]
    set_crossings: dict[str, list[Crossing]]
    mode_changes: list[ModeChange]
    solves: int
    notes: list[str]

    def as_dict(self) -> dict:
        return {"Mt": self.Mt,
                "crossings": [c.as_dict() for c in self.crossings],
                "mode_changes": [m.as_dict() for m in self.mode_changes],
                "set_crossings": {k: [c.as_dict() for c in v] for k, v in self.set_crossings.items()},
                "scan": [{"Qt": c.Qt, "L": c.L.re if c.L else None,
                          "S": c.S.re if c.S else None, "K_S": c.S.K if c.S else None,
                          "dominant": c.dominant.set if c.dominant else None}
                         for c in self.scan],
                "eigen_solves": self.solves, "notes": self.notes}


def neutral(search: ChiefSearch, Mt: float, Qt_values, material: Material | None = None,
            xtol: float = 1e-4) -> NeutralResult:
    """Crossings of zero and mode changes along Q_t at fixed M_t, bracketed on Qt_values."""
    Qt_values = np.asarray(Qt_values, dtype=float)
    if Qt_values.size < 2 or np.any(np.diff(Qt_values) <= 0):
        raise InputError("the Q_t scan needs at least two increasing values")
    start = search.solves
    line = QtLine(search, Mt, material)
    scan = line.scan(Qt_values)
    crossings = line.crossings(Qt_values, "dominant", xtol)
    sets = {w: line.crossings(Qt_values, w, xtol) for w in ("L", "S")}
    changes = line.mode_changes(Qt_values, xtol)
    return NeutralResult(Mt=float(Mt), scan=scan, crossings=crossings, set_crossings=sets,
                         mode_changes=changes, solves=search.solves - start,
                         notes=line.notes)


# ---- following one chief's zero across M_t (neutral contours, fig 13) ---------------------------
def follow_zero(search: ChiefSearch, which: str, Mt: float, Qt_guess: float,
                material: Material | None = None, K_hint: float | None = None,
                step: float = 5.0, xtol: float = 1e-3, Qt_min: float = 0.5,
                Qt_max: float = 1000.0) -> Crossing | None:
    """The zero of the `which` ("L" or "S") chief's Omega_r along Q_t at fixed M_t nearest
    Qt_guess: steps of doubling length from the guess (upward while Omega_r < 0: growth
    rates rise with Q_t, paper section 4) until the sign changes, then brentq. The S chief
    is followed locally from K_hint. None if the chief vanishes or the range is left."""
    if which not in ("L", "S"):
        raise InputError(f"which must be 'L' or 'S', got {which!r}")
    hint = {"K": K_hint}

    def value(q):
        c = search.at(Mt, q, material, K_hint=hint["K"], local=True, search_S=which == "S")
        if c.S is not None:
            hint["K"] = c.S.K
        chief = c.L if which == "L" else c.S
        if chief is None:
            raise _Vanished
        return chief.re

    try:
        q0 = min(max(float(Qt_guess), Qt_min), Qt_max)
        f0 = None
        # Absent at the guess: look for the chief below and above it, farther each time.
        for h in (0.0, step, 2 * step, 4 * step):
            for q in ((q0,) if h == 0.0 else (q0 - h, q0 + h)):
                if f0 is None and Qt_min <= q <= Qt_max:
                    try:
                        f0, q_found = value(q), q
                    except _Vanished:
                        pass
        if f0 is None:
            return None
        q0 = q_found
        direction = 1.0 if f0 < 0 else -1.0
        h = step
        while True:
            q1 = min(max(q0 + direction * h, Qt_min), Qt_max)
            if q1 == q0:
                return None                     # the range ends before the sign changes
            try:
                f1 = value(q1)
            except _Vanished:
                # The chief does not exist that far: approach the edge of its range.
                if h < xtol:
                    return None
                h *= 0.5
                continue
            if (f1 > 0) != (f0 > 0):
                break
            q0, f0, h = q1, f1, 2 * h
        root = brentq(value, min(q0, q1), max(q0, q1), xtol=xtol)
        c = search.at(Mt, root, material, K_hint=hint["K"], local=True, search_S=which == "S")
    except _Vanished:
        return None
    chief = c.L if which == "L" else c.S
    if chief is None:
        return None
    return Crossing(Qt=float(root), set=which, K=chief.K, residual=abs(chief.re),
                    error_estimate=chief.error_estimate)


def neutral_curve(search: ChiefSearch, Mt_values, Qt_guess: float,
                  material: Material | None = None, xtol: float = 1e-3) -> dict:
    """Neutral contour over Mt_values: per M_t the zeros of the L and of the S chief
    (followed from the previous M_t's), the neutral Q_t (the lower of the two: both grow
    with Q_t) with its set, and the dividing points where the two zeros coincide (L and S
    equal at Omega_r = 0), located by brentq along M_t."""
    rows = []
    guess = {"L": float(Qt_guess), "S": float(Qt_guess)}
    K_hint = None

    def zeros(Mt):
        nonlocal K_hint
        out = {}
        for which in ("L", "S"):
            z = follow_zero(search, which, Mt, guess[which], material,
                            K_hint=K_hint if which == "S" else None, xtol=xtol)
            out[which] = z
            if z is not None:
                guess[which] = z.Qt
                if which == "S":
                    K_hint = z.K
        return out

    for Mt in Mt_values:
        z = zeros(float(Mt))
        found = [c for c in z.values() if c is not None]
        low = min(found, key=lambda c: c.Qt) if found else None
        rows.append({"Mt": float(Mt), "L": z["L"], "S": z["S"],
                     "Qt": low.Qt if low else None, "set": low.set if low else None})
    dividing = []
    for a, b in zip(rows[:-1], rows[1:]):
        if not all(r[w] is not None for r in (a, b) for w in ("L", "S")):
            continue
        da, db = a["L"].Qt - a["S"].Qt, b["L"].Qt - b["S"].Qt
        if (da > 0) == (db > 0):
            continue
        last = {}

        def gap(Mt, a=a, b=b, last=last):
            # Guesses interpolated between the bracketing rows' zeros.
            nonlocal K_hint
            w = (Mt - a["Mt"]) / (b["Mt"] - a["Mt"])
            guess.update({k: (1 - w) * a[k].Qt + w * b[k].Qt for k in ("L", "S")})
            K_hint = (1 - w) * a["S"].K + w * b["S"].K
            z = zeros(Mt)
            last.update(Mt=Mt, z=z)
            if z["L"] is None or z["S"] is None:
                raise _Vanished
            return z["L"].Qt - z["S"].Qt

        try:
            Mt_c = brentq(gap, a["Mt"], b["Mt"], xtol=1e-3)
            if last["Mt"] != Mt_c:
                gap(Mt_c)
        except _Vanished:
            continue
        z = last["z"]
        dividing.append({"Mt": float(Mt_c), "Qt": 0.5 * (z["L"].Qt + z["S"].Qt),
                         "K_S": z["S"].K, "gap": abs(z["L"].Qt - z["S"].Qt)})
    return {"rows": rows, "dividing": dividing}
