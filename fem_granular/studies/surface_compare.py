"""The flat and the moving free surface side by side (the data of demos/fig27_moving_surface.py).

On the same operating points, for both surfaces: figure 8's diagram (fem_granular.diagram.sweep,
`surface=`), the neutral points along lines of constant M_t (fem_granular.chiefs.crossings.neutral),
figure 9's dispersion relations at points A and B (Session.dispersion), the column mass
balance of the leading eigenvectors there (fem_granular.eigen.moving_surface.mass_balance), the
dominant mode's profile at B, and checks of the moving surface's chiefs against a finer
resolution and against the flat surface's K search.

K search of the moving surface (SEARCH): a moving surface has a branch that rises toward 0
from below as K_x grows (a relaxing short surface wave), which would extend the flat search
to its K_limit at every point without finding a maximum; so K_x is scanned on a fixed range
without extension, wide enough for the S maxima of the dilute corner, and the checks say how
far that is from the flat search.
"""

from __future__ import annotations

import time

import numpy as np

from fem_granular.core.paper import POINT_A, POINT_B
from fem_granular.diagram import make_search, sweep
from fem_granular.eigen import mass_balance
from fem_granular.chiefs import KSearch, neutral
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution
from fem_granular.studies.session import Session

SURFACES = ("flat", "moving")
SEARCH = {"flat": KSearch(), "moving": KSearch(K_max=9.0, K_limit=9.0)}
LINES_MT = (3.0, 4.75)
CHECK_POINTS = (POINT_A, POINT_B, (2.0, 140.0), (5.5, 140.0))
REFERENCE = Resolution(cells=48, degree=4, grading=3.0)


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


def compute(Mt_values, Qt_values, Ks, lines_Qt, lines_Mt=LINES_MT, check_points=CHECK_POINTS,
            resolution=SWEEP_RESOLUTION, material=Material(), cache_dir=None, session=None):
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
