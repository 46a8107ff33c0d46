"""`evolve`'s honest outcomes and records (issue 27): outcomes from stated criteria (never
`steady` for a run too short to tell, never `decayed` as a fallback), the TS settings the
run actually used, checkpoints keyed on everything that shapes the trajectory and refused
with one line when damaged, one run per output directory, the flat lid's eigenvalue the
leading vertical mode, and a full disk as one error line."""

import json
import math
import os
import subprocess
import time

import numpy as np
import pytest

from fem_granular.cli.main import main
from fem_granular.core.files import LOCK_NAME, locked_directory
from fem_granular.evolve import OUTCOME_CRITERIA, outcome
from fem_granular.evolve.analysis import DECAYED_BELOW, GROWN_ABOVE, SETTLING_TIME

from fulldisk import CLI, ENV, cli, full_disk, one_error_line

SHORT = ["evolve", "--Mt", "3.0", "--Qt", "19.83", "--cells", "16", "--no-images"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# ---- the criteria, on synthetic histories (physics-free) ------------------------------------------
def _history(t_end, norm_of_t, n=400):
    t = np.linspace(0.0, t_end, n)
    norm = norm_of_t(t)
    return t, norm, 1.0 + 0.0 * t


@pytest.mark.contract
@pytest.mark.parametrize("t_end, norm, expected", [
    (0.005, lambda t: 1e-4 * (1 - 0.7 * t), "undecided"),        # was `steady`
    (1e-300, lambda t: 1e-4 + 0 * t, "undecided"),
    (0.05, lambda t: 1e-4 * np.exp(0.48 * t), "undecided"),     # ratio 1.024: was `decayed`
    (50.0, lambda t: 1e-4 * np.exp(-0.2 * t), "decayed"),
    (1.0, lambda t: 1e-4 * np.exp(-8.0 * t), "decayed"),         # decayed fast: no settling
    (5.0, lambda t: 1e-4 * np.exp(0.8 * t), "growing"),
    (100.0, lambda t: 1e-2 * np.tanh(t / 5) + 1e-4, "steady"),  # grown, then settled
    (100.0, lambda t: 1e-4 * (1 + 1e-6 * t), "undecided"),     # flat, but never went away
    (30.0, lambda t: 1e-4 * np.exp(0.5 * t) * np.exp(-((t - 20) / 4) ** 2), "undecided"),
])
def test_outcome_criteria(t_end, norm, expected):
    t, n, h = _history(t_end, norm)
    res = outcome(t, n, h, None)
    assert res["outcome"] == expected, res
    assert res["duration"] == pytest.approx(t_end)
    if expected == "undecided":
        assert res["reason"]
    if expected == "decayed":
        assert res["norm_ratio"] <= DECAYED_BELOW
    if expected in ("growing", "steady"):
        assert res["norm_ratio"] >= GROWN_ABOVE


@pytest.mark.contract
def test_unperturbed_run_is_steady_only_after_the_settling_time():
    for t_end, expected in ((SETTLING_TIME / 2, "undecided"), (2 * SETTLING_TIME, "steady")):
        t, n, h = _history(t_end, lambda t: 0.0 * t)
        n[0] = 0.0
        res = outcome(t, n, h, None)
        assert res["outcome"] == expected and res["norm_ratio"] is None
    assert res["at"] == "base state"


@pytest.mark.contract
def test_failure_comes_first():
    t, n, h = _history(50.0, lambda t: 1e-4 * np.exp(-t))
    assert outcome(t, n, h, "close packing")["outcome"] == "failed"


# ---- the command line ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """Probe: `evolve --t-end 0.005` said `steady`, "a state away from the base state", of
    the untouched initial data; the record stated rtol 1e-6 although the TS used 1e-2."""
    out = tmp_path_factory.mktemp("short") / "e"
    code = main([*SHORT, "--t-end", "0.005", "--out", str(out),
                 "--petsc-option=-fem_granular_evolve_ts_rtol=1e-2"])
    assert code == 0
    return out, json.loads((out / "result.json").read_text())


@pytest.mark.contract
def test_too_short_a_run_is_undecided(short_run):
    _, rec = short_run
    assert rec["outcome"] == "undecided" and "settling time" in rec["reason"]
    assert rec["outcome_criteria"] == OUTCOME_CRITERIA
    assert 0.9 < rec["norm_ratio"] < 1.1 and rec["duration"] == pytest.approx(0.005)


@pytest.mark.contract
def test_record_states_the_tolerances_used(short_run):
    _, rec = short_run
    integ = rec["integrator"]
    assert integ["rtol"] == 1e-2                         # the user's option, read back
    assert integ["requested"]["rtol"] == 1e-6            # --tol, which it overrode
    assert integ["type"] == "arkimex l2" and integ["adapt"] == "basic"
    assert integ["snes"]["max_it"] == 20 and integ["atol"] > 0


@pytest.mark.contract
def test_resume_with_another_ts_type_is_refused(short_run, capsys):
    """Probe: a resume with `-fem_granular_evolve_ts_type=bdf` of a finished ARKIMEX run
    continued silently (options and code version were not in the checkpoint key)."""
    out, _ = short_run
    t0 = time.perf_counter()
    code, stdout, err = run(capsys, *SHORT, "--t-end", "0.005", "--out", out, "--resume",
                            "--petsc-option=-fem_granular_evolve_ts_rtol=1e-2",
                            "--petsc-option=-fem_granular_evolve_ts_type=bdf")
    line = one_error_line(err)
    assert code == 2 and stdout == "" and time.perf_counter() - t0 < 10
    assert "checkpoint.npz belongs to another run" in line
    assert "fem_granular_evolve_ts_type: (absent) -> bdf" in line


@pytest.mark.contract
def test_resume_ignores_reporting_options_and_names_changed_parameters(short_run, capsys):
    out, _ = short_run
    code, _, err = run(capsys, *SHORT, "--t-end", "0.005", "--out", out, "--resume", "--json",
                       "--petsc-option=-fem_granular_evolve_ts_rtol=1e-2",
                       "--petsc-option=-fem_granular_evolve_ts_monitor")
    assert code == 0, err
    code, _, err = run(capsys, *SHORT, "--t-end", "0.005", "--out", out, "--resume",
                       "--petsc-option=-fem_granular_evolve_ts_rtol=1e-2", "--ep", "0.8")
    assert code == 2 and "material.e_p: 0.9 -> 0.8" in one_error_line(err)


@pytest.mark.contract
@pytest.mark.parametrize("damage", ["truncate", "garbage", "fifo", "directory"])
def test_damaged_checkpoint_is_one_line_exit_2(short_run, tmp_path, capsys, damage):
    """Probe: a damaged checkpoint was an "internal error", exit 1."""
    import shutil

    out = tmp_path / "e"
    shutil.copytree(short_run[0], out)
    ck = out / "checkpoint.npz"
    if damage == "truncate":
        ck.write_bytes(ck.read_bytes()[:300])
    elif damage == "garbage":
        data = bytearray(ck.read_bytes())
        data[len(data) // 2:len(data) // 2 + 64] = b"\x00" * 64
        ck.write_bytes(bytes(data))
    elif damage == "fifo":
        ck.unlink()
        os.mkfifo(ck)
    else:
        ck.unlink()
        ck.mkdir()
    code, stdout, err = run(capsys, *SHORT, "--t-end", "0.005", "--out", out, "--resume",
                            "--petsc-option=-fem_granular_evolve_ts_rtol=1e-2")
    line = one_error_line(err)
    assert code == 2 and stdout == ""
    assert str(ck) in line and "damaged" in line and "internal error" not in line


@pytest.mark.contract
def test_checkpoint_of_an_older_version_is_refused(short_run, tmp_path, capsys):
    """A checkpoint whose key lacks the code version and options (written before them) is
    refused with that reason, not resumed."""
    out = tmp_path / "e"
    out.mkdir()
    with np.load(short_run[0] / "checkpoint.npz") as d:
        np.savez(out / "checkpoint.npz", **{k: d[k] for k in d.files if k != "inputs"})
    code, _, err = run(capsys, *SHORT, "--t-end", "0.005", "--out", out, "--resume")
    assert code == 2 and "older version" in one_error_line(err)


@pytest.mark.slow
@pytest.mark.contract
def test_a_second_run_into_the_same_out_is_refused(tmp_path, capsys):
    """Probe: two `evolve` runs into one --out both exited 0 and left history.csv of one and
    result.json of the other. A running evolve holds the directory; another is refused at
    once, naming its pid; the lock goes when the run ends."""
    out = tmp_path / "e"
    child = subprocess.Popen([CLI, *SHORT, "--t-end", "500", "--out", str(out)], env=ENV,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(600):
            if (out / LOCK_NAME).exists() and (out / LOCK_NAME).read_text().strip():
                break
            time.sleep(0.1)
        code, stdout, err = run(capsys, *SHORT, "--t-end", "0.005", "--out", out)
        line = one_error_line(err)
        assert code == 2 and stdout == "" and f"pid {child.pid}" in line
    finally:
        child.kill()
        child.wait()
    with locked_directory(out):       # a dead holder's lock is free
        pass


# ---- a full disk ----------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.contract
def test_full_disk_is_one_error_line(tmp_path):
    """Probe: ENOSPC writing checkpoint.npz gave an internal error and a ZipFile.__del__
    traceback. Now one line naming the file and the cause, exit 1."""
    with full_disk(tmp_path / "full", "8k") as full:
        code, out, err = cli(*SHORT, "--t-end", "0.5", "--out", full / "e")
        line = one_error_line(err)
        assert code == 1 and "checkpoint.npz" in line and "No space left on device" in line
        assert "Traceback" not in err and "Exception ignored" not in err


# ---- the flat lid's eigenvalue -------------------------------------------------------------------
@pytest.fixture(scope="module")
def flat_modes():
    from fem_granular.core import Resolution
    from fem_granular.evolve import EvolveConfig, prepare

    return {p: prepare(EvolveConfig(*p, resolution=Resolution(cells=24)))
            for p in ((5.0, 27.7), (3.0, 19.83))}


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("point", [(5.0, 27.7), (3.0, 19.83)])
def test_flat_eigenvalue_is_a_vertical_mode_and_shear_modes_apart(flat_modes, point):
    """At K_x = 0 the U-shear and the vertical modes decouple exactly: the flat lid's
    reported eigenvalue has v' != 0 (as the moving surface's), the shear modes have U
    alone, and no vertical mode above the reported one is converged."""
    from fem_granular.eigen import family

    setup = flat_modes[point]
    assert family(setup.flat.mode) == "vertical"
    assert all(family(e.mode) == "shear" for e in setup.flat_shear)
    vals = setup.flat.mode.fields(np.linspace(0, 1, 50))
    assert np.max(np.abs(vals["U"])) < 1e-6 * np.max(np.abs(vals["nu"]))


@pytest.mark.regression
def test_flat_eigenvalue_at_5_27_7_is_the_vertical_mode(flat_modes):
    """Probe: evolve's `eigenvalue_flat_surface` at (5.0, 27.7) was the U-shear mode
    (-0.166211) while the moving one is vertical; the flat vertical mode is near -0.666."""
    setup = flat_modes[(5.0, 27.7)]
    assert setup.flat.re == pytest.approx(-0.6657, abs=2e-3)
    assert setup.flat_shear and setup.flat_shear[0].re == pytest.approx(-0.16621, abs=1e-4)
    assert math.isfinite(setup.flat.error_estimate)
