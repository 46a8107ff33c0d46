"""Figure 9: the dispersion relations at points A and B (paper sections 4-5).

`compute(session)` gives, per point, the leading eigenvalue on a K_x grid with its chiefs
(Session.dispersion, shared with other scenes) and the regimes of standing and travelling
waves, their boundaries bisected in K_x; `convergence(fine, coarse)` the change of the
dominant eigenvalue on half the cells; `verdicts(data)` the paper's statements: at A the
layer mode dominates at K_x = 0; at B the stationary mode near K_x = 2.2 with Omega_r about 0;
at both, regimes I and III standing and II travelling.
"""

from __future__ import annotations

import itertools
import time

import numpy as np

from fem_granular.chiefs import k_grid
from fem_granular.core import Resolution, paper
from fem_granular.studies.verdicts import Verdict

POINTS = {"A": paper.POINT_A, "B": paper.POINT_B}
K_GRID, K_QUICK = "0:4:0.05", "0:4:0.2"
# Regime boundaries are bisected to this width in K_x.
REGIME_XTOL = 1e-4
ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII")
# The paper's "about 0" and "at K_x = 2.2" for B read as these tolerances (B lies on the
# paper's neutral curve; the paper prints K_x to one decimal).
OMEGA_ABOUT_ZERO = 5e-3
K_NEAR = 0.05


def travelling(eigenvalue) -> bool:
    return eigenvalue.im != 0.0


def _resolution(cells, degree) -> dict:
    """Resolution keywords only where given, so that the default resolution shares its
    Session memo entry with every other scene that asks for the default."""
    return {k: v for k, v in (("cells", cells), ("degree", degree)) if v is not None}


def regimes(session, Mt, Qt, d, resolution, xtol=REGIME_XTOL) -> list[dict]:
    """Maximal K_x intervals of standing (real leading eigenvalue) or travelling (complex)
    waves, with the boundaries between grid points bisected to `xtol`."""
    kinds = [travelling(e) for e in d.leading]
    edges = []
    for i in range(len(d.K) - 1):
        if kinds[i] != kinds[i + 1]:
            lo, hi = float(d.K[i]), float(d.K[i + 1])
            while hi - lo > xtol:
                mid = 0.5 * (lo + hi)
                if travelling(session.leading(Mt, Qt, mid, **resolution)) == kinds[i]:
                    lo = mid
                else:
                    hi = mid
            edges.append(0.5 * (lo + hi))
    bounds = [float(d.K[0])] + edges + [float(d.K[-1])]
    starts = [0] + [int(np.searchsorted(d.K, e)) for e in edges]
    return [{"name": ROMAN[j] if j < len(ROMAN) else str(j + 1),
             "kind": "travelling" if kinds[starts[j]] else "standing", "K_lo": a, "K_hi": b}
            for j, (a, b) in enumerate(itertools.pairwise(bounds))]


def compute(session, points=POINTS, Ks=None, cells=None, degree=None, quick=False) -> dict:
    """Per point: the dispersion relation (leading eigenvalue, chiefs), its regimes, its
    largest error estimate and run time. cells/degree None: the Spectrum defaults."""
    Ks = k_grid(K_QUICK if quick else K_GRID) if Ks is None else np.asarray(Ks, dtype=float)
    resolution = _resolution(cells, degree)
    t0 = time.perf_counter()
    out = {}
    for name, (Mt, Qt) in points.items():
        t1 = time.perf_counter()
        d = session.dispersion(Mt, Qt, Ks, **resolution)
        out[name] = {"name": name, "Mt": Mt, "Qt": Qt, "dispersion": d,
                     "regimes": regimes(session, Mt, Qt, d, resolution),
                     "max_error_estimate": max(e.error_estimate for e in d.leading),
                     "runtime_s": time.perf_counter() - t1}
    return {"points": out, "K": Ks, "cells": cells or Resolution().cells,
            "resolution": resolution, "runtime_s": time.perf_counter() - t0}


def convergence(fine, coarse) -> dict:
    """Per point: the change of the dominant eigenvalue and of its K_x on the coarse mesh,
    and whether the dominant stays in the same set."""
    out = {}
    for name, f in fine["points"].items():
        df, dc = f["dispersion"].dominant, coarse["points"][name]["dispersion"].dominant
        out[name] = {"dOmega": abs(df.omega - dc.omega), "dK": abs(df.K - dc.K),
                     "same_set": df.set == dc.set}
    return out


def verdicts(data) -> list[Verdict]:
    """Per point: the dominant chief and the regimes against the paper (a point other than
    A and B: its regimes only)."""
    out = []
    for name, pt in data["points"].items():
        dom = pt["dispersion"].dominant
        kinds = tuple(r["kind"] for r in pt["regimes"])
        where = f"point {name} ({pt['Mt']:g}, {pt['Qt']:g})"
        if dom is not None and name in ("A", "B"):
            ours = (f"set {dom.set}, {dom.kind}, K_x = {dom.K:.4f}, Omega = {dom.re:+.6f} "
                    f"({dom.verdict})")
            if name == "A":
                out.append(Verdict(f"{where}: dominant eigenvalue", "set L at K_x = 0 (layer "
                                   "mode)", ours, dom.set == "L" and dom.K == 0.0,
                                   "set L and K_x = 0", "9a"))
            else:
                near = abs(dom.K - paper.POINT_B_K) <= K_NEAR
                ok = (dom.set == "S" and near and abs(dom.re) <= OMEGA_ABOUT_ZERO
                      and dom.kind == "standing")
                out.append(Verdict(f"{where}: dominant eigenvalue", "set S, standing, at "
                                   f"K_x = {paper.POINT_B_K:g}, Omega_r about 0",
                                   ours + f"; K_x - {paper.POINT_B_K:g} = "
                                   f"{dom.K - paper.POINT_B_K:+.4f}", ok,
                                   f"set S, standing, |K_x - {paper.POINT_B_K:g}| <= "
                                   f"{K_NEAR:g}, |Omega_r| <= {OMEGA_ABOUT_ZERO:g}", "9b"))
        out.append(Verdict(f"{where}: regimes I, II, III", ", ".join(paper.FIG09_REGIMES),
                           ", ".join(kinds), kinds == paper.FIG09_REGIMES,
                           "the kinds of the leading eigenvalue's K_x intervals, in order",
                           "9"))
    return out


CURVE_COLUMNS = ["point", "Mt", "Qt", "K", "Omega_r", "abs_Omega_i", "error_estimate", "kind"]
CHIEF_COLUMNS = ["point", "set", "kind", "K", "Omega_r", "abs_Omega_i", "phase_velocity",
                 "error_estimate", "dominant"]


def curve_rows(data) -> list[list]:
    """The leading eigenvalue along every point's K_x grid, as rows of CURVE_COLUMNS."""
    return [[name, pt["Mt"], pt["Qt"], float(K), e.re, abs(e.im), e.error_estimate,
             "travelling" if travelling(e) else "standing"]
            for name, pt in data["points"].items()
            for K, e in zip(pt["dispersion"].K, pt["dispersion"].leading)]


def chief_rows(data) -> list[list]:
    """Every point's chiefs as rows of CHIEF_COLUMNS (phase velocity "" for a standing
    wave; dominant: whether it is the point's dominant chief)."""
    return [[name, c.set, c.kind, c.K, c.re, abs(c.im),
             "" if c.phase_velocity is None else c.phase_velocity, c.error_estimate,
             c is pt["dispersion"].dominant]
            for name, pt in data["points"].items() for c in pt["dispersion"].chiefs]
