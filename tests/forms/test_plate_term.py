"""Issue 27's researcher: a plate loss term beta v T*^(3/2) added to
forms.constitutive.plate_energy_flux, with a Material field beta. The balances must follow it
with no other edit: `base`'s "input = wall loss + dissipation" used to be off by the new term
(2.58 in the issue's probe) while its imbalance read -2.2e-16, and `evolve`'s energy budget
closed only to 0.13, with exit 0. Here the edit is made in-process (monkeypatch, a subclass of
Material); tests/forms/test_extension_loop.py makes it in a copy of the checkout and runs the
consistency tests against it."""

import dataclasses

import numpy as np
import pytest

from forms import constitutive as law

from fem_granular.base import BaseStateSolver
from fem_granular.core import Material, Resolution, parameter

from conftest import POINT_A

BETA = 0.3
PlateMaterial = dataclasses.make_dataclass(
    "PlateMaterial", [("beta", float, parameter(BETA, "--beta", "plate loss coefficient",
                                                (0.0, 1e3, False, False)))],
    bases=(Material,), frozen=True)


@pytest.fixture
def plate_term(monkeypatch):
    paper = law.plate_energy_flux

    def with_term(v, T, Qt, p, heating=0):
        return paper(v, T, Qt, p, heating) + p.beta * v * T**1.5

    monkeypatch.setattr(law, "plate_energy_flux", with_term)
    return paper


@pytest.mark.consistency
def test_base_balance_adds_up_with_a_new_plate_term(plate_term):
    state = BaseStateSolver(Resolution(24, 3), PlateMaterial()).solve(*POINT_A)
    bal = state.energy_balance()
    s0 = np.array([0.0])
    v0, T0 = state.v_of_s(s0)[0], state.T_of_s(s0)[0]
    p = state.material.bundle(float)
    term = BETA * v0 * T0**1.5
    assert term > 1e-2 * bal["input_flux"]     # far above round-off and any tolerance
    # "wall loss" is all that the plate takes back: what it took before the edit (the
    # paper's wall loss, in the paper's model) and the new term
    before = float(law.plate_energy_input(v0, T0, state.Qt, p) + plate_term(v0, T0, state.Qt, p))
    assert bal["wall_loss"] == pytest.approx(before + term, rel=1e-12)
    # the printed sentence input = wall loss + dissipation adds up
    assert abs(bal["input_flux"] - bal["wall_loss"] - bal["dissipation"]) < 1e-9 * bal["input_flux"]
    assert abs(bal["relative_imbalance"]) < 1e-9 and state.as_dict()["warnings"] == []


@pytest.mark.slow
@pytest.mark.consistency
def test_evolve_budget_closes_with_a_new_plate_term(plate_term):
    from fem_granular.evolve import EvolveConfig, HISTORY, integrate, prepare

    cfg = EvolveConfig(*POINT_A, material=PlateMaterial(), resolution=Resolution(16, 3),
                       t_end=2.0, amplitude=1e-2, tol=1e-6)
    res = integrate(prepare(cfg, flat=False), cfg, None)
    assert res["failure"] is None
    history = np.asarray(res["run"].history, float)
    assert history[:, HISTORY.index("E_kin")].max() > 1e-6       # the state moved
    residual = history[:, HISTORY.index("energy_residual")]
    assert np.abs(residual).max() < 10 * cfg.tol
    from fem_granular.evolve.integrate import energy_budget_check

    worst, warning, failure = energy_budget_check(residual, cfg.tol)
    assert worst < 10 * cfg.tol and warning is None and failure is None


@pytest.mark.contract
def test_energy_budget_check_warns_then_fails():
    from fem_granular.evolve.integrate import ENERGY_TOL, ENERGY_WARN_FACTOR, energy_budget_check

    tol = 1e-6
    assert energy_budget_check([0.0, 1e-9, -2e-8], tol) == (2e-8, None, None)
    worst, warning, failure = energy_budget_check([0.0, -5 * ENERGY_WARN_FACTOR * tol], tol)
    assert worst == 5 * ENERGY_WARN_FACTOR * tol and failure is None
    assert warning.startswith("the energy budget closes only to")
    worst, warning, failure = energy_budget_check([0.0, 0.13], tol)
    assert warning is None and "does not close" in failure and str(ENERGY_TOL) in failure
    assert energy_budget_check([0.0, float("nan")], tol)[2] is not None
