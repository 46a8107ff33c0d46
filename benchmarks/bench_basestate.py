"""Benchmark: a warm base-state solve at the paper's point A to 1e-8 relative accuracy,
dolfinx FEM (this package) against scipy.integrate.solve_bvp on the same equations
(benchmarks/bvp_reference.py), in the same run; plus the first, form-compiling FEM solve in
a fresh process with an empty JIT cache.

Run: `.venv/bin/python -m benchmarks.bench_basestate` (about 5 s, a third of it the
compile measurement) or `make bench`.

Accuracy is the largest of the relative errors of H/d_p and of v and T* at 101 heights,
against a reference of degree 4 on 320 cells (its own error is ~1e-10 in the profiles and
round-off in H: see demos/table03_04_base_resolution.py). For each FEM degree the
coarsest mesh, and for solve_bvp the loosest tolerance, that meets 1e-8 is timed.

Warm: a solve at point A starting from the converged solution at a neighbouring point
(Q_t 0.5 % lower), the situation of every step of a parameter sweep. FEM: the solver
continues from its previous solution with the compiled form. solve_bvp: the previous
solution's mesh and values are the initial guess. Times are wall-clock medians over repeats
and include computing H (both methods).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks import bvp_reference as bvp

from fem_granular.base import BaseStateSolver
from fem_granular.core import Resolution
from fem_granular.core import Material

POINT_A = (3.0, 19.83)
NEIGHBOUR = (3.0, 19.83 * 0.995)
TARGET = 1e-8
Y_CHECK = np.linspace(0.0, 1.0, 101)
REFERENCE = (4, 320)
FEM_CELLS = (10, 15, 20, 30, 40, 60, 80, 120, 160, 240, 320, 480, 640)
FEM_DEGREES = (2, 3, 4, 5)
BVP_TOLS = (1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
REPEATS = 30
COMPILE_TARGET_S = 30.0


def accuracy(state, ref) -> float:
    """Largest relative error of H/d_p and of the profiles at Y_CHECK."""
    v, T = state.profiles(Y_CHECK)
    return max(abs(state.H_over_dp / ref["H"] - 1), float(np.max(np.abs(v / ref["v"] - 1))),
               float(np.max(np.abs(T / ref["T"] - 1))))


def reference(material):
    state = BaseStateSolver(Resolution(REFERENCE[1], REFERENCE[0]), material).solve(*POINT_A)
    v, T = state.profiles(Y_CHECK)
    return {"H": state.H_over_dp, "v": v, "T": T, "state": state}


# ---- FEM ------------------------------------------------------------------------------------
def fem_warm(degree, cells, material, repeats):
    """(state at A, median ms) of warm solves alternating neighbour -> A."""
    solver = BaseStateSolver(Resolution(cells, degree), material)
    solver.solve(*NEIGHBOUR)
    times = []
    for _ in range(repeats):
        solver.solve(*NEIGHBOUR)
        t0 = time.perf_counter()
        state = solver.solve(*POINT_A)
        times.append(time.perf_counter() - t0)
    return state, 1e3 * statistics.median(times)


def fem_coarsest(degree, ref, material):
    """The coarsest mesh in FEM_CELLS meeting TARGET at this degree, with its error."""
    for cells in FEM_CELLS:
        err = accuracy(BaseStateSolver(Resolution(cells, degree), material).solve(*POINT_A), ref)
        if err < TARGET:
            return cells, err
    return None, None


# ---- solve_bvp ------------------------------------------------------------------------------
def bvp_warm(tol, seed, material, repeats):
    """(state at A, median ms, nodes) of warm solve_bvp solves from the neighbour's solution
    at the same tolerance."""
    previous = bvp.solve(*NEIGHBOUR, material, guess=bvp.solve(*NEIGHBOUR, material, seed, tol),
                         tol=tol)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        state = bvp.solve(*POINT_A, material, previous, tol=tol)
        times.append(time.perf_counter() - t0)
    return state, 1e3 * statistics.median(times), len(state.solution.x)


def bvp_loosest(ref, seed, material):
    for tol in BVP_TOLS:
        state, _, _ = bvp_warm(tol, seed, material, repeats=1)
        err = accuracy(state, ref)
        if err < TARGET:
            return tol, err
    return None, None


# ---- first solve ----------------------------------------------------------------------------
FIRST_SOLVE = """
import json, time
t0 = time.perf_counter()
from fem_granular.base.solver import BaseStateSolver
from fem_granular.core.parameters import Resolution
t1 = time.perf_counter()
solver = BaseStateSolver(Resolution({cells}, {degree}))
t2 = time.perf_counter()
state = solver.solve({Mt}, {Qt})
t3 = time.perf_counter()
print(json.dumps({{"import": t1 - t0, "build": t2 - t1, "solve": t3 - t2,
                   "H_over_dp": state.H_over_dp}}))
"""


def first_solve(cells=Resolution().cells, degree=Resolution().degree):
    """Wall time of a fresh process's first solve with an empty form cache (XDG_CACHE_HOME
    points to a new temporary directory, so ~/.cache/fenics is neither used nor touched)."""
    code = FIRST_SOLVE.format(cells=cells, degree=degree, Mt=POINT_A[0], Qt=POINT_A[1])
    with tempfile.TemporaryDirectory(prefix="fem-granular-jit-") as cache:
        env = dict(os.environ, XDG_CACHE_HOME=cache)
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True)
        wall = time.perf_counter() - t0
        compiled = len(list(Path(cache).rglob("*.so")))
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return {**out, "wall": wall, "compiled_modules": compiled, "cells": cells, "degree": degree}


# ---- report ---------------------------------------------------------------------------------
def row(method, resolution, err, ms, best):
    return f"{method:<18} {resolution:<30} {err:>10.1e} {ms:>10.2f} {ms / best:>8.2f}"


def main():
    material = Material()
    ref = reference(material)
    seed = bvp.seed_from(BaseStateSolver(Resolution(10, 1), material).solve(*NEIGHBOUR))
    check = bvp.solve(*POINT_A, material, seed, tol=1e-10)
    print(f"Point A (M_t, Q_t) = {POINT_A}, accuracy target {TARGET:g} (max relative error of "
          f"H/d_p and of v, T* at {len(Y_CHECK)} heights)")
    print(f"Reference: FEM P{REFERENCE[0]} on {REFERENCE[1]} cells (grading "
          f"{ref['state'].grading:g}), H/d_p = {ref['H']:.12f}; "
          f"solve_bvp at tol 1e-10 differs from it by {accuracy(check, ref):.1e} "
          f"(H alone: {abs(check.H_over_dp / ref['H'] - 1):.1e})")
    print()
    results = []
    for degree in FEM_DEGREES:
        cells, err = fem_coarsest(degree, ref, material)
        if cells is None:
            print(f"FEM P{degree}: no mesh up to {FEM_CELLS[-1]} cells meets {TARGET:g}")
            continue
        state, ms = fem_warm(degree, cells, material, REPEATS)
        results.append(("FEM (dolfinx)", f"P{degree}, {cells} cells, grading {state.grading:g}",
                        accuracy(state, ref), ms))
    tol, _ = bvp_loosest(ref, seed, material)
    if tol is None:
        print(f"solve_bvp: no tolerance down to {BVP_TOLS[-1]:g} meets {TARGET:g}")
    else:
        state, ms, nodes = bvp_warm(tol, seed, material, max(5, REPEATS // 3))
        results.append(("scipy solve_bvp", f"tol {tol:g}, {nodes} nodes", accuracy(state, ref),
                        ms))
    fem = [r for r in results if r[0].startswith("FEM")]
    best = min(r[3] for r in fem)
    print(f"{'method':<18} {'resolution':<30} {'error':>10} {'ms/point':>10} {'ratio':>8}")
    print("-" * 80)
    for r in results:
        print(row(*r, best))
    bvp_rows = [r for r in results if r[0].startswith("scipy")]
    if bvp_rows:
        print(f"\nWarm solve at 1e-8: solve_bvp takes {bvp_rows[0][3] / best:.1f} times as "
              f"long as the fastest FEM resolution ({best:.2f} ms per point).")
    print()
    first = first_solve()
    verdict = "within" if first["wall"] < COMPILE_TARGET_S else "OVER"
    print(f"First solve in a fresh process with an empty JIT cache (P{first['degree']}, "
          f"{first['cells']} cells, the default): {first['wall']:.1f} s wall ({verdict} the "
          f"{COMPILE_TARGET_S:g} s target): import {first['import']:.1f} s, building the "
          f"solver (form compilation) {first['build']:.1f} s, solve {first['solve']:.2f} s; "
          f"{first['compiled_modules']} modules compiled into the temporary cache.")


if __name__ == "__main__":
    main()
