"""Benchmark: a warm eigen solve (nev 6) on the fast path (A(K) combined from its K terms
A0 + K A1 + K^2 A2, assembled once per base state; the shifted pencil with B's zeros
dropped; see fem_granular.eigen.solver) against the full reassembly of A and B per solve
(`full=True`, the reference path), measured in the same run on the same
StabilityProblem, at the paper's points A (K = 0.5) and B (K = 2.2), default resolution
(P3 on 48 cells), in-plane and 3D (K, Kz) = (1.3, 0.9). The solve is repeated at one K
here (benchmarks/bench_eigen.py times K sweeps and profiles the parts).

Run: `.venv/bin/python -m benchmarks.bench_assembly`. Wall-clock medians (and the fastest
run, the machine may be shared); the two variants alternate so load affects both alike.
"""

from __future__ import annotations

import statistics
import time

from fem_granular.core import Resolution
from fem_granular.eigen import StabilityProblem

CASES = [("A", (3.0, 19.83), 0.5, 0.0, False), ("B", (4.75, 51.31), 2.2, 0.0, False),
         ("A 3D", (3.0, 19.83), 1.3, 0.9, True)]
NEV = 6
REPEATS = 30


def main():
    print(f"Warm StabilityProblem.solve(K, Kz, nev={NEV}), {Resolution()}, median of {REPEATS}")
    print(f"{'case':<7}{'dofs':>6}{'full reassembly':>17}{'fast path':>11}{'ratio':>8}"
          f"{'assembly only: full':>22}{'K terms':>10}")
    for name, (Mt, Qt), K, Kz, three_d in CASES:
        P = StabilityProblem(Resolution(), three_d=three_d)
        P.base(Mt, Qt)
        P.solve(K, Kz, nev=NEV)
        P.solve(K, Kz, nev=NEV, full=True)
        t = {"full": [], "terms": [], "asm_full": [], "asm_terms": []}
        for _ in range(REPEATS):
            for key, full in (("full", True), ("terms", False)):
                t0 = time.perf_counter()
                P.solve(K, Kz, nev=NEV, full=full)
                t[key].append(time.perf_counter() - t0)
            for key, full in (("asm_full", True), ("asm_terms", False)):
                t0 = time.perf_counter()
                P.eig.assemble(full)
                t[key].append(time.perf_counter() - t0)
        # the last assemble(full=True) rebuilt B outside the cache of terms: B is identical
        med = {k: 1e3 * statistics.median(v) for k, v in t.items()}
        best = {k: 1e3 * min(v) for k, v in t.items()}
        print(f"{name:<7}{P.eig.A.getSize()[0]:>6}{med['full']:>15.2f}ms{med['terms']:>9.2f}ms"
              f"{med['full'] / med['terms']:>7.2f}x{med['asm_full']:>20.2f}ms{med['asm_terms']:>8.2f}ms"
              f"   (fastest: {best['full']:.2f} / {best['terms']:.2f} ms, "
              f"ratio {best['full'] / best['terms']:.2f}x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
