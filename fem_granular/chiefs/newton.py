"""Locating the chiefs of fem_granular.chiefs.definitions by Newton iteration with exact K-derivatives
(ChiefSearch with KSearch(method="newton")); the definitions themselves stay in chiefs.py.

The S chief is a zero of dOmega_r/dK with d2Omega_r/dK2 < 0. Both derivatives are exact
(fem_granular.eigen.branch: bordered systems of the K-polynomial operator), so Newton converges
quadratically from the neighbouring point's K_S (continuation along a sweep), starting from
the neighbour's eigenvector when the previous call computed it, else from one fine solve
at the neighbour's K_S. The result is accepted only if the eigenvalue followed is the
leading one at K* (a full solve on the fine mesh there). Its error estimate needs the coarse
mesh's counterpart: that eigenpair is followed by Newton too, from the last point's
(`NewtonChiefs.resolved`), with a coarse solve only where it cannot be.

Where the neighbour has no S chief, its absence is followed too: where the S maximum
vanished (merging with a minimum), dOmega_r/dK keeps a local maximum below zero, the
*ghost* (a zero of d2Omega_r/dK2, located by secant steps on the exact second derivative).
While the ghost's dOmega_r/dK stays negative and the L test (the curvature at K = 0) does not
change, the S chief is still absent; when it turns positive, a maximum has appeared and the
scan runs.

The scan (the reference method's K grid, here fem_granular.chiefs.scan) runs where there is no
neighbour, where a chief appears or vanishes, and whenever Newton fails: Omega_r'' >= 0 at
an iterate, a step leaving the bracket K_hint +- 2 K_step (or below the curvature test's
delta), no convergence, or a followed eigenvalue that is not the leading one.
"""

from __future__ import annotations

import numpy as np

from fem_granular.chiefs.definitions import Chief, Chiefs
from fem_granular.chiefs.scan import scan
from fem_granular.eigen import Branch, BranchError, Point
from fem_granular.chiefs.extrema import (NewtonFailed, ghost, hidden_turn, largest_maximum, maxima_between,
                      newton_max, same_eigenvalue, unresolved)

CHECK_K = 2.0         # where a sweep of the K = 0 branch is checked against a full solve
SWEEP_STEPS = 2       # a sweep samples the branch every SWEEP_STEPS * K_step (4 missed an S chief)
HIDDEN_DEPTH = 5      # halvings of a sweep step not resolved or hiding a turn of the slope


def eigenvector_of(problem, omega) -> np.ndarray:
    """The eigenvector of the last fine solve on `problem` whose eigenvalue is nearest
    `omega` (SLEPc keeps the pairs of its last solve)."""
    eps = problem.eig.eps
    A = problem.eig.A
    best, vec = None, None
    for i in range(eps.getConverged()):
        w = complex(eps.getEigenvalue(i)) + problem.eig.added
        if best is None or abs(w - omega) < abs(best - omega):
            best, vec = w, i
    if vec is None:
        raise BranchError("no eigenpair kept from the last solve")
    vr = A.createVecRight()
    eps.getEigenpair(vec, vr)
    return vr.array.copy()


class NewtonChiefs:
    """Newton machinery for one ChiefSearch (its fine problem)."""

    def __init__(self, search):
        self.search = search
        self.branch = Branch(search.spectrum.fine)
        # the coarse eigenpairs of the error estimates, followed like the fine ones
        self.coarse_branch = Branch(search.spectrum.coarse)
        self.coarse_track = {}   # "L" | "S": Point on the coarse mesh
        self.track = None        # (point key, "max" | "ghost" | "none", Point | None)
        self.points = {}         # the last point: its key and the Points of its L and S chiefs

    @staticmethod
    def available(search) -> bool:
        P = search.spectrum.fine
        return P.polynomial is not None and getattr(P.eig, "border", None) is None

    # ---- pieces ----------------------------------------------------------------------------
    def resolved(self, K: float, slot: str = "S"):
        """The fine leading eigenvalue at K with its error estimate, and the fine
        eigenvector: Spectrum.leading(variant="this_mesh"), except that the coarse
        counterpart of the estimate is the coarse eigenpair of `slot` ("L": K = 0, "S": the
        S chief) followed from the last point by Newton, and a coarse solve is made only
        when there is none, the correction fails, or the estimate it gives exceeds the
        accuracy (the coarse solve's nearest eigenvalue is never farther than the followed
        one, so the estimate is then the spectrum's own)."""
        cfg = self.search.search
        spectrum = self.search.spectrum
        e = spectrum.leading(K, nev=cfg.nev, target=cfg.target, variant="fine")
        self.search.solves += 1
        q = eigenvector_of(spectrum.fine, e.omega)
        followed = self.coarse_track.get(slot)
        if followed is not None:
            try:
                p = self.coarse_branch.correct(K, followed.q, e.omega)
                estimate = spectrum.estimated(e.mode, [p.omega], e.target)
                if estimate.converged:
                    self.coarse_track[slot] = p
                    return estimate, q
            except BranchError:
                pass
        coarse = spectrum.coarse_eigenvalues(K, 0.0, cfg.nev, e.target)
        self.search.solves += 1
        try:
            nearest = min(coarse, key=lambda w: abs(w - e.omega))
            self.coarse_track[slot] = self.coarse_branch.correct(
                K, eigenvector_of(spectrum.coarse, nearest), nearest)
        except BranchError:
            self.coarse_track.pop(slot, None)
        return spectrum.estimated(e.mode, coarse, e.target), q

    def fine(self, K: float):
        cfg = self.search.search
        e = self.search.spectrum.leading(K, nev=cfg.nev, target=cfg.target, variant="fine")
        self.search.solves += 1
        return e, eigenvector_of(self.search.spectrum.fine, e.omega)

    # ---- the chiefs at one point (called by ChiefSearch.at) ---------------------------------
    def L_test(self, e0, q0, delta):
        """(L test, Point at K = 0 or None): the curvature test of chiefs.L_is_chief,
        Omega_r(delta) < Omega_r(0), with Omega(delta) followed from K = 0 (exact to
        round-off); a fine solve if that fails."""
        margin, p0 = self.L_margin(e0, q0, delta)
        return bool(margin < 0), p0

    def L_margin(self, e0, q0, delta):
        """(Omega_r(delta) - Omega_r(0), Point at K = 0 or None) for the L test: negative iff
        the L chief exists; a smooth function of the operating point, whose zero is where the
        S chief is born from K = 0. Omega(delta) is followed from K = 0, or where that fails
        taken from a fine solve (the Point at K = 0 is kept if its own correction held)."""
        try:
            p0 = self.branch.correct(0.0, q0, e0.omega)
        except BranchError:
            p0 = None
        if p0 is not None:
            try:
                try:      # delta is short: K = 0's factorisation serves (no new one)
                    omega = self.branch.value_at(p0, delta)
                except BranchError:
                    omega = self.branch.move(p0, delta).omega
                return omega.real - p0.omega.real, p0
            except BranchError:
                # e.g. an exceptional point between 0 and delta (two real eigenvalues
                # meeting into a pair): the pair at K = 0 stays valid (its sensitivities)
                pass
        e, _ = self.fine(delta)
        return e.re - e0.re, p0

    def margin_along(self, point_of, material, memo: dict):
        """x -> L_margin_at(*point_of(x), material) along a line of operating points, its
        values kept in the caller's `memo`, so that root finders on one line share them."""
        def margin(x):
            x = float(x)
            if x not in memo:
                memo[x] = self.L_margin_at(*point_of(x), material)
            return memo[x]

        return margin

    def L_margin_at(self, Mt, Qt, material):
        """L_margin at (M_t, Q_t) alone (no S search): the base states and the K = 0
        eigenpair; the next point's continuation starts from here. The base state moves,
        so the chiefs kept for sensitivities (`points`) no longer belong to it."""
        self.points = {}
        self.search.spectrum.set_point(Mt, Qt, material)
        e0, q0 = self.resolved(0.0, "L")
        return self.L_margin(e0, q0, self.search.search.delta)[0]

    def sweep(self, p0: Point, L_chief: bool):
        """The leading branch followed from K = 0 to K_max in steps of SWEEP_STEPS K_step with its
        exact derivatives: ("S", [(Point, Point)] brackets where Omega_r' turns from + to -,
        also inside one step: where the slope's interior maximum, the ghost, is positive),
        ("ghost", Point) (Omega_r' has an interior local maximum below 0) or ("none", None);
        None if the branch cannot be followed or Omega_r still rises at K_max."""
        cfg = self.search.search
        Ks = np.arange(0.0, cfg.K_max + 1e-9, SWEEP_STEPS * cfg.K_step)[1:]
        pts, p = [p0], p0
        try:
            for K in Ks:
                q = self.branch.move(p, float(K))
                pts += self._between(p, q, HIDDEN_DEPTH)
                p = q
        except BranchError:
            return None
        # Omega_r rising at K_max, or a step still not resolved (a move across a kink, onto
        # another eigenvalue): the scan
        if pts[-1].d1.real > 0 or any(unresolved(a, b) for a, b in zip(pts, pts[1:])):
            return None
        # The branch of K = 0 need not stay the leading one (another may overtake it): one
        # full solve at CHECK_K, inside the range where S chiefs lie in the paper's map.
        check = min(pts[1:], key=lambda x: abs(x.K - CHECK_K))
        e, _ = self.fine(check.K)
        if not same_eigenvalue(e.omega, check.omega):
            return None
        # at K = 0, Omega_r' = 0: the sign just right of it is that of -(L test)
        return maxima_between(self.branch, pts, -1.0 if L_chief else 1.0)

    def _between(self, a: Point, b: Point, depth: int) -> list[Point]:
        """The points of the step a -> b after a, b included: where the step is not resolved
        (`extrema.unresolved`: Omega_r'' bends within it, or it crosses a kink) or hides a
        turn of the slope (`extrema.hidden_turn`), its midpoint too, and so on `depth` times."""
        if depth == 0 or not (hidden_turn(a, b) or unresolved(a, b)):
            return [b]
        m = self.branch.move(a, 0.5 * (a.K + b.K))
        return self._between(a, m, depth - 1) + self._between(m, b, depth - 1)

    def start(self, key_prev, K_hint: float, lo: float, hi: float):
        """A Point at K_hint on the leading branch: the previous point's eigenpair corrected
        (if the previous call computed the neighbour), else one fine solve."""
        t = self.track
        # the last point's S eigenpair, if the hint is its K_S (whichever point the caller
        # took the hint from): only a start, the result is checked by a full solve
        if t is not None and t[1] == "max" and (t[0] == key_prev or abs(t[2].K - K_hint) < 1e-12):
            try:
                return self.branch.correct(K_hint, t[2].q, t[2].omega), True
            except BranchError:
                pass
        e, q = self.fine(K_hint)
        return self.branch.correct(K_hint, q, e.omega), False

    def follow_S(self, key_prev, K_hint, notes):
        """(Chief-ready eigenvalue, Point) of the S chief followed from K_hint, or raise
        NewtonFailed."""
        cfg = self.search.search
        lo, hi = max(cfg.delta, K_hint - 2 * cfg.K_step), min(cfg.K_limit, K_hint + 2 * cfg.K_step)
        for attempt in range(2):
            try:
                p, reused = self.start(key_prev if attempt == 0 else None, K_hint, lo, hi)
                p = newton_max(self.branch, p, lo, hi)
            except BranchError as exc:
                raise NewtonFailed(str(exc)) from None
            e, _ = self.resolved(p.K)
            if same_eigenvalue(e.omega, p.omega):
                return e, p
            if not reused:
                break
        raise NewtonFailed(f"the maximum followed to K = {p.K:.6g} (Omega = {p.omega:.6g}) is "
                           f"not the leading eigenvalue there ({e.omega:.6g})")

    def follow_absence(self, key_prev, L_prev, L_now, p0):
        """The track of an S chief absent at the previous point: ("ghost", Point) while the
        ghost's slope stays negative; else the branch swept from K = 0 (`sweep`): ("none",
        None), ("ghost", Point), or an S chief found there as ("max", Point) with its
        eigenvalue resolved; None (scan) if none of this works."""
        t = self.track
        cfg = self.search.search
        if t is not None and t[0] == key_prev and t[1] == "ghost" and L_prev == L_now:
            K = t[2].K
            try:
                p = self.branch.correct(K, t[2].q, t[2].omega)
                g = ghost(self.branch, p, max(cfg.delta, K - 2 * cfg.K_step), min(cfg.K_limit, K + 2 * cfg.K_step))
                if g.d1.real < 0:
                    return ("ghost", g), None
            except (BranchError, NewtonFailed):
                pass
        return self.swept(p0, L_now)

    def swept(self, p0, L_chief):
        """The chiefs' track from `sweep` at this point: ("none", None) or ("ghost", Point)
        with eigenvalue None, or ("max", Point) with the S chief's resolved eigenvalue (the
        largest maximum, each located by Newton in its bracket); (None, None) on failure."""
        if p0 is None:
            return None, None
        cfg = self.search.search
        found = self.sweep(p0, L_chief)
        if found is None or found[0] != "S":
            return found, None
        # a failed bracket or a maximum merging into K = 0: the scan decides
        best = largest_maximum(self.branch, found[1], cfg.delta, strict=True)
        if best is None:
            return None, None
        e, _ = self.resolved(best.K)
        if not same_eigenvalue(e.omega, best.omega):
            return None, None
        return ("max", best), e

    def at(self, Mt, Qt, material, K_hint, search_S, neighbour):
        """ChiefSearch.at for the newton method (module docstring)."""
        search = self.search
        state = search.spectrum.set_point(Mt, Qt, material)
        cfg, nw = search.search, self
        material = search.spectrum.material
        notes: list[str] = []
        e0, q0 = nw.resolved(0.0, "L")
        L_chief, p0 = nw.L_test(e0, q0, cfg.delta)
        prev = None if neighbour is None else (float(neighbour.Mt), float(neighbour.Qt), material)
        S, track = None, None
        if not search_S:
            notes.append("S chief not searched")
        elif K_hint is not None and K_hint > 0:
            try:
                e, p = nw.follow_S(prev, K_hint, notes)
                S, track = Chief.of("S", p.K, e), ("max", p)
            except NewtonFailed as exc:
                track, e = nw.swept(p0, L_chief)
                S = Chief.of("S", track[1].K, e) if e is not None else None
                notes.append(f"Newton from K_S = {K_hint:.6g} failed ({exc}): "
                             + ("scan" if track is None else "branch swept from K = 0"))
        elif neighbour is not None and neighbour.S is None:
            track, e = nw.follow_absence(prev, neighbour.L_is_chief, L_chief, p0)
            if e is not None:
                S = Chief.of("S", track[1].K, e)
        if search_S and track is None:
            S, track = self.scan(L_chief, K_hint, notes)
        key = (float(Mt), float(Qt), material)
        nw.track = (key, *track) if track else None
        nw.points = {"key": key, "L": p0, "S": track[1] if track and track[0] == "max" else None}
        return Chiefs(Mt=float(Mt), Qt=float(Qt), H_over_dp=state.H_over_dp,
                      K0=Chief.of("L", 0.0, e0), L_is_chief=L_chief, S=S, notes=notes)

    def scan(self, L_chief, K_hint, notes):
        """The scan fallback (fem_granular.chiefs.scan.scan)."""
        return scan(self, L_chief, K_hint, notes)
