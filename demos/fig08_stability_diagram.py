# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 8: the stability diagram in the $(M_t, Q_t)$ plane
#
# Contours of $\Omega_r$ of the two chief eigenvalues over $2 \le M_t \le 5.5$,
# $10 \le Q_t \le 140$ (paper, section 4, figure 8): set L (the leading eigenvalue at
# $K_x = 0$ where that is a local maximum of $\Omega_r(K_x)$; thick grey) and set S (the
# largest local maximum at $K_x > 0$; thin blue), each drawn only where it exists. The
# paper's curves are located by root finding between grid neighbours
# (fem_granular.diagram.curves), not read off the grid: the zero contours of L-C (thick)
# and S-C (thin), the L/S divide (thin dashed), the curve where set S begins (heavy dashed)
# and the edge of the zone where only set S exists (heavy dash-dotted). Points A and B and
# the critical points the paper quotes in section 4 are marked and compared in a table.
#
# Run: `.venv/bin/python demos/fig08_stability_diagram.py [--out results/]`. The first run
# computes the 15 x 27 grid and about 150 grid edges' curve points (`mpirun -n 2 fem-granular
# diagram` when mpirun is there, else serially), the M_t = 3.35 neutral line, five
# reference checks on 48 cells and the short-wave points again with K_x <= 4: a few minutes
# on 2 cores. A repeated run reads every grid point, row and curve edge from OUT/cache
# (keyed by all its inputs). `--quick`: an 8 x 14 grid, curves to a 10x coarser tolerance.
# Part of `fem-granular reproduce`.
#
# Resolution: P4/P3 elements on 16 cells, grading 3 (fem_granular.core.parameters.SWEEP_RESOLUTION);
# each chief carries the error estimate of its value against half the cells, and the chiefs
# at five points and three curve points are computed again on 48 cells in this run
# (self-convergence, printed below).

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.paper import POINT_A, POINT_B
from fem_granular.diagram import (ACCURACY, Diagram, grid, make_search, plot_fig08, sweep, sweep_mpirun, write_outputs)
from fem_granular.diagram import PAPER_K_MAX, XTOL, Line, locate, locate_on
from fem_granular.chiefs import KSearch, neutral
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution
from fem_granular.studies import run_scene
from fem_granular.studies import Session

MT_GRID, QT_GRID = "2:5.5:0.25", "10:140:5"
MT_QUICK, QT_QUICK = "2:5.5:0.5", "10:140:10"
# The paper's critical values (section 4 text and the captions of figs 10-11): (M_t, Q_t,
# what, our curve, "Qt" if read along Q_t at that M_t, "Mt" along M_t at that Q_t).
PAPER = [
    (4.75, 51.31, "S-C reaches zero (Q_tc1, point B)", "S_zero", "Qt"),
    (4.75, 68.80, "L-C reaches zero (fig 10c b')", "L_zero", "Qt"),
    (4.75, 79.30, "L-C has vanished (fig 10c c')", "only_S", "Qt"),
    (4.75, 114.29, "L-C reappears (fig 10c e')", "only_S", "Qt"),
    (4.75, 126.45, "stationary -> layer mode (Q_tc2, f')", "divide", "Qt"),
    (3.35, 26.24, "L-C reaches zero (fig 10b a')", "L_zero", "Qt"),
    (3.35, 30.32, "L-C = S-C, lower branch (b')", "divide", "Qt"),
    (3.35, 49.56, "L-C = S-C, upper branch (d')", "divide", "Qt"),
    (3.35, 58.31, "S-C has disappeared (f')", "S_boundary", "Qt"),
    (2.75, 15.74, "L-C reaches zero (fig 10a b')", "L_zero", "Qt"),
    (2.75, 46.65, "S-C has blended into L-C (e')", "S_boundary", "Qt"),
    (3.10, 46.67, "S-C is born (fig 11 b')", "S_boundary", "Mt"),
    (3.32, 46.67, "S-C becomes dominant (fig 11 c')", "divide", "Mt"),
    (4.56, 46.67, "dominant reaches zero (fig 11 e')", "S_zero", "Mt"),
]
LINE_MT = 3.35          # not a grid row: its roots by neutral() along Q_t
CHECK_POINTS = (POINT_A, POINT_B, (2.0, 140.0), (3.35, 30.0), (5.5, 140.0))
REFERENCE = Resolution(cells=48, degree=4, grading=3.0)
PAPER_SEARCH = KSearch(K_max=PAPER_K_MAX, K_limit=PAPER_K_MAX)
# -


# ## Computation
#
# The grid sweep with its curves (in parallel through the CLI when `ranks` > 1), the
# M_t = 3.35 line, the self-convergence checks (chiefs at CHECK_POINTS and one point of
# each zero contour and of the divide, on 48 cells) and the short-wave points recomputed
# with K_x searched on [0, 4] only.

def compute(Mt_values, Qt_values, resolution=SWEEP_RESOLUTION, material=Material(),
            cache_dir=None, ranks=1, workdir=None, check_points=(), xtol_scale=1.0,
            line_Mt=LINE_MT):
    t0 = time.perf_counter()
    diagram = None
    if ranks > 1 and xtol_scale == 1.0:
        diagram = sweep_mpirun(Mt_values, Qt_values, material, resolution, cache_dir, ranks,
                               workdir, curves=True)
    parallel = diagram is not None and diagram.curves is not None
    if not parallel:
        diagram = sweep(Mt_values, Qt_values, material, resolution, cache_dir=cache_dir,
                        roots=True, progress=False)
        diagram.curves = locate(diagram, cache_dir=cache_dir, xtol_scale=xtol_scale).as_dict()
    t_grid = time.perf_counter() - t0
    search = make_search(resolution, material)
    line = neutral(search, line_Mt, Qt_values, material, xtol=1e-4) if line_Mt else None
    checks, curve_checks = [], []
    if check_points:
        ref = make_search(REFERENCE, material)
        for Mt, Qt in check_points:
            ours, theirs = search.at(Mt, Qt, material), ref.at(Mt, Qt, material)
            diffs = [abs(a.re - b.re) for a, b in ((ours.L, theirs.L), (ours.S, theirs.S))
                     if a is not None and b is not None]
            same = ((ours.L is None) == (theirs.L is None)
                    and (ours.S is None) == (theirs.S is None))
            checks.append({"Mt": Mt, "Qt": Qt, "max_diff": max(diffs) if diffs else 0.0,
                           "same_structure": same})
        curve_checks = _curve_checks(diagram, ref, material)
    short = _short_wave(diagram, material)
    points = {"A": search.at(*POINT_A, material), "B": search.at(*POINT_B, material)}
    return {"diagram": diagram, "line": line, "points": points, "checks": checks,
            "curve_checks": curve_checks,
            "short": short, "parallel": parallel, "ranks": ranks if parallel else 1,
            "grid_s": t_grid, "runtime_s": time.perf_counter() - t0}


def _curve_checks(diagram, ref, material):
    """One Q_t-line point of L_zero, S_zero and the divide (brentq ones) located again on
    the reference mesh: |Delta Q_t|."""
    out = []
    for name in ("L_zero", "S_zero", "divide"):
        pts = [p for p in diagram.curves["curve_points"][name]
               if p["along"] == "Qt" and p["method"] == "brentq"]
        if not pts:
            continue
        p = min(pts, key=lambda p: abs(p["Mt"] - POINT_B[0]) + abs(p["Qt"] - POINT_B[1]) / 40)
        lo, hi = p["bracket"]
        ends = {q: ref.at(p["Mt"], q, material) for q in (lo, hi)}
        found = locate_on(Line(ref, "Qt", p["Mt"], material, ends), name, lo, hi, XTOL)
        if found is not None:
            out.append({"curve": name, "Mt": p["Mt"], "Qt": p["Qt"], "Qt_ref": found[0]})
    return out


def _short_wave(diagram, material):
    """The grid points whose S chief lies beyond PAPER_K_MAX, and their chiefs again with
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
                        "K0_re": c.K0.re, "L_is_chief": c.L_is_chief,
                        "limited": {"L": r.L.re if r.L else None, "S": (r.S.K, r.S.re)
                                    if r.S else None,
                                    "rises": any("still rises" in n for n in r.notes)}})
    return out


# ## What the run shows, measured

def crossing(curves, name, along, value, near):
    """Our curve `name` where it crosses M_t = value (along="Qt") or Q_t = value ("Mt"):
    (coordinate, how) nearest `near`; how is "root found" when a located point lies on that
    line, else "interpolated" between the two root-found points around it."""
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


def at_end(p, settings) -> bool:
    """A located point within two tolerances of its bracket's end: the line's evaluations
    and the grid's record at that end disagree about the event (see the report)."""
    x = p["Qt"] if p["along"] == "Qt" else p["Mt"]
    tol = settings["xtol_Qt"] if p["along"] == "Qt" else settings["xtol_Mt"]
    return min(abs(x - b) for b in p["bracket"]) < 2 * tol


def ours_for(data, Mt, Qt, name, along):
    line = data["line"]
    if line is not None and along == "Qt" and Mt == line.Mt:
        if name == "L_zero":
            cands = line.set_crossings.get("L", [])
            hits = [c.Qt for c in cands]
        elif name == "divide":
            hits = [m.Qt for m in line.mode_changes]
        else:
            hits = []
        if hits:
            return min(hits, key=lambda q: abs(q - Qt)), "root found (M_t line)"
    return crossing(data["diagram"].curves, name, along, Mt if along == "Qt" else Qt,
                    Qt if along == "Qt" else Mt)


def growth_along_Qt(d):
    """Per M_t row: whether the dominant Omega_r rises with Q_t; where it does not, its
    largest value and where, and its last value."""
    dom = d.field("dominant")
    out = []
    for i, Mt in enumerate(d.Mt):
        v = dom[i]
        if v.count() < 2:
            continue
        vals = np.ma.filled(v, np.nan)
        ok = bool(np.all(np.diff(vals[~np.isnan(vals)]) > 0))
        k = int(np.nanargmax(vals))
        out.append({"Mt": float(Mt), "rises": ok, "max": float(vals[k]), "Qt_max": float(d.Qt[k]),
                    "last": float(vals[~np.isnan(vals)][-1]), "Qt_last": float(d.Qt[-1])})
    return out


def plot(data, path):
    d = data["diagram"]
    paper = [(m, q, t) for m, q, t, _, _ in PAPER]
    plot_fig08(d, path, paper=paper,
               title=f"Figure 8: stability diagram ({len(d.Mt)} x {len(d.Qt)} points)")


def scene(out: Path, session: Session, quick: bool = False) -> str:
    t_scene = time.perf_counter()
    Mt = grid(MT_QUICK if quick else MT_GRID, "M_t")
    Qt = grid(QT_QUICK if quick else QT_GRID, "Q_t")
    workdir = out / "fig08_diagram"
    data = compute(Mt, Qt, cache_dir=out / "cache", ranks=2, workdir=workdir,
                   check_points=() if quick else CHECK_POINTS,
                   xtol_scale=10.0 if quick else 1.0)
    d = data["diagram"]
    workdir.mkdir(parents=True, exist_ok=True)
    write_outputs(d, workdir, ("diagram.json",))
    plot(data, out / "fig08_stability_diagram.png")
    files.write_csv(out / "fig08_stability_diagram.csv", Diagram.CSV_HEADER, d.csv_rows())
    return report(data, Mt, Qt, quick, time.perf_counter() - t_scene)


def report(data, Mt, Qt, quick, runtime):
    d = data["diagram"]
    st, cst = d.stats, d.curves.get("curve_stats", {})
    err = d.max_error_estimate()
    degree = d.resolution.degree
    cur, pts = d.curves["curves"], d.curves["curve_points"]
    lines = [
        "## Figure 8: stability diagram", "",
        "![fig08](fig08_stability_diagram.png)", "",
        f"Data: `fig08_stability_diagram.csv` ({len(Mt)} x {len(Qt)} points, M_t "
        f"{Mt[0]:g}-{Mt[-1]:g}, Q_t {Qt[0]:g}-{Qt[-1]:g}); the located curves in "
        "`fig08_diagram/diagram.json` (\"curves\": L_zero, S_zero, divide, S_boundary, only_S; "
        "\"curve_points\" with each point's bracket, method and residual). "
        f"P{degree}/P{degree - 1} on {d.resolution.cells} cells, grading "
        f"{d.resolution.grading:g}; K_x scanned on [0, {d.search.K_max:g}] step "
        f"{d.search.K_step:g}, maxima to {d.search.xtol:g} in K_x.",
        f"Curves: located between grid neighbours on {cst.get('edges', 0)} grid edges "
        f"({cst.get('located', 0)} computed, {cst.get('cached', 0)} from the cache): zeros "
        "and L = S crossings by brentq, existence boundaries by bisection or, where the L "
        "chief appears or vanishes, by brentq on the L test's margin, to "
        f"{d.curves['curve_settings']['xtol_Qt']:g} in Q_t along Q_t lines and "
        f"{d.curves['curve_settings']['xtol_Mt']:g} in M_t along M_t lines. Points (by "
        "brentq): " + ", ".join(
            f"{k} {len(v)} ({sum(p['method'] == 'brentq' for p in pts.get(k, []))})"
            for k, v in cur.items()) + ".",
        f"Time: grid and curves {data['grid_s']:.1f} s on {data['ranks']} rank(s) "
        f"({'mpirun' if data['parallel'] else 'serial'}; {st['computed']} points computed, "
        f"{st['cached']} from the cache); scene {runtime:.1f} s.",
        f"Self-convergence: every chief's Omega_r against half the cells "
        f"({d.resolution.cells // 2}): largest error estimate {err:.1e}; target accuracy "
        f"{ACCURACY:g}.",
    ]
    if data["checks"]:
        worst = max(c["max_diff"] for c in data["checks"])
        same = all(c["same_structure"] for c in data["checks"])
        lines.append(
            f"Against P{REFERENCE.degree} on {REFERENCE.cells} cells at "
            + ", ".join(f"({c['Mt']:g}, {c['Qt']:g})" for c in data["checks"])
            + f": largest |Delta Omega_r| of the chiefs {worst:.1e}; the same chiefs exist on "
            f"both meshes at {'every point' if same else 'NOT every point'}.")
    if data["curve_checks"]:
        lines.append("Curve points located again on 48 cells: " + "; ".join(
            f"{c['curve']} at M_t = {c['Mt']:g}: Q_t {c['Qt']:.4f} vs {c['Qt_ref']:.4f} "
            f"(|Delta| {abs(c['Qt'] - c['Qt_ref']):.1e})" for c in data["curve_checks"]) + ".")
    if d.failures():
        lines.append(f"**Failed points ({len(d.failures())}):** " + "; ".join(
            f"({f['Mt']:g}, {f['Qt']:g}): {f['error']}" for f in d.failures()))
    for note in d.curves.get("curve_notes", [])[:5]:
        lines.append(f"Note (curves): {note}")
    lines += _paper_table(data) + [""] + _structure(data)
    return "\n".join(lines)


def _paper_table(data):
    out = ["", "Critical points the paper quotes (diamonds in the figure; B is one of them):", "",
           "| M_t | Q_t | paper | our curve | ours | difference | how |",
           "|---|---|---|---|---|---|---|"]
    for Mt_p, Qt_p, text, name, along in PAPER:
        hit = ours_for(data, Mt_p, Qt_p, name, along)
        p_val = Qt_p if along == "Qt" else Mt_p
        where = f"Q_t at M_t = {Mt_p:g}" if along == "Qt" else f"M_t at Q_t = {Qt_p:g}"
        if hit is None:
            out.append(f"| {Mt_p:g} | {Qt_p:g} | {text} | {name} | not found ({where}) | - | - |")
            continue
        v, how = hit
        out.append(f"| {Mt_p:g} | {Qt_p:g} | {text} | {name} | {where}: {v:.3f} | "
                   f"{100 * (v - p_val) / p_val:+.2f} % | {how} |")
    out.append("")
    out.append("The entries from figs 10-11 (a', b', ...) are the Q_t or M_t of the curves "
               "the paper drew at each stage (its captions), not located events.")
    return out


def _structure(data):
    d = data["diagram"]
    cur = d.curves["curves"]
    lines = []
    growth = growth_along_Qt(d)
    falling = [g for g in growth if not g["rises"]]
    if falling:
        lines.append("The paper: \"the growth rate increases with increased energy\". Along Q_t "
                     "the dominant Omega_r does not rise everywhere: " + "; ".join(
                         f"at M_t = {g['Mt']:g} it peaks at {g['max']:.3f} (Q_t = "
                         f"{g['Qt_max']:g}) and ends at {g['last']:.3f} (Q_t = {g['Qt_last']:g})"
                         for g in falling) + ".")
    elif growth:
        lines.append("The dominant Omega_r rises with Q_t on every M_t row (the paper: the "
                     "growth rate increases with energy).")
    for name, text in (("S_boundary", "set S begins"), ("only_S", "only set S exists")):
        lines.append(f"Curve where {text}: {len(cur[name])} located points" + (
            f", M_t {min(p[0] for p in cur[name]):.3f}-{max(p[0] for p in cur[name]):.3f}, "
            f"Q_t {min(p[1] for p in cur[name]):.2f}-{max(p[1] for p in cur[name]):.2f}."
            if cur[name] else " (none in this range)."))
    ends = [(name, p) for name, pts in d.curves["curve_points"].items() for p in pts
            if at_end(p, d.curves["curve_settings"])]
    if ends:
        lines.append(
            f"{len(ends)} located point(s) converge to a grid point at the end of their "
            "bracket: " + ", ".join(f"{n} at ({p['Mt']:.4g}, {p['Qt']:.4g})" for n, p in ends)
            + ". There the chiefs evaluated on the line within the tolerance of that grid "
            "point disagree with the grid point's own record about the event (the chief "
            "finder's answer depends on the point it continues from), so the event is "
            "located at the grid point, not to the tolerance.")
    else:
        lines.append("Every located point lies strictly inside its bracket (no disagreement "
                     "between a line's evaluations and the grid's records).")
    short = data["short"]
    if short:
        far = max(short, key=lambda s: s["K_S"])
        Ms = sorted({s["Mt"] for s in short})
        Qs = sorted({s["Qt"] for s in short})
        none_L = sum(1 for s in short if not s["L_is_chief"])
        lim = [s["limited"] for s in short]
        no_chief = sum(1 for x in lim if x["L"] is None and x["S"] is None)
        rises = sum(1 for x in lim if x["rises"])
        lines.append(
            f"Short waves (hatched): at {len(short)} grid points ({_span('M_t', Ms)}, "
            f"{_span('Q_t', Qs)}) the S chief lies beyond K_x = {PAPER_K_MAX:g}, the largest "
            f"K_x the paper names (figs 16-17), up to K_x = {far['K_S']:.2f} (Omega_r = "
            f"{far['re']:.3f}) at ({far['Mt']:g}, {far['Qt']:g}). K_x = 0 is "
            + ("a local minimum at all of them (only set S)" if none_L == len(short) else
               f"a local minimum at {none_L} of them") + ". " + _born_at_zero(d, short)
            + f" Searched on [0, {PAPER_K_MAX:g}] only, these points have no chief at "
            f"{no_chief} of {len(short)} (Omega_r still rising at K_x = {PAPER_K_MAX:g} at "
            f"{rises}). The paper's text mentions no chief beyond K_x = 4.")
    a, b = data["points"]["A"], data["points"]["B"]
    for name, p, c, paper in (("A", POINT_A, a, "layer mode, K_x = 0"),
                              ("B", POINT_B, b, "stationary mode at K_x = 2.2, Omega_r about 0")):
        if c is not None and c.dominant is not None:
            lines.append(f"Point {name} {p}: dominant {c.dominant.set} at K_x = "
                         f"{c.dominant.K:.4f}, Omega_r = {c.dominant.re:+.5f} (paper: {paper}).")
    return lines


def _born_at_zero(d, short):
    """Whether, on each M_t row holding short-wave points, the S chief runs without a gap
    from a located only-S point (where it is born at K_x near 0) up to them with K_S rising
    along Q_t: the sentence saying so, or saying where it does not hold."""
    out = []
    for Mt in sorted({s["Mt"] for s in short}):
        i = int(np.flatnonzero(np.isclose(d.Mt, Mt))[0])
        born = [p for p in d.curves["curve_points"]["only_S"]
                if p["along"] == "Qt" and p["Mt"] == Mt and p["K_S"] is not None]
        q_short = min(s["Qt"] for s in short if s["Mt"] == Mt)
        born = [p for p in born if p["Qt"] < q_short]
        if not born:
            out.append(f"at M_t = {Mt:g} no located only-S point lies below them")
            continue
        b = max(born, key=lambda p: p["Qt"])
        Ks = [(float(q), c.S.K if c.S else None) for q, c in
              ((q, d.chiefs(i, j)) for j, q in enumerate(d.Qt)) if b["Qt"] < q]
        run = [k for _, k in Ks]
        rise = [k for q, k in Ks if q <= q_short]
        ok = all(k is not None for k in run) and all(np.diff([b["K_S"]] + rise) > 0)
        out.append(f"at M_t = {Mt:g} the S chief is born at Q_t = {b['Qt']:.3f} with K_x = "
                   f"{b['K_S']:.3f} and " + (f"exists at every grid point above it, K_x rising "
                   f"to {rise[-1]:.2f} at Q_t = {q_short:g} (the same maximum moving out to "
                   "short waves)" if ok else "does NOT run without a gap, K_x rising, up to "
                   "the short-wave points"))
    return "Along Q_t: " + "; ".join(out) + "."


def _span(name, values):
    return (f"{name} = {values[0]:g}" if values[0] == values[-1]
            else f"{name} {values[0]:g}-{values[-1]:g}")


if __name__ == "__main__":
    run_scene(scene)
