"""Small numerical tools every study uses, written once: Richardson extrapolation, observed
orders of convergence, central differences with one Richardson step, and best-of timing.

Each takes plain numbers or callables (no dolfinx), so a scene, a study, a test and a
benchmark all measure error and run time the same way.
"""

from __future__ import annotations

import math
import time


def richardson(coarse, fine, ratio: float, order: float):
    """The limit of a sequence whose error falls like h^order, from its values on two grids
    whose spacings differ by `ratio` (= h_coarse / h_fine > 1): fine + (fine - coarse) /
    (ratio^order - 1). Works on floats, complex numbers and numpy arrays."""
    if not ratio > 1.0 or not order > 0.0:
        raise ValueError(f"Richardson needs ratio > 1 and order > 0, got {ratio!r}, {order!r}")
    return fine + (fine - coarse) / (ratio**order - 1.0)


def richardson_error(coarse, fine, ratio: float, order: float):
    """|fine - limit|: the error estimate of the fine value that `richardson` implies."""
    return abs(fine - coarse) / (ratio**order - 1.0)


def observed_order(e_coarse: float, e_fine: float, ratio: float) -> float | None:
    """log(e_coarse / e_fine) / log(ratio): the order two errors at spacings differing by
    `ratio` show; None where either error is zero or not finite (round-off reached)."""
    if not (e_coarse > 0 and e_fine > 0 and math.isfinite(e_coarse) and math.isfinite(e_fine)):
        return None
    return math.log(e_coarse / e_fine) / math.log(ratio)


def central_difference(f, x: float, h: float, extrapolate: bool = True):
    """df/dx at x by central differences: (f(x + h) - f(x - h)) / 2h, and with `extrapolate`
    one Richardson step with step h/2 (error O(h^4) instead of O(h^2)). f may return complex
    numbers or arrays."""
    d1 = (f(x + h) - f(x - h)) / (2.0 * h)
    if not extrapolate:
        return d1
    d2 = (f(x + h / 2) - f(x - h / 2)) / h
    return (4.0 * d2 - d1) / 3.0


def best_of(fn, repeats: int = 3, clock=time.perf_counter, before=None):
    """(last result, fastest time in seconds) of `repeats` calls of fn(): the usual
    estimate of a computation's own cost, least disturbed by the rest of the machine.
    `clock`: wall time by default (time.process_time: this process's CPU time); `before`:
    called untimed before each call (e.g. to move a solver to another state)."""
    result, times = timings(fn, repeats, clock, before)
    return result, min(times)


class Stopwatch:
    """`with Stopwatch() as clock: ...` then `clock.seconds`: one wall-time measurement."""

    def __enter__(self):
        self._t0 = time.perf_counter()
        self.seconds = math.nan
        return self

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self._t0
        return False


def timings(fn, repeats: int = 3, clock=time.perf_counter, before=None):
    """(last result, [time of each call]) of `repeats` calls of fn(), each timed by `clock`,
    `before()` called untimed ahead of each: best_of's measurement, with the spread kept
    (the slowest repeat against the fastest says how noisy the machine was)."""
    if repeats < 1:
        raise ValueError(f"repeats must be at least 1, got {repeats!r}")
    result, times = None, []
    for _ in range(repeats):
        if before is not None:
            before()
        t0 = clock()
        result = fn()
        times.append(clock() - t0)
    return result, times
