"""The nonlinear 1D evolution (fem_granular.evolve.integrate, forms.lagrangian): the base state is a
fixed point, mass and energy are conserved, early growth follows the moving-surface
eigenvalue, the integrator has its order, and the `evolve` command keeps its contract."""

import json
import math

import numpy as np
import pytest

from fem_granular.evolve import HISTORY, EvolveConfig, Interrupted, integrate, prepare
from fem_granular.evolve import fit_growth
from fem_granular.evolve import mass_drift
from fem_granular.evolve import LagrangianProblem
from fem_granular.core import Resolution

from conftest import POINT_A, cli_json

COARSE = Resolution(cells=16, degree=3)


@pytest.fixture(scope="module")
def setup_A():
    return prepare(EvolveConfig(*POINT_A, resolution=COARSE, t_end=2.0), flat=False)


def _col(history, name):
    return np.asarray(history, float)[:, HISTORY.index(name)]


@pytest.mark.consistency
@pytest.mark.parametrize("point", [POINT_A, (5.0, 80.0)])
def test_base_state_is_a_fixed_point(point):
    """Energy and mass rows vanish at the package's base state to round-off; the momentum
    rows differ by the (H1 vs Galerkin) discretisation error, which the well-balancing
    removes exactly, so the balanced residual is zero there."""
    problem = LagrangianProblem(COARSE)
    problem.base(*point)
    r = np.abs(problem.base_residual())
    V, a, th = problem.offsets
    assert r[a].max() == 0.0
    assert r[th].max() < 1e-10
    assert 0 < r[V].max() < 1e-4          # O(h^p): not zero, small
    assert np.abs(problem.residual(np.zeros(r.size))).max() == 0.0


@pytest.mark.consistency
def test_unperturbed_run_stays_put(setup_A):
    cfg = EvolveConfig(*POINT_A, resolution=COARSE, t_end=50.0, perturb="none", amplitude=0.0,
                       dt0=0.01)
    res = integrate(setup_A, cfg, None)
    assert res["failure"] is None and res["run"].t == pytest.approx(50.0)
    assert np.abs(res["run"].x).max() < 1e-9
    assert np.abs(_col(res["run"].history, "height") - 1.0).max() < 1e-9


@pytest.fixture(scope="module")
def short_run(setup_A):
    cfg = EvolveConfig(*POINT_A, resolution=COARSE, t_end=3.0, amplitude=1e-2, tol=1e-6)
    return cfg, integrate(setup_A, cfg, None)


@pytest.mark.slow
@pytest.mark.consistency
def test_mass_conserved_to_round_off(setup_A, short_run):
    _, res = short_run
    run = res["run"]
    assert np.abs(run.x).max() > 1e-4          # the state did move
    assert mass_drift(setup_A.problem, [run.history_x0, run.x]) < 1e-12


@pytest.mark.consistency
def test_energy_budget_closes_to_the_tolerance(short_run):
    cfg, res = short_run
    resid = np.abs(_col(res["run"].history, "energy_residual"))
    # E(t) - E(0) - int (input - wall loss - dissipation - surface work) dt, relative to
    # the energy fed in; the terms themselves change by far more
    kin = _col(res["run"].history, "E_kin")
    assert kin.max() > 1e-6
    assert resid.max() < 10 * cfg.tol


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("point", [(5.0, 80.0), (5.0, 27.7)])
def test_early_growth_rate_is_the_moving_surface_eigenvalue(point):
    setup = prepare(EvolveConfig(*point), flat=False)
    omega = setup.mode.omega
    # about three decay lengths: the norm stays above 1e-3 of its start (fit window)
    cfg = EvolveConfig(*point, t_end=min(7.0 / abs(omega.real), 20.0), amplitude=1e-4,
                       tol=1e-6)
    res = integrate(setup, cfg, None)
    run = res["run"]
    fit = fit_growth(_col(run.history, "t"), _col(run.history, "perturbation_norm"))
    assert fit["method"] == "maxima"            # a complex pair: the norm oscillates
    assert abs(fit["rate"] - omega.real) < 1e-3 * abs(omega.real)


@pytest.mark.slow
@pytest.mark.consistency
def test_integrator_order_in_fixed_steps(setup_A):
    """Self-convergence with fixed steps dt, dt/2, dt/4 against dt/8: ARKIMEX L2 is second
    order (observed order between 1.8 and 2.5)."""
    finals = []
    for n in (20, 40, 80, 160):
        cfg = EvolveConfig(*POINT_A, resolution=COARSE, t_end=1.0, amplitude=1e-2,
                           fixed_dt=1.0 / n)
        res = integrate(setup_A, cfg, None)
        assert res["run"].step == n
        finals.append(np.real(res["run"].x))
    err = [np.abs(f - finals[-1]).max() for f in finals[:-1]]
    # errors against dt/8 are (1 - 8^-p) e(dt): ratios of successive ones are 2^p-ish
    orders = [math.log2(err[i] / err[i + 1]) for i in range(len(err) - 1)]
    assert all(1.8 < p < 2.6 for p in orders), orders


@pytest.mark.consistency
def test_agrees_with_fourier_moving_surface():
    """The ufl.derivative K_x = 0 eigenvalues of the Lagrangian problem equal the vertical
    modes of the Fourier eigenproblem with the moving surface (fem_granular.eigen.moving_surface):
    two discretisations of one continuum problem, Lagrangian and Eulerian perturbations, so
    they agree to their discretisation errors, hence the finer mesh."""
    # Measured at (5.0, 80.0): differences 5.3e-8, 2.8e-9, 2.6e-10 on 48, 96, 192 cells (P3),
    # the same limit; on 48 cells the Fourier value is the one further from it.
    from fem_granular.eigen import StabilityProblem

    resolution = Resolution(cells=96)
    try:
        fourier = StabilityProblem(resolution, surface="moving")
    except TypeError:
        pytest.skip("no moving-surface Fourier eigenproblem")
    problem = LagrangianProblem(resolution)
    for point in (POINT_A, (5.0, 80.0)):
        problem.base(*point)
        fourier.base(*point)
        ours = [w for w, _, _ in problem.modes(4)]
        theirs = np.array([m.omega for m in fourier.solve(0.0, nev=12)])
        for w in ours:
            assert np.min(np.abs(theirs - w)) < 1e-8 * max(1.0, abs(w)), (point, w, theirs)


# ---- the command -------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.contract
def test_cli_json_files_and_resume(tmp_path):
    common = ["evolve", "--Mt", 3.0, "--Qt", 19.83, "--cells", 16, "--t-end", 1.5,
              "--amplitude", 1e-3]
    rec = cli_json(*common, "--out", tmp_path / "a", "--json")
    for key in ("eigenvalue_moving_surface", "eigenvalue_flat_surface", "growth_rate_fit",
                "fit_window", "outcome", "final_state", "mass_drift", "energy_residual_max",
                "steps", "runtime_s"):
        assert key in rec
    for key in ("re", "im"):
        assert math.isfinite(rec["eigenvalue_moving_surface"][key])
        assert math.isfinite(rec["eigenvalue_flat_surface"][key])
    assert rec["outcome"] in ("decayed", "steady", "periodic", "growing", "undecided", "failed")
    for name in ("history.csv", "evolution.xdmf", "evolution.h5", "space_time.png",
                 "growth.png", "checkpoint.npz", "result.json"):
        assert (tmp_path / "a" / name).exists(), name
    header = (tmp_path / "a" / "history.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == HISTORY
    assert json.loads((tmp_path / "a" / "result.json").read_text())["steps"] == rec["steps"]


@pytest.mark.slow
@pytest.mark.contract
def test_resume_repeats_the_history(tmp_path, setup_A):
    cfg = EvolveConfig(*POINT_A, resolution=COARSE, t_end=1.0, amplitude=1e-3)
    whole = integrate(setup_A, cfg, tmp_path / "whole")["run"].history
    with pytest.raises(Interrupted):
        integrate(setup_A, cfg, tmp_path / "cut", stop_after=60)
    resumed = integrate(setup_A, cfg, tmp_path / "cut", resume=True)["run"].history
    assert len(resumed) == len(whole) > 100
    np.testing.assert_array_equal(np.array(resumed), np.array(whole))


@pytest.mark.contract
@pytest.mark.parametrize("argv", [
    ["--amplitude", "-1"], ["--t-end", "0"], ["--surface", "flat"], ["--tol", "1"],
    ["--perturb", "sine"], ["--max-steps", "0"], ["--degree", "1"], ["--top", "zero-stress"]])
def test_bad_input_is_one_error_line(tmp_path, capsys, argv):
    from fem_granular.cli.main import main

    code = main(["evolve", "--Mt", "3", "--Qt", "19.83", "--out", str(tmp_path / "o"), *argv])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error:") and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o" / "history.csv").exists()


@pytest.mark.contract
def test_resume_without_checkpoint_is_refused(tmp_path, capsys):
    from fem_granular.cli.main import main

    code = main(["evolve", "--Mt", "3", "--Qt", "19.83", "--out", str(tmp_path), "--resume"])
    assert code == 2 and "checkpoint" in capsys.readouterr().err


@pytest.mark.contract
def test_failed_run_is_an_error_with_its_files(tmp_path, capsys):
    """A run the integrator cannot continue (here: no Newton iteration allowed in a stage,
    one failure per run) ends with outcome "failed" in result.json, one `error:` line
    naming the cause, and exit status 1: a numerical failure is not an answer."""
    from fem_granular.cli.main import main

    code = main(["evolve", "--Mt", "3.0", "--Qt", "19.83", "--cells", "16", "--t-end", "1.5",
                 "--amplitude", "1e-3", "--no-images", "--out", str(tmp_path / "f"),
                 "--petsc-option=-fem_granular_evolve_snes_max_it=0",
                 "--petsc-option=-fem_granular_evolve_ts_max_snes_failures=1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert [line for line in err if line.startswith("error:")] and "failed" in err[-1]
    rec = json.loads((tmp_path / "f" / "result.json").read_text())
    assert rec["outcome"] == "failed" and rec["cause"]
