"""Stationary points of Omega_r(K) along one eigenvalue branch (fem_granular.eigen.branch, whose
Points carry the exact K-derivatives): the S chief's maximum (dOmega_r/dK = 0,
d2Omega_r/dK2 < 0) by Newton from a start or safeguarded in a bracket, and the ghost, the
local maximum of dOmega_r/dK (d2Omega_r/dK2 = 0) that marks where a maximum vanished or is
about to be born. Used by the newton chief search (fem_granular.chiefs.newton, chief_scan)."""

from __future__ import annotations

from fem_granular.eigen import Branch, BranchError, Point

KTOL = 1e-10          # Newton stops when its next K step is below this (quadratic convergence)
MAX_CHECK = 1e-6      # a bracketed maximum's own Newton step must be below this (a stationary point)
MAXIT = 12
GHOST_KTOL = 1e-4     # the ghost only needs locating roughly: dOmega_r/dK is flat there
GHOST_H = 1e-2        # first secant step for the ghost
# A move between two points of one branch is resolved when the Hermite cubic through their
# Omega_r and Omega_r' reproduces their Omega_r'' to within this times their |Omega_r'|
# (in slope units, over the step): a move across an exceptional point's kink lands on the
# other real eigenvalue beyond it, whose curvature the cubic misses by far more.
RESOLVED = 0.5


class NewtonFailed(Exception):
    """Newton (or the ghost's secant) gave up; the message says why (goes into notes)."""


def newton_max(branch: Branch, p: Point, lo: float, hi: float) -> Point:
    """Newton on dOmega_r/dK = 0 from p, inside (lo, hi)."""
    for _ in range(MAXIT):
        d2 = p.d2.real
        if not d2 < 0:
            raise NewtonFailed(f"Omega_r'' = {d2:.3g} >= 0 at K = {p.K:.6g}: not near a maximum")
        dK = -p.d1.real / d2
        if abs(dK) < KTOL and lo < p.K < hi:
            return p        # within this step of the maximum (quadratic convergence)
        K = p.K + dK
        if not lo < K < hi:
            raise NewtonFailed(f"Newton step to K = {K:.6g} leaves the bracket ({lo:.4g}, {hi:.4g})")
        p = branch.move(p, K)
    raise NewtonFailed(f"Newton did not converge in {MAXIT} steps (last K = {p.K:.6g})")


def bracketed_max(branch: Branch, a: Point, b: Point) -> Point:
    """The maximum between a and b (Omega_r' > 0 at a, <= 0 at b): Newton on
    Omega_r' = 0, a bisection step wherever Newton would leave the bracket or
    Omega_r'' >= 0 (safeguarded Newton). The bracket always shrinks, but it holds a
    maximum only if a and b lie on one branch: where two eigenvalues nearly cross
    inside it, the moves from one end follow the other branch and the bracket closes on
    an end that is no stationary point. So the point returned must be a maximum
    (Omega_r'' < 0, Newton's next step below MAX_CHECK), else NewtonFailed. Where a move
    fails, the branch ends between the last point and that K (at an exceptional point,
    where a complex pair splits into two real eigenvalues and Omega_r has a kink): the
    failed K bounds the bracket on that side, and the bisection closes in on a maximum
    just beside the kink."""
    lo, hi = a.K, b.K
    p = a if a.K > 0 and a.d2.real < 0 else b
    for _ in range(4 * MAXIT):
        d2 = p.d2.real
        K = p.K - p.d1.real / d2 if d2 < 0 else None
        if K is None or not lo < K < hi:
            K = 0.5 * (lo + hi)
        step = abs(K - p.K)
        try:
            p = branch.move(p, K)
        except BranchError:
            lo, hi = (K, hi) if K < p.K else (lo, K)
            if hi - lo < KTOL:
                break
            continue
        if p.d1.real > 0:
            lo = K
        else:
            hi = K
        if step < KTOL or hi - lo < KTOL:
            d2 = p.d2.real
            if d2 < 0 and abs(p.d1.real / d2) < MAX_CHECK:
                return p
            break
    else:
        raise NewtonFailed(f"no maximum located between K = {a.K:.6g} and {b.K:.6g}")
    raise NewtonFailed(f"the bracket ({a.K:.6g}, {b.K:.6g}) closed at K = {p.K:.6g}, no maximum "
                       f"(Omega_r' = {p.d1.real:.3g}, Omega_r'' = {p.d2.real:.3g}): its ends lie "
                       "on different branches")


def ghost(branch: Branch, p: Point, lo: float, hi: float) -> Point:
    """The local maximum of dOmega_r/dK near p (Omega_r'' = 0, Omega_r''' < 0) by secant
    steps on the exact Omega_r''."""
    K1 = min(max(p.K + GHOST_H, lo + GHOST_H), hi - GHOST_H)
    p0, p1 = p, branch.move(p, K1)
    for _ in range(MAXIT):
        f0, f1 = p0.d2.real, p1.d2.real
        if f1 == f0:
            raise NewtonFailed("Omega_r'' is flat: no ghost located")
        slope = (f1 - f0) / (p1.K - p0.K)
        K = p1.K - f1 / slope
        if not lo < K < hi:
            raise NewtonFailed(f"the ghost's secant step to K = {K:.4g} leaves ({lo:.4g}, {hi:.4g})")
        p0, p1 = p1, branch.move(p1, K)
        if abs(p1.K - p0.K) < GHOST_KTOL:
            if slope >= 0:
                raise NewtonFailed("the zero of Omega_r'' is a minimum of Omega_r'")
            return p1
    raise NewtonFailed("the ghost's secant did not converge")


def bracketed_ghost(branch: Branch, a: Point, b: Point) -> Point:
    """The ghost between two samples of a sweep (Omega_r'' > 0 at a, <= 0 at b) by
    false position (Illinois) on the exact Omega_r'': the zero stays bracketed, where
    `ghost`'s secant from one end extrapolates out of the interval where Omega_r'' bends
    (a ghost missed is a maximum's birth missed). Each step moves
    from the nearer end. A ghost below an end's Omega_r' means the ends lie on
    different branches: NewtonFailed."""
    lo, hi, flo, fhi, side, K_old = a, b, a.d2.real, b.d2.real, 0, None
    for _ in range(4 * MAXIT):
        K = (lo.K * fhi - hi.K * flo) / (fhi - flo)
        p = branch.move(lo if K - lo.K < hi.K - K else hi, K)
        if p.d2.real > 0:
            lo, flo = p, p.d2.real
            fhi = fhi / 2 if side > 0 else fhi     # Illinois: the stale end's weight halves
            side = 1
        else:
            hi, fhi = p, p.d2.real
            flo = flo / 2 if side < 0 else flo
            side = -1
        if (K_old is not None and abs(K - K_old) < GHOST_KTOL) or hi.K - lo.K < GHOST_KTOL:
            if p.d1.real < max(a.d1.real, b.d1.real):
                raise NewtonFailed(f"the ghost between K = {a.K:.4g} and {b.K:.4g} lies "
                                   "below an end's Omega_r': the ends are on different branches")
            return p
        K_old = K
    raise NewtonFailed(f"no ghost located between K = {a.K:.4g} and {b.K:.4g}")


def maxima_between(branch: Branch, pts: list[Point], slope0: float | None = None):
    """What samples of one branch (ascending K) show of Omega_r's maxima: ("S", brackets
    [(Point, Point)]) where Omega_r' turns from + to - between two samples, or else where a
    ghost between two samples (located where Omega_r'' turns from + to -) lies above zero: a
    minimum and a maximum inside one step, which the samples' signs miss, bracketed from the
    ghost to the next sample with Omega_r' < 0. Otherwise ("ghost", a ghost below zero: of
    the steps whose samples' Omega_r' is largest, the first where one is located) or
    ("none", None). `slope0`: the sign taken for Omega_r' at the first sample when
    that is K = 0 (where it vanishes; no ghost is sought in the first step then)."""
    slope = [x.d1.real for x in pts]
    if slope0 is not None:
        slope[0] = slope0
    brackets = [(a, b) for a, b, sa, sb in zip(pts, pts[1:], slope, slope[1:]) if sa > 0 >= sb]
    if brackets:
        return ("S", brackets)
    first = 0 if slope0 is None else 1
    ghosts = [i for i in range(first, len(pts) - 1) if pts[i].d2.real > 0 >= pts[i + 1].d2.real]
    found, below = [], None
    for i in sorted(ghosts, key=lambda j: -max(pts[j].d1.real, pts[j + 1].d1.real)):
        try:
            g = bracketed_ghost(branch, pts[i], pts[i + 1])
        except (BranchError, NewtonFailed):
            continue
        if g.d1.real < 0:
            below = below or g
            continue
        right = next((x for x in pts[i + 1:] if x.d1.real < 0), None)
        if right is not None:
            found.append((g, right))
    if found:
        return ("S", found)
    return ("ghost", below) if below is not None else ("none", None)


def largest_maximum(branch: Branch, brackets, delta: float, strict: bool) -> Point | None:
    """The largest of the maxima located in `brackets` (`bracketed_max`) at K > delta, or
    None. `strict` (the caller has a fallback): a bracket that fails, or a maximum at
    K <= delta (merging into K = 0), gives None; else those are passed over."""
    best = None
    for a, b in brackets:
        try:
            p = bracketed_max(branch, a, b)
        except (BranchError, NewtonFailed):
            if strict:
                return None
            continue
        if p.K <= delta:
            if strict:
                return None
            continue
        if best is None or p.omega.real > best.omega.real:
            best = p
    return best


def same_eigenvalue(a: complex, b: complex) -> bool:
    """The leading eigenvalue of a full solve is the followed one: the same real part, and
    the same |imaginary part| (a travelling pair's members share the real part; an
    imaginary part below the error estimate is reported as 0, see fem_granular.eigen.spectrum)."""
    tol = 1e-8 * max(1.0, abs(a))
    return abs(a.real - b.real) < tol and abs(abs(a.imag) - abs(b.imag)) < max(tol, 1e-3 * abs(b))


def unresolved(p: Point, q: Point) -> bool:
    """Whether the move between p and q (Points of one followed branch) is not resolved."""
    a, b = (p, q) if p.K < q.K else (q, p)
    h = b.K - a.K
    sa, sb = a.d1.real, b.d1.real
    mean = (b.omega.real - a.omega.real) / h
    ca = (6 * mean - 4 * sa - 2 * sb) / h       # the cubic's Omega_r'' at a and at b
    cb = (-6 * mean + 2 * sa + 4 * sb) / h
    miss = max(abs(a.d2.real - ca), abs(b.d2.real - cb)) * h
    return miss > RESOLVED * (abs(sa) + abs(sb) + 1e-3)


def hidden_turn(a: Point, b: Point) -> bool:
    """Whether Omega_r' turns twice inside the step a -> b (a.K < b.K) unseen by the samples:
    with Omega_r'' of one sign at both ends and none between, Omega_r' is monotone there and
    the mean slope lies between the ends' slopes; a mean slope outside them (beyond the
    eigenvalues' round-off) needs Omega_r'' to change sign twice inside: a dip and a ghost,
    between which a shallow minimum and maximum can hide."""
    if a.d2.real * b.d2.real <= 0:
        return False            # one sign change: a ghost the samples bracket
    h = b.K - a.K
    mean = (b.omega.real - a.omega.real) / h
    slack = 1e-10 * max(1.0, abs(a.omega)) / h
    lo, hi = sorted((a.d1.real, b.d1.real))
    return not lo - slack <= mean <= hi + slack
