"""The nonlinear (X, Y) layer: its base state is a fixed point, it conserves mass and closes its
energy budget, its linearisation is the Fourier route's problem, a small perturbation grows at
the eigenvalue's rate, MPI changes nothing, the integrator has its order, and X-independent
data is the 1D layer (consistency: any physics); the command's contract."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from fem_granular.core import Material, Resolution, compat
from fem_granular.evolve.layer2d import LayerProblem
from fem_granular.evolve.layer2d_run import HISTORY, LayerConfig, initial_state, integrate

# A cheap box: 12 cells of P3 in s, 8 in X over one wavelength; the moving surface's stationary
# mode is unstable at GROWING.
CHEAP = Resolution(12, 3, 3.0)
GROWING = (3.0, 51.31, 2.5)


@pytest.fixture(scope="module")
def growing_box():
    Mt, Qt, K = GROWING
    P = LayerProblem(2 * math.pi / K, 8, CHEAP)
    P.base(Mt, Qt)
    return P


def _col(run, name):
    return np.asarray(run.history, float)[:, HISTORY.index(name)]


@pytest.mark.consistency
@pytest.mark.parametrize("point,material", [((3.0, 51.31), Material()),
                                            ((4.75, 51.31), Material(e_p=0.8, e_w=0.7, v_m=0.6))])
def test_base_state_is_a_fixed_point(point, material):
    """The well-balanced residual vanishes at the base state, and an unperturbed run stays
    there (within 1e-9)."""
    P = LayerProblem(2.0, 4, CHEAP, material)
    P.base(*point)
    zero = P.new_vector()
    zero.set(0.0)
    assert P.residual(zero, None, P.new_vector()).norm() < 1e-12
    cfg = LayerConfig(*point, 2.0, 4, material=material, resolution=CHEAP, perturb="none",
                      t_end=2.0)
    run = integrate(P, cfg, zero, None)["run"]
    assert np.max(np.abs(run.x)) < 1e-9
    assert np.max(_col(run, "perturbation_norm")) < 1e-9


@pytest.mark.consistency
def test_mass_conserved_and_energy_budget_closed(growing_box):
    """The mass of the moving layer to round-off; its energy budget (from the residual's own
    boundary terms) closed to the integration tolerance."""
    Mt, Qt, K = GROWING
    cfg = LayerConfig(Mt, Qt, growing_box.length, 8, resolution=CHEAP, amplitude=1e-2,
                      t_end=0.5, tol=1e-6)
    _, vec, _ = growing_box.eigenvalues(nev=2, vectors=True)[0]
    run = integrate(growing_box, cfg, initial_state(growing_box, cfg, vec), None)["run"]
    mass = _col(run, "mass")
    assert np.max(np.abs(mass / mass[0] - 1)) < 1e-12
    assert np.max(np.abs(_col(run, "energy_residual"))) < cfg.tol
    assert _col(run, "h_1")[-1] > 1e-4      # the surface did move


@pytest.mark.consistency
def test_early_rate_is_the_eigenvalue(growing_box):
    """A small perturbation along the leading mode grows at that mode's rate (the fit from
    the history against the linearisation's eigenvalue, to 1e-3 relative)."""
    Mt, Qt, K = GROWING
    omega, vec, _ = growing_box.eigenvalues(nev=2, vectors=True)[0]
    cfg = LayerConfig(Mt, Qt, growing_box.length, 8, resolution=CHEAP, amplitude=1e-5,
                      t_end=1.0, tol=1e-6)
    run = integrate(growing_box, cfg, initial_state(growing_box, cfg, vec), None)["run"]
    t, n = _col(run, "t"), _col(run, "perturbation_norm")
    rate = np.polyfit(t[len(t) // 4:], np.log(n[len(t) // 4:]), 1)[0]
    assert omega.real > 0 and abs(rate - omega.real) < 1e-3 * abs(omega.real)


@pytest.mark.slow
@pytest.mark.consistency
def test_a_decaying_mode_decays_at_its_rate(growing_box):
    """The box's leading X-independent layer mode (its n = 0 harmonic, a decaying K_x = 0
    eigenvalue of the Fourier route, whose v and T move: the leading K_x = 0 one is the
    horizontal shear U(s), which perturbation_norm does not see) decays at its rate in the
    nonlinear run."""
    from fem_granular.eigen.fourier_point import fourier_spectrum
    from fem_granular.evolve.layer2d_run import perturbation_norm

    Mt, Qt, _ = GROWING
    f = fourier_spectrum(Mt, Qt, 0.0, CHEAP, Material())
    for re, im, *_ in f["eigenvalues"]:
        if im != 0.0:
            continue
        omega, vec, _ = growing_box.eigenvalues(nev=2, vectors=True, near=complex(re))[0]
        if perturbation_norm(growing_box, vec) > 1e-2 * vec.norm():
            break
    else:
        pytest.fail("no real K_x = 0 mode of the layer (v, T) among the Fourier eigenvalues")
    assert abs(omega - re) < 1e-5 * abs(re) and omega.imag == 0 and omega.real < 0
    cfg = LayerConfig(Mt, Qt, growing_box.length, 8, resolution=CHEAP, amplitude=1e-5,
                      t_end=1.5, tol=1e-6)
    run = integrate(growing_box, cfg, initial_state(growing_box, cfg, vec), None)["run"]
    t, n = _col(run, "t"), _col(run, "perturbation_norm")
    rate = np.polyfit(t[len(t) // 4:], np.log(n[len(t) // 4:]), 1)[0]
    assert abs(rate - omega.real) < 1e-3 * abs(omega.real)


@pytest.mark.slow
@pytest.mark.consistency
def test_integrator_is_second_order(growing_box):
    """Fixed steps dt, dt/2, dt/4 against a fine reference: the observed order of ARKIMEX
    L2 is 2 (at least 1.8)."""
    Mt, Qt, K = GROWING
    _, vec, _ = growing_box.eigenvalues(nev=2, vectors=True)[0]
    finals = {}
    for dt in (0.1, 0.05, 0.025, 0.00625):
        cfg = LayerConfig(Mt, Qt, growing_box.length, 8, resolution=CHEAP, amplitude=1e-2,
                          t_end=0.4, fixed_dt=dt)
        finals[dt] = integrate(growing_box, cfg, initial_state(growing_box, cfg, vec), None)[
            "run"].x
    ref = finals[0.00625]
    err = [np.max(np.abs(finals[dt] - ref)) for dt in (0.1, 0.05, 0.025)]
    orders = [math.log2(a / b) for a, b in zip(err, err[1:])]
    assert min(orders) > 1.8, orders


@pytest.mark.slow
@pytest.mark.consistency
def test_x_independent_data_is_the_1d_layer():
    """A temperature perturbation of the base state, X-independent: the box and the 1D layer in
    its Lagrangian mass coordinate (fem_granular.evolve.lagrangian) follow the same history
    (surface height, energies, plate loss, dissipation) to 1e-6."""
    from fem_granular.evolve.integrate import Integrator
    from fem_granular.evolve.lagrangian import LagrangianProblem

    Mt, Qt, res, amp, t_end = 3.0, 19.83, Resolution(12, 3, 3.0), 1e-3, 0.3

    def theta(s):
        return amp * np.cos(np.pi * s)

    cfg = LayerConfig(Mt, Qt, 2.0, 4, resolution=res, amplitude=amp, perturb="none",
                      t_end=t_end, tol=1e-6)
    P = LayerProblem(cfg.length, cfg.nx, res)
    P.base(Mt, Qt)
    x0 = P.new_vector()
    x0.set(0.0)
    space, dofs = P.space.sub(3).collapse()
    x0.array[np.asarray(dofs, dtype=np.int64).ravel()] = theta(
        space.tabulate_dof_coordinates()[:, 1])
    compat.mpc_set_slaves(P.mpc, x0)
    run = integrate(P, cfg, x0, None)["run"]
    L1 = LagrangianProblem(res)
    L1.base(Mt, Qt)
    x1 = np.zeros(L1.u.x.array.size)
    x1[L1.offsets[2]] = theta(L1.field_coordinates(2))
    step = Integrator(L1, atol=1e-6 * amp, rtol=1e-6)
    step.restart(0.0, x1, 1e-3, 0)
    t, rows = 0.0, []
    while t < t_end * (1 - 1e-12):
        t, _ = step.step(t_end - t)
        rows.append((t, L1.scalars(step.solution())))
    t1 = np.array([r[0] for r in rows])
    for one, two in (("height", "mean_height"), ("E_th", "E_th"), ("E_pot", "E_pot"),
                     ("wall_loss", "wall_loss"), ("dissipation", "dissipation")):
        y1 = np.array([r[1][one] for r in rows])
        y2 = np.interp(t1, _col(run, "t"), _col(run, two))
        assert np.max(np.abs(y1 - y2)) < 1e-6, one


def _cli(*argv, ranks=1, timeout=1200):
    env = dict(os.environ, FEM_GRANULAR_SCALAR="real", OMPI_ALLOW_RUN_AS_ROOT="1",
               OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    cmd = [sys.executable, "-m", "fem_granular.cli", "evolve", "--dim", "2", *map(str, argv)]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
@pytest.mark.consistency
def test_two_ranks_equal_serial(tmp_path):
    """mpirun -n 2 on a distributed box gives the serial history (to 1e-8 of each column's
    scale), on fixed steps: the adaptive controller's choices follow the round-off of the
    parallel LU and GMRES, and were seen to differ (Debian unstable)."""
    args = ["--Mt", "3", "--Qt", "51.31", "--K", "2.5", "--nx", "8", "--cells", "12",
            "--amplitude", "1e-3", "--t-end", "0.1", "--no-images", "--json",
            "--petsc-option=-fem_granular_evolve_ts_adapt_type=none"]
    one = _cli(*args, "--out", tmp_path / "one")
    two = _cli(*args, "--out", tmp_path / "two", ranks=2)
    assert one.returncode == 0 and two.returncode == 0, (one.stderr, two.stderr)
    r1, r2 = json.loads(one.stdout), json.loads(two.stdout)
    assert (r1["ranks"], r2["ranks"]) == (1, 2) and r1["dofs"] == r2["dofs"]
    h1 = np.loadtxt(tmp_path / "one" / "history.csv", delimiter=",", skiprows=1)
    h2 = np.loadtxt(tmp_path / "two" / "history.csv", delimiter=",", skiprows=1)
    assert h1.shape == h2.shape
    # each column against its own scale: a power against the plate's input (the budget's
    # small terms are differences of large ones), a harmonic against its field's largest
    power = ("input", "wall_loss", "dissipation", "surface_work", "balance_power",
             "energy_residual")
    for j, name in enumerate(HISTORY):
        if name in power:
            scale = np.max(np.abs(h1[:, HISTORY.index("input")]))
        elif "_" in name and name.split("_")[-1].isdigit():
            field = name.rsplit("_", 1)[0] + "_"
            scale = max(np.max(np.abs(h1[:, i])) for i, c in enumerate(HISTORY)
                        if c.startswith(field) and c[len(field):].isdigit())
        else:
            scale = np.max(np.abs(h1[:, j]))
        assert np.max(np.abs(h1[:, j] - h2[:, j])) <= 1e-8 * scale + 1e-300, name


@pytest.mark.slow
@pytest.mark.consistency
def test_mpirun_from_the_complex_start_with_adaptive_steps(tmp_path):
    """What a user types: `mpirun -n 2 fem-granular evolve --dim 2 ...` without choosing the
    build (every rank hands itself to the real one before MPI starts) and with the adaptive
    step (its error norm over the unknowns: the periodic constraint's slaves, whose masters
    sit on the other rank, once had every step rejected at t = 0). The end state is the
    serial one to the integration tolerance."""
    env = {k: v for k, v in os.environ.items() if k != "FEM_GRANULAR_SCALAR"}
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    cli = [sys.executable, "-m", "fem_granular.cli", "evolve", "--dim", "2", "--Mt", "3",
           "--Qt", "50", "--K", "2.27", "--nx", "8", "--cells", "12", "--amplitude", "1e-3",
           "--t-end", "0.3", "--tol", "1e-5", "--no-images", "--json"]
    runs = {}
    for n in (1, 2):
        cmd = ["mpirun", "-n", str(n), *cli, "--out", str(tmp_path / str(n))]
        res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stderr[-2000:]
        runs[n] = json.loads(res.stdout)
        h = np.loadtxt(tmp_path / str(n) / "history.csv", delimiter=",", skiprows=1)
        runs[n]["h_1"] = h[-1, HISTORY.index("h_1")]
    assert (runs[1]["ranks"], runs[2]["ranks"]) == (1, 2)
    assert runs[2]["steps"] > 0 and runs[2]["integrator"]["rtol"] == 1e-5
    assert abs(runs[2]["h_1"] - runs[1]["h_1"]) <= 1e-5 * abs(runs[1]["h_1"])


@pytest.mark.slow
@pytest.mark.contract
def test_cli_record_and_files(tmp_path):
    res = _cli("--Mt", "3", "--Qt", "51.31", "--K", "2.5", "--nx", "8", "--cells", "12",
               "--t-end", "0.2", "--json", "--out", tmp_path / "run")
    assert res.returncode == 0, res.stderr
    rec = json.loads(res.stdout)
    for key in ("eigenvalue_2d_linear", "eigenvalue_fourier", "growth_rate_fit", "fit_window",
                "outcome", "saturated_amplitude", "dominant_wavenumber", "mass_drift",
                "energy_residual_max", "steps", "dofs", "ranks", "runtime_s"):
        assert key in rec
    names = {p.name for p in (tmp_path / "run").iterdir()}
    assert {"history.csv", "result.json", "checkpoint.npz"} <= names
    assert "animation.gif" in names and "final_state.png" in names


@pytest.mark.contract
@pytest.mark.parametrize("argv,needle", [
    ([], "--L"), (["--L", "-1"], "--L"), (["--K", "2", "--waves", "0"], "--waves"),
    (["--K", "2", "--L", "3"], "either"), (["--K", "2", "--nx", "1"], "nx"),
])
def test_cli_bad_box_is_one_error_line(tmp_path, argv, needle):
    res = _cli("--Mt", "3", "--Qt", "51.31", *argv, "--out", tmp_path / "o", timeout=120)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:")
    assert needle in lines[0]
