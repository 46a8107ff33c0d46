"""The scan fallback of the Newton chief search (fem_granular.chiefs.newton): where there is no
neighbour to follow, a chief appears or vanishes, or Newton fails, the K grid of the scan
method (chiefs.ChiefSearch.scan_grid) brackets the maxima, each is then located by Newton
from its grid point (Brent where Newton fails), and the ghost of a scan without S chief is
located for the next point's continuation."""

from __future__ import annotations

import numpy as np

from fem_granular.chiefs.definitions import Chief, brent_max, maximum_brackets
from fem_granular.eigen import BranchError
from fem_granular.chiefs.extrema import (NewtonFailed, largest_maximum, maxima_between, newton_max,
                      same_eigenvalue, unresolved)


def scan(nw, L_chief, K_hint, notes):
    """The scan's brackets (`maximum_brackets` on the K_step grid), each maximum located
    by Newton from its grid point (Brent where Newton fails); (S chief, track)."""
    search = nw.search
    cfg = search.search
    search.scans += 1
    re, lead = search.fine_function()
    grid, values = search.scan_grid(re, notes)
    best = None
    for a, b in maximum_brackets(grid, values, L_chief, cfg.delta, K_hint, cfg.K_step):
        inside = [(v, K) for K, v in zip(grid, values) if a < K < b]
        K0 = max(inside)[1] if inside else 0.5 * (a + b)
        try:
            e, q = nw.fine(K0)
            p = newton_max(nw.branch, nw.branch.correct(K0, q, e.omega), a, b)
            K, value = p.K, p.omega.real
            if value < max(re(a), re(b)):
                continue
        except (NewtonFailed, BranchError):
            K = brent_max(re, a, b, cfg.xtol)
            if K is None:
                continue
            value = re(K)
        if best is None or value > best[1]:
            best = (K, value)
    if best is None:
        track = ghost_start(nw, grid, values)
        if track[0] != "S":
            return None, track
        # maxima the grid's values straddle (inside one step, with the minimum before them)
        p = largest_maximum(nw.branch, track[1], cfg.delta, strict=False)
        if p is None:
            return None, ("none", None)
        e, _ = nw.resolved(p.K)
        if not same_eigenvalue(e.omega, p.omega):
            return None, ("none", None)
        notes.append(f"S chief at K = {p.K:.6g} between the scan's grid points (its branch followed)")
        return Chief.of("S", p.K, e), ("max", p)
    e, q = nw.resolved(best[0])
    try:
        p = nw.branch.correct(best[0], q, e.omega)
    except BranchError:
        return Chief.of("S", best[0], e), None
    return Chief.of("S", best[0], e), ("max", p)


def ghost_start(nw, grid, values):
    """The track of a scan without S chief, from the branch near each interior local
    maximum of the grid slope of Omega_r (largest first): followed to the grid points up to
    one step either side of that grid interval, its exact Omega_r' and Omega_r'' there show
    a maximum the grid's values straddle, inside one or two steps: where Omega_r' turns
    from + to - between two of these points (e.g. a maximum just right of an exceptional
    point, where the leading eigenvalue's Omega_r has a kink), or where a ghost (a zero of
    Omega_r'' between two of them) lies above zero (`extrema.maxima_between`). Then ("S",
    the maxima's brackets); else ("ghost", the first ghost below zero found), or ("none",
    None). Points the branch cannot be followed to are left out. Where a branch ends (or
    bends too sharply for its moves, `unresolved`) the track is ("none", None): a maximum
    next to a kink can appear without any ghost rising through zero, so the next point
    must not trust a ghost."""
    slopes = np.diff(values) / np.diff(grid)
    peaks = [i for i in range(1, len(slopes) - 1)
             if slopes[i] > slopes[i - 1] and slopes[i] >= slopes[i + 1]]
    cfg = nw.search.search
    below, kink = None, False
    for i in sorted(peaks, key=lambda j: -slopes[j]):
        K = 0.5 * (grid[i] + grid[i + 1])
        try:
            e, q = nw.fine(K)
            p = nw.branch.correct(K, q, e.omega)
        except BranchError:
            continue
        left, ended_left = _followed(nw, p, [grid[i], grid[i - 1]], cfg.delta)
        right, ended_right = _followed(nw, p, grid[i + 1:i + 3], cfg.delta)
        track = maxima_between(nw.branch, left[::-1] + [p] + right)
        if track[0] == "S":
            return track
        below, kink = below or track[1], kink or ended_left or ended_right
    return ("ghost", below) if below is not None and not kink else ("none", None)


REFINEMENTS = 8         # halvings of a move that is not resolved, before it is taken as it is


def _followed(nw, p, Ks, delta, bisections=6):
    """(points, whether the branch ended or bent): p's branch followed to Ks in turn (above
    delta), as far as it can be followed. A move that is not resolved (`unresolved`) is
    halved, from the last point reached, and the points reached are kept: a branch that
    ends at an exceptional point's kink is so followed up to the kink instead of onto the
    other eigenvalue beyond it. Where a move fails (the branch ends) the end is bisected,
    `bisections` times, between the last point reached and the K that failed, and the
    points reached are kept: they come close to the end of the branch, where a maximum
    next to the kink lies."""
    out, bent = [], False
    for K in Ks:
        if K <= delta:
            break
        target, refinements = K, REFINEMENTS
        try:
            while True:
                q = nw.branch.move(p, target)
                if refinements and unresolved(p, q):
                    target, refinements, bent = 0.5 * (p.K + target), refinements - 1, True
                    continue
                p = q
                out.append(p)
                if target == K:
                    break
                target = K
            continue
        except BranchError:
            pass
        failed = target
        for _ in range(bisections):
            try:
                p = nw.branch.move(p, 0.5 * (p.K + failed))
                out.append(p)
            except BranchError:
                failed = 0.5 * (p.K + failed)
        return out, True
    return out, bent
