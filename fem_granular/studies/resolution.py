"""Error against resolution and run time: the base state (tables 3-4), the leading eigenvalue
(tables 5-6) and both against run time (work-precision), on one harness.

The harness: `time_solve` times a solve at one resolution (core.numerics' best-of timing,
with the spread of the repeats kept), `error_table` puts every run beside a reference with a
measure (`base_errors`, `eigen_errors`) and gives the resolution floor (the reference's own
change on halving its cells), `rises` finds where a series' error grows on refinement and
whether the signed error explains it (a sign change: two error terms cancel and the modulus
dips through zero). Each study's `verdicts` turns the data into the report's claims.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from fem_granular.base import BaseStateSolver
from fem_granular.core import Material, Resolution, paper
from fem_granular.core.numerics import observed_order, richardson, timings
from fem_granular.eigen import StabilityProblem
from fem_granular.studies.verdicts import Verdict, compare

GRADING = Resolution().grading
FLOOR_FACTOR = 10.0     # errors within this factor of the floor are not resolved
ROUNDOFF = 1e-13        # H is a quadrature of the solution: relative changes below are round-off


# ---- the harness --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Timed:
    result: object
    fastest: float
    slowest: float


def time_solve(solve, repeats: int, before=None, warm_up: bool = False, cpu: bool = True) -> Timed:
    """The result of solve() and the fastest and slowest of `repeats` timed calls, `before()`
    untimed ahead of each (a fresh solver, or a move to a neighbouring state), after one
    untimed call with `warm_up`. CPU time of this process by default: on a shared machine the
    wall time of a millisecond solve mostly measures the other processes."""
    if warm_up:
        solve()
    result, times = timings(solve, repeats, time.process_time if cpu else time.perf_counter,
                            before)
    return Timed(result, min(times), max(times))


def error_table(runs, reference, measure, half=None):
    """(rows, floor): a row per run (Resolution, Timed, value) with degree, cells, grading,
    time_s, slowest_s, value and measure(value, reference); floor = measure(half, reference)."""
    rows = [{"degree": r.degree, "cells": r.cells, "grading": r.grading, "time_s": t.fastest,
             "slowest_s": t.slowest, "value": v, **measure(v, reference)} for r, t, v in runs]
    return rows, None if half is None else measure(half, reference)


def base_sample(state, Y, H=None) -> dict:
    """H (H/d_p unless given: a study compares H in the unit it prints), v, T* at Y."""
    v, T = state.profiles(Y)
    return {"H": state.H_over_dp if H is None else H, "v": v, "T": T}


def base_errors(s, ref) -> dict:
    """Relative errors: of H (signed and not), the largest of v and of T* over the heights."""
    ev = float(np.max(np.abs(s["v"] - ref["v"]) / ref["v"]))
    eT = float(np.max(np.abs(s["T"] - ref["T"]) / ref["T"]))
    dH = (s["H"] - ref["H"]) / ref["H"]
    return {"H_signed": dH, "H": abs(dH), "v": ev, "T": eT, "profile": max(ev, eT)}


def folded(omega) -> complex:
    """The conjugate pair's sign is arbitrary: Omega with |Omega_i|."""
    return complex(omega.real, abs(omega.imag))


def eigen_errors(omega, ref) -> dict:
    d = omega - ref
    return {"error": abs(d), "signed": d.real, "rel": abs(d) / abs(ref)}


def series(rows, degree, grading=GRADING):
    """The rows of one degree and grading in order of cells (the reference row left out)."""
    return sorted((r for r in rows if r["degree"] == degree and r["grading"] == grading
                   and not r.get("is_reference")), key=lambda r: r["cells"])


def fitted_rate(cells, errors, floor):
    """Slope of -log(error) against log(cells) over the errors above `floor` (None below two)."""
    keep = [(n, e) for n, e in zip(cells, errors) if e > floor]
    if len(keep) < 2:
        return None
    n, e = np.array(keep).T
    return float(-np.polyfit(np.log(n), np.log(e), 1)[0])


def last_rate(cells, errors, floor):
    """The order over the finest refinement above `floor` (closest to asymptotic)."""
    keep = [(n, e) for n, e in zip(cells, errors) if e > floor]
    return observed_order(keep[-2][1], keep[-1][1], keep[-1][0] / keep[-2][0]) \
        if len(keep) >= 2 else None


def rises(rows, key, signed_key, floor) -> list[dict]:
    """Where the error `key` grows from one row of a series to the next: the cells, the two
    errors, whether both are within FLOOR_FACTOR of the floor, and where the signed error
    changes sign at the rise or one refinement before it (None: no sign change)."""
    out = []
    for i in range(1, len(rows)):
        a, b = rows[i - 1], rows[i]
        if b[key] <= a[key]:
            continue
        flip, signed = None, None
        if signed_key:
            s = [np.sign(r[signed_key]) for r in rows]
            flip = next(((rows[j - 1]["cells"], rows[j]["cells"]) for j in (i, i - 1)
                         if j > 0 and s[j] != s[j - 1]), None)
            signed = [(r["cells"], r[signed_key]) for r in rows[max(0, i - 2):i + 1]]
        out.append({"degree": a["degree"], "cells": (a["cells"], b["cells"]),
                    "values": (a[key], b[key]), "floor": floor, "flip": flip, "signed": signed,
                    "at_floor": max(a[key], b[key]) <= FLOOR_FACTOR * floor})
    return out


RISE_RULE = ("explained: the signed error changes sign at the rise or one refinement before "
             "(two error terms cancel, the modulus dips through zero), or both errors are within "
             "10 times the resolution floor")


def rise_verdict(what: str, r: dict, figure: str = "") -> Verdict:
    (a, b), (ea, eb) = r["cells"], r["values"]
    ours = f"{ea:.1e} ({a} cells) -> {eb:.1e} ({b} cells)"
    if r["signed"]:
        ours += "; signed " + ", ".join(f"{s:+.1e} ({n})" for n, s in r["signed"])
    if r["flip"]:
        ours += f"; sign change between {r['flip'][0]} and {r['flip'][1]} cells"
    if r["at_floor"]:
        ours += f"; both within 10 times the floor {r['floor']:.0e}"
    return Verdict(claim=f"{what}, P{r['degree']}: the error's rise from {a} to {b} cells is "
                   "explained", ours=ours, holds=bool(r["at_floor"] or r["flip"]),
                   rule=RISE_RULE, figure=figure)


# ---- tables 3 and 4: the base state -------------------------------------------------------
BASE_POINTS = {"A": paper.POINT_A, "B": paper.POINT_B}
BASE_PAPER = {"A": paper.TABLE3, "B": paper.TABLE4}
BASE_REFERENCE = (3, 320)              # (degree, cells)
MODEL_EXPECTS = {"H": 0.2, "v": 0.3, "T": 1.0}   # MODEL.md: table 3 against converged, in %


def cold_solve(resolution, material, Mt, Qt, repeats) -> Timed:
    """A solve from the default initial guess on a fresh solver (built untimed), `repeats`
    times: every resolution does the same Newton work."""
    fresh = {}
    return time_solve(lambda: fresh["solver"].solve(Mt, Qt), repeats, cpu=False,
                      before=lambda: fresh.update(solver=BaseStateSolver(resolution, material)))


def base_tables(points=BASE_POINTS, degrees=(1, 2, 3), cells=(10, 20, 40, 80, 160),
                extra_cells={1: (320, 640)}, reference=BASE_REFERENCE, repeats=3,
                Y_table=paper.TABLE3_Y, Y_error=np.linspace(0.0, 1.0, 101),
                material=Material(), quick=False):
    """Every degree on `cells` (and extra_cells), the reference and its half: cold solves on
    fresh solvers, the fastest of `repeats` (one with `quick`); errors against the reference
    over the heights Y_error, the table's values at Y_table."""
    repeats = 1 if quick else repeats
    t0 = time.perf_counter()
    out = {}
    for name, (Mt, Qt) in points.items():
        def run(p, n, k):
            res = Resolution(n, p, GRADING)
            t = cold_solve(res, material, Mt, Qt, k)
            H = 100 * t.result.H                    # table 3 prints H in 1e-2 m
            return res, t, {**base_sample(t.result, Y_error, H),
                            "table": base_sample(t.result, np.asarray(Y_table), H)}
        ref, half = run(*reference, repeats), run(reference[0], reference[1] // 2, 1)
        runs = [run(p, n, repeats) for p in degrees for n in tuple(cells) + extra_cells.get(p, ())]
        rows, floor = error_table(runs + [ref], ref[2], base_errors, half[2])
        rows[-1]["is_reference"] = True
        floors = {k: max(FLOOR_FACTOR * floor[k], ROUNDOFF) for k in ("H", "profile")}
        rates = {}
        for p in degrees:
            ser = series(rows, p)
            rates[p] = {f"{k}{s}": f([r["cells"] for r in ser], [r[k] for r in ser], floors[k])
                        for k in ("H", "profile") for s, f in (("", fitted_rate),
                                                                ("_last", last_rate))}
        out[name] = {"Mt": Mt, "Qt": Qt, "rows": rows, "reference": rows[-1], "floors": floors,
                     "rates": rates, "paper": BASE_PAPER.get(name)}
    return {"points": out, "Y": tuple(Y_table), "reference": tuple(reference),
            "repeats": repeats, "runtime_s": time.perf_counter() - t0}


def base_verdicts(data) -> list[Verdict]:
    out = []
    for name, pt in data["points"].items():
        for p, r in pt["rates"].items():
            for key, expected, what in (("H", 2 * p, "H converges"),
                                        ("profile", p + 1, "the profiles converge")):
                fit, last = r[key], r[f"{key}_last"]
                out.append(Verdict(
                    claim=f"Point {name}, P{p}: {what} at the rate {expected} in cells",
                    ours=f"{rate_text(fit)} fit / {rate_text(last)} finest refinement",
                    holds=None if fit is None else abs(fit / expected - 1) <= 0.1,
                    rule="least-squares slope within 10 % of the rate (errors above the floor)"))
        table = pt["paper"]
        if table:
            out += paper_base_verdicts(table, pt["reference"]["value"])
    return out


def paper_base_verdicts(table, ref) -> list[Verdict]:
    """Table 3 (n = 100) against our finest, as MODEL.md states it; and whether the paper's
    grid error explains the difference in H (its H extrapolated from n = 70 and 100)."""
    H, v, T = table[100]
    H_ref = ref["table"]["H"]                          # in 1e-2 m, as table 3
    diffs = {"H": 100 * (H - H_ref) / H_ref,
             "v": 100 * np.max(np.abs(np.array(v) / ref["table"]["v"] - 1)),
             "T": 100 * np.max(np.abs(np.array(T) / ref["table"]["T"] - 1))}
    ours = {"H": f"{diffs['H']:+.3f} %", "v": f"up to {diffs['v']:.2f} %",
            "T": f"up to {diffs['T']:.2f} %"}
    out = [Verdict(claim=f"Table 3 (n = 100) against our finest: {label} within about "
                   f"{MODEL_EXPECTS[k]:g} % (MODEL.md)", paper=f"{MODEL_EXPECTS[k]:g} %",
                   ours=ours[k], holds=bool(abs(diffs[k]) <= MODEL_EXPECTS[k]),
                   rule="at most MODEL.md's figure")
           for k, label in (("H", "H"), ("v", "v0"), ("T", "T0*"))]
    H_rich = richardson(table[70][0], H, ratio=100 / 70, order=2)
    d_rich = 100 * (H_rich - H_ref) / H_ref
    out.append(Verdict(
        claim="The paper's grid error explains most of its difference in H (its H "
              "extrapolated from n = 70 and 100 assuming O(Delta^2))", paper=f"{H_rich:.5f}",
        ours=f"{d_rich:+.3f} % from our finest (n = 100: {diffs['H']:+.3f} %)",
        holds=bool(abs(d_rich) < 0.5 * abs(diffs["H"])),
        rule="extrapolated difference below half the n = 100 difference (where not, the "
             "paper's outer iteration on H, stopped when M_t is 'close enough', may contribute; "
             "the paper gives no tolerance)"))
    return out


def rate_text(r) -> str:
    return "n/a" if r is None else f"{r:.2f}"


# ---- tables 5 and 6: the leading eigenvalue -----------------------------------------------
EIGEN_POINTS = {"A": (paper.POINT_A, (0.0, 0.5)), "B": (paper.POINT_B, (1.0, paper.K_DOMINANT_B))}
EIGEN_PAPER = {"A": paper.TABLE5, "B": paper.TABLE6}
EIGEN_REFERENCE = (4, 192)
TIMED_REPEATS = 3


def eigen_tables(points=EIGEN_POINTS, degrees=(2, 3, 4), cells=(12, 24, 48, 96, 192),
                 uniform_degree=3, reference=EIGEN_REFERENCE, material=Material(),
                 quick=False):
    """Every (degree, cells) at the default grading, uniform_degree on uniform meshes, the
    reference and its half: warm solves (one untimed first), fastest CPU time of three."""
    if quick:
        cells, reference = cells[:4], (reference[0], reference[1] // 2)
    t0 = time.perf_counter()
    configs = [(p, n, GRADING) for p in degrees for n in cells]
    configs += [(uniform_degree, n, 0.0) for n in cells] if uniform_degree is not None else []
    ref_key, half_key = (*reference, GRADING), (reference[0], reference[1] // 2, GRADING)
    configs += [c for c in (ref_key, half_key) if c not in configs]
    runs = {}
    for p, n, g in configs:
        res = Resolution(n, p, g)
        problem = StabilityProblem(res, material)
        for name, ((Mt, Qt), Ks) in points.items():
            problem.base(Mt, Qt, material)
            for K in Ks:
                t = time_solve(lambda: problem.solve(K), TIMED_REPEATS, warm_up=True)
                runs[p, n, g, name, K] = (res, t, folded(t.result[0].omega))
    out = {}
    for name, ((Mt, Qt), Ks) in points.items():
        per_K = {}
        for K in Ks:
            ref, half = runs[(*ref_key, name, K)][2], runs[(*half_key, name, K)][2]
            rows, floor = error_table([runs[(*c, name, K)] for c in configs], ref,
                                      eigen_errors, half)
            for r in rows:
                r["is_reference"] = (r["degree"], r["cells"], r["grading"]) == ref_key
            table = (EIGEN_PAPER.get(name) or {}).get(K)
            paper_rows = None if table is None else [
                {"n": n, "spacing": h, "omega": complex(re, im),
                 "error": abs(complex(re, im) - ref)} for n, h, re, im in table]
            per_K[K] = {"reference": ref, "reference_change": floor["error"], "rows": rows,
                        "paper": paper_rows}
        out[name] = {"Mt": Mt, "Qt": Qt, "K": per_K}
    return {"points": out, "degrees": tuple(degrees), "cells": tuple(cells),
            "uniform_degree": uniform_degree, "reference": tuple(reference),
            "runtime_s": time.perf_counter() - t0}


def paper_direction(table) -> str:
    """How the paper's |Omega(n) - our finest| moves as its grid is refined: "toward" (falls
    at every step), "away" (rises at every step) or "neither"."""
    d = np.diff([q["error"] for q in table])
    return "toward" if np.all(d < 0) else "away" if np.all(d > 0) else "neither"


def omega_text(w) -> str:
    return f"{w.real:+.7f} {'+' if w.imag >= 0 else '-'} {abs(w.imag):.7f}i"


def eigen_verdicts(data) -> list[Verdict]:
    out = []
    for name, pt in data["points"].items():
        for K, sK in pt["K"].items():
            for p in data["degrees"]:
                ser = series(sK["rows"], p)
                out += [rise_verdict(f"Omega at {name}, K_x = {K:g}", r) for r in
                        rises(ser, "error", "signed", sK["reference_change"]) if not r["at_floor"]]
            if sK["paper"]:
                out += paper_eigen_verdicts(name, K, sK)
    return out


def paper_eigen_verdicts(name, K, sK) -> list[Verdict]:
    """Whether the paper's sequence approaches our finest as its grid is refined, whether its
    second-order extrapolation lands within its last change of ours (its grid error then
    accounts for the difference), and its n = 300 value against ours within 1 %."""
    table, ref = sK["paper"], sK["reference"]
    way = paper_direction(table)
    (h1, w1), (h2, w2) = [(1.0 / q["n"], q["omega"]) for q in table[-2:]]
    ext = richardson(w1, w2, ratio=h1 / h2, order=2)
    last_change, gap = abs(w2 - w1), abs(ext - ref)
    first, last = table[0], table[-1]
    where = f"Table 5 at {name}, K_x = {K:g}"
    out = [Verdict(claim=f"{where}: the paper's sequence moves toward our finest at every "
                   "refinement", ours=f"|paper - ours| {first['error']:.1e} (n = {first['n']}) "
                   f"-> {last['error']:.1e} (n = {last['n']}): {way}",
                   holds=way == "toward", rule="|paper - our finest| falls at every n"),
           Verdict(claim=f"{where}: the paper's grid error accounts for the difference from ours",
                   paper=f"{omega_text(ext)} (extrapolated, second order)",
                   ours=f"{gap:.1e} from ours = {gap / last_change:.0f} times the paper's last "
                   f"change {last_change:.1e}", holds=way == "toward" and gap <= last_change,
                   rule="moves toward ours, and its extrapolation within its last change of ours")]
    parts = [("Omega_r", last["omega"].real, ref.real)]
    parts += [("|Omega_i|", last["omega"].imag, ref.imag)] if ref.imag else []
    for what, theirs, ours in parts:
        v = compare(f"{where}, n = {last['n']}: {what} within 1 % of our finest", ours, theirs,
                    rel=0.01)
        out.append(dataclasses.replace(v, paper=f"{theirs:.5f}", ours=(
            f"{ours:.7f} (paper {100 * (theirs - ours) / abs(ours):+.2f} % from it)")))
    return out
