"""The diagram's pure computation: one grid point, one row's root finding, and the Diagram
that holds the results (no MPI, no cache, no files; fem_granular.diagram.distribute runs these
over the ranks, fem_granular.diagram.cache stores them, fem_granular.diagram.figure writes them).

At every grid point: the base state, the leading eigenvalue at K_x = 0 (the L chief where
K_x = 0 is a local maximum) and the S chief (largest local maximum at K_x > 0), each with its
error estimate (neutral.ChiefSearch). Optionally, per M_t row, the crossings of zero and the
L/S mode changes located by root finding along Q_t (neutral.QtLine), bracketed by the row's
grid values so they cost only the root finder's own evaluations.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from fem_granular.core import SolverError
from fem_granular.core import parse_grid
from fem_granular.chiefs import ChiefSearch, Chiefs, KSearch, QtLine, search_for
from fem_granular.core import Material, Resolution
from fem_granular.diagram.provenance import ACCURACY, code_version

# The keys of diagram.json's "curves" (fem_granular.diagram.curves locates them).
CURVE_NAMES = ("L_zero", "S_zero", "divide", "S_boundary", "only_S")



def make_search(resolution: Resolution, material: Material, search: KSearch = KSearch(),
                surface: str = "flat"):
    from fem_granular.eigen import Spectrum

    search = search_for(search, surface)
    spectrum = Spectrum(resolution, material, atol=ACCURACY, rtol=0.0, surface=surface)
    return ChiefSearch(spectrum, search)


def grid(text: str, name: str) -> np.ndarray:
    """Operating-point grid from text (positive values; see fem_granular.core.grids)."""
    return parse_grid(text, name, positive=True)


def row_order(i: int, n_cols: int) -> list[int]:
    """Row i runs along Q_t ascending for even i, descending for odd i (serpentine)."""
    cols = list(range(n_cols))
    return cols if i % 2 == 0 else cols[::-1]


def compute_point(chief_search: ChiefSearch, Mt, Qt, material, hint, previous=None) -> dict:
    """The record of one point: Chiefs.as_dict with status "ok", or status "failed" with
    the error; runtime_s either way. `hint`: a K_S to start from (the scan's hint bracket);
    `previous`: the neighbouring point's record, whose chiefs the newton search follows
    (fem_granular.chiefs.newton; it then takes the place of the hint)."""
    t0 = time.perf_counter()
    neighbour = None
    if isinstance(previous, dict) and previous.get("status") == "ok":
        neighbour = Chiefs.from_dict(previous)
    try:
        chiefs = chief_search.at(Mt, Qt, material, K_hint=hint, neighbour=neighbour)
    except SolverError as exc:
        return {"Mt": Mt, "Qt": Qt, "status": "failed", "error": str(exc),
                "runtime_s": time.perf_counter() - t0}
    return {**chiefs.as_dict(), "status": "ok", "runtime_s": time.perf_counter() - t0}


def row_roots(chief_search: ChiefSearch, Mt, records, material, xtol) -> dict:
    """Crossings and mode changes along one row, bracketed by its grid points."""
    line = QtLine(chief_search, Mt, material)
    ok = [r for r in records if r["status"] == "ok"]
    for r in ok:
        line.points[float(r["Qt"])] = Chiefs.from_dict(r)
    Qts = [float(r["Qt"]) for r in ok]
    out = {"Mt": Mt, "crossings": [], "set_crossings": {"L": [], "S": []}, "mode_changes": [],
           "notes": []}
    if len(Qts) < 2:
        return out
    try:
        out["crossings"] = [c.as_dict() for c in line.crossings(Qts, "dominant", xtol)]
        out["set_crossings"] = {w: [c.as_dict() for c in line.crossings(Qts, w, xtol)]
                                for w in ("L", "S")}
        out["mode_changes"] = [m.as_dict() for m in line.mode_changes(Qts, xtol)]
    except SolverError as exc:
        out["notes"].append(f"root finding failed: {exc}")
    out["notes"] += line.notes
    return out


@dataclasses.dataclass
class Diagram:
    Mt: np.ndarray
    Qt: np.ndarray
    points: list[list[dict]]        # [row i (M_t)][column j (Q_t)]: a point record
    rows: list[dict | None]         # per row: crossings and mode changes (None without roots)
    material: Material
    resolution: Resolution
    search: KSearch
    stats: dict
    # The curves of fig 8 located by root finding (fem_granular.diagram.curves.Curves.as_dict),
    # None when not located: diagram.json then has "curves" with empty lists.
    curves: dict | None = None
    # "flat" (the paper's fixed top) or "moving" (the mass-conserving free surface)
    surface: str = "flat"

    def chiefs(self, i, j) -> Chiefs | None:
        rec = self.points[i][j]
        return Chiefs.from_dict(rec) if rec["status"] == "ok" else None

    def field(self, what: str) -> np.ma.MaskedArray:
        """Grid array [i, j] of 'L' (Omega_r of the L chief), 'S', 'dominant', 'K0' (leading
        at K = 0 whether or not a chief), 'K_S'; masked where absent."""
        out = np.ma.masked_all((len(self.Mt), len(self.Qt)))
        for i in range(len(self.Mt)):
            for j in range(len(self.Qt)):
                c = self.chiefs(i, j)
                if c is None:
                    continue
                value = {"L": c.L.re if c.L else None, "S": c.S.re if c.S else None,
                         "dominant": c.dominant.re if c.dominant else None,
                         "K0": c.K0.re, "K_S": c.S.K if c.S else None}[what]
                if value is not None:
                    out[i, j] = value
        return out

    def max_error_estimate(self) -> float:
        errs = [e for row in self.points for r in row if r["status"] == "ok"
                for e in ([r["K0"]["error_estimate"]] if r["L_is_chief"] else [])
                + ([r["S"]["error_estimate"]] if r["S"] else [])]
        return max(errs) if errs else 0.0

    def failures(self) -> list[dict]:
        return [r for row in self.points for r in row if r["status"] != "ok"]

    def unconverged(self) -> list[dict]:
        """[{"Mt", "Qt", "chiefs"}] of every point whose chiefs (L where it is one, S where
        it exists) miss the accuracy (Chiefs.unconverged), then of every root of the rows'
        (a crossing's chief, a mode change's chiefs) that does ("chiefs": the root's kind)."""
        out = []
        for i, row in enumerate(self.points):
            for j, r in enumerate(row):
                c = self.chiefs(i, j)
                bad = c.unconverged() if c is not None else []
                if bad:
                    out.append({"Mt": float(r["Mt"]), "Qt": float(r["Qt"]), "chiefs": bad})
        for row in self.rows or []:
            if not row:
                continue
            roots = [("crossing", c) for c in row.get("crossings", [])]
            roots += [(f"{w} crossing", c) for w, cs in row.get("set_crossings", {}).items()
                      for c in cs]
            roots += [("mode change", m) for m in row.get("mode_changes", [])]
            for kind, c in roots:
                if c.get("converged", True) is False:
                    out.append({"Mt": float(row["Mt"]), "Qt": float(c["Qt"]), "chiefs": [kind]})
        return out

    def as_dict(self) -> dict:
        return {"Mt": [float(x) for x in self.Mt], "Qt": [float(x) for x in self.Qt],
                "material": self.material.as_dict(), "resolution": self.resolution.as_dict(),
                "search": self.search.as_dict(), "surface": self.surface, "accuracy": ACCURACY,
                "version": code_version(), "stats": self.stats,
                "max_error_estimate": self.max_error_estimate(),
                "points": [r for row in self.points for r in row], "rows": self.rows,
                **(self.curves or {"curves": {name: [] for name in CURVE_NAMES}})}

    @classmethod
    def from_dict(cls, d: dict, material: Material | None = None) -> "Diagram":
        """The Diagram of a diagram.json (e.g. written by `mpirun ... fem-granular diagram`).
        `material`: the Material object when its class is not the table-1 one (a subclass
        with more fields); it must match the file's."""
        Mt, Qt = np.asarray(d["Mt"], dtype=float), np.asarray(d["Qt"], dtype=float)
        flat = d["points"]
        points = [flat[i * len(Qt):(i + 1) * len(Qt)] for i in range(len(Mt))]
        if material is None:
            material = Material(**d["material"])
        elif material.as_dict() != d["material"]:
            raise ValueError(f"the diagram's material {d['material']} is not {material}")
        return cls(Mt=Mt, Qt=Qt, points=points, rows=d["rows"], material=material,
                   resolution=Resolution(**d["resolution"]), search=KSearch(**d["search"]),
                   stats=d["stats"],
                   curves={k: v for k, v in d.items() if k.startswith("curve")}
                   if "curve_points" in d else None, surface=d.get("surface", "flat"))

    CSV_HEADER = ["Mt", "Qt", "status", "H_over_dp", "K0_re", "K0_im", "K0_error",
                  "L_is_chief", "S_K", "S_re", "S_im", "S_error", "S_kind", "dominant",
                  "dominant_re", "verdict", "converged"]

    def csv_rows(self):
        for row in self.points:
            for r in row:
                if r["status"] != "ok":
                    yield [r["Mt"], r["Qt"], r["status"]] + [""] * (len(self.CSV_HEADER) - 3)
                    continue
                S, K0 = r["S"], r["K0"]
                dom = r["dominant"]
                dom_re = (K0["re"] if dom == "L" else S["re"]) if dom else ""
                chiefs = Chiefs.from_dict(r)
                verdict = chiefs.dominant.verdict if chiefs.dominant else ""
                yield [r["Mt"], r["Qt"], "ok", r["H_over_dp"], K0["re"], K0["im"],
                       K0["error_estimate"], int(r["L_is_chief"]),
                       S["K"] if S else "", S["re"] if S else "", S["im"] if S else "",
                       S["error_estimate"] if S else "", S["kind"] if S else "",
                       dom or "", dom_re, verdict, int(not chiefs.unconverged())]
