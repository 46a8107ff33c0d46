"""The diagram's cache and output directory (issue 27, "data mixed or lost"): its keys hold
every PETSc option that can change a number (and nothing that only reports), its entries
carry checksums, a FIFO at an entry's path does not hang a run, the output directory is
locked for the run (under mpirun too), and a grid with one M_t or one Q_t still gives its
data and a figure. Contract tests: tiny grids, only the interface is checked."""

import json
import os
import shutil
import signal
import subprocess
import time

import pytest
from petsc4py import PETSc

from fem_granular.chiefs import KSearch
from fem_granular.cli.main import main
from fem_granular.core import InUseError, Material, Resolution
from fem_granular.core.files import LOCK_NAME, locked_directory
from fem_granular.diagram import Cache, cache_inputs
from fem_granular.diagram.cache import checksum

from fulldisk import CLI, ENV, one_error_line

pytestmark = pytest.mark.contract

COARSE = Resolution(8, 3, 3.0)
GRID = ["diagram", "--Mt", "3", "--Qt", "20,25", "--cells", "16", "--degree", "3", "--no-roots",
        "--no-curves", "--no-progress", "--json"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == 0 else out), err


def _inputs():
    return cache_inputs("point", Material(), COARSE, KSearch(), Mt=3.0, Qt=20.0)


# ---- 1: keys ------------------------------------------------------------------------------------
def test_result_options_enter_the_key_and_reporting_ones_do_not():
    opts = PETSc.Options()
    base = _inputs()
    try:
        opts["fem_granular_eps_view"] = ""
        opts["fem_granular_base_snes_monitor"] = ""
        assert _inputs() == base                      # a viewer or monitor changes no number
        opts["fem_granular_st_pc_type"] = "jacobi"
        changed = _inputs()
        assert changed != base and changed["petsc"] == {"fem_granular_st_pc_type": "jacobi"}
    finally:
        for name in ("fem_granular_eps_view", "fem_granular_base_snes_monitor",
                     "fem_granular_st_pc_type"):
            opts.delValue(name)
    assert _inputs() == base


def test_method_and_resolution_are_in_the_key():
    assert cache_inputs("point", Material(), COARSE, KSearch(method="scan"), Mt=3.0,
                        Qt=20.0) != _inputs()
    assert cache_inputs("point", Material(), Resolution(8, 4, 3.0), KSearch(), Mt=3.0,
                        Qt=20.0) != _inputs()


def test_building_solvers_leaves_the_key_as_it_was():
    """The default key is stable: dolfinx's NonlinearProblem left the base state's defaults
    in PETSc's database (deleted by unprefixed names), so every key made after the first
    solver differed from the keys made before it, and a rerun missed its own cache."""
    from fem_granular.diagram import compute_point, make_search

    before = _inputs()
    rec = compute_point(make_search(COARSE, Material(), KSearch()), 3.0, 20.0, Material(), None)
    assert rec["status"] == "ok"
    assert _inputs() == before


@pytest.mark.slow
def test_a_run_with_other_petsc_options_never_serves_the_defaults_cache(capsys, tmp_path):
    """Probe: a diagram run with `--petsc-option=-st_pc_type=jacobi` wrote its cache, and a
    clean run pointed at that cache served it ("computed 0, cached 4"). Here with an option
    that changes digits but not validity (the eigensolver's tolerance), both ways round."""
    cache = tmp_path / "cache"
    code, first, err = run(capsys, *GRID, "--out", tmp_path / "a", "--cache", cache,
                           "--petsc-option=-eps_tol=1e-11")
    assert code == 0, err
    assert (first["stats"]["computed"], first["stats"]["cached"]) == (2, 0)
    code, clean, err = run(capsys, *GRID, "--out", tmp_path / "b", "--cache", cache)
    assert code == 0, err
    assert (clean["stats"]["computed"], clean["stats"]["cached"]) == (2, 0)
    code, again, err = run(capsys, *GRID, "--out", tmp_path / "c", "--cache", cache,
                           "--petsc-option=-eps_tol=1e-11",
                           "--petsc-option=-fem_granular_eps_monitor_conv")
    assert code == 0, err
    assert (again["stats"]["computed"], again["stats"]["cached"]) == (0, 2)   # each its own


# ---- 2: checksums -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cached(tmp_path_factory):
    out = tmp_path_factory.mktemp("keys") / "d"
    assert main([*GRID, "--out", str(out)]) == 0
    return out


@pytest.fixture
def copy(cached, tmp_path):
    out = tmp_path / "d"
    shutil.copytree(cached, out)
    return out


def _entry(out):
    """The entry of the grid's first point in row order (Q_t = 20): no point computed after
    it in the sweep, so recomputing it alone repeats the first run's arithmetic. (By file
    name the choice followed the keys' hash, which an edit of forms/ reorders.)"""
    for path in sorted((out / "cache" / "point").glob("*.json")):
        if json.loads(path.read_text())["Qt"] == 20.0:
            return path
    raise AssertionError("no cache entry of the point Q_t = 20")


def test_every_entry_carries_its_checksum(cached):
    for path in (cached / "cache").rglob("*.json"):
        if path.parent.name == "timing":
            continue
        rec = json.loads(path.read_text())
        assert rec["checksum"] == checksum(rec)


def test_a_plausible_edit_is_detected_and_recomputed(copy, capsys):
    """Probe: flipping the sign of a cached K0.re kept the entry valid for the schema, and
    it was served although the README said edited values are recomputed."""
    victim = _entry(copy)
    rec = json.loads(victim.read_text())
    rec["K0"]["re"] = -rec["K0"]["re"]
    victim.write_text(json.dumps(rec, indent=1))
    code, summary, err = run(capsys, *GRID, "--out", copy)
    assert code == 0, err
    assert (summary["stats"]["computed"], summary["stats"]["cached"]) == (1, 1)
    notes = [line for line in err.splitlines() if line.startswith("note: cache entry")]
    assert len(notes) == 1 and "checksum" in notes[0] and str(victim) in notes[0]
    assert json.loads(victim.read_text())["K0"]["re"] == -rec["K0"]["re"]   # recomputed


def test_an_edit_that_recomputes_the_checksum_is_not_detected(copy, capsys):
    """What the README states: the checksum catches accidents, not a deliberate edit that
    signs the entry again (the cache is not a security boundary)."""
    victim = _entry(copy)
    rec = json.loads(victim.read_text())
    rec["K0"]["re"] = -rec["K0"]["re"]
    rec["checksum"] = checksum(rec)
    victim.write_text(json.dumps(rec))
    code, summary, err = run(capsys, *GRID, "--out", copy)
    assert code == 0 and summary["stats"]["cached"] == 2 and "note: cache entry" not in err


def test_a_fifo_at_an_entry_path_does_not_hang(copy, capsys):
    """Probe: a FIFO named like a cache entry hung `diagram` (a blocking open)."""
    victim = _entry(copy)
    inputs = json.loads(victim.read_text())["inputs"]
    victim.unlink()
    os.mkfifo(victim)

    def hung(*_):
        raise TimeoutError("reading the cache blocked on a FIFO")

    old = signal.signal(signal.SIGALRM, hung)
    signal.alarm(120)
    try:
        assert Cache(copy / "cache").load(inputs, quiet=True) is None
        code, summary, err = run(capsys, *GRID, "--out", copy)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert code == 0 and (summary["stats"]["computed"], summary["stats"]["cached"]) == (1, 1)
    assert "not a regular file" in err and victim.is_file()


# ---- 3: one run per output directory --------------------------------------------------------------
def test_a_second_run_into_a_locked_out_is_refused_at_once(capsys, tmp_path):
    out = tmp_path / "d"
    with locked_directory(out):
        t0 = time.perf_counter()
        code, _, err = run(capsys, *GRID, "--out", out)
        assert code == 2 and time.perf_counter() - t0 < 10
        line = one_error_line(err)
        assert "in use by another run" in line and f"pid {os.getpid()}" in line
    assert not (out / "diagram.json").exists()
    assert not (out / LOCK_NAME).exists()            # the lock goes with its holder


@pytest.mark.slow
def test_the_lock_holds_under_mpirun(tmp_path):
    """Rank 0 holds the lock: a parallel run into a locked directory is refused (exit 2,
    one line naming the holder), and a parallel run of its own leaves no lock behind."""
    if shutil.which("mpirun") is None:
        pytest.skip("mpirun not installed")
    out = tmp_path / "d"
    argv = ["mpirun", "-n", "2", CLI, *GRID, "--out", str(out)]
    with locked_directory(out):
        proc = subprocess.run(argv, env=ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and proc.stdout == ""
    # one line of ours (rank 0); what follows is mpirun's own banner about the exit status
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and f"pid {os.getpid()}" in errors[0]
    proc = subprocess.run(argv, env=ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["stats"]["ranks"] == 2
    assert not (out / LOCK_NAME).exists()


def test_a_killed_holder_leaves_no_lock(tmp_path):
    """The kernel drops a flock with its process, even after kill -9: the stale lock file
    (with the dead pid) does not block the next run."""
    out = tmp_path / "d"
    code = ("import sys, time; from fem_granular.core.files import locked_directory\n"
            "with locked_directory(sys.argv[1]):\n    print('held', flush=True)\n"
            "    time.sleep(600)\n")
    import sys

    child = subprocess.Popen([sys.executable, "-c", code, str(out)], stdout=subprocess.PIPE,
                             text=True)
    try:
        assert child.stdout.readline().strip() == "held"
        assert (out / LOCK_NAME).read_text().strip() == str(child.pid)
        with pytest.raises(InUseError, match=f"pid {child.pid}"):
            with locked_directory(out):
                pass
    finally:
        child.kill()
        child.wait()
    assert (out / LOCK_NAME).exists()                   # stale file, no holder
    with locked_directory(out):
        assert (out / LOCK_NAME).read_text().strip() == str(os.getpid())


# ---- 4: the figure never loses the data ----------------------------------------------------------
@pytest.mark.parametrize("Mt, Qt, note", [
    ("2.5:3:0.25", "20", "one Q_t"), ("3", "20,25", "one M_t"), ("3", "20", "one grid point")])
@pytest.mark.slow
def test_degenerate_grids_give_data_and_a_figure(capsys, tmp_path, Mt, Qt, note):
    """Probe: `diagram --Mt 2.5:3:0.25 --Qt 20` did all the work, then died in the plot
    (zero y-span) and wrote nothing. Now: CSV, JSON and a line plot, with a note."""
    from conftest import check_png

    out = tmp_path / "d"
    argv = [*GRID[:1], "--Mt", Mt, "--Qt", Qt, *GRID[5:], "--out", out]
    code, summary, err = run(capsys, *argv)
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir() if p.is_file()) == [
        "diagram.csv", "diagram.json", "fig08.png"]
    assert [line for line in err.splitlines() if line.startswith("note:") and note in line]
    assert summary["notes"] and note in summary["notes"][0]
    check_png(out / "fig08.png")
    assert len(json.loads((out / "diagram.json").read_text())["points"]) == \
        len(summary["Mt"]) * len(summary["Qt"])


@pytest.mark.slow
def test_sweep_mpirun_forwards_the_result_options(tmp_path):
    """A serial caller's PETSc options reach its mpirun children (they compute and key their
    entries with them), so `reproduce --petsc-option=...` means the same in every scene."""
    from fem_granular.diagram import sweep_mpirun

    if shutil.which("mpirun") is None:
        pytest.skip("mpirun not installed")
    opts = PETSc.Options()
    opts["fem_granular_eps_tol"] = "1e-11"
    try:
        d = sweep_mpirun([3.0], [20.0, 25.0], resolution=COARSE, workdir=tmp_path / "w",
                         cache_dir=tmp_path / "cache", roots=False)
    finally:
        opts.delValue("fem_granular_eps_tol")
    assert d is not None
    entries = sorted((tmp_path / "cache" / "point").glob("*.json"))
    assert len(entries) == 2
    for path in entries:
        assert json.loads(path.read_text())["inputs"]["petsc"] == {"fem_granular_eps_tol": "1e-11"}
