"""The (M_t, Q_t) diagram: MPI against serial, resumption from the on-disk cache (simulated
and after a real kill), the `fem-granular diagram` contract and bad input. Grids are small
and the resolution coarse (P4 on 8 cells): these tests check the machinery, not numbers."""

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fem_granular.cli import main
from fem_granular.diagram import Cache, cache_inputs, sweep
from fem_granular.neutral import KSearch
from fem_granular.parameters import SWEEP_RESOLUTION, Material, Resolution

COARSE = Resolution(cells=8, degree=4, grading=3.0)
MT, QT = [3.0, 4.75], [20.0, 35.0, 50.0]
GRID_ARGS = ["--Mt", "3,4.75", "--Qt", "20,35,50", "--cells", "8"]
CLI = str(Path(sys.executable).parent / "fem-granular")
MPI_ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
# Serial and parallel runs differ only in where each row's base-state continuation starts;
# Newton converges to increments of 1e-10 either way. Measured differences: 1e-13 in
# Omega_r, 5e-10 in K_S. Asserted: 1e-8 in Omega, 1e-5 in K (a tenth of Brent's xtol).
OMEGA_TOL, K_TOL = 1e-8, 1e-5


def _files(cache_dir):
    return {p: p.stat().st_mtime_ns for p in Path(cache_dir).glob("point/*.json")}


def _assert_same_points(a, b):
    assert len(a) == len(b)
    for p, q in zip(a, b):
        assert (p["Mt"], p["Qt"], p["status"]) == (q["Mt"], q["Qt"], q["status"]) and p["status"] == "ok"
        assert p["H_over_dp"] == pytest.approx(q["H_over_dp"], rel=1e-9)
        assert p["L_is_chief"] == q["L_is_chief"] and p["dominant"] == q["dominant"]
        assert abs(p["K0"]["re"] - q["K0"]["re"]) < OMEGA_TOL
        assert abs(p["K0"]["im"] - q["K0"]["im"]) < OMEGA_TOL
        assert (p["S"] is None) == (q["S"] is None)
        if p["S"]:
            assert abs(p["S"]["re"] - q["S"]["re"]) < OMEGA_TOL
            assert abs(p["S"]["K"] - q["S"]["K"]) < K_TOL


@pytest.fixture(scope="module")
def serial():
    """The reference serial run (in this process: COMM_WORLD has one rank), no cache."""
    return sweep(MT, QT, resolution=COARSE, roots=True, progress=False)


def test_serial_diagram_structure(serial):
    assert serial.stats["ranks"] == 1 and serial.stats["computed"] == 6
    d = serial.as_dict()
    assert len(d["points"]) == 6 and d["Mt"] == MT and d["Qt"] == QT
    json.dumps(d, allow_nan=False)
    b = serial.chiefs(1, 2)  # (4.75, 50): near point B, set S dominant at K ~ 2.2
    assert b.dominant.set == "S" and 2.0 < b.S.K < 2.4
    # Along M_t = 4.75 the dominant set switches from L to S between Q_t = 20 and 50.
    (change,) = serial.rows[1]["mode_changes"]
    assert (change["from"], change["to"]) == ("L", "S") and 35 < change["Qt"] < 50
    L = serial.field("L")
    assert L.mask.sum() + L.count() == 6


def test_mpi_two_ranks_equal_serial(serial, tmp_path):
    if shutil.which("mpirun") is None:
        pytest.skip("mpirun not installed")
    out = tmp_path / "mpi"
    proc = subprocess.run(["mpirun", "-n", "2", CLI, "diagram", *GRID_ARGS, "--out", str(out),
                           "--no-progress", "--no-cache", "--json"],
                          env=MPI_ENV, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)  # rank 0 alone prints
    assert summary["stats"]["ranks"] == 2 and summary["stats"]["computed"] == 6
    assert len(summary["stats"]["rank_runtime_s"]) == 2
    par = json.loads((out / "diagram.json").read_text())
    _assert_same_points(serial.as_dict()["points"], par["points"])
    for r_serial, r_par in zip(serial.rows, par["rows"]):
        assert len(r_serial["mode_changes"]) == len(r_par["mode_changes"])
        for m, n in zip(r_serial["mode_changes"], r_par["mode_changes"]):
            assert m["Qt"] == pytest.approx(n["Qt"], abs=1e-6)


def test_resume_computes_only_missing_points(serial, tmp_path):
    cache = tmp_path / "cache"
    first = {(0, 0), (0, 1), (1, 2)}
    part = sweep(MT, QT, resolution=COARSE, cache_dir=cache, progress=False, only=first)
    assert part.stats["computed"] == 3 and part.stats["skipped"] == 3
    before = _files(cache)
    assert len(before) == 3
    time.sleep(0.01)
    full = sweep(MT, QT, resolution=COARSE, cache_dir=cache, progress=False, roots=True)
    assert full.stats["computed"] == 3 and full.stats["cached"] == 3
    after = _files(cache)
    assert len(after) == 6
    assert all(after[p] == t for p, t in before.items())  # cached points were not rewritten
    _assert_same_points(serial.as_dict()["points"], full.as_dict()["points"])
    again = sweep(MT, QT, resolution=COARSE, cache_dir=cache, progress=False, roots=True)
    assert again.stats["computed"] == 0 and again.stats["cached"] == 6
    assert again.stats["eigen_solves"] == 0          # the rows' roots come from the cache too
    # A damaged file (not something our atomic writer leaves) is recomputed, stray
    # temporary files are ignored.
    victim = sorted(after)[0]
    victim.write_text('{"Mt": 3.0, "Qt"')
    (victim.parent / ".x.tmp123.json").write_text("{")
    fixed = sweep(MT, QT, resolution=COARSE, cache_dir=cache, progress=False)
    assert fixed.stats["computed"] == 1 and fixed.stats["cached"] == 5
    json.loads(victim.read_text())


def test_cache_key_covers_every_input(tmp_path):
    base = cache_inputs("point", Material(), COARSE, KSearch(), Mt=3.0, Qt=20.0)
    variants = [
        cache_inputs("point", Material(e_w=0.7), COARSE, KSearch(), Mt=3.0, Qt=20.0),
        cache_inputs("point", Material(), Resolution(8, 4, 2.0), KSearch(), Mt=3.0, Qt=20.0),
        cache_inputs("point", Material(), COARSE, KSearch(K_max=6.0), Mt=3.0, Qt=20.0),
        cache_inputs("point", Material(), COARSE, KSearch(), Mt=3.0, Qt=20.0 + 1e-12),
    ]
    cache = Cache(tmp_path)
    cache.store(base, {"value": 1})
    assert cache.load(base)["value"] == 1
    paths = {cache._path(v) for v in variants} | {cache._path(base)}
    assert len(paths) == len(variants) + 1
    assert all(cache.load(v) is None for v in variants)
    assert "version" in base and "accuracy" in base


def test_killed_sweep_resumes(tmp_path):
    """A real interruption: SIGKILL the command once a few points are cached, then rerun."""
    out = tmp_path / "killed"
    argv = [CLI, "diagram", "--Mt", "3,3.5", "--Qt", "10:140:5", "--cells", "8", "--out",
            str(out), "--no-progress", "--no-roots", "--json"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    while time.time() < deadline and proc.poll() is None and len(_files(out / "cache")) < 5:
        time.sleep(0.05)
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = len(_files(out / "cache"))
    assert 5 <= done < 54            # interrupted, with some points cached
    for p in (out / "cache" / "point").glob("*.json"):
        json.loads(p.read_text())          # every cached file is whole
    rerun = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    stats = json.loads(rerun.stdout)["stats"]
    assert stats["cached"] == done and stats["computed"] == 54 - done


def test_cli_diagram_outputs(tmp_path, capsys):
    out = tmp_path / "d"
    code = main(["diagram", *GRID_ARGS, "--out", str(out), "--no-progress", "--json"])
    stdout, _ = capsys.readouterr()
    assert code == 0
    summary = json.loads(stdout)
    assert summary["points"] == 6 and summary["failed"] == []
    for name in ("diagram.csv", "diagram.json", "fig08.png"):
        assert (out / name).is_file()
    assert (out / "fig08.png").stat().st_size > 10000
    rows = list(csv.reader((out / "diagram.csv").open()))
    assert rows[0][:3] == ["Mt", "Qt", "status"] and len(rows) == 7
    assert not any(cell.lower() in ("nan", "inf", "-inf") for r in rows for cell in r)
    d = json.loads((out / "diagram.json").read_text())
    assert {"Mt", "Qt", "points", "rows", "resolution", "search", "version"} <= set(d)
    assert not list(out.glob(".*"))   # no temporary file left behind


@pytest.mark.parametrize("argv", [
    ["diagram", "--Mt", "5:2:0.25", "--out", "X"],
    ["diagram", "--Mt", "2:5:0", "--out", "X"],
    ["diagram", "--Qt", "abc", "--out", "X"],
    ["diagram", "--Qt", "0:10:5", "--out", "X"],
    ["diagram", "--cells", "0", "--out", "X"],
    ["diagram", "--degree", "1", "--out", "X"],
    ["diagram", "--ep", "0", "--out", "X"],
    ["diagram", "--Mt", "3"],
])
def test_cli_diagram_bad_input(capsys, argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:")
    assert not (tmp_path / "X").exists()


def test_cli_diagram_out_is_a_file(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    code = main(["diagram", *GRID_ARGS, "--out", str(f), "--no-progress"])
    _, err = capsys.readouterr()
    assert code == 2 and err.startswith("error:") and len(err.strip().splitlines()) == 1
