"""Where the chief eigenvalues cross zero or exchange dominance along Q_t at fixed M_t, and
neutral contours across M_t (paper section 4, figs 8, 10, 12-14).

The chiefs at one operating point (the L chief's curvature test, the S chief as the
largest interior maximum, the dominant eigenvalue) are defined once, in
fem_granular.chiefs (ChiefSearch.at); KSearch, Chief(Value), Chiefs and ChiefSearch are
re-exported here for the diagram and older callers.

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

import numpy as np
from scipy.optimize import brentq

from .chiefs import Chief, ChiefSearch, Chiefs, ChiefValue, KSearch  # noqa: F401 (re-exported)
from .errors import InputError
from .parameters import Material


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
