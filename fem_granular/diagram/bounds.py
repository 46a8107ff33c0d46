"""The existence boundaries of the chiefs on one grid line of fem_granular.diagram.curves
(`Line`): where a boolean of the Chiefs (TESTS: the dominant set, S chief or L chief present,
only set S) changes between the line's ends.

Booleans are located by bisection (`joint_bisect`, several at once). Where the L chief
appears or vanishes, the newton search has a smooth function instead: the L test's margin
Omega_r(delta) - Omega_r(0) (NewtonChiefs.L_margin_at), negative exactly where the L chief
exists, whose zero brentq finds in a few evaluations (`L_boundary`).
"""

from __future__ import annotations

from scipy.optimize import brentq

from fem_granular.chiefs import Chiefs
from fem_granular.core import SolverError


def only_S(c: Chiefs) -> bool:
    return c.L is None and c.S is not None


# The boolean each bisected curve changes across (on Chiefs).
TESTS = {"divide": lambda c: c.dominant.set if c.dominant is not None else None,
         "S_boundary": lambda c: c.S is not None,
         "only_S": only_S,
         "L_exists": lambda c: c.L is not None}


def joint_bisect(line, lo: float, hi: float, names, xtol: float, how: str) -> dict:
    """Bisection of several booleans (TESTS) at once, each changing once between lo and hi
    ({name: (midpoint, final bracket)}):
    the widest bracket is halved, and every bracket holding the midpoint is narrowed by it,
    so curves through one point (e.g. where the S chief is born from K_x = 0: divide,
    S_boundary and only_S together) share their evaluations."""
    at_lo = line.at(lo)
    start = {n: TESTS[n](at_lo) for n in names}
    br = {n: [lo, hi] for n in names}
    while True:
        n = max(br, key=lambda m: abs(br[m][1] - br[m][0]))
        if abs(br[n][1] - br[n][0]) <= xtol:
            break
        mid = 0.5 * (br[n][0] + br[n][1])
        c = line.at(mid, how)
        for m, (a, b) in br.items():
            if min(a, b) < mid < max(a, b):
                br[m] = [mid, b] if TESTS[m](c) == start[m] else [a, mid]
    return {n: (0.5 * (a + b), (a, b)) for n, (a, b) in br.items()}


def side(line, a: float, b: float) -> Chiefs:
    """Of a final bracket's two (evaluated) ends, the one where set S exists, if any: the
    K_S reported at a bisected point."""
    ca, cb = line.at(a), line.at(b)
    return ca if ca.S is not None or cb.S is None else cb


def L_boundary(line, lo: float, hi: float, xtol: float) -> tuple[float, str]:
    """(x, method) where the L chief appears or vanishes between lo and hi (it exists at one
    end only): brentq on the L test's margin with the newton search ("brentq"), the margin's
    signs at both ends checked against the ends' L chiefs; bisection on L_exists where there
    is no newton search or the signs disagree ("bisection")."""
    nw = getattr(line.search, "newton", None)
    if nw is not None:
        # kept on the line: an edge can need this boundary twice (the only-S edge and the
        # other curves through the same point)
        margin = nw.margin_along(line.point, line.material, line.memo.setdefault("margin", {}))
        try:
            fa, fb = margin(lo), margin(hi)
            if (fa < 0) == (line.at(lo).L is not None) and (fb < 0) == (line.at(hi).L is not None) \
                    and (fa < 0) != (fb < 0):
                return brentq(margin, lo, hi, xtol=xtol), "brentq"
        except SolverError:
            pass
    x, _ = joint_bisect(line, lo, hi, ["L_exists"], xtol, "L")["L_exists"]
    return x, "bisection"
