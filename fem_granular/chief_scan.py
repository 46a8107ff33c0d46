"""The scan fallback of the Newton chief search (fem_granular.chief_newton): where there is no
neighbour to follow, a chief appears or vanishes, or Newton fails, the K grid of the scan
method (chiefs.ChiefSearch._scan_grid) brackets the maxima, each is then located by Newton
from its grid point (Brent where Newton fails), and the ghost of a scan without S chief is
located for the next point's continuation."""

from __future__ import annotations

import numpy as np

from .branch import BranchError
from .chief_newton import NewtonFailed


def scan(nw, L_chief, K_hint, notes):
    """The scan's brackets (`maximum_brackets` on the K_step grid), each maximum located
    by Newton from its grid point (Brent where Newton fails); (S chief, track)."""
    from .chiefs import Chief, brent_max, maximum_brackets

    search = nw.search
    cfg = search.search
    search.scans += 1
    re, lead = search._fine_function()
    grid, values = search._scan_grid(re, notes)
    best = None
    for a, b in maximum_brackets(grid, values, L_chief, cfg.delta, K_hint, cfg.K_step):
        inside = [(v, K) for K, v in zip(grid, values) if a < K < b]
        K0 = max(inside)[1] if inside else 0.5 * (a + b)
        try:
            e, q = nw.fine(K0)
            p = nw.newton_max(nw.branch.correct(K0, q, e.omega), a, b)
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
        g = ghost_start(nw, grid, values)
        return None, ("ghost", g) if g is not None else ("none", None)
    e, q = nw.resolved(best[0])
    try:
        p = nw.branch.correct(best[0], q, e.omega)
    except BranchError:
        return Chief.of("S", best[0], e), None
    return Chief.of("S", best[0], e), ("max", p)


def ghost_start(nw, grid, values):
    """The ghost of a scan without S chief: where the grid slope of Omega_r has its
    largest interior local maximum, refined by `NewtonChiefs.ghost`; None if none."""
    slopes = np.diff(values) / np.diff(grid)
    peaks = [i for i in range(1, len(slopes) - 1)
             if slopes[i] > slopes[i - 1] and slopes[i] >= slopes[i + 1]]
    if not peaks:
        return None
    i = max(peaks, key=lambda j: slopes[j])
    K = 0.5 * (grid[i] + grid[i + 1])
    cfg = nw.search.search
    try:
        e, q = nw.fine(K)
        p = nw.branch.correct(K, q, e.omega)
        g = nw.ghost(p, max(cfg.delta, grid[i - 1]), grid[min(i + 2, len(grid) - 1)])
    except (BranchError, NewtonFailed):
        return None
    return g if g.d1.real < 0 else None
