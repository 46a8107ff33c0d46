"""After a physics edit (e.g. a new g0 in forms/coefficients.py): every test carries one marker.
  pytest -m consistency  MUST pass: operators agree, balances close, independent solvers agree,
                         convergence rates and symmetries hold, at several points and materials.
  pytest -m contract     MUST pass: CLI flags, JSON keys, exit statuses, errors, files, caches.
  pytest -m regression   is EXPECTED to move (stored numbers; `-m paper`: the paper's digits):
                         review each failure as a change of results, then re-record the stored
                         values with `.venv/bin/python tests/test_release_reference.py --record`
                         and update the measured numbers quoted in the failing tests.
A consistency or contract failure is a bug in the edit, never an expected change.
Shared fixtures: solvers are expensive to set up, so tests share them."""

import pytest

from fem_granular.basestate import BaseStateSolver
from fem_granular.parameters import Material

POINT_A = (3.0, 19.83)
POINT_B = (4.75, 51.31)
# Consistency tests run at these operating points and materials (table 1 and a different one).
POINTS = [POINT_A, POINT_B, (2.5, 60.0), (5.0, 27.7)]
OTHER_MATERIAL = Material(e_p=0.8, e_w=0.7, phi=0.3, v_m=0.6)
MATERIALS = [Material(), OTHER_MATERIAL]
MATERIAL_IDS = ["table1", "other"]


@pytest.fixture(scope="session")
def base_solver():
    return BaseStateSolver(material=Material())  # the defaults users get


@pytest.fixture(scope="session")
def state_A(base_solver):
    return base_solver.solve(*POINT_A)
