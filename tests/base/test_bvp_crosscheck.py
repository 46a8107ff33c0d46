"""Independent verification of the weak form: scipy's solve_bvp on the strong form of the
same equations (benchmarks/bvp_reference.py: collocation on the first-order system, no
finite elements, no weak form) agrees with the FEM base state."""


import numpy as np
import importlib

import pytest

from fem_granular.base import BaseStateSolver
from fem_granular.core import Material, Resolution

from conftest import OTHER_MATERIAL, POINTS

pytestmark = pytest.mark.consistency
# the fields in which the other material differs from table 1 (whatever fields Material has)
OTHER = {f: x for f, x in OTHER_MATERIAL.as_dict().items() if x != getattr(Material(), f)}
Y = np.linspace(0.0, 1.0, 41)


def _load_bvp():
    
    return importlib.import_module("benchmarks.bvp_reference")


bvp = _load_bvp()


@pytest.mark.parametrize("Mt, Qt, changes", [
    (3.0, 19.83, {}),               # point A
    (4.75, 51.31, {}),              # point B
    (3.5, 23.32, {"e_w": 0.97}),    # nearly elastic plate (figure 6)
    (2.5, 60.0, {}),
    (5.0, 27.7, {}),
] + [(Mt, Qt, OTHER) for Mt, Qt in POINTS])
@pytest.mark.slow
def test_solve_bvp_agrees_with_fem(Mt, Qt, changes):
    material = Material(**changes)
    fem = BaseStateSolver(Resolution(80, 3), material).solve(Mt, Qt)
    # solve_bvp needs a rough start: a 1 %-accurate P1 solution on 10 cells.
    seed = bvp.seed_from(BaseStateSolver(Resolution(10, 1), material).solve(Mt, Qt))
    ref = bvp.solve(Mt, Qt, material, seed, tol=1e-8)
    # Measured over these cases: H 3.8e-11 (was rel=1e-7), v 9.2e-8, T 5.1e-7, flux 8.7e-10 Q_t
    # (was 1e-6 Q_t); the profiles are limited by solve_bvp's tol.
    assert fem.H_over_dp == pytest.approx(ref.H_over_dp, rel=5e-10)
    v_fem, T_fem = fem.profiles(Y)
    v_bvp, T_bvp = ref.profiles(Y)
    np.testing.assert_allclose(v_fem, v_bvp, rtol=1e-6)
    np.testing.assert_allclose(T_fem, T_bvp, rtol=1e-6)
    # The FEM flux is post-processed from the integrated balance; solve_bvp carries it as
    # an unknown.
    np.testing.assert_allclose(fem.upward_flux(Y), ref.upward_flux(Y), atol=1e-8 * Qt)
