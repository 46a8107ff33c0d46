"""A session shares compiled solvers and computed states across the scenes of one run.

`fem-granular reproduce` passes one Session to every demo, so a base state (or, later, an
eigenproblem) needed by two figures is solved once, and a solver compiled for one
resolution is reused by every figure at that resolution.
"""

from __future__ import annotations

import dataclasses

from .basestate import DEFAULT_CELLS, DEFAULT_DEGREE, DEFAULT_GRADING, BaseState, BaseStateSolver
from .parameters import Material


class Session:
    def __init__(self):
        self._solvers: dict = {}
        self._states: dict = {}
        self.stats = {"base_solves": 0, "base_hits": 0}

    def base_solver(self, cells=DEFAULT_CELLS, degree=DEFAULT_DEGREE, grading=DEFAULT_GRADING,
                    material: Material = Material()) -> BaseStateSolver:
        key = (int(cells), int(degree), float(grading))
        if key not in self._solvers:
            self._solvers[key] = BaseStateSolver(cells, degree, material, grading)
        return self._solvers[key]

    def base(self, Mt, Qt, material: Material = Material(), cells=DEFAULT_CELLS,
             degree=DEFAULT_DEGREE, grading=DEFAULT_GRADING) -> BaseState:
        """The base state at (M_t, Q_t), solved once per session (continuing from the
        solver's previous solution)."""
        key = (float(Mt), float(Qt), dataclasses.astuple(material), int(cells), int(degree),
               float(grading))
        if key in self._states:
            self.stats["base_hits"] += 1
            return self._states[key]
        state = self.base_solver(cells, degree, grading, material).solve(Mt, Qt, material)
        self.stats["base_solves"] += 1
        self._states[key] = state
        return state

    def base_path(self, points, material: Material = Material(), **resolution):
        """Base states along a path [(M_t, Q_t), ...], in order, for continuation."""
        return [self.base(Mt, Qt, material, **resolution) for Mt, Qt in points]
