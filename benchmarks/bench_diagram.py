"""Benchmark: the stability map of figure 8 (15 x 27 points, M_t 2:5.5:0.25 x Q_t 10:140:5,
chief eigenvalues to 1e-4 in Omega_r, the rows' roots and the curves of figure 8) by the
newton chief search against the scan-and-Brent reference, serially and with `mpirun -n 2`,
all in the same run; then `neutral --Mt 4.75` by both methods.

Run: `.venv/bin/python -m benchmarks.bench_diagram [--resolution] [--curves]` or `make
bench` (about 4-6 minutes on 2 cores, most of it the scan reference; --curves adds the
curves of fig 8 located between grid neighbours, which takes far longer).

1. (--resolution only) the mesh: on 25 points spread over the grid each candidate mesh is
   compared with P4 on 48 cells; the coarsest one meeting 1e-4 (largest |dOmega_r| of the
   L and S chiefs and largest error estimate) should be the diagram default.
2. The map, each method in its own process (`fem-granular diagram ... --no-cache --json`,
   the rows' roots (and with --curves the curves) to XTOL in Q_t for both, so that their
   roots can be compared to 1e-6),
   serially and under `mpirun -n 2`: eigen solves per point (grid points, the rows' roots
   and the curves; summed over the ranks), newton's LU factorisations, wall time (the
   command's, including start-up) and the sweep's own time; the largest difference of the
   chiefs' Omega_r and of every root (rows' crossings and mode changes, the curves' points)
   between the methods; the ratios scan / newton. Where the largest root difference
   exceeds 1e-6, each method finds that root again with the row's Q_t brackets shifted by
   half a step (`neutral`): how far each moves is its own scatter there, printed beside the
   difference.
3. `fem-granular neutral --Mt 4.75 --xtol 1e-9` by both methods: wall time, eigen solves,
   the largest difference of the roots.

Targets (issue 14): >= 10x fewer eigen solves per point, >= 5x less wall time, roots within
1e-6 (map) and 1e-8 (neutral), neutral >= 5x faster. Each is printed as met or NOT met;
exit status 1 if the methods disagree (different chiefs or roots beyond the tolerances).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MT, QT = "2:5.5:0.25", "10:140:5"
XTOL = 1e-7
NEUTRAL_XTOL = 1e-9
METHODS = ("newton", "scan")
# The curves of fig 8 by root finding between grid neighbours (fem_granular.diagram.curves):
# --curves adds them (and their eigen solves) to the map; without, the map's roots are the
# rows' crossings and mode changes (the neutral curve and the L/S divide per M_t).
CURVES = "--curves" in sys.argv[1:]
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


def run(argv):
    t0 = time.perf_counter()
    proc = subprocess.run(argv, env=ENV, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv[:6])} ... failed: {proc.stderr.strip()[-800:]}")
    return wall, json.loads(proc.stdout)


def diagram(method, ranks, out):
    cli = [sys.executable, "-m", "fem_granular.cli.main", "diagram", "--Mt", MT, "--Qt", QT,
           "--out", str(out), "--no-cache", "--no-progress", "--files", "json",
           "--xtol", repr(XTOL), "--method", method, "--json"]
    if not CURVES:
        cli.append("--no-curves")
    argv = (["mpirun", "-n", str(ranks)] if ranks > 1 else []) + cli
    wall, summary = run(argv)
    data = json.loads((Path(out) / "diagram.json").read_text())
    st = data["stats"]
    curve_solves = data.get("curve_stats", {}).get("eigen_solves", 0)
    return {"wall": wall, "sweep": st["runtime_s"], "points": st["points"],
            "solves": st["eigen_solves"] + curve_solves, "grid_solves": st["eigen_solves"],
            "lus": st.get("factorisations", 0), "data": data}


def roots(data) -> dict:
    """{(kind, row or edge, set/from-to, n): Q_t} of every root of a diagram.json."""
    out = {}
    for row in data["rows"] or []:
        if not row:
            continue
        for i, c in enumerate(row["crossings"]):
            out[("crossing", row["Mt"], c["set"], i)] = c["Qt"]
        for w, cs in row["set_crossings"].items():
            for i, c in enumerate(cs):
                out[(f"{w}-crossing", row["Mt"], w, i)] = c["Qt"]
        for i, m in enumerate(row["mode_changes"]):
            out[("mode", row["Mt"], f"{m['from']}{m['to']}", i)] = m["Qt"]
    for curve, pts in (data.get("curve_points") or {}).items():
        for p in pts:
            out[("curve", curve, tuple(p["edge"]), p["along"])] = (p["Mt"], p["Qt"])
    return out


def compare(a, b):
    """(same status and L test everywhere, largest |dOmega_r|, largest root difference, root keys only
    in one of them, the root key of the largest difference, both methods' roots, the points
    where only one method has an S chief: [(M_t, Q_t, K_S, that method's index)])."""
    same, d_omega, where, only_S = True, 0.0, None, []
    for p, q in zip(a["points"], b["points"]):
        if p["status"] != "ok" or q["status"] != "ok":
            same = same and p["status"] == q["status"]
            continue
        if (p["S"] is None) != (q["S"] is None):
            only_S.append((p["Mt"], p["Qt"], (p["S"] or q["S"])["K"], 0 if p["S"] else 1))
            continue
        if p["L_is_chief"] != q["L_is_chief"]:
            same = False
            continue
        d = max(abs(p["K0"]["re"] - q["K0"]["re"]),
                abs(p["S"]["re"] - q["S"]["re"]) if p["S"] else 0.0)
        if d > d_omega:
            d_omega, where = d, (p["Mt"], p["Qt"])
    ra, rb = roots(a), roots(b)
    d_root, root_key = 0.0, None
    for k in set(ra) & set(rb):
        x, y = ra[k], rb[k]
        d = max(abs(x[0] - y[0]), abs(x[1] - y[1])) if isinstance(x, tuple) else abs(x - y)
        if d > d_root:
            d_root, root_key = d, k
    print(f"   (largest |dOmega_r| at (M_t, Q_t) = {where}; largest root difference: {root_key})")
    return same, d_omega, d_root, sorted(set(ra) ^ set(rb), key=str), root_key, ra, rb, only_S


_DENSE = {}


def dense_maxima(Mt, Qt, K, half=0.25, step=0.002):
    """K of the interior local maxima of the leading eigenvalue's Omega_r on a dense grid of
    full solves (the diagram's fine mesh, step 0.002 within `half` of K): independent of
    both searches, whose samples (the scan's 0.25, the sweep's 0.5) can straddle a shallow
    maximum."""
    import numpy as np

    from fem_granular.chiefs import KSearch
    from fem_granular.core import SWEEP_RESOLUTION, Material
    from fem_granular.diagram import make_search

    cfg = KSearch()
    if "spectrum" not in _DENSE:
        _DENSE["spectrum"] = make_search(SWEEP_RESOLUTION, Material(), cfg).spectrum
    spectrum = _DENSE["spectrum"]
    spectrum.set_point(Mt, Qt, Material())
    Ks = np.arange(max(cfg.delta, K - half), K + half, step)
    w = [spectrum.fine.solve(float(k), nev=cfg.nev, target=cfg.target)[0].omega.real for k in Ks]
    return [float(Ks[i]) for i in range(1, len(w) - 1) if w[i - 1] < w[i] >= w[i + 1]]


BIRTH_H = {"Mt": 1e-5, "Qt": 1e-4}   # either side of a "set S begins" point: the curves' tolerances


def birth_check(data, method):
    """The "set S begins" points located by bisection at K_S > 0.05 (a maximum born or
    vanishing inside the K range), checked by `dense_maxima` (within 0.15 of K_S) at
    BIRTH_H either side: a point is confirmed if exactly one side shows a maximum."""
    pts = [p for p in data["curve_points"]["S_boundary"]
           if p["method"] == "bisection" and p["K_S"] is not None and p["K_S"] > 0.05]
    off = []
    for p in pts:
        h = BIRTH_H[p["along"]]
        sides = [bool(dense_maxima(p["Mt"] + s, p["Qt"], p["K_S"], 0.15) if p["along"] == "Mt"
                      else dense_maxima(p["Mt"], p["Qt"] + s, p["K_S"], 0.15)) for s in (-h, h)]
        if sides[0] == sides[1]:
            off.append((round(p["Mt"], 5), round(p["Qt"], 4), "both" if sides[0] else "neither"))
    print(f"   {method}: {len(pts) - len(off)} of {len(pts)} \"set S begins\" points (bisection, "
          f"K_S > 0.05) confirmed by full solves every 0.002 in K (a maximum on exactly one side "
          f"at +-{BIRTH_H['Mt']:g} in M_t, +-{BIRTH_H['Qt']:g} in Q_t)"
          + (f"; not confirmed (maximum on which sides): {off}" if off else ""), flush=True)


def adjudicate(only_S) -> bool:
    """Print, for each point where one method alone has an S chief, what the dense grid
    shows; True if the method that has it is right at each (a maximum within two grid
    steps of its K_S)."""
    right = True
    for Mt, Qt, K, who in only_S:
        maxima = dense_maxima(Mt, Qt, K)
        real = any(abs(k - K) <= 0.004 for k in maxima)
        right = right and real
        print(f"   at ({Mt:g}, {Qt:g}) only {METHODS[who]} has an S chief (K_S = {K:.4f}); "
              f"full solves every 0.002 in K within 0.25 of it show "
              + (f"maxima at K = {', '.join(f'{k:.3f}' for k in maxima)}" if maxima else
                 "no maximum")
              + f": {METHODS[who]} is {'right' if real else 'WRONG'}")
    return right


def kinds(data) -> dict:
    """{(M_t, from-to, n): "crossing" | "merge"} of every mode change of a diagram.json."""
    return {(row["Mt"], f"{m['from']}{m['to']}", i): m["kind"]
            for row in data["rows"] or [] if row for i, m in enumerate(row["mode_changes"])}


def row_root(record, key):
    """The root of a `neutral --json` record matching a row key of `roots` (nearest Q_t
    of the same kind and sets), or None."""
    kind, _, sets, _ = key
    if kind == "mode":
        found = [m["Qt"] for m in record["mode_changes"] if f"{m['from']}{m['to']}" == sets]
    elif kind == "crossing":
        found = [c["Qt"] for c in record["crossings"] if c["set"] == sets]
    else:
        found = [c["Qt"] for c in record["set_crossings"].get(sets, [])]
    return found


def scatter(key, map_roots) -> dict:
    """Each method's own scatter at the root `key` (a row's root): the same root found again
    by `neutral` on that row with the Q_t brackets shifted by half a step, so that the
    continuation reaches it along other points; {method: |root again - root in the map|}."""
    lo, hi, step = (float(x) for x in QT.split(":"))
    out = {}
    for method in METHODS:
        _, rec = run([sys.executable, "-m", "fem_granular.cli.main", "neutral", "--Mt", repr(key[1]),
                      "--Qt-range", f"{lo + step / 2}:{hi - step / 2}", "--Qt-step", repr(step),
                      "--xtol", repr(XTOL), "--method", method, "--json"])
        again = row_root(rec, key)
        x = map_roots[method][key]
        out[method] = min((abs(q - x) for q in again), default=None)
    return out


def verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def map_benchmark() -> bool:
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for ranks in (1, 2):
            if ranks == 2 and shutil.which("mpirun") is None:
                print("   mpirun not found: no parallel measurement")
                continue
            for method in METHODS:
                r = diagram(method, ranks, Path(tmp) / f"{method}-{ranks}")
                results[(method, ranks)] = r
                n = r["points"]
                print(f"   {method:6s} {ranks} rank(s): wall {r['wall']:7.1f} s (sweep "
                      f"{r['sweep']:.1f} s), {r['solves']} eigen solves = "
                      f"{r['solves'] / n:.2f} per point (grid and rows' roots "
                      f"{r['grid_solves'] / n:.2f}, curves {(r['solves'] - r['grid_solves']) / n:.2f})"
                      + (f", {r['lus'] / n:.1f} LU factorisations per point" if r["lus"] else ""),
                      flush=True)
    ok = True
    for ranks in (1, 2):
        if ("newton", ranks) not in results:
            continue
        nw, sc = results[("newton", ranks)], results[("scan", ranks)]
        same, d_omega, d_root, only, key, ra, rb, only_S = compare(nw["data"], sc["data"])
        solves = (sc["solves"] / sc["points"]) / (nw["solves"] / nw["points"])
        wall = sc["wall"] / nw["wall"]
        print(f"\n   {ranks} rank(s), scan / newton: {solves:.1f}x eigen solves per point "
              f"(target >= 10: {verdict(solves >= 10)}), {wall:.1f}x wall time (target >= 5: "
              f"{verdict(wall >= 5)}), {sc['sweep'] / nw['sweep']:.1f}x sweep time")
        print("   same chiefs at every point: "
              + ("yes" if same and not only_S else
                 f"S chief at {len(only_S)} point(s) in one method only (below)" if same else "NO")
              + "; largest |dOmega_r| "
              f"{d_omega:.1e}; largest root difference {d_root:.1e} (target 1e-6: "
              f"{verdict(d_root <= 1e-6)})" + (f"; roots found by one method only: {only[:6]}"
                                                  if only else ""))
        # where the methods differ on an S chief's presence, the dense grid decides; a shallow
        # maximum that only newton's exact slope sees is a disagreement newton wins
        newton_right = adjudicate(only_S) and all(who == 0 for *_, who in only_S)
        ka, kb = kinds(nw["data"]), kinds(sc["data"])
        differ = sorted(k for k in set(ka) & set(kb) if ka[k] != kb[k])
        print("   same kind (crossing or merge) of every mode change: "
              + ("yes" if not differ else f"NO at {differ[:6]}"))
        ok = ok and same and newton_right and d_root <= 1e-6 and not only and not differ
        if ranks == 1 and d_root > 1e-6 and key is not None and key[0] != "curve":
            sc_ = scatter(key, {"newton": ra, "scan": rb})
            if None in sc_.values():
                print(f"   at {key}: the shifted bracketing did not find that root again")
            else:
                within = sc_["scan"] >= d_root / 3
                print(f"   at {key}, each method's own scatter (the root found again with the "
                      f"Q_t brackets shifted by half a step): newton {sc_['newton']:.1e}, scan "
                      f"{sc_['scan']:.1e}: the difference between the methods is "
                      + ("of the scan reference's own scatter" if within else
                         "NOT explained by the scan reference's scatter"))
    if ("newton", 2) in results:
        for method in METHODS:
            s, p = results[(method, 1)], results[(method, 2)]
            print(f"   {method}: serial / mpirun -n 2 wall {s['wall'] / p['wall']:.2f}x")
    if CURVES:
        print("\n   the births and deaths of the S chief's maximum, checked independently:")
        for method in METHODS:
            birth_check(results[(method, 1)]["data"], method)
    return ok


def neutral_benchmark() -> bool:
    out = {}
    for method in METHODS:
        wall, rec = run([sys.executable, "-m", "fem_granular.cli.main", "neutral", "--Mt", "4.75",
                         "--xtol", repr(NEUTRAL_XTOL), "--method", method, "--json"])
        out[method] = (wall, rec)
        print(f"   {method:6s}: wall {wall:5.1f} s (command's own {rec['runtime_s']:.1f} s), "
              f"{rec['eigen_solves']} eigen solves; crossings "
              + ", ".join(f"{c['Qt']:.9f} ({c['set']})" for c in rec["crossings"])
              + "; mode changes " + ", ".join(f"{m['Qt']:.9f}" for m in rec["mode_changes"]),
              flush=True)
    (wn, n), (ws, s) = out["newton"], out["scan"]
    pairs = [(a["Qt"], b["Qt"]) for key in ("crossings", "mode_changes")
             for a, b in zip(n[key], s[key])]
    same = all(len(n[k]) == len(s[k]) for k in ("crossings", "mode_changes"))
    d = max((abs(a - b) for a, b in pairs), default=0.0)
    print(f"   scan / newton: {ws / wn:.1f}x wall time (target >= 5: {verdict(ws / wn >= 5)}), "
          f"{s['runtime_s'] / n['runtime_s']:.1f}x own time, "
          f"{s['eigen_solves'] / n['eigen_solves']:.1f}x eigen solves; largest root difference "
          f"{d:.1e} (target 1e-8: {verdict(d <= 1e-8)}); same roots found: {'yes' if same else 'NO'}")
    return same and d <= 1e-8


def resolution_check() -> bool:
    from fem_granular.diagram import ACCURACY, grid, make_search
    from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution

    Mt, Qt = grid(MT, "M_t"), grid(QT, "Q_t")
    rows = sorted({0, 4, 8, 11, len(Mt) - 1})
    cols = sorted({0, 6, 13, 20, len(Qt) - 1})
    points = [(float(Mt[i]), float(Qt[j])) for i in rows for j in cols]

    def along(res):
        search, out, prev = make_search(res, Material()), [], None
        for Mt_, Qt_ in points:
            prev = search.at(Mt_, Qt_, neighbour=prev)
            out.append(prev)
        return out

    ref = along(Resolution(48, 4, 3.0))
    chosen = None
    for res in (Resolution(8, 4, 3.0), Resolution(12, 4, 3.0), Resolution(16, 4, 3.0)):
        diff, est, same = 0.0, 0.0, True
        for a, b in zip(along(res), ref):
            for x, y in ((a.L, b.L), (a.S, b.S)):
                if (x is None) != (y is None):
                    same = False
                elif x is not None:
                    diff, est = max(diff, abs(x.re - y.re)), max(est, x.error_estimate)
        good = diff <= ACCURACY and est <= ACCURACY and same
        chosen = chosen or (res if good else None)
        print(f"   P{res.degree} {res.cells:3d} cells: max |dOmega_r| {diff:.1e}, max error "
              f"estimate {est:.1e}, same chiefs {'yes' if same else 'NO'}")
    print(f"   coarsest meeting {ACCURACY:g}: {chosen}; the diagram default is {SWEEP_RESOLUTION}")
    return chosen == SWEEP_RESOLUTION


def main() -> int:
    ok = True
    if "--resolution" in sys.argv[1:]:
        print("1. resolution against P4 on 48 cells (25 sample points)")
        ok = resolution_check() and ok
    print(f"2. figure 8 map {MT} x {QT}, newton vs scan, rows' roots"
          + (" and curves" if CURVES else "") + f" to {XTOL:g} in Q_t", flush=True)
    ok = map_benchmark() and ok
    print(f"\n3. neutral --Mt 4.75 (roots to {NEUTRAL_XTOL:g}), newton vs scan", flush=True)
    ok = neutral_benchmark() and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
