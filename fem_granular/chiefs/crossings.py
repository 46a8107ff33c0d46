"""Where the chief eigenvalues cross zero or exchange dominance along Q_t at fixed M_t, and
neutral contours across M_t (paper section 4, figs 8, 10, 12-14).

The chiefs at one operating point (the L chief's curvature test, the S chief as the
largest interior maximum, the dominant eigenvalue) are defined once, in
fem_granular.chiefs.definitions (ChiefSearch.at). One line's result, `neutral`, is in
fem_granular.chiefs.neutral_line.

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

With the newton chief search (KSearch(method="newton"), the default) the chiefs at each Q_t
are continued from the nearest Q_t already solved, and the roots are found by safeguarded
Newton in Q_t instead of brentq: a neutral point solves Omega_r(K*, Q_t) = 0 together with
dOmega_r/dK(K*, Q_t) = 0 (the chief, by Newton in K at every Q_t), and since
dOmega_r/dK = 0 there, dOmega_r/dQ_t of the chief (fem_granular.eigen.sensitivities, exact) is the
derivative of Omega_r(K*(Q_t), Q_t); a mode change solves Omega_L - Omega_S = 0 the same
way. Each crossing then carries dQ_tc/dp for p in CRITICAL_PARAMS by the implicit function
theorem: dQ_tc/dp = -(dOmega_r/dp) / (dOmega_r/dQ_t). `--method scan` keeps brentq (the
reference) and reports no derivatives.

Across M_t (`follow_zero`, `neutral_curve`, fig 13): fem_granular.chiefs.contour.
"""

from __future__ import annotations

import dataclasses

from scipy.optimize import brentq

from fem_granular.chiefs.definitions import Chief, Chiefs
from fem_granular.chiefs.search import ChiefSearch
from fem_granular.core import SolverError
from fem_granular.core import Material
from fem_granular.eigen import MATERIAL_FIELDS

# dQ_tc/dp of every crossing is reported for these (fem_granular.eigen.sensitivities names):
# M_t and every Material field the forms use (Material.form_fields, via MATERIAL_FIELDS)
CRITICAL_PARAMS = ("Mt", *MATERIAL_FIELDS)
# dOmega_r/dp of the chief kept on every crossing: K (checks the theorem's dOmega_r/dK = 0)
# and Q_t, the denominator, besides the numerators
CHIEF_PARAMS = ("K", "Qt") + CRITICAL_PARAMS
MERGE_CHECK = 1e-6      # the dominant set is checked this far (relative) each side of a merge
NEWTON_QTOL = 1e-7      # Newton in Q_t stops when its next step is below this (the root's error)


# ---- along Q_t at fixed M_t --------------------------------------------------------------------
@dataclasses.dataclass
class Crossing:
    Qt: float
    set: str
    K: float
    residual: float         # |Omega_r| of the chief at the root (round-off unless a jump)
    error_estimate: float = 0.0   # of the chief's Omega_r there (against half the cells)
    dQt: dict | None = None       # dQ_tc/dp for p in CRITICAL_PARAMS (newton search)
    # Re dOmega/dp of the chief for p in CHIEF_PARAMS, dQt's ingredients (newton search; not
    # in as_dict, so `neutral --json` reports dQt alone)
    dOmega_r: dict | None = None
    # the chief at the root meets the search's accuracy (Chief.converged)
    converged: bool = True

    def as_dict(self) -> dict:
        out = {"Qt": self.Qt, "set": self.set, "K": self.K, "residual": self.residual,
               "error_estimate": self.error_estimate, "converged": self.converged}
        if self.dQt is not None:
            out["dQt"] = dict(self.dQt)
        return out


@dataclasses.dataclass
class ModeChange:
    Qt: float
    from_set: str
    to_set: str
    kind: str               # "crossing" (Omega_L = Omega_S) or "merge" (a chief is born/vanishes)
    re: float | None        # Omega_r of the dominant there
    K_S: float | None       # K of the S chief at the switch (near 0 at a merge)
    # the largest error estimate of the chiefs at the switch, and whether all are converged
    error_estimate: float = 0.0
    converged: bool = True

    def as_dict(self) -> dict:
        return {"Qt": self.Qt, "from": self.from_set, "to": self.to_set, "kind": self.kind,
                "re": self.re, "K_S": self.K_S, "error_estimate": self.error_estimate,
                "converged": self.converged}


class QtLine:
    """Chiefs along Q_t at fixed M_t with continuation, memoised per Q_t."""

    def __init__(self, search: ChiefSearch, Mt: float, material: Material | None = None):
        self.search = search
        self.Mt = float(Mt)
        self.material = material or search.spectrum.material
        self.points: dict[float, Chiefs] = {}
        self._slopes: dict[tuple, float | None] = {}
        self._margins: dict[float, float] = {}      # L test margins (NewtonChiefs.margin_along)
        self.notes: list[str] = []

    @property
    def newton(self) -> bool:
        return self.search.search.method == "newton"

    def at(self, Qt: float) -> Chiefs:
        Qt = float(Qt)
        if Qt not in self.points:
            near = min(self.points.items(), key=lambda kv: abs(kv[0] - Qt))[1] if self.points else None
            self.points[Qt] = self.search.at(self.Mt, Qt, self.material, K_hint=self._hint(Qt),
                                             neighbour=near if self.newton else None)
        return self.points[Qt]

    def slope(self, Qt: float, which: str) -> tuple[float, float]:
        """(Omega_r, dOmega_r/dQ_t) of the `which` chief at Q_t (newton search: exact, from
        fem_granular.eigen.sensitivities; at a chief dOmega_r/dK = 0, so the partial derivative is
        the total one); raises Vanished if the chief does not exist there."""
        c = self.at(Qt)
        chief = {"L": c.L, "S": c.S, "dominant": c.dominant}[which]
        if chief is None:
            raise Vanished
        key = (float(Qt), chief.set)
        if key not in self._slopes:
            d = self.search.sensitivity(c, chief.set, ("Qt",))
            self._slopes[key] = None if d is None else d["Qt"].real
        if self._slopes[key] is None:
            raise Vanished
        return chief.re, self._slopes[key]

    def _root(self, f_df, a, b, fa, fb, xtol):
        """Zero of f in (a, b) (f(a) f(b) < 0): Newton with the exact derivative, a
        bisection step wherever Newton leaves the bracket (safeguarded Newton). Stops once
        the next step would be below min(xtol, NEWTON_QTOL) and returns the last evaluated
        iterate, within that step of the root."""
        q = a - fa * (b - a) / (fb - fa)
        tol = min(xtol, NEWTON_QTOL)
        for _ in range(100):
            f, df = f_df(q)
            if f == 0.0:
                return q
            if (f > 0) == (fa > 0):
                a, fa = q, f
            else:
                b, fb = q, f
            new = q - f / df if df != 0.0 else None
            if new is None or not a < new < b:
                new = 0.5 * (a + b)
            if abs(new - q) < tol or b - a < tol:
                # q, evaluated, is within this last step of the root (Newton converges
                # quadratically): evaluating `new` too would cost a chief search for
                # accuracy beyond the tolerance asked for
                return q
            q = new
        raise SolverError(f"safeguarded Newton for a root in Q_t did not converge (M_t = {self.Mt:g})")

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
                    raise Vanished
                return v

            try:
                if fa == 0.0 or fb == 0.0:
                    root = a.Qt if fa == 0.0 else b.Qt
                elif self.newton:
                    root = self._root(lambda q: self.slope(q, which), a.Qt, b.Qt, fa, fb, xtol)
                else:
                    root = brentq(f, a.Qt, b.Qt, xtol=xtol)
            except Vanished:
                self.notes.append(f"the {which} chief vanishes between Q_t = {a.Qt:g} and "
                                  f"{b.Qt:g} (M_t = {self.Mt:g}) although it changes sign there:"
                                  " no crossing located; refine the Q_t scan")
                continue
            c = self.at(root)
            chief = {"L": c.L, "S": c.S, "dominant": c.dominant}[which]
            if chief is None:
                # e.g. the S maximum merging into K_x = 0 right at the root: no chief there
                self.notes.append(f"no {which} chief at the root Q_t = {root:.6g} (M_t = "
                                  f"{self.Mt:g}) although it changes sign between {a.Qt:g} "
                                  f"and {b.Qt:g}: no crossing reported")
                continue
            out.append(crossing_at(self.search, c, chief, root))
        return out

    def critical_sensitivity(self, c: Chiefs, which: str) -> dict | None:
        """dQ_tc/dp at a crossing of the `which` chief (`onset_derivatives`)."""
        return onset_derivatives(self.search, c, which)[0]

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
            present = [x for x in (c.L, c.S) if x is not None]
            out.append(ModeChange(Qt=float(root), from_set=da.set, to_set=db.set, kind=kind,
                                  re=dom.re if dom else None,
                                  K_S=c.S.K if c.S else None,
                                  error_estimate=max((x.error_estimate for x in present),
                                                     default=0.0),
                                  converged=all(x.converged for x in present)))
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
        start, tried = a.dominant.set, False
        while hi.Qt - lo.Qt > xtol:
            if all(c.L is not None and c.S is not None for c in (lo, hi)):
                try:
                    if self.newton:
                        ga, gb = self._gap(lo.Qt), self._gap(hi.Qt)
                        if (ga > 0) != (gb > 0):
                            return self._root(self._gap_slope, lo.Qt, hi.Qt, ga, gb, xtol), "crossing"
                    else:
                        return brentq(self._gap, lo.Qt, hi.Qt, xtol=xtol), "crossing"
                except Vanished:
                    pass
            if self.newton and lo.L_is_chief != hi.L_is_chief and not tried:
                tried = True
                root = self._merge_root(lo, hi, start, xtol)
                if root is not None:
                    return root, "merge"
            q = 0.5 * (lo.Qt + hi.Qt)
            if self.newton:
                step = self._newton_from_end(lo, hi, xtol)
                if step is not None and step[1]:
                    return step[0], "crossing"
                if step is not None:
                    q = step[0]
            mid = self.at(q)
            if mid.dominant is not None and mid.dominant.set == start:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo.Qt + hi.Qt), "merge"

    def _newton_from_end(self, lo: Chiefs, hi: Chiefs, xtol: float) -> tuple[float, bool] | None:
        """Where only one end of (lo, hi) has both chiefs: the Newton step on their gap from
        that end, (Q_t, False), where it stays inside the bracket and is new (a step to a
        point already evaluated, beyond the end where a chief is missing, would repeat:
        bisection instead); (that end's Q_t, True) where the step is below the tolerance
        (the crossing is there). None: bisection. Each step costs two sensitivities where
        bisection would cost chief searches until both chiefs exist at both ends."""
        ends = [c for c in (lo, hi) if c.L is not None and c.S is not None]
        if len(ends) != 1:
            return None
        try:
            g, dg = self._gap_slope(ends[0].Qt)
        except Vanished:
            return None
        if dg == 0.0:
            return None
        q = ends[0].Qt - g / dg
        if abs(q - ends[0].Qt) < min(xtol, NEWTON_QTOL):
            return ends[0].Qt, True
        if not lo.Qt < q < hi.Qt or float(q) in self.points:
            return None
        return q, False

    def _merge_root(self, lo: Chiefs, hi: Chiefs, start: str, xtol: float) -> float | None:
        """Where the L test flips between lo and hi (newton search): brentq on its smooth
        margin Omega_r(delta) - Omega_r(0) (NewtonChiefs.L_margin_at), instead of bisection on
        the dominant set; accepted if the dominant set is `start` just below the root and
        not just above it (the switch is the L chief's end or start), else None. "Just":
        MERGE_CHECK relative, beyond the scatter of the margin's zero (round-off over a
        slope that vanishes with the curvature at K = 0), or xtol if larger."""
        nw = self.search.newton
        if nw is None:
            return None
        margin = nw.margin_along(lambda q: (self.Mt, q), self.material, self._margins)
        try:
            root = brentq(margin, lo.Qt, hi.Qt, xtol=xtol)
        except ValueError:      # the ends' signs did not hold on re-evaluation
            return None
        h = max(xtol, MERGE_CHECK * max(1.0, abs(root)))
        below, above = self.at(max(lo.Qt, root - h)), self.at(min(hi.Qt, root + h))
        if (below.dominant is not None and below.dominant.set == start
                and (above.dominant is None or above.dominant.set != start)):
            return root
        return None

    def _gap(self, q):
        c = self.at(q)
        if c.L is None or c.S is None:
            raise Vanished
        return c.L.re - c.S.re

    def _gap_slope(self, q):
        L, dL = self.slope(q, "L")
        S, dS = self.slope(q, "S")
        return L - S, dL - dS


def onset_derivatives(search: ChiefSearch, c: Chiefs,
                      which: str) -> tuple[dict | None, dict | None]:
    """(dQ_tc/dp for p in CRITICAL_PARAMS, Re dOmega/dp for p in CHIEF_PARAMS) of the
    `which` ("L" or "S") chief of `c` at a crossing: the implicit function theorem on
    Omega_r(K*, Q_t, p) = 0 with dOmega_r/dK = 0 at the chief gives
    dQ_tc/dp = -(dOmega_r/dp) / (dOmega_r/dQ_t). (None, None) with the scan search or
    without the chief; dQ_tc/dp None where dOmega_r/dQ_t = 0."""
    if search.search.method != "newton":
        return None, None
    d = search.sensitivity(c, which, CHIEF_PARAMS)
    if d is None:
        return None, None
    dr = {p: d[p].real for p in CHIEF_PARAMS}
    if dr["Qt"] == 0.0:
        return None, dr
    return {p: -dr[p] / dr["Qt"] for p in CRITICAL_PARAMS}, dr


def crossing_at(search: ChiefSearch, c: Chiefs, chief: Chief, Qt: float,
                derivatives: bool = True) -> Crossing:
    """The Crossing of `chief` (one of `c`, the chiefs at its root Qt), with its derivatives
    (`onset_derivatives`) if `derivatives`: QtLine.crossings and
    neutral_contour.follow_zero build theirs here."""
    dQt, dr = onset_derivatives(search, c, chief.set) if derivatives else (None, None)
    return Crossing(Qt=float(Qt), set=chief.set, K=chief.K, residual=abs(chief.re),
                    error_estimate=chief.error_estimate, dQt=dQt, dOmega_r=dr,
                    converged=chief.converged)


class Vanished(Exception):
    """A chief vanished inside a bracket of the Omega_L - Omega_S root finder."""


# Following one chief's zero across M_t (fig 13) lives in fem_granular.chiefs.contour.
