"""The flat and the moving free surface side by side (figure 27, demos/fig27_moving_surface.py).

On the same operating points, for both surfaces: figure 8's diagram (fem_granular.diagram.sweep,
`surface=`), the neutral points along lines of constant M_t (fem_granular.chiefs.neutral_line.neutral),
figure 9's dispersion relations at points A and B (Session.dispersion), the column mass
balance of the leading eigenvectors there (fem_granular.eigen.moving_surface.mass_balance), the
dominant mode's profile at B, and checks of the moving surface's chiefs against a finer
resolution and against the flat surface's K search.

K search of the moving surface (SEARCH): a moving surface has a branch that rises toward 0
from below as K_x grows (a relaxing short surface wave), which would extend the flat search
to its K_limit at every point without finding a maximum; so K_x is scanned on a fixed range
without extension, wide enough for the S maxima of the dilute corner, and the checks say how
far that is from the flat search.

`verdicts` says what the comparison finds: mass conserved by the moving surface, the layer
mode's set L gone, points stabilised and none destabilised, the onset delayed along the
lines, the flat onset against the paper's, the holdup mode damped at finite K_x, and the
checks within the grid's error estimate.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from fem_granular.chiefs import KSearch, k_grid, neutral
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution, paper
from fem_granular.core.paper import POINT_A, POINT_B
from fem_granular.diagram import grid, make_search, sweep
from fem_granular.eigen import mass_balance
from fem_granular.studies.session import Session
from fem_granular.studies.verdicts import Verdict, compare

SURFACES = ("flat", "moving")
SEARCH = {"flat": KSearch(), "moving": KSearch(K_max=9.0, K_limit=9.0)}
LINES_MT = (3.0, 4.75)
CHECK_POINTS = (POINT_A, POINT_B, (2.0, 140.0), (5.5, 140.0))
REFERENCE = Resolution(cells=48, degree=4, grading=3.0)
# Figure 8's grid, the dispersion relations' K_x and the neutral lines' Q_t; and --quick's.
GRIDS = {False: {"Mt": "2:5.5:0.25", "Qt": "10:140:5", "K": "0:4:0.05", "lines_Qt": "10:140:10"},
         True: {"Mt": "2:5.5:1.0", "Qt": "10:130:20", "K": "0:4:0.2", "lines_Qt": "10:130:20"}}
MASS_CONSERVED = 1e-10      # a mass balance defect at round-off


def _leading_mass(session, Mt, Qt, K, surface):
    """The mass balance of the leading converged eigenpair that has a solids fraction (at
    K_x = 0 the U shear mode, v' = 0, may lead; it has no mass to balance)."""
    for e in session.eigenvalues(Mt, Qt, K, vectors=True, surface=surface):
        b = mass_balance(e.mode, K)
        if e.converged and b["residual"] is not None:
            return {"omega": e.omega, "residual": b["residual"], "eta": b["eta"]}
    return None


def _pattern(session, Mt, Qt, K, label, surface, ny=121):
    """The leading mode's v' profile (and eta) at K, on ny uniform heights."""
    e = session.leading(Mt, Qt, K, vectors=True, surface=surface)
    Y = np.linspace(0.0, 1.0, ny)
    nu = e.mode.fields(Y)["nu"]
    return {"K": K, "omega": e.omega, "Y": Y, "nu": nu, "eta": e.mode.eta, "set": label}


def compute(session=None, quick=False, cache_dir=None, **overrides) -> dict:
    """The scene's comparison: figure 8's grid and every check point (`quick`: GRIDS[True]
    and the check points A and B); `overrides` go to compare_surfaces."""
    g = GRIDS[bool(quick)]
    args = {"Mt_values": grid(g["Mt"], "M_t"), "Qt_values": grid(g["Qt"], "Q_t"),
            "Ks": k_grid(g["K"]), "lines_Qt": list(grid(g["lines_Qt"], "Q_t")),
            "check_points": CHECK_POINTS[:2] if quick else CHECK_POINTS}
    return compare_surfaces(**{**args, **overrides}, cache_dir=cache_dir, session=session)


def compare_surfaces(Mt_values, Qt_values, Ks, lines_Qt, lines_Mt=LINES_MT,
                     check_points=CHECK_POINTS, resolution=SWEEP_RESOLUTION, material=Material(),
                     cache_dir=None, session=None):
    """Both surfaces on the grid Mt_values x Qt_values (diagrams), along M_t = each of
    lines_Mt over lines_Qt (neutral lines), at A and B over Ks (dispersion, chiefs, mass
    balances at K_x = 0 and at each dominant K_x, the pattern at B), and the moving chiefs
    at check_points against REFERENCE and against the flat search (none if empty). Returns
    a dict keyed by part, with (surface, ...) keys inside, and the wall time of each part."""
    session = session or Session()
    t0 = time.perf_counter()
    times, diagrams, searches, lines = {}, {}, {}, {}
    for s in SURFACES:
        t = time.perf_counter()
        diagrams[s] = sweep(Mt_values, Qt_values, material, resolution, SEARCH[s],
                            cache_dir=cache_dir, roots=False, progress=False, surface=s)
        times[f"diagram_{s}"] = time.perf_counter() - t
        searches[s] = make_search(resolution, material, SEARCH[s], surface=s)
    t = time.perf_counter()
    for s in SURFACES:
        for Mt in lines_Mt:
            lines[s, Mt] = neutral(searches[s], Mt, lines_Qt, material, xtol=1e-3)
    times["neutral"] = time.perf_counter() - t
    t = time.perf_counter()
    points = {"A": POINT_A, "B": POINT_B}
    disp, mass, chiefs = {}, {}, {}
    for name, (Mt, Qt) in points.items():
        for s in SURFACES:
            disp[s, name] = session.dispersion(Mt, Qt, Ks, material, surface=s)
            chiefs[s, name] = searches[s].at(Mt, Qt, material)
        Ks_mass = {0.0} | {chiefs[s, name].dominant.K for s in SURFACES
                           if chiefs[s, name].dominant is not None}
        for K in sorted(Ks_mass):
            for s in SURFACES:
                mass[s, name, K] = _leading_mass(session, Mt, Qt, K, s)
    # the dominant chief's mode at B; without a chief, the leading mode at the other
    # surface's dominant K_x
    patterns = {}
    for s in SURFACES:
        own = chiefs[s, "B"].dominant
        other = chiefs[[o for o in SURFACES if o != s][0], "B"].dominant
        if own is not None:
            patterns[s] = _pattern(session, *POINT_B, own.K, f"set {own.set}", s)
        elif other is not None:
            patterns[s] = _pattern(session, *POINT_B, other.K, "no chief: leading", s)
    times["dispersion_patterns"] = time.perf_counter() - t
    t = time.perf_counter()
    checks = {"resolution": [], "search": []}
    if check_points:
        refs = {"resolution": make_search(REFERENCE, material, SEARCH["moving"], surface="moving"),
                "search": make_search(resolution, material, SEARCH["flat"], surface="moving")}
        for Mt, Qt in check_points:
            ours = searches["moving"].at(Mt, Qt, material)
            for what, ref in refs.items():
                theirs = ref.at(Mt, Qt, material)
                diffs = [abs(a.re - b.re) for a, b in ((ours.L, theirs.L), (ours.S, theirs.S))
                         if a is not None and b is not None]
                same = ((ours.L is None) == (theirs.L is None)
                        and (ours.S is None) == (theirs.S is None))
                checks[what].append({"Mt": Mt, "Qt": Qt, "max_diff": max(diffs) if diffs else 0.0,
                                     "same_structure": same})
    times["checks"] = time.perf_counter() - t
    return {"diagrams": diagrams, "lines": lines, "dispersion": disp, "mass": mass,
            "chiefs": chiefs, "patterns": patterns, "checks": checks,
            "K": np.asarray(Ks), "times": times, "runtime_s": time.perf_counter() - t0}


# ---- the report's data ---------------------------------------------------------------------
MASS_HEADER = ["point", "K_x", "flat: Omega", "flat: mass balance defect", "moving: Omega",
               "moving: mass balance defect", "moving: abs(eta)"]


def csv_rows(d) -> list:
    """The rows of fig27_moving_surface.csv: every grid point of both diagrams."""
    rows = []
    for s in SURFACES:
        for i, Mt in enumerate(d[s].Mt):
            for j, Qt in enumerate(d[s].Qt):
                c = d[s].chiefs(i, j)
                L, S = (c.L, c.S) if c else (None, None)
                rows.append([s, Mt, Qt, L.re if L else "", S.re if S else "", S.K if S else "",
                             c.dominant.set if c and c.dominant else ""])
    return rows


def mass_rows(data) -> list:
    def omega(r):
        return f"{r['omega'].real:+.5f}{r['omega'].imag:+.4f}i" if r else "-"

    rows = []
    for name, K in sorted({(n, K) for (_, n, K) in data["mass"]}):
        f, m = data["mass"].get(("flat", name, K)), data["mass"].get(("moving", name, K))
        rows.append([name, f"{K:.3f}", omega(f), f"{f['residual']:.2e}" if f else "-", omega(m),
                     f"{m['residual']:.2e}" if m else "-", f"{abs(m['eta']):.3f}" if m else "-"])
    return rows


def largest_text(data, s, name) -> str:
    d = data["dispersion"][s, name]
    k = int(np.argmax([e.re for e in d.leading]))
    e = d.leading[k]
    return (f"{s}: largest Omega_r {e.re:+.5f} at K_x = {d.K[k]:.2f} ("
            + ("standing" if e.im == 0 else f"|Omega_i| = {abs(e.im):.3f}") + ")")


def pattern_text(s, p) -> str:
    text = f"{s} ({p['set']} at K_x = {p['K']:.3f}): Omega = {p['omega'].real:+.5f}" \
        f"{p['omega'].imag:+.4f}i"
    if p["eta"] is not None:
        text += f", |eta| / max|v'| = {abs(p['eta']) / np.max(np.abs(p['nu'])):.3f}"
    return text + "."


def runtime_text(data) -> str:
    d, t = data["diagrams"], data["times"]
    return (f"Run time {data['runtime_s']:.1f} s: diagrams {t['diagram_flat']:.1f} s (flat; "
            f"{d['flat'].stats['cached']} points from the cache) and {t['diagram_moving']:.1f} s "
            f"(moving; {d['moving'].stats['cached']} from the cache), neutral lines "
            f"{t['neutral']:.1f} s, dispersion, mass and patterns {t['dispersion_patterns']:.1f} "
            f"s, checks {t['checks']:.1f} s.")


def dispersion_text(data, name) -> str:
    return "; ".join(largest_text(data, s, name) for s in SURFACES)


# ---- what the comparison finds ------------------------------------------------------------
def grid_counts(d) -> dict:
    """Where each set is chief and where the dominant chief is unstable, over a diagram."""
    unstable = np.ma.filled(d.field("dominant") > 0, False)
    return {"L": int(d.field("L").count()), "S": int(d.field("S").count()),
            "unstable": unstable, "n": len(d.Mt) * len(d.Qt)}


def chief_text(c) -> str:
    if c is None:
        return ("no chief (no local maximum of Omega_r at K_x > 0 in the scan, and K_x = 0 is "
                "not one)")
    kind = "standing" if c.im == 0.0 else f"travelling, |Omega_i| = {abs(c.im):.4f}"
    return f"set {c.set} at K_x = {c.K:.3f}, Omega_r = {c.re:+.5f} ({kind})"


def crossings_text(line) -> str:
    if not line.crossings:
        return "no zero of the dominant Omega_r"
    return ", ".join(f"Q_t = {c.Qt:.2f} (set {c.set}, K_x = {c.K:.3f})" for c in line.crossings)


def _unstable(c) -> bool:
    return c is not None and c.re > 0


def verdicts(data) -> list[Verdict]:
    flat, moving = (grid_counts(data["diagrams"][s]) for s in SURFACES)
    uf, um = flat["unstable"], moving["unstable"]
    defects = [m["residual"] for (s, _, _), m in data["mass"].items() if s == "moving" and m]
    out = [Verdict(claim="The moving surface's leading modes conserve mass (column mass balance)",
                   ours=f"largest defect {max(defects):.2e}" if defects else "-",
                   holds=bool(defects) and max(defects) <= MASS_CONSERVED,
                   rule=f"defect at most {MASS_CONSERVED:g} (round-off)", figure="mass table"),
           Verdict(claim="Set L (the layer mode, K_x = 0 a maximum of Omega_r) disappears with "
                         "the moving surface", ours=f"chief at {flat['L']} of {flat['n']} grid "
                   f"points flat, {moving['L']} moving", holds=moving["L"] == 0 < flat["L"],
                   rule="no L chief with the moving surface, some with the flat", figure="8"),
           Verdict(claim="The moving surface stabilises and destabilises nowhere (dominant "
                         "Omega_r > 0)", ours=f"unstable at {int(uf.sum())} points flat, "
                   f"{int(um.sum())} moving; {int((uf & um).sum())} in both, "
                   f"{int((uf & ~um).sum())} only flat, {int((~uf & um).sum())} only moving",
                   holds=not (~uf & um).any(), rule="no point unstable only with the moving "
                   "surface", figure="8")]
    for Mt in sorted({m for _, m in data["lines"]}):
        lf, lm = data["lines"]["flat", Mt], data["lines"]["moving", Mt]
        a, b = (line.crossings[0] if line.crossings else None for line in (lf, lm))
        ours = f"flat {crossings_text(lf)}; moving {crossings_text(lm)}"
        if a and b:
            ours += (f"; the first moves by {b.Qt - a.Qt:+.2f} "
                     f"({100 * (b.Qt - a.Qt) / a.Qt:+.1f} %), set {a.set} -> {b.set}, K_x {a.K:.3f} -> {b.K:.3f}")
        out.append(Verdict(claim=f"Along M_t = {Mt:g} the moving surface delays the onset",
                           ours=ours, holds=None if not (a and b) else bool(b.Qt > a.Qt),
                           rule="first neutral Q_t larger with the moving surface", figure="8"))
        if Mt == 4.75 and a:
            v = compare("Flat surface, M_t = 4.75: the S-C eigenvalue reaches zero at the "
                        "paper's Q_tc1 (section 4)", a.Qt, paper.QTC1_MT475, rel=0.01, figure="8")
            pct = 100 * (a.Qt - paper.QTC1_MT475) / paper.QTC1_MT475
            out += [dataclasses.replace(v, ours=f"{a.Qt:.2f} ({pct:+.2f} % from the paper)"),
                    compare("Flat surface, M_t = 4.75: the neutral mode's K_x is the paper's (near "
                            "2.2, section 5)", a.K, paper.K_DOMINANT_B, abs_=0.05, figure="8")]
    for name in ("A", "B"):
        cf, cm = data["chiefs"]["flat", name].dominant, data["chiefs"]["moving", name].dominant
        state = ("unstable with both" if _unstable(cf) and _unstable(cm) else "stable with both"
                 if not (_unstable(cf) or _unstable(cm)) else
                 "unstable only with the " + ("flat" if _unstable(cf) else "moving") + " surface")
        out.append(Verdict(claim=f"Point {name}: the moving surface does not destabilise it",
                           ours=f"{state}; flat dominant {chief_text(cf)}; moving dominant "
                           f"{chief_text(cm)}", holds=not (_unstable(cm) and not _unstable(cf)),
                           rule="not unstable with the moving surface alone", figure="8"))
    for name in ("A", "B"):
        d = data["dispersion"]["moving", name]
        if len(d.K) > 1 and d.K[0] == 0.0:
            K1, e1, e0 = d.K[1], d.leading[1], d.leading[0]
            out.append(Verdict(
                claim=f"Point {name}, moving surface: the holdup mode, neutral at K_x = 0 (a "
                      "closed layer cannot change its mass), is damped at finite K_x",
                ours=f"Omega_r / K_x^2 = {e1.re / K1 ** 2:+.3f} (Omega = {e1.re:+.5f}"
                     f"{e1.im:+.5f}i at K_x = {K1:g}; at K_x = 0, where it is removed, the "
                     f"leading eigenvalue is {e0.re:+.5f}{e0.im:+.5f}i)",
                holds=bool(e1.re < 0), rule="Omega_r < 0 at the first K_x > 0", figure="9"))
    failed = sum(len(data["diagrams"][s].failures()) for s in SURFACES)
    out.append(Verdict(claim="Every grid point of both diagrams solved", ours=f"{failed} failed",
                       holds=failed == 0, rule="no failed grid point", figure="8"))
    err = data["diagrams"]["moving"].max_error_estimate()
    what = {"resolution": f"P{REFERENCE.degree} on {REFERENCE.cells} cells",
            "search": "the flat surface's K search (step 0.25, extended to 32 while Omega_r rises)"}
    for key, checks in data["checks"].items():
        if checks:
            worst = max(c["max_diff"] for c in checks)
            same = all(c["same_structure"] for c in checks)
            out.append(Verdict(
                claim=f"Moving chiefs against {what[key]} at "
                      + ", ".join(f"({c['Mt']:g}, {c['Qt']:g})" for c in checks),
                ours=f"largest |Delta Omega_r| {worst:.1e}; same chiefs present: "
                     f"{'yes' if same else 'NO'}", holds=same and worst <= err,
                rule=f"same chiefs, within the grid's largest error estimate {err:.1e}"))
    return out
