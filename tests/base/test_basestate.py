"""Base state: the paper's table 3, self-convergence rates, conservation, continuation and
stiff cases."""

import numpy as np
import pytest

from fem_granular.base import BaseStateSolver
from fem_granular.core import NoBaseStateError, SolverError
from fem_granular.core import Material, Resolution

from conftest import MATERIAL_IDS, MATERIALS, POINT_A, POINTS

Y6 = np.linspace(0.0, 1.0, 6)
# Paper, table 3, n = 100 (point A). Not converged itself (MODEL.md): compare at ~1 %.
PAPER_H = 0.43137e-2
PAPER_V = np.array([0.16921, 0.24973, 0.3422, 0.41725, 0.44354, 0.36216])
PAPER_T = np.array([7.09963, 2.66375, 0.92976, 0.34603, 0.15912, 0.11071])


@pytest.mark.regression
@pytest.mark.paper
def test_table3_point_A(state_A):
    v, T = state_A.profiles(Y6)
    assert state_A.H == pytest.approx(PAPER_H, rel=3e-3)
    np.testing.assert_allclose(v, PAPER_V, rtol=5e-3)
    np.testing.assert_allclose(T, PAPER_T, rtol=1.2e-2)


@pytest.mark.regression
@pytest.mark.paper
def test_cli_height_at_point_A_matches_paper(capsys):
    """The same through `fem-granular base` (its JSON contract: tests/test_cli_base.py)."""
    import json

    from fem_granular.cli.main import main

    assert main(["base", "--Mt", "3.0", "--Qt", "19.83", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["H"] == pytest.approx(PAPER_H, rel=3e-3)


Y_DENSE = np.linspace(0.0, 1.0, 401)


def _errors(degree, cells_list, ref):
    """Relative errors of H and of the profiles (max over 401 heights) against `ref`."""
    H_ref, v_ref, T_ref = ref
    out = []
    for n in cells_list:
        b = BaseStateSolver(Resolution(n, degree)).solve(*POINT_A)
        v, T = b.profiles(Y_DENSE)
        prof = max(np.max(np.abs(v - v_ref) / v_ref), np.max(np.abs(T - T_ref) / T_ref))
        out.append((abs(b.H_over_dp - H_ref) / H_ref, prof))
    return np.array(out)


@pytest.fixture(scope="module")
def reference():
    b = BaseStateSolver(Resolution(320, 4)).solve(*POINT_A)
    v, T = b.profiles(Y_DENSE)
    return b.H_over_dp, v, T


@pytest.mark.consistency
@pytest.mark.parametrize("degree, cells, rate_H, rate_profile", [
    (1, [40, 80, 160], 2.0, 2.0),
    (2, [20, 40, 80], 4.0, 3.0),
    (3, [10, 20, 40], 6.0, 4.0),
])
def test_self_convergence_rates(reference, degree, cells, rate_H, rate_profile):
    """Profiles converge like h^(p+1) in the max norm; H, an integral of the solution,
    superconverges like h^(2p). Rates are fitted over the last two refinements, where the
    profiles are close to asymptotic (they approach from below)."""
    err = _errors(degree, cells, reference)
    observed = np.log2(err[-2] / err[-1])
    assert observed[0] > rate_H - 0.5, observed
    assert observed[1] > rate_profile - 0.7, observed


@pytest.mark.consistency
def test_default_resolution_meets_its_accuracy_claim(reference):
    err = _errors(3, [48], reference)[0]
    assert err[0] < 1e-9 and err[1] < 1e-5


@pytest.fixture(scope="module", params=[(pt, m) for m in MATERIALS for pt in POINTS],
                ids=[f"{pt[0]:g},{pt[1]:g}-{i}" for i in MATERIAL_IDS for pt in POINTS])
def state(request, base_solver):
    """The base state at the default resolution at each consistency point and material."""
    (Mt, Qt), material = request.param
    return base_solver.solve(Mt, Qt, material)


# Measured at the default resolution over POINTS x MATERIALS: mass residual <= 4e-16,
# energy imbalance <= 7e-16, top flux <= 7e-16 of the input (round-off).
@pytest.mark.consistency
def test_mass_constraint(state):
    assert state.mass_residual() < 1e-14          # was 1e-10


@pytest.mark.consistency
def test_energy_balance(state):
    bal = state.energy_balance()
    assert abs(bal["relative_imbalance"]) < 1e-14  # was 1e-10
    assert bal["wall_loss"] > 0 and bal["dissipation"] > 0


@pytest.mark.consistency
def test_upward_flux_vanishes_at_top_and_starts_at_input_minus_loss(state):
    bal = state.energy_balance()
    q = state.upward_flux(np.array([0.0, 0.5, 1.0]))
    assert q[0] == pytest.approx(bal["input_flux"] - bal["wall_loss"], rel=1e-14)  # was 1e-12
    assert abs(q[2]) < 1e-14 * bal["input_flux"]  # was 1e-9
    assert q[0] > q[1] > q[2]


@pytest.mark.consistency
def test_Y_map_round_trip(state):
    Y = np.linspace(0, 1, 37)
    s = state.map.s_of_Y(Y)
    np.testing.assert_allclose(state.map.Y(s), Y, atol=1e-15)  # was 1e-13; measured 6e-17
    assert np.all(np.diff(s) > 0)


@pytest.mark.consistency
def test_continuation_sweep_matches_fresh_solves():
    """A path reuses each solution as the next initial guess (fewer Newton iterations) and
    lands on the same states as independent cold solves."""
    path = [(3.0, q) for q in (15.0, 20.0, 30.0, 45.0)] + [(4.0, 45.0)]
    solver = BaseStateSolver(Resolution(32, 2))
    states = solver.solve_path(path)
    cold = []
    for (Mt, Qt), b in zip(path, states):
        fresh = BaseStateSolver(Resolution(32, 2)).solve(Mt, Qt)
        cold.append(fresh.newton_iterations)
        # measured <= 6e-16 (was rel=1e-10)
        assert b.H_over_dp == pytest.approx(fresh.H_over_dp, rel=1e-14)
    assert sum(b.newton_iterations for b in states[1:]) < sum(cold[1:])


@pytest.mark.consistency
def test_continuation_in_restitution_coefficients():
    solver = BaseStateSolver(Resolution(32, 2))
    solver.solve(3.0, 19.83)
    b = solver.solve(3.0, 19.83, Material(e_p=0.95, e_w=0.8))
    fresh = BaseStateSolver(Resolution(32, 2)).solve(3.0, 19.83, Material(e_p=0.95, e_w=0.8))
    assert b.H_over_dp == pytest.approx(fresh.H_over_dp, rel=1e-14)  # measured 9e-16 (was 1e-10)
    assert b.H_over_dp > solver.solve(3.0, 19.83, Material()).H_over_dp  # less dissipation: taller


@pytest.mark.consistency
@pytest.mark.parametrize("Mt, Qt, changes", [
    (6.0, 1.0, {}),            # dense: v/v_m > 0.99 in the upper bed
    (10.0, 5.0, {}),           # dense and deep
    (3.0, 1000.0, {}),         # very dilute, T* ~ 1e4
    (3.0, 19.83, {"e_p": 0.99}),
    (3.0, 19.83, {"e_p": 1.0}),  # elastic particles: all energy leaves through the plate
    (3.0, 19.83, {"e_w": 0.97}),
    (3.0, 19.83, {"e_w": 1.0}),  # elastic plate: all energy dissipated in the bed
    (3.0, 19.83, {"e_p": 0.15}),
])
def test_stiff_and_extreme_cases_converge_physically(Mt, Qt, changes):
    b = BaseStateSolver(Resolution(64, 2)).solve(Mt, Qt, Material(**changes))
    v, T = b.profiles(np.linspace(0, 1, 21))
    m = b.material
    assert np.all((v > 0) & (v < m.v_m)) and np.all(T > 0)
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(T))
    # measured: imbalance <= 4.3e-14 (was 1e-6), mass residual <= 1e-15 (was 1e-10)
    assert abs(b.energy_balance()["relative_imbalance"]) < 5e-13
    assert b.mass_residual() < 1e-14


@pytest.mark.consistency
def test_every_returned_state_closes_its_energy_balance():
    """Issue 11: a coarse mesh too (quadrature-limited: measured <= 1.7e-13, was 1e-10)."""
    solver = BaseStateSolver(Resolution(16, 2))
    for Mt, Qt in ((3.0, 19.83), (2.0, 140.0), (6.0, 1.0)):
        state = solver.solve(Mt, Qt)
        assert abs(state.energy_balance()["relative_imbalance"]) < 2e-12


@pytest.mark.contract
def test_no_base_state_without_dissipation():
    with pytest.raises(NoBaseStateError, match="nothing dissipates"):
        BaseStateSolver(Resolution(16, 1)).solve(3.0, 19.83, Material(e_p=1.0, e_w=1.0))


@pytest.mark.contract
def test_close_packing_is_reported_not_hidden():
    """Far below any paper point (Q_t = 1e-3 at M_t = 20) the bed is at close packing to
    within round-off: the solver must say so instead of returning a garbage state."""
    with pytest.raises(SolverError, match="close packing"):
        BaseStateSolver(Resolution(32, 2)).solve(20.0, 1e-3)
