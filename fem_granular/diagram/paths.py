"""Paths through the curve points of fig 8 (fem_granular.diagram.curves): marching squares
with root-found positions on the grid edges instead of interpolated ones, then the
segments chained into polylines; `Curves`, the located points and their JSON. Grid edges
are keyed ("Q", i, j) (joining grid points (i, j) and (i, j+1)) and ("M", i, j) (joining
(i, j) and (i+1, j))."""

from __future__ import annotations

import dataclasses
import math

from fem_granular.diagram.sweep import CURVE_NAMES as CURVES

# Where the S chief's K_x crosses diagram_curves.PAPER_K_MAX (the short-wave region's edge).
EXTRA = ("S_short",)


def cell_segments(points: dict, n_Mt: int, n_Qt: int) -> list[tuple]:
    """Marching squares on located points: in every grid cell, the points of one curve on
    its edges joined in pairs (two: one segment; four, a saddle: the pairing of shorter total
    length; one or three: the curve ends in this cell, the odd one stays unjoined). `points`
    maps edge keys to CurvePoints; returns pairs of edge keys."""
    segs = []
    for i in range(n_Mt - 1):
        for j in range(n_Qt - 1):
            keys = [k for k in (("Q", i, j), ("M", i, j + 1), ("Q", i + 1, j), ("M", i, j))
                    if k in points]
            if len(keys) < 2:
                continue
            if len(keys) == 2:
                segs.append(tuple(keys))
                continue
            best = None
            for pairs in (((0, 1), (2, 3)), ((0, 3), (1, 2)), ((0, 2), (1, 3))):
                pairs = [pr for pr in pairs if max(pr) < len(keys)]
                length = sum(_distance(points[keys[a]], points[keys[b]]) for a, b in pairs)
                if best is None or length < best[0]:
                    best = (length, pairs)
            segs += [(keys[a], keys[b]) for a, b in best[1]]
    return segs


def _distance(p, q) -> float:
    # Scaled to the diagram's aspect (M_t ~ 3.5 wide, Q_t ~ 130 high).
    return math.hypot(p.Mt - q.Mt, (p.Qt - q.Qt) / 40.0)


def chain(points: dict, segs) -> list[list]:
    """Paths (lists of edge keys) through the segments; every edge has at most two."""
    nbr = {k: [] for k in points}
    for a, b in segs:
        nbr[a].append(b)
        nbr[b].append(a)
    seen, paths = set(), []
    ends = [k for k in sorted(nbr) if len(nbr[k]) != 2] + sorted(nbr)
    for start in ends:
        if start in seen:
            continue
        path, k = [start], start
        seen.add(start)
        while True:
            nxt = [n for n in nbr[k] if n not in seen]
            if not nxt:
                break
            k = nxt[0]
            seen.add(k)
            path.append(k)
        paths.append(path)
    return paths


@dataclasses.dataclass
class Curves:
    points: dict            # curve -> {edge key: CurvePoint}
    n_Mt: int
    n_Qt: int
    notes: list
    stats: dict
    settings: dict          # tolerances, PAPER_K_MAX

    def paths(self, curve) -> list[list]:
        """The curve's points (diagram_curves.CurvePoint) as ordered paths."""
        pts = self.points[curve]
        return [[pts[k] for k in path]
                for path in chain(pts, cell_segments(pts, self.n_Mt, self.n_Qt))]

    def as_dict(self) -> dict:
        """The diagram.json keys: "curves" (per curve the [M_t, Q_t] points in path order,
        [] where absent), "curve_paths" (the same as separate paths, for drawing),
        "curve_points" (every point's record), "curve_settings", "curve_notes",
        "curve_stats"."""
        paths = {c: self.paths(c) for c in CURVES + EXTRA}
        return {"curves": {c: [[p.Mt, p.Qt] for path in paths[c] for p in path] for c in CURVES},
                "curve_paths": {c: [[[p.Mt, p.Qt] for p in path] for path in paths[c]]
                                for c in CURVES + EXTRA},
                "curve_points": {c: [self.points[c][k].as_dict() for k in sorted(self.points[c])]
                                 for c in CURVES + EXTRA},
                "curve_settings": dict(self.settings),
                "curve_notes": list(self.notes), "curve_stats": dict(self.stats)}
