"""Benchmark: the warm eigen solve (nev 6) at 1e-6 relative accuracy, fast path against the
full reassembly measured in the same run, at the paper's point A (K_x = 0.5) and point B
(K_x = 2.2); with a profile of where the time goes and a dense QZ for scale.

Run: `.venv/bin/python -m benchmarks.bench_eigen [--quick]` (about 60 s, 25 s with
`--quick`) or `make bench`.

Accuracy: |Omega - Omega_ref| / |Omega_ref| of the leading eigenvalue against a reference
of degree 4 on 192 cells. For each degree the coarsest mesh of CELLS that meets 1e-6 at
both points is found by measurement; the resolution "at 1e-6" is the fastest of those.

Warm solve: base state solved, forms compiled, solver objects made; K_x steps along a
sweep (K0, K0 + 0.01, ..., K0 + 0.04, repeated), the situation of every step of a K_x scan
or of a chief's Newton iteration. Timed per step, the two paths alternating so that load
on the shared machine affects both alike, each on its own problem objects (as in any real
sweep, where one path runs alone):
  (a) StabilityProblem.solve(K, nev=6): the fast path (A from its K terms, the shifted
      pencil with B's zeros dropped, solver objects and symbolic LU kept, fast_ncv) against
      `full=True`, the reference path (GeneralisedEigenSolver(..., reassemble=True): full
      assembly of A and B, SLEPc shifting the full-pattern pencil, baseline_ncv): the
      code as it was before the fast path;
  (b) Spectrum.eigenvalues(K, nev=6): (a) plus the solve on cells // 2 (nev + 1) for the
      error estimates, against the same two solves on the reference path.
Profile: per solve, from PETSc's log events (EPSSolve and its parts: LU factorisation,
the ST's and EPS's other set-up, the Krylov iteration's operator applications (LU solves
and products with B), orthogonalisation, the projected dense problem) and perf_counter
(matrix assembly or combination; the rest of StabilityProblem.solve: residuals, Python,
sorting; eigenvector extraction with vectors=True: copy into a dolfinx Function and
normalisation). At the resolution at 1e-6, SWEEP_RESOLUTION and the default resolution.
Times are wall-clock medians and CPU-time medians (process time: less disturbed when
other processes share the cores); the target is printed for both.
"""

from __future__ import annotations

import statistics
import sys
import time

from petsc4py import PETSc

from fem_granular.core import SWEEP_RESOLUTION, Resolution
from fem_granular.eigen.spectrum import COARSE_EXTRA
from fem_granular.eigen import Spectrum
from fem_granular.eigen import StabilityProblem

CASES = {"A": ((3.0, 19.83), 0.5), "B": ((4.75, 51.31), 2.2)}
TARGET = 1e-6
NEV = 6
REFERENCE = (4, 192)
DEGREES = (3, 4)
CELLS = (16, 24, 32, 48, 64, 96, 128)
STEPS = 40
DENSE_REPEATS = 3
TARGET_RATIO = 2.5        # issue 14: warm solve at least 2.5x faster than full reassembly
EVENTS = ("EPSSolve", "EPSSetUp", "STSetUp", "MatLUFactorSym", "MatLUFactorNum", "STApply",
          "BVOrthogonalizeV", "DSSolve")


def folded(omega) -> complex:
    """The conjugate pair's sign is arbitrary: compare with |Omega_i|."""
    return complex(omega.real, abs(omega.imag))


def leading(problem, K, full=False):
    return folded(problem.solve(K, nev=NEV, full=full)[0].omega)


def references():
    P = StabilityProblem(Resolution(REFERENCE[1], REFERENCE[0]))
    out = {}
    for name, ((Mt, Qt), K) in CASES.items():
        P.base(Mt, Qt)
        out[name] = leading(P, K)
    return out


def accuracy(degree, cells, refs) -> float:
    P = StabilityProblem(Resolution(cells, degree))
    worst = 0.0
    for name, ((Mt, Qt), K) in CASES.items():
        P.base(Mt, Qt)
        worst = max(worst, abs(leading(P, K) - refs[name]) / abs(refs[name]))
    return worst


def coarsest(degree, refs):
    for cells in CELLS:
        err = accuracy(degree, cells, refs)
        if err < TARGET:
            return cells, err
    return None, None


def ks(K0, steps):
    return [K0 + 0.01 * (i % 5) for i in range(steps)]


def alternating(fns, Ks):
    """{name: (wall median, cpu median)} in ms of fn(K) over the sweep, the functions
    alternating at every K (one warm-up step each first)."""
    for fn in fns.values():
        fn(Ks[0])
    wall = {k: [] for k in fns}
    cpu = {k: [] for k in fns}
    for K in Ks:
        for name, fn in fns.items():
            w, c = time.perf_counter(), time.process_time()
            fn(K)
            wall[name].append(time.perf_counter() - w)
            cpu[name].append(time.process_time() - c)
    return {k: (1e3 * statistics.median(wall[k]), 1e3 * statistics.median(cpu[k])) for k in fns}


def profile(P, K0, full, steps):
    """Per-solve breakdown in ms (see the module docstring) of `steps` warm solves."""
    P.solve(K0, nev=NEV, full=full)
    t_asm = []
    for K in ks(K0, steps):
        P.K.value = K
        t0 = time.perf_counter()
        P.eig.assemble(full)
        t_asm.append(time.perf_counter() - t0)
    PETSc.Log.begin()
    before = {e: PETSc.Log.Event(e).getPerfInfo()["time"] for e in EVENTS}
    t0 = time.perf_counter()
    for K in ks(K0, steps):
        P.solve(K, nev=NEV, full=full)
    total = (time.perf_counter() - t0) / steps
    ev = {e: (PETSc.Log.Event(e).getPerfInfo()["time"] - before[e]) / steps for e in EVENTS}
    t0 = time.perf_counter()
    for K in ks(K0, steps):
        P.solve(K, nev=NEV, full=full, vectors=True)
    with_vectors = (time.perf_counter() - t0) / steps
    asm = statistics.mean(t_asm)
    lu = ev["MatLUFactorSym"] + ev["MatLUFactorNum"]
    krylov_rest = ev["EPSSolve"] - ev["EPSSetUp"] - ev["STApply"] - ev["BVOrthogonalizeV"] \
        - ev["DSSolve"]
    parts = {
        "assembly / combination of A, B": asm,
        "LU factorisation": lu,
        "ST set-up, other (A - sigma B)": ev["STSetUp"] - lu,
        "EPS set-up, other": ev["EPSSetUp"] - ev["STSetUp"],
        "Krylov: operator (LU solve, B product)": ev["STApply"],
        "Krylov: orthogonalisation": ev["BVOrthogonalizeV"],
        "Krylov: projected dense problem": ev["DSSolve"],
        "Krylov: rest (restarts, convergence)": krylov_rest,
        "residuals, sorting, Python": total - asm - ev["EPSSolve"],
        "total": total,
        "eigenvector extraction (vectors=True), extra": with_vectors - total,
    }
    return {k: 1e3 * v for k, v in parts.items()}


def spectrum_pair(spectrum, reference):
    """(fast, reference) callables of K: Spectrum.eigenvalues, and the two solves it makes
    (the fine mesh at nev, cells // 2 at nev + COARSE_EXTRA) on the reference path, each
    on its own Spectrum (see time_resolution)."""
    def fast(K):
        spectrum.eigenvalues(K, nev=NEV)

    def ref(K):
        reference.fine.solve(K, nev=NEV, full=True)
        reference.coarse.solve(K, nev=NEV + COARSE_EXTRA, full=True)

    return {"fast": fast, "reassembly": ref}


def time_resolution(label, resolution, steps, dense=False):
    rows = []
    for name, ((Mt, Qt), K0) in CASES.items():
        # Each path on its own problem objects: a reassembly of the shared B between two
        # fast solves would make the fast path rebuild its zero-free copy of B every step,
        # which no warm sweep does.
        spectrum, reference = Spectrum(resolution), Spectrum(resolution)
        spectrum.set_point(Mt, Qt)
        reference.set_point(Mt, Qt)
        P, R = spectrum.fine, reference.fine
        a = alternating({"fast": lambda K: P.solve(K, nev=NEV),
                         "reassembly": lambda K: R.solve(K, nev=NEV, full=True)},
                        ks(K0, steps))
        b = alternating(spectrum_pair(spectrum, reference), ks(K0, steps // 2))
        diff = max(abs(x - y) for K in ks(K0, 5)
                   for x, y in zip(sorted(map(folded, (m.omega for m in P.solve(K))),
                                          key=lambda z: -z.real)[:3],
                                   sorted(map(folded, (m.omega for m in R.solve(K, full=True))),
                                          key=lambda z: -z.real)[:3]))
        row = {"label": label, "name": name, "K": K0, "size": P.eig.A.getSize()[0],
               "a": a, "b": b, "diff": diff,
               "profile": {"fast": profile(P, K0, False, steps),
                           "reassembly": profile(R, K0, True, steps)}}
        if dense:
            P.solve(K0, nev=NEV)             # the matrices at K0 again (the profile moved K)
            t0 = time.perf_counter()
            for _ in range(DENSE_REPEATS):
                w = P.eig.dense()
            row["dense"] = 1e3 * (time.perf_counter() - t0) / DENSE_REPEATS
            row["dense_agree"] = abs(folded(w[0]) - leading(P, K0))
        rows.append(row)
    return rows


def print_rows(rows, resolution):
    print(f"\n{rows[0]['label']}: {resolution} ({rows[0]['size']} dofs), warm K sweep, "
          f"wall (cpu) median per step")
    print(f"{'point':<7}{'(a) reassembly':>19}{'(a) fast':>17}{'ratio':>8}"
          f"{'(b) reassembly':>19}{'(b) fast':>17}{'ratio':>8}{'|fast - reasm|':>16}")
    for r in rows:
        a, b = r["a"], r["b"]
        print(f"{r['name']:<7}{a['reassembly'][0]:>9.2f} ({a['reassembly'][1]:5.2f}) ms"
              f"{a['fast'][0]:>7.2f} ({a['fast'][1]:5.2f}) ms"
              f"{a['reassembly'][0] / a['fast'][0]:>7.2f}x"
              f"{b['reassembly'][0] / 1:>9.2f} ({b['reassembly'][1]:5.2f}) ms"
              f"{b['fast'][0]:>7.2f} ({b['fast'][1]:5.2f}) ms"
              f"{b['reassembly'][0] / b['fast'][0]:>7.2f}x{r['diff']:>16.1e}")
    print(f"  profile per solve at {rows[-1]['name']} (ms): reassembly / fast")
    prof = rows[-1]["profile"]
    for key in prof["fast"]:
        print(f"    {key:<48}{prof['reassembly'][key]:>8.3f}{prof['fast'][key]:>9.3f}")


def main(argv=None):
    quick = "--quick" in (argv if argv is not None else sys.argv[1:])
    steps = STEPS // 2 if quick else STEPS
    if quick:
        degree, cells, err, refs = 4, 32, None, None
        print("--quick: resolution at 1e-6 taken as P4/P3 on 32 cells (not measured)")
    else:
        refs = references()
        print(f"Leading eigenvalue (nev {NEV}), accuracy target {TARGET:g} relative, against "
              f"P{REFERENCE[0]} on {REFERENCE[1]} cells: "
              + ", ".join(f"{n} (K = {CASES[n][1]:g}) {w.real:+.10f} {w.imag:+.10f}i"
                          for n, w in refs.items()))
        candidates = []
        for degree in DEGREES:
            cells, err = coarsest(degree, refs)
            if cells is None:
                print(f"  P{degree}/P{degree - 1}: no mesh up to {CELLS[-1]} cells meets {TARGET:g}")
                continue
            P = StabilityProblem(Resolution(cells, degree))
            (Mt, Qt), K = CASES["A"]
            P.base(Mt, Qt)
            ms = alternating({"fast": lambda K: P.solve(K, nev=NEV)}, ks(K, 10))["fast"][0]
            print(f"  P{degree}/P{degree - 1}: coarsest mesh meeting {TARGET:g}: {cells} cells "
                  f"(worst relative error {err:.1e}), warm solve at A {ms:.2f} ms")
            candidates.append((ms, degree, cells))
        if not candidates:
            print("FAILED: no resolution meets the accuracy target")
            return 1
        _, degree, cells = min(candidates)
    at_target = Resolution(cells, degree)
    results = {}
    for label, res, dense in (("at 1e-6", at_target, not quick),
                              ("SWEEP_RESOLUTION", SWEEP_RESOLUTION, False),
                              ("default", Resolution(), False)):
        rows = time_resolution(label, res, steps, dense)
        print_rows(rows, res)
        results[label] = rows
    rows = results["at 1e-6"]
    if not quick:
        for r in rows:
            print(f"{r['name']}: dense QZ of the same matrices {r['dense']:.0f} ms "
                  f"({r['dense'] / r['a']['fast'][0]:.0f}x the fast solve); its rightmost "
                  f"eigenvalue differs from SLEPc's by {r['dense_agree']:.1e}")
    diff = max(r["diff"] for rs in results.values() for r in rs)
    print(f"\nTarget: warm solve at 1e-6 ({at_target}) >= {TARGET_RATIO:g}x faster than full "
          "reassembly (worst of A and B):")
    for clock, i in (("wall", 0), ("cpu", 1)):
        worst = min(r["a"]["reassembly"][i] / r["a"]["fast"][i] for r in rows)
        worst_b = min(r["b"]["reassembly"][i] / r["b"]["fast"][i] for r in rows)
        print(f"  {clock}: (a) {worst:.2f}x ({'met' if worst >= TARGET_RATIO else 'MISSED'}); "
              f"with the error estimate (b) {worst_b:.2f}x "
              f"({'met' if worst_b >= TARGET_RATIO else 'MISSED'}).")
    print(f"Largest difference of the leading three eigenvalues between the paths: {diff:.1e}. "
          "On a shared machine the CPU-time ratio is the less disturbed one.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
