"""Figure 8: the stability diagram in the (M_t, Q_t) plane against the paper's section 4.

`compute(session, ...)` runs the grid sweep with the curves of figure 8
(fem_granular.diagram.run_sweep: mpirun where it runs, else serial), the figure 10(b) line
M_t = 3.35 (not a grid row: its roots by chiefs.neutral), the self-convergence checks on 48
cells (the chiefs at CHECK_POINTS, one point of each zero contour and of the divide) and the
short-wave points (S chief beyond K_x = 4) again with K_x searched on [0, 4] only.
`critical_points(data)` reads our curves where the paper quotes a critical value;
`verdicts(data)` the paper's statements and our checks of the diagram.
"""

from __future__ import annotations

import time

import numpy as np

from fem_granular.chiefs import KSearch, neutral
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution, paper
from fem_granular.diagram import PAPER_K_MAX, XTOL, Line, grid, locate_on, make_search, run_sweep
from fem_granular.studies import dispersion
from fem_granular.studies.verdicts import Verdict

MT_GRID, QT_GRID = "2:5.5:0.25", "10:140:5"
MT_QUICK, QT_QUICK = "2:5.5:0.5", "10:140:10"
CHECK_POINTS = (paper.POINT_A, paper.POINT_B, (2.0, 140.0), (3.35, 30.0), (5.5, 140.0))
REFERENCE = Resolution(cells=48, degree=4, grading=3.0)
PAPER_SEARCH = KSearch(K_max=PAPER_K_MAX, K_limit=PAPER_K_MAX)


def compute(session=None, quick=False, cache_dir=None, ranks=1, workdir=None,
            resolution=SWEEP_RESOLUTION, material=Material(), Mt_values=None, Qt_values=None,
            check_points=None, line_Mt=paper.FIG10B_MT) -> dict:
    """The diagram, its curves and checks (see the module docstring). `session` is not used:
    the diagram has its own solvers and its on-disk cache (cache_dir). quick: an 8 x 14
    grid, curves to a 10x coarser tolerance, no checks on 48 cells."""
    t0 = time.perf_counter()
    Mt = grid(MT_QUICK if quick else MT_GRID, "M_t") if Mt_values is None else Mt_values
    Qt = grid(QT_QUICK if quick else QT_GRID, "Q_t") if Qt_values is None else Qt_values
    if check_points is None:
        check_points = () if quick else CHECK_POINTS
    run = run_sweep(Mt, Qt, material, resolution, cache_dir, ranks, workdir, curves=True,
                    xtol_scale=10.0 if quick else 1.0)
    d = run.diagram
    search = make_search(resolution, material)
    line = neutral(search, line_Mt, Qt, material, xtol=1e-4) if line_Mt else None
    checks, curve_checks = [], []
    if check_points:
        ref = make_search(REFERENCE, material)
        for p in check_points:
            ours, theirs = search.at(*p, material), ref.at(*p, material)
            diffs = [abs(a.re - b.re) for a, b in ((ours.L, theirs.L), (ours.S, theirs.S))
                     if a is not None and b is not None]
            same = ((ours.L is None) == (theirs.L is None)
                    and (ours.S is None) == (theirs.S is None))
            checks.append({"Mt": p[0], "Qt": p[1], "max_diff": max(diffs, default=0.0),
                           "same_structure": same})
        curve_checks = _curve_checks(d, ref, material)
    return {"diagram": d, "Mt": Mt, "Qt": Qt, "line": line, "checks": checks,
            "curve_checks": curve_checks, "short": _short_wave(d, material),
            "points": {"A": search.at(*paper.POINT_A, material),
                       "B": search.at(*paper.POINT_B, material)},
            "parallel": run.parallel, "ranks": run.ranks, "grid_s": run.runtime_s,
            "runtime_s": time.perf_counter() - t0}


def _curve_checks(diagram, ref, material) -> list[dict]:
    """One Q_t-line point of L_zero, S_zero and the divide (brentq ones, nearest B) located
    again on the reference mesh."""
    out = []
    B = paper.POINT_B
    for name in ("L_zero", "S_zero", "divide"):
        pts = [p for p in diagram.curves["curve_points"][name]
               if p["along"] == "Qt" and p["method"] == "brentq"]
        if not pts:
            continue
        p = min(pts, key=lambda p: abs(p["Mt"] - B[0]) + abs(p["Qt"] - B[1]) / 40)
        lo, hi = p["bracket"]
        ends = {q: ref.at(p["Mt"], q, material) for q in (lo, hi)}
        found = locate_on(Line(ref, "Qt", p["Mt"], material, ends), name, lo, hi, XTOL)
        if found is not None:
            out.append({"curve": name, "Mt": p["Mt"], "Qt": p["Qt"], "Qt_ref": found[0]})
    return out


def _short_wave(diagram, material) -> list[dict]:
    """The grid points whose S chief lies beyond PAPER_K_MAX, with their chiefs again with
    K_x searched on [0, PAPER_K_MAX] only."""
    search = make_search(diagram.resolution, material, PAPER_SEARCH)
    out = []
    for i, Mt in enumerate(diagram.Mt):
        for j, Qt in enumerate(diagram.Qt):
            c = diagram.chiefs(i, j)
            if c is None or c.S is None or c.S.K <= PAPER_K_MAX:
                continue
            r = search.at(float(Mt), float(Qt), material)
            out.append({"Mt": float(Mt), "Qt": float(Qt), "K_S": c.S.K, "re": c.S.re,
                        "L_is_chief": c.L_is_chief, "limited_L": r.L is not None,
                        "limited_S": r.S is not None,
                        "rises": any("still rises" in n for n in r.notes)})
    return out


# ---- reading the curves --------------------------------------------------------------------
def at_end(p, settings) -> bool:
    """A located point within two tolerances of its bracket's end: the line's evaluations
    and the grid's record at that end disagree about the event."""
    x = p["Qt"] if p["along"] == "Qt" else p["Mt"]
    tol = settings["xtol_Qt"] if p["along"] == "Qt" else settings["xtol_Mt"]
    return min(abs(x - b) for b in p["bracket"]) < 2 * tol


def crossing(curves, name, along, value, near):
    """Curve `name` where it crosses M_t = value (along="Qt") or Q_t = value ("Mt"):
    (coordinate, how) nearest `near`; how is "root found" when a located point lies on that
    line, else "interpolated" between the two located points around it; None if it does
    not cross."""
    k = 0 if along == "Qt" else 1
    hits = []
    for p in curves["curve_points"][name]:
        if p["along"] == along and abs((p["Mt"], p["Qt"])[k] - value) < 1e-9:
            hits.append(((p["Mt"], p["Qt"])[1 - k],
                         "at a grid point (bracket end)" if at_end(p, curves["curve_settings"])
                         else "root found"))
    for path in curves["curve_paths"][name]:
        for a, b in zip(path[:-1], path[1:]):
            if (a[k] - value) * (b[k] - value) < 0:
                w = (value - a[k]) / (b[k] - a[k])
                hits.append((a[1 - k] + w * (b[1 - k] - a[1 - k]), "interpolated"))
    return min(hits, key=lambda h: abs(h[0] - near)) if hits else None


def ours_for(data, Mt, Qt, name, along):
    """Our value of a critical point: on the M_t line's roots where it is that line, else
    read off the located curve."""
    line = data["line"]
    if line is not None and along == "Qt" and Mt == line.Mt and name in ("L_zero", "divide"):
        hits = ([c.Qt for c in line.set_crossings.get("L", [])] if name == "L_zero"
                else [m.Qt for m in line.mode_changes])
        if hits:
            return min(hits, key=lambda q: abs(q - Qt)), "root found (M_t line)"
    return crossing(data["diagram"].curves, name, along, Mt if along == "Qt" else Qt,
                    Qt if along == "Qt" else Mt)


def growth_along_Qt(d) -> list[dict]:
    """Per M_t row: whether the dominant Omega_r rises with Q_t, its largest value and
    where, and its last value."""
    out, dominant = [], d.field("dominant")
    for i, Mt in enumerate(d.Mt):
        v = dominant[i]
        if v.count() < 2:
            continue
        vals = np.ma.filled(v, np.nan)
        ok = bool(np.all(np.diff(vals[~np.isnan(vals)]) > 0))
        k = int(np.nanargmax(vals))
        out.append({"Mt": float(Mt), "rises": ok, "max": float(vals[k]),
                    "Qt_max": float(d.Qt[k]), "last": float(vals[~np.isnan(vals)][-1]),
                    "Qt_last": float(d.Qt[-1])})
    return out


def born_at_zero(d, short) -> list[dict]:
    """Per M_t row holding short-wave points: the last located only-S point below them
    (where the S chief is born at K_x near 0) and whether the S chief runs from it without
    a gap up to them, K_S rising along Q_t."""
    out = []
    for Mt in sorted({s["Mt"] for s in short}):
        i = int(np.flatnonzero(np.isclose(d.Mt, Mt))[0])
        q_short = min(s["Qt"] for s in short if s["Mt"] == Mt)
        born = [p for p in d.curves["curve_points"]["only_S"] if p["along"] == "Qt"
                and p["Mt"] == Mt and p["K_S"] is not None and p["Qt"] < q_short]
        if not born:
            out.append({"Mt": Mt, "born": None})
            continue
        b = max(born, key=lambda p: p["Qt"])
        Ks = [(float(q), c.S.K if c.S else None) for q, c in
              ((q, d.chiefs(i, j)) for j, q in enumerate(d.Qt)) if b["Qt"] < q]
        rise = [k for q, k in Ks if q <= q_short]
        ok = all(k is not None for _, k in Ks) and all(np.diff([b["K_S"]] + rise) > 0)
        out.append({"Mt": Mt, "born": (b["Qt"], b["K_S"]), "runs": bool(ok),
                    "K_short": rise[-1], "Qt_short": q_short})
    return out


# ---- what the report claims -------------------------------------------------------------------
def critical_points(data) -> list[Verdict]:
    """Our curves where the paper quotes a critical value (no tolerance: the entries of
    figs 10-11 are the Q_t or M_t of the curves the paper drew, not located events)."""
    out = []
    for Mt, Qt, text, name, along in paper.FIG08_CRITICAL:
        hit = ours_for(data, Mt, Qt, name, along)
        value = Qt if along == "Qt" else Mt
        where = f"Q_t at M_t = {Mt:g}" if along == "Qt" else f"M_t at Q_t = {Qt:g}"
        ours = "not found" if hit is None else (
            f"{hit[0]:.3f} ({100 * (hit[0] - value) / value:+.2f} %, {hit[1]})")
        out.append(Verdict(f"{text}: {where}, our curve {name}", value, ours, None,
                           "no tolerance stated", "8"))
    return out


def _span(name, values) -> str:
    return (f"{name} = {values[0]:g}" if values[0] == values[-1]
            else f"{name} {values[0]:g}-{values[-1]:g}")


def verdicts(data) -> list[Verdict]:
    """The growth with energy, the located points' brackets, the short waves and the
    dominant mode at A and B."""
    d = data["diagram"]
    falling = [g for g in growth_along_Qt(d) if not g["rises"]]
    ends = [(n, p) for n, pts in d.curves["curve_points"].items() for p in pts
            if at_end(p, d.curves["curve_settings"])]
    out = [
        Verdict("dominant Omega_r along Q_t, every M_t row", "increases with energy",
                "; ".join(f"at M_t = {g['Mt']:g} it peaks at {g['max']:.3f} (Q_t = "
                          f"{g['Qt_max']:g}) and ends at {g['last']:.3f} (Q_t = "
                          f"{g['Qt_last']:g})" for g in falling) or "rises on every row",
                not falling, "increases between neighbouring grid points on every row", "8"),
        Verdict("located curve points strictly inside their brackets", None,
                ", ".join(f"{n} at ({p['Mt']:.4g}, {p['Qt']:.4g}) at its bracket's end"
                          for n, p in ends) or "every one",
                not ends, "none within two tolerances of a bracket's end (there the line's "
                "evaluations and the grid's record disagree about the event)", "8"),
    ]
    short = data["short"]
    if short:
        far = max(short, key=lambda s: s["K_S"])
        Ms, Qs = sorted({s["Mt"] for s in short}), sorted({s["Qt"] for s in short})
        none_L = sum(not s["L_is_chief"] for s in short)
        no_chief = sum(not s["limited_L"] and not s["limited_S"] for s in short)
        rises = sum(s["rises"] for s in short)
        n = len(short)
        out += [
            Verdict("S chiefs within K_x <= 4 (hatched where not)",
                    "K_x <= 4 (the largest it names, figs 16-17)",
                    f"{n} grid points beyond ({_span('M_t', Ms)}, {_span('Q_t', Qs)}), up to "
                    f"K_x = {far['K_S']:.2f} (Omega_r = {far['re']:.3f}) at ({far['Mt']:g}, "
                    f"{far['Qt']:g})", False, f"every S chief at K_x <= {PAPER_K_MAX:g}", "8"),
            Verdict("K_x = 0 at the short-wave points", None, f"a local minimum at {none_L} "
                    f"of {n}", none_L == n, "a local minimum at all (only set S)", "8"),
            *(_born_verdict(b) for b in born_at_zero(d, short)),
            Verdict(f"the short-wave points searched on [0, {PAPER_K_MAX:g}] only", None,
                    f"no chief at {no_chief} of {n} (Omega_r still rising at K_x = "
                    f"{PAPER_K_MAX:g} at {rises})", no_chief == n, "no chief at any", "8"),
        ]
    for name, p, want in (("A", paper.POINT_A, "layer mode (set L), K_x = 0"),
                          ("B", paper.POINT_B, f"stationary mode (set S) at K_x = "
                                               f"{paper.POINT_B_K:g}, Omega_r about 0")):
        c = data["points"][name]
        if c is None or c.dominant is None:
            continue
        dom = c.dominant
        ok = (dom.set == "L" and dom.K == 0.0 if name == "A" else dom.set == "S"
              and abs(dom.K - paper.POINT_B_K) <= dispersion.K_NEAR
              and abs(dom.re) <= dispersion.OMEGA_ABOUT_ZERO)
        rule = ("set L and K_x = 0" if name == "A" else
                f"set S, |K_x - {paper.POINT_B_K:g}| <= {dispersion.K_NEAR:g}, |Omega_r| <= "
                f"{dispersion.OMEGA_ABOUT_ZERO:g}")
        out.append(Verdict(f"point {name} {p}: dominant chief", want, f"{dom.set} at K_x = "
                           f"{dom.K:.4f}, Omega_r = {dom.re:+.5f}", ok, rule, "8, 9"))
    return out


def _born_verdict(b) -> Verdict:
    claim = (f"M_t = {b['Mt']:g}: the short-wave S chief is the maximum born near K_x = 0, "
             "moving out along Q_t")
    if b["born"] is None:
        return Verdict(claim, None, "no located only-S point lies below them", False,
                       "a located birth below, then an S chief at every grid point above it, "
                       "K_x rising", "8")
    q, k = b["born"]
    ours = (f"born at Q_t = {q:.3f} with K_x = {k:.3f}; " + (
        f"at every grid point above it, K_x rising to {b['K_short']:.2f} at Q_t = "
        f"{b['Qt_short']:g}" if b["runs"] else "NOT without a gap, K_x rising, up to them"))
    return Verdict(claim, None, ours, b["runs"], "an S chief at every grid point above the "
                   "birth, K_x rising up to the short-wave points", "8")
