"""The curves of figure 8, located by root finding between grid neighbours of the diagram.

The grid (fem_granular.diagram.sweep) says between which neighbours a curve passes; each is then
located on the grid line joining them (a Q_t line at fixed M_t, or an M_t line at fixed Q_t),
with the package's one chief finder (ChiefSearch.at, fem_granular.chiefs.definitions):

- `L_zero`: Omega_r of the L chief = 0, where the L chief exists at both ends and changes
  sign (brentq on Omega_r(L)).
- `S_zero`: the same for the S chief (brentq; every evaluation continued from the nearest
  point known on the line, its K_S the hint, as the sweep continues along a row).
- `divide`: the dominant set changes (L <-> S). Where both chiefs exist along the bracket,
  brentq on Omega_r(L) - Omega_r(S) ("brentq"); where one is born or vanishes at the
  switch (a merge), bisection on which set dominates ("bisection").
- `S_boundary`: where the S chief begins to exist (bisection on its existence).
- `only_S`: the edge of the zone where only set S exists (L absent, S present; bisection).

Tolerances: XTOL (1e-4) in Q_t along Q_t lines, XTOL_MT (1e-5) in M_t along M_t lines (the
curves rise by at most ~50 in Q_t per unit M_t over the paper's range, so 1e-5 in M_t is a
few 1e-4 in Q_t). A point's record keeps its bracket, method, residual (|Omega_r| at a zero,
|Omega_L - Omega_S| at a crossing) and K_S; `short_wave` flags an S chief beyond the
largest K_x the paper names (PAPER_K_MAX); curve "S_short" (in "curve_paths" and
"curve_points" only) is where the S chief's K_x crosses PAPER_K_MAX (brentq on K_S - 4).

Each cell of the grid joins the points on its edges into segments and the segments into
paths for drawing (fem_granular.diagram.paths). Every edge's result is cached like the grid
points (fem_granular.diagram.cache; kind "curve-edge"), and the edges are shared out over the ranks
of `comm` in contiguous blocks balanced by estimated cost (distribute.balanced_blocks).
"""

from __future__ import annotations

import dataclasses
import math
import time

from scipy.optimize import brentq

from fem_granular.chiefs import Chiefs
from fem_granular.diagram.bounds import TESTS, L_boundary, joint_bisect, only_S, side
from fem_granular.diagram.paths import EXTRA, Curves
from fem_granular.diagram.provenance import CURVE_VERSION
from fem_granular.core import SolverError
from fem_granular.diagram.sweep import CURVE_NAMES

CURVES = CURVE_NAMES
XTOL = 1e-4             # in Q_t along Q_t lines
XTOL_MT = 1e-5          # in M_t along M_t lines
PAPER_K_MAX = 4.0       # the largest K_x the paper names (figs 16-17, K_x = 4.0)
# Relative cost of one edge (full chief searches per evaluation x evaluations), for balance.
COST = {"L_zero": 1.0, "S_zero": 4.0, "divide": 6.0, "S_boundary": 12.0, "only_S": 3.0}


class _Vanished(Exception):
    """The chief a root finder follows does not exist at an evaluation point."""


# ---- what the grid shows between two neighbours -----------------------------------------------
def events(a: Chiefs, b: Chiefs) -> list[str]:
    """The curves that pass between neighbours a and b, as the grid shows them."""
    out = []
    if a.L and b.L and (a.L.re > 0) != (b.L.re > 0):
        out.append("L_zero")
    if a.S and b.S and (a.S.re > 0) != (b.S.re > 0):
        out.append("S_zero")
    if a.dominant and b.dominant and a.dominant.set != b.dominant.set:
        out.append("divide")
    if (a.S is None) != (b.S is None):
        out.append("S_boundary")
    if only_S(a) != only_S(b):
        out.append("only_S")
    return out


def grid_edges(diagram):
    """Every pair of grid neighbours: (key, (i, j), (i2, j2)); key ("Q", i, j) joins (i, j)
    and (i, j+1) along Q_t, ("M", i, j) joins (i, j) and (i+1, j) along M_t."""
    n, m = len(diagram.Mt), len(diagram.Qt)
    for i in range(n):
        for j in range(m):
            if j + 1 < m:
                yield ("Q", i, j), (i, j), (i, j + 1)
            if i + 1 < n:
                yield ("M", i, j), (i, j), (i + 1, j)


# ---- one grid line ----------------------------------------------------------------------------
class Line:
    """Chiefs along one grid line between two grid points: Q_t varies at fixed M_t
    (along="Qt") or M_t at fixed Q_t (along="Mt"), memoised per coordinate. Every evaluation
    is ChiefSearch.at continued from the nearest point already known on the line (its K_S
    as the hint, its Chiefs as the neighbour): the way the sweep computes its grid, so the
    S chief is the one the grid's ends hold. how="L" asks for the L chief alone."""

    def __init__(self, search, along, fixed, material, ends):
        self.search, self.along, self.fixed, self.material = search, along, float(fixed), material
        self.memo = {"full": dict(ends), "L": {}}

    def point(self, x):
        return (self.fixed, x) if self.along == "Qt" else (x, self.fixed)

    def at(self, x: float, how: str = "full") -> Chiefs:
        x = float(x)
        if x in self.memo["full"]:
            return self.memo["full"][x]
        if how == "L" and x in self.memo["L"]:
            return self.memo["L"][x]
        Mt, Qt = self.point(x)
        if how == "L":
            c = self.search.at(Mt, Qt, self.material, search_S=False)
        else:
            # The nearest known point; of equally near ones (a bisection's midpoint) the one
            # evaluated last, whose continuation (Newton's track) the chief finder still holds.
            known = list(self.memo["full"].items())
            d = min(abs(q - x) for q, _ in known)
            near = [c for q, c in known if abs(q - x) <= d * (1 + 1e-9)][-1]
            c = self.search.at(Mt, Qt, self.material, K_hint=near.S.K if near.S else None,
                               local=True, neighbour=near)
        self.memo[how][x] = c
        return c

    # scalar functions for the root finders
    def omega(self, which):
        def f(x):
            c = self.at(x, "L" if which == "L" else "full")
            chief = c.L if which == "L" else c.S
            if chief is None:
                raise _Vanished
            return chief.re
        return f

    def gap(self, x):
        c = self.at(x)
        if c.L is None or c.S is None:
            raise _Vanished
        return c.L.re - c.S.re


@dataclasses.dataclass
class CurvePoint:
    curve: str
    Mt: float
    Qt: float
    edge: tuple            # the grid edge key (see grid_edges)
    along: str             # "Qt" or "Mt": the line it was located on
    bracket: tuple         # (lo, hi) in the `along` coordinate: the grid neighbours
    method: str            # "brentq" or "bisection"
    residual: float | None
    K_S: float | None
    short_wave: bool

    def as_dict(self) -> dict:
        return {"Mt": self.Mt, "Qt": self.Qt, "edge": list(self.edge), "along": self.along,
                "bracket": list(self.bracket), "method": self.method,
                "residual": self.residual, "K_S": self.K_S, "short_wave": self.short_wave}

    @classmethod
    def from_dict(cls, curve, d) -> "CurvePoint":
        return cls(curve=curve, Mt=float(d["Mt"]), Qt=float(d["Qt"]), edge=tuple(d["edge"]),
                   along=d["along"], bracket=tuple(d["bracket"]), method=d["method"],
                   residual=d["residual"], K_S=d["K_S"], short_wave=bool(d["short_wave"]))


def locate_on(line: Line, curve: str, lo: float, hi: float, xtol: float):
    """A root-found point of `curve` ("L_zero", "S_zero", or "divide" where both chiefs exist
    at both ends) between the line's coordinates lo and hi: (x, method, residual, Chiefs),
    or None when the root function meets a missing chief (the caller bisects instead).
    Raises _Vanished when a zero's chief vanishes inside the bracket."""
    a, b = line.at(lo), line.at(hi)
    if curve == "L_zero":
        x = brentq(line.omega("L"), lo, hi, xtol=xtol)
        c = line.at(x, "L")
        return x, "brentq", abs(c.L.re), c
    if curve == "S_zero":
        x = brentq(line.omega("S"), lo, hi, xtol=xtol)
        c = line.at(x)
        return x, "brentq", abs(c.S.re), c
    if curve == "divide" and all(c.L is not None and c.S is not None for c in (a, b)):
        try:
            x = brentq(line.gap, lo, hi, xtol=xtol)
        except _Vanished:
            return None
        c = line.at(x)
        if c.L is not None and c.S is not None:
            return x, "brentq", abs(c.L.re - c.S.re), c
    return None


def locate_edge(search, diagram, key, p, q, curves, notes, xtol=(XTOL, XTOL_MT)
                ) -> dict[str, CurvePoint]:
    """The points of `curves` on one grid edge (p, q: grid indices); xtol: (in Q_t along Q_t
    lines, in M_t along M_t lines)."""
    ca, cb = diagram.chiefs(*p), diagram.chiefs(*q)
    along = "Qt" if key[0] == "Q" else "Mt"
    if along == "Qt":
        lo, hi, fixed = float(diagram.Qt[p[1]]), float(diagram.Qt[q[1]]), float(diagram.Mt[p[0]])
    else:
        lo, hi, fixed = float(diagram.Mt[p[0]]), float(diagram.Mt[q[0]]), float(diagram.Qt[p[1]])
    line = Line(search, along, fixed, diagram.material, {lo: ca, hi: cb})
    tol = xtol[0] if along == "Qt" else xtol[1]
    found, bisect = {}, []
    for curve in curves:
        try:
            if curve == "S_short":
                found[curve] = _locate_short(line, lo, hi, tol)
            elif curve in ("S_boundary", "only_S"):
                bisect.append(curve)
            else:
                r = locate_on(line, curve, lo, hi, tol)
                if r is None:
                    bisect.append(curve)
                else:
                    found[curve] = r
        except _Vanished:
            notes.append(f"{curve}: a chief vanishes inside the bracket {line.point(lo)} - "
                         f"{line.point(hi)}: no point located there")
        except SolverError as exc:
            notes.append(f"{curve} between {line.point(lo)} and {line.point(hi)}: {exc}")
    try:
        # With set S at both ends the only-S zone's edge is where the L chief appears: the
        # L chief alone decides it (no K scan).
        cheap = ["only_S"] if "only_S" in bisect and ca.S is not None and cb.S is not None else []
        if cheap:
            x, how = L_boundary(line, lo, hi, tol)
            found["only_S"] = (x, how, None, line.at(x, "L"))
        rest = [c for c in bisect if c not in cheap]
        if rest and ca.L_is_chief != cb.L_is_chief:
            # Where the S chief is born from K_x = 0 (the L chief's curvature changes sign),
            # the other curves pass there too: the L test alone finds the point, two full
            # evaluations, one tolerance either side, confirm which curves it is.
            x, how = L_boundary(line, lo, hi, tol)
            below, above = line.at(x - 0.5 * tol * math.copysign(1, hi - lo)), \
                line.at(x + 0.5 * tol * math.copysign(1, hi - lo))
            for c in list(rest):
                if TESTS[c](below) == TESTS[c](ca) and TESTS[c](above) == TESTS[c](cb):
                    found[c] = (x, how, None, above if above.S is not None else below)
                    rest.remove(c)
        if rest:
            for c, (x, ends) in joint_bisect(line, lo, hi, rest, tol, "full").items():
                found[c] = (x, "bisection", None, side(line, *ends))
    except SolverError as exc:
        notes.append(f"{bisect} between {line.point(lo)} and {line.point(hi)}: {exc}")
    out = {}
    for curve, (x, method, residual, c) in found.items():
        if curve == "only_S" and c.S is None:
            c = line.at(x + 0.5 * tol * math.copysign(1, hi - lo) * (1 if cb.S else -1))
        Mt, Qt = line.point(x)
        K_S = c.S.K if c.S is not None else None
        out[curve] = CurvePoint(curve=curve, Mt=float(Mt), Qt=float(Qt), edge=key, along=along,
                                bracket=(lo, hi), method=method, residual=residual, K_S=K_S,
                                short_wave=K_S is not None and K_S > PAPER_K_MAX)
    return out


# ---- the whole diagram ------------------------------------------------------------------------
def _short_event(a: Chiefs, b: Chiefs) -> bool:
    return bool(a.S and b.S and (a.S.K > PAPER_K_MAX) != (b.S.K > PAPER_K_MAX))


def _locate_short(line: Line, lo, hi, xtol):
    def f(x):
        c = line.at(x)
        if c.S is None:
            raise _Vanished
        return c.S.K - PAPER_K_MAX
    x = brentq(f, lo, hi, xtol=xtol)
    return x, "brentq", abs(f(x)), line.at(x)


def tasks(diagram) -> list[tuple]:
    """(key, p, q, curves) for every grid edge the grid shows a curve on, in grid order."""
    out = []
    for key, p, q in grid_edges(diagram):
        ca, cb = diagram.chiefs(*p), diagram.chiefs(*q)
        if ca is None or cb is None:
            continue
        names = events(ca, cb) + (["S_short"] if _short_event(ca, cb) else [])
        if names:
            out.append((key, p, q, names))
    return out


def _valid(rec, p_lo, p_hi) -> bool:
    """A cached edge result: point records that read back, each inside its bracket."""
    try:
        (m0, q0), (m1, q1) = sorted((p_lo, p_hi))
        pts = [CurvePoint.from_dict(c, r) for c, r in rec["found"].items()]
        return all(math.isfinite(p.Mt) and math.isfinite(p.Qt) and m0 <= p.Mt <= m1
                   and q0 <= p.Qt <= q1 for p in pts)
    except (KeyError, TypeError, ValueError, AttributeError):
        return False


def locate(diagram, cache_dir=None, comm=None, search=None, xtol_scale: float = 1.0,
           surface: str = "flat") -> Curves:
    """Every curve of figure 8 on `diagram`, collective over `comm` (default: serial; every
    rank returns all curves). Edge results are cached under cache_dir (kind "curve-edge").
    `search`: a ChiefSearch of the diagram's resolution and material (default: a new one);
    `xtol_scale` multiplies both tolerances (a coarser, cheaper location)."""
    from fem_granular.diagram.cache import Cache, NoCache, cache_inputs, surface_key
    from fem_granular.diagram.distribute import balanced_blocks
    from fem_granular.diagram.sweep import make_search

    t0 = time.perf_counter()
    size, rank = (comm.Get_size(), comm.Get_rank()) if comm is not None else (1, 0)
    todo = tasks(diagram)
    costs = [sum(COST.get(c, 4.0) for c in t[3]) for t in todo]
    block = balanced_blocks(costs, size)[rank] if todo else range(0)
    cache = Cache(cache_dir) if cache_dir is not None else NoCache()
    mine, notes = {}, []
    stats = {"edges": len(todo), "cached": 0, "located": 0, "eigen_solves": 0}
    chief_search = search
    error = None
    try:
        for n in block:
            key, p, q, names = todo[n]
            pa, pb = ((float(diagram.Mt[i]), float(diagram.Qt[j])) for i, j in (p, q))
            inputs = cache_inputs("curve-edge", diagram.material, diagram.resolution,
                                  diagram.search, Mt=[pa[0], pb[0]], Qt=[pa[1], pb[1]],
                                  xtol=[XTOL * xtol_scale, XTOL_MT * xtol_scale],
                                  **surface_key(surface))
            inputs.update(curves=list(names), curve_version=CURVE_VERSION)
            rec = cache.load(inputs)
            if rec is not None and _valid(rec, pa, pb):
                stats["cached"] += 1
                notes += rec.get("notes", [])
                mine[key] = rec["found"]
                continue
            if chief_search is None:
                chief_search = make_search(diagram.resolution, diagram.material, diagram.search,
                                           surface=surface)
            before, edge_notes = chief_search.solves, []
            found = locate_edge(chief_search, diagram, key, p, q, names, edge_notes,
                                (XTOL * xtol_scale, XTOL_MT * xtol_scale))
            stats["eigen_solves"] += chief_search.solves - before
            stats["located"] += 1
            rec = {"found": {c: pt.as_dict() for c, pt in found.items()}, "notes": edge_notes}
            cache.store(inputs, rec)
            notes += edge_notes
            mine[key] = rec["found"]
    except Exception as exc:  # noqa: BLE001 (carried to every rank below, then raised)
        if comm is None or size == 1:
            raise
        error = f"rank {rank}: {type(exc).__name__}: {exc}"
    if comm is not None and size > 1:
        # An error on one rank must not leave the others waiting: it travels with the results.
        parts = comm.allgather((mine, notes, stats, error))
        errors = [e for *_, e in parts if e]
        if errors:
            raise SolverError("locating the curves failed: " + "; ".join(errors))
        mine, notes = {}, []
        for m, nt, _, _ in parts:
            mine.update(m)
            notes += nt
        stats = {k: sum(st[k] for _, _, st, _ in parts) for k in stats}
        stats["edges"] = len(todo)      # every rank counted all of them
    points = {c: {} for c in CURVES + EXTRA}
    for key, found in mine.items():
        for c, d in found.items():
            points[c][tuple(key)] = CurvePoint.from_dict(c, d)
    stats["runtime_s"] = time.perf_counter() - t0
    stats["ranks"] = size
    settings = {"xtol_Qt": XTOL * xtol_scale, "xtol_Mt": XTOL_MT * xtol_scale,
                "paper_K_max": PAPER_K_MAX}
    return Curves(points=points, n_Mt=len(diagram.Mt), n_Qt=len(diagram.Qt), notes=notes,
                  stats=stats, settings=settings)
