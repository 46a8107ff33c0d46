"""Shared fixtures. Solvers are expensive to set up (form compilation is cached on disk
under ~/.cache/fenics, but building forms per mesh is not free), so tests share them."""

import pytest

from fem_granular.basestate import BaseStateSolver
from fem_granular.parameters import Material

POINT_A = (3.0, 19.83)
POINT_B = (4.75, 51.31)


@pytest.fixture(scope="session")
def base_solver():
    return BaseStateSolver(material=Material())  # the defaults users get


@pytest.fixture(scope="session")
def state_A(base_solver):
    return base_solver.solve(*POINT_A)
