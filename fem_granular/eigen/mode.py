"""One eigenpair and what it carries (eigenvector, base state, left vector, surface amplitude)."""

from __future__ import annotations

import dataclasses
import math

from dolfinx import fem

from fem_granular.base import BaseState
from fem_granular.core import SolverError


class HasOmega:
    """Real and imaginary parts of the `omega` attribute."""

    @property
    def re(self) -> float:
        return self.omega.real

    @property
    def im(self) -> float:
        return self.omega.imag


@dataclasses.dataclass
class Mode(HasOmega):
    """One eigenpair: Omega and the eigenvector (a dolfinx Function in the mixed space),
    with the base state it perturbs (needed to map the mesh coordinate s to Y)."""

    omega: complex
    residual: float
    vector: fem.Function | None = None
    state: BaseState | None = None
    problem: object = None     # the StabilityProblem that solved it
    # left eigenvector a (a^H A = Omega a^H B), scaled so that a^H B q = 1 for `vector` q
    left: fem.Function | None = None
    # moving free surface (fem_granular.eigen.moving_surface): the surface amplitude of `vector`,
    # and of `left` (a_ext^H B_ext q_ext = 1 then)
    eta: complex | None = None
    left_eta: complex | None = None
    # ||A x - Omega B x|| / (||A||_F ||x||) against the assembled pencil (fem_granular.eigen.solver)
    true_residual: float = math.nan

    def fields(self, Y) -> dict:
        """Complex eigenvector fields (U, V, [W], nu, T) at heights Y."""
        if self.vector is None:
            raise SolverError("this eigenpair was computed without its eigenvector")
        return self.problem.fields_at(self.vector, Y, self.state)
