"""Benchmark: warm leading eigenvalues (nev 6) at 1e-6 relative accuracy, at the paper's
point A (K_x = 0.5) and point B (K_x = 2.2): SLEPc shift-and-invert on the sparse matrices
(this package) against a dense QZ (scipy.linalg.eigvals) of the same assembled matrices, in
the same run.

Run: `.venv/bin/python benchmarks/bench_eigen.py` (about 20 s, most of it the dense QZ)
or `make bench`.

Accuracy: |Omega - Omega_ref| / |Omega_ref| of the leading eigenvalue against a reference
of degree 4 on 192 cells (its own change from 96 cells is ~1e-11, i.e. < 1e-7 relative
even at B where |Omega| ~ 1.4e-3: see demos/table05_06_eigen_resolution.py). For each
degree the coarsest mesh of CELLS that meets 1e-6 at both points is found by measurement;
the timed resolution is the fastest of those.

Timed per (M_t, Q_t, K) with the base state already solved and forms compiled (the
situation of every step of a K_x sweep):
  (a) one StabilityProblem.solve(K, nev=6): assembly, LU factorisation, Krylov-Schur;
  (b) Spectrum.eigenvalues(K, nev=6): (a) on the fine mesh plus a solve on cells // 2
      for the error estimates;
  dense: GeneralisedEigenSolver.dense() of the fine problem: the same assembly, conversion
      to dense arrays and scipy.linalg.eigvals (all eigenvalues).
Also reported: one base-state continuation step (Q_t 0.5 % away) on both meshes, the extra
cost when (M_t, Q_t) changes. Times are wall-clock medians (targets are judged on them);
the fastest run is printed too, since the machine may be shared.
"""

from __future__ import annotations

import statistics
import time

from fem_granular.parameters import Resolution
from fem_granular.spectrum import Spectrum
from fem_granular.stability import StabilityProblem

CASES = {"A": ((3.0, 19.83), 0.5), "B": ((4.75, 51.31), 2.2)}
TARGET = 1e-6
NEV = 6
REFERENCE = (4, 192)
DEGREES = (2, 3, 4)
CELLS = (12, 16, 24, 32, 48, 64, 96, 128, 192)
REPEATS = 25
DENSE_REPEATS = 3
TARGET_MS = 20.0
TARGET_RATIO = 10.0


def folded(omega) -> complex:
    """The conjugate pair's sign is arbitrary: compare with |Omega_i|."""
    return complex(omega.real, abs(omega.imag))


def leading(problem, K):
    return folded(problem.solve(K, nev=NEV)[0].omega)


def references():
    P = StabilityProblem(Resolution(REFERENCE[1], REFERENCE[0]))
    out = {}
    for name, ((Mt, Qt), K) in CASES.items():
        P.base(Mt, Qt)
        out[name] = leading(P, K)
    return out


def accuracy(degree, cells, refs) -> float:
    """Largest relative error of the leading eigenvalue over the cases."""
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


def timings_ms(fn, repeats):
    """(median, fastest) wall time in ms over `repeats` calls after one warm-up call."""
    fn()                                   # warm-up (same matrices)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times), 1e3 * min(times)


def median_ms(fn, repeats):
    return timings_ms(fn, repeats)[0]


def time_case(degree, cells, name, refs):
    (Mt, Qt), K = CASES[name]
    spectrum = Spectrum(Resolution(cells, degree))
    spectrum.set_point(Mt, Qt)
    P = spectrum.fine
    sparse = P.solve(K, nev=NEV)
    t_a, best_a = timings_ms(lambda: P.solve(K, nev=NEV), REPEATS)
    t_b, best_b = timings_ms(lambda: spectrum.eigenvalues(K, nev=NEV), REPEATS)

    def base_step():
        spectrum.set_point(Mt, Qt * 0.995)
        t0 = time.perf_counter()
        spectrum.set_point(Mt, Qt)
        return time.perf_counter() - t0

    t_base = 1e3 * statistics.median(base_step() for _ in range(5))
    lead = spectrum.leading(K, nev=NEV)
    # Dense last: GeneralisedEigenSolver.dense() converts A and B to dense in place
    # (petsc4py's Mat.convert without `out`), after which every sparse solve of this
    # problem would run dense LU. Its warm-up call does that conversion; the timed calls
    # assemble into the dense matrices and run the QZ.
    t_dense = median_ms(lambda: P.eig.dense(), DENSE_REPEATS)
    dense = P.eig.dense()
    # The dense spectrum's right end must be SLEPc's leading eigenvalue (same matrices).
    agree = abs(folded(dense[0]) - folded(sparse[0].omega))
    return {"name": name, "Mt": Mt, "Qt": Qt, "K": K, "a": t_a, "b": t_b, "dense": t_dense,
            "best_a": best_a, "best_b": best_b, "abs_error": abs(folded(lead.omega) - refs[name]),
            "base": t_base, "size": P.eig.A.getSize()[0], "agree": agree,
            "omega": lead.omega, "error_estimate": lead.error_estimate,
            "rel_error": abs(folded(lead.omega) - refs[name]) / abs(refs[name])}


def main():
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
        ms = median_ms(lambda P=P, K=K: P.solve(K, nev=NEV), REPEATS)
        print(f"  P{degree}/P{degree - 1}: coarsest mesh meeting {TARGET:g}: {cells} cells "
              f"(worst relative error {err:.1e}), warm solve at A {ms:.2f} ms")
        candidates.append((ms, degree, cells))
    if not candidates:
        print("FAILED: no resolution meets the accuracy target")
        return 1
    _, degree, cells = min(candidates)
    print(f"\nTimed resolution: P{degree}/P{degree - 1} on {cells} cells, node grading "
          f"{Resolution().grading:g} (fastest of the above), coarse mesh for the error estimate "
          f"{cells // 2} cells.\n")
    rows = [time_case(degree, cells, name, refs) for name in CASES]
    print(f"{'point':<6}{'(Mt, Qt, K)':<22}{'dofs':>6}{'(a) solve':>12}{'(b) Spectrum':>14}"
          f"{'dense QZ':>11}{'dense/(a)':>11}{'dense/(b)':>11}{'base step':>11}")
    print("-" * 104)
    for r in rows:
        point = f"({r['Mt']:g}, {r['Qt']:g}, {r['K']:g})"
        print(f"{r['name']:<6}{point:<22}{r['size']:>6}"
              f"{r['a']:>10.2f}ms{r['b']:>12.2f}ms{r['dense']:>9.1f}ms"
              f"{r['dense'] / r['a']:>10.0f}x{r['dense'] / r['b']:>10.0f}x{r['base']:>9.2f}ms")
    print()
    for r in rows:
        print(f"{r['name']}: leading Omega = {r['omega'].real:+.10f} {r['omega'].imag:+.10f}i, "
              f"error {r['abs_error']:.1e} (relative {r['rel_error']:.1e}; the Spectrum's "
              f"estimate {r['error_estimate']:.1e}); dense QZ's rightmost eigenvalue differs "
              f"from SLEPc's by {r['agree']:.1e}; fastest of {REPEATS}: (a) {r['best_a']:.2f} ms, "
              f"(b) {r['best_b']:.2f} ms")
    worst_a = max(r["a"] for r in rows)
    worst_b = max(r["b"] for r in rows)
    ratio_a = min(r["dense"] / r["a"] for r in rows)
    ratio_b = min(r["dense"] / r["b"] for r in rows)
    print(f"\nTarget <= {TARGET_MS:g} ms per point: (a) {worst_a:.2f} ms "
          f"({'met' if worst_a <= TARGET_MS else 'MISSED'}), (b) {worst_b:.2f} ms "
          f"({'met' if worst_b <= TARGET_MS else 'MISSED'}).")
    print(f"Target >= {TARGET_RATIO:g}x faster than dense: (a) {ratio_a:.0f}x "
          f"({'met' if ratio_a >= TARGET_RATIO else 'MISSED'}), (b) {ratio_b:.0f}x "
          f"({'met' if ratio_b >= TARGET_RATIO else 'MISSED'}).")
    print("A new (M_t, Q_t) adds a base-state continuation step on both meshes: "
          + ", ".join(f"{r['name']} {r['base']:.2f} ms" for r in rows) + ".")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
