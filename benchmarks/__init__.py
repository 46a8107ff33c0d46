"""Benchmarks (bench_*.py: timings, each against a baseline measured in the same run) and the
independent reference solvers they and the tests compare with: `bvp_reference` (the base
state by scipy's solve_bvp) and `chebyshev_reference` (appendix A by Chebyshev collocation),
which share only `forms/` with the package. Run from the checkout's root:
`python -m benchmarks.run_all` (make bench) or `python -m benchmarks.bench_eigen`."""
