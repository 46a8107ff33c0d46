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

from fem_granular.cli.main import main
from fem_granular.diagram import Cache, cache_inputs, sweep
from fem_granular.chiefs import KSearch
from fem_granular.core import Material, Resolution

COARSE = Resolution(cells=12, degree=4, grading=3.0)     # as GRID_ARGS and SMALL
MT, QT = [3.0, 4.75], [20.0, 35.0, 50.0]
# 12 cells: the coarsest mesh whose chiefs on this grid meet the diagram's accuracy (on 8
# the command writes its data, then exits 1: docs/reliability.md)
GRID_ARGS = ["--Mt", "3,4.75", "--Qt", "20,35,50", "--cells", "12"]
CLI = str(Path(sys.executable).parent / "fem-granular")
MPI_ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
# Serial and parallel runs differ only in where each row's base-state continuation starts;
# Newton converges to increments of 1e-10 either way. Measured differences: 1e-13 in
# Omega_r on 8 cells, 2.6e-12 on 12 (a resumed sweep's continuation), 5e-10 in K_S.
# Asserted: 1e-11 in Omega, 5e-9 in K (were 1e-8 and 1e-5).
OMEGA_TOL, K_TOL = 1e-11, 5e-9


def _files(cache_dir):
    """The cache's finished point files. A point is written to a hidden temporary file and
    renamed into place, so a look while the sweep runs skips those (they may be gone by the
    time they are stat'ed)."""
    files = {}
    for p in Path(cache_dir).glob("point/*.json"):
        if p.name.startswith("."):
            continue
        try:
            files[p] = p.stat().st_mtime_ns
        except FileNotFoundError:
            continue
    return files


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


@pytest.mark.slow
@pytest.mark.contract
def test_serial_diagram_structure(serial):
    assert serial.stats["ranks"] == 1 and serial.stats["computed"] == 6
    d = serial.as_dict()
    assert len(d["points"]) == 6 and d["Mt"] == MT and d["Qt"] == QT
    json.dumps(d, allow_nan=False)
    L = serial.field("L")
    assert L.mask.sum() + L.count() == 6


@pytest.mark.regression
@pytest.mark.paper
def test_serial_diagram_finds_the_S_mode_near_B(serial):
    b = serial.chiefs(1, 2)  # (4.75, 50): near point B, set S dominant at K ~ 2.2
    assert b.dominant.set == "S" and 2.0 < b.S.K < 2.4
    # Along M_t = 4.75 the dominant set switches from L to S between Q_t = 20 and 50.
    (change,) = serial.rows[1]["mode_changes"]
    assert (change["from"], change["to"]) == ("L", "S") and 35 < change["Qt"] < 50


@pytest.mark.slow
@pytest.mark.contract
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


@pytest.mark.slow
@pytest.mark.contract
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


@pytest.mark.contract
def test_cache_key_covers_every_input(tmp_path):
    # A kind without a schema (as demos use): the point schema would refuse {"value": 1}.
    base = cache_inputs("probe", Material(), COARSE, KSearch(), Mt=3.0, Qt=20.0)
    variants = [
        cache_inputs("probe", Material(e_w=0.7), COARSE, KSearch(), Mt=3.0, Qt=20.0),
        cache_inputs("probe", Material(), Resolution(8, 4, 2.0), KSearch(), Mt=3.0, Qt=20.0),
        cache_inputs("probe", Material(), COARSE, KSearch(K_max=6.0), Mt=3.0, Qt=20.0),
        cache_inputs("probe", Material(), COARSE, KSearch(), Mt=3.0, Qt=20.0 + 1e-12),
    ]
    cache = Cache(tmp_path)
    cache.store(base, {"value": 1})
    assert cache.load(base)["value"] == 1
    paths = {cache._path(v) for v in variants} | {cache._path(base)}
    assert len(paths) == len(variants) + 1
    assert all(cache.load(v) is None for v in variants)
    assert "version" in base and "accuracy" in base and "physics" in base


@pytest.mark.slow
@pytest.mark.contract
def test_killed_sweep_resumes(tmp_path):
    """A real interruption: SIGKILL the command once a few points are cached, then rerun.
    Six rows, so that the sweep cannot end between two looks at the cache."""
    out = tmp_path / "killed"
    total = 6 * 27
    argv = [CLI, "diagram", "--Mt", "3:4.25:0.25", "--Qt", "10:140:5", "--cells", "16", "--out",
            str(out), "--no-progress", "--no-roots", "--json"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    while time.time() < deadline and proc.poll() is None and len(_files(out / "cache")) < 5:
        time.sleep(0.05)
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = len(_files(out / "cache"))
    assert 5 <= done < total         # interrupted, with some points cached
    for p in _files(out / "cache"):
        json.loads(p.read_text())          # every cached file is whole (a SIGKILL may leave a
                                           # hidden temporary one, which no reader looks at)
    rerun = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    stats = json.loads(rerun.stdout)["stats"]
    assert stats["cached"] == done and stats["computed"] == total - done


@pytest.mark.slow
@pytest.mark.contract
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


@pytest.mark.contract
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


@pytest.mark.contract
def test_cli_diagram_out_is_a_file(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    code = main(["diagram", *GRID_ARGS, "--out", str(f), "--no-progress"])
    _, err = capsys.readouterr()
    assert code == 2 and err.startswith("error:") and len(err.strip().splitlines()) == 1


# ---- Material as the single source of parameters (issue 10) -------------------------------------
XI_MODULE = '''
import dataclasses

from fem_granular.core.parameters import Material


@dataclasses.dataclass(frozen=True)
class XiMaterial(Material):
    xi: float = 1.0          # the one-line change: a new field with a default
'''


@pytest.fixture
def xi_material(tmp_path, monkeypatch):
    """A Material with one more field, importable here and in mpirun children."""
    import importlib

    pkg = tmp_path / "xi_pkg"
    pkg.mkdir()
    (pkg / "xi_material.py").write_text(XI_MODULE)
    monkeypatch.syspath_prepend(str(pkg))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(pkg)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    return importlib.import_module("xi_material").XiMaterial


@pytest.mark.slow
@pytest.mark.contract
def test_new_material_field_serial_equals_mpirun(xi_material, tmp_path):
    from fem_granular.base import path_keys
    from fem_granular.diagram import Cache as C
    from fem_granular.diagram import sweep_mpirun

    if shutil.which("mpirun") is None:
        pytest.skip("mpirun not installed")
    material = xi_material(xi=2.5)
    assert path_keys(material)[-1] == "xi"           # continued, not set in one jump
    assert xi_material.from_json(material.to_json()) == material
    grid_Mt, grid_Qt = [3.0, 4.75], [20.0, 35.0]
    serial = sweep(grid_Mt, grid_Qt, material, COARSE, cache_dir=tmp_path / "c1", progress=False)
    par = sweep_mpirun(grid_Mt, grid_Qt, material, COARSE, cache_dir=tmp_path / "c2", ranks=2,
                       workdir=tmp_path / "w", roots=False)
    assert par is not None and par.stats["ranks"] == 2 and par.stats["computed"] == 4
    assert par.material == material
    written = json.loads((tmp_path / "w" / "diagram.json").read_text())
    assert written["material"]["xi"] == 2.5          # not reverted to the default 1.0
    _assert_same_points(serial.as_dict()["points"], par.as_dict()["points"])
    # The children's cache keys carry the field; they are the serial run's keys.
    names = lambda d: sorted(p.name for p in (d / "point").glob("*.json"))  # noqa: E731
    assert names(tmp_path / "c1") == names(tmp_path / "c2") and len(names(tmp_path / "c1")) == 4
    for p in (tmp_path / "c2" / "point").glob("*.json"):
        assert json.loads(p.read_text())["inputs"]["material"]["xi"] == repr(2.5)
    keys = {C(tmp_path)._path(cache_inputs("point", m, COARSE, KSearch(), Mt=3.0, Qt=20.0))
            for m in (material, xi_material(), xi_material(xi=2.5 + 1e-12), Material())}
    assert len(keys) == 4


@pytest.mark.contract
def test_material_fields_drive_flags_help_and_ranges():
    import dataclasses

    from fem_granular.cli.args import material_from
    from fem_granular.cli.main import build_parser
    from fem_granular.core import InputError
    from fem_granular.core import parameter

    flags = {f: field for f, field, _ in Material.cli_fields()}
    # the flags of table 1's fields are a contract (kept, never renamed); a field added to
    # Material with a flag brings its own
    assert {"--ep": "e_p", "--ew": "e_w", "--phi": "phi", "--alpha": "alpha", "--dp": "d_p",
            "--rhop": "rho_p", "--vm": "v_m", "--g": "g"}.items() <= flags.items()
    assert flags == {m["flag"]: f.name for f in dataclasses.fields(Material)
                     if (m := f.metadata) and m.get("flag")}
    args = build_parser().parse_args(["diagram", "--out", "x", "--ew", "0.7"])
    assert material_from(args) == Material(e_w=0.7)
    Sub = dataclasses.make_dataclass(
        "Sub", [("zeta", float, parameter(0.5, range=(0.0, 1.0, False, True)))],
        bases=(Material,), frozen=True)
    assert Sub().zeta == 0.5 and Sub(zeta=0.2).replace(e_p=0.8).as_dict()["zeta"] == 0.2
    with pytest.raises(InputError, match="zeta"):
        Sub(zeta=1.0)
    assert Sub(zeta=0.2).bundle(float).zeta == 0.2
    assert Material.continued_fields() == ("e_p", "e_w", "v_m")


# ---- the physics in the cache key (issue 10) ----------------------------------------------------
@pytest.mark.contract
def test_forms_hash_follows_the_sources(tmp_path):
    from fem_granular.core.provenance import forms_directory, forms_hash

    copy = tmp_path / "forms"
    shutil.copytree(forms_directory(), copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert forms_hash(copy) == forms_hash()
    edited = tmp_path / "forms2"
    shutil.copytree(copy, edited)
    f = edited / "constitutive.py"
    f.write_text(f.read_text() + "\n# an edit\n")
    assert forms_hash(edited) != forms_hash()


@pytest.mark.slow
@pytest.mark.contract
def test_forms_edit_recomputes(small_cache, tmp_path, monkeypatch):
    import fem_granular.diagram.cache as cache_module

    again = sweep([3.0], [20.0, 35.0], resolution=COARSE, cache_dir=small_cache / "cache",
                  progress=False)
    assert again.stats["cached"] == 2
    monkeypatch.setattr(cache_module, "forms_hash", lambda directory=None: "edited-forms")
    edited = sweep([3.0], [20.0, 35.0], resolution=COARSE, cache_dir=small_cache / "cache",
                   progress=False)
    assert edited.stats["computed"] == 2 and edited.stats["cached"] == 0


# ---- balance ------------------------------------------------------------------------------------
@pytest.mark.contract
def test_rows_balanced_by_cost(small_cache):
    from fem_granular.diagram import balanced_blocks, row_blocks, row_costs

    assert balanced_blocks([10, 1, 1, 1, 1], 2) == [range(0, 1), range(1, 5)]
    assert balanced_blocks([1, 1, 1, 1], 2) == row_blocks(4, 2)
    assert balanced_blocks([1, 2], 3) == [range(0, 0), range(0, 1), range(1, 2)]
    # Measured times are kept; a cached point costs next to nothing, an uncached point at
    # a measured (M_t, Q_t) costs its measured time.
    from fem_granular.diagram import Cache as C

    cache = C(small_cache / "cache")
    timing = cache.load_timing(COARSE, KSearch())
    measured = timing[repr(3.0)]["points"]
    assert set(measured) == {repr(20.0), repr(35.0)} and all(t > 0 for t in measured.values())
    (cached,) = row_costs([3.0], [20.0, 35.0], Material(), COARSE, KSearch(), cache, False, 1e-3)
    (fresh,) = row_costs([3.0], [20.0, 35.0], Material(e_w=0.6), COARSE, KSearch(), cache,
                         False, 1e-3)
    assert cached < 0.01 and fresh == pytest.approx(sum(measured.values()))


# ---- cache trust (issue 11 item 3) --------------------------------------------------------------
SMALL = ["diagram", "--Mt", "3", "--Qt", "20,35", "--cells", "12", "--no-roots", "--no-progress",
         "--json"]


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("small") / "d"
    assert main([*SMALL, "--out", str(out)]) == 0
    return out


@pytest.fixture
def small_cache(small_run, tmp_path):
    """A complete cache (and outputs) of the 1 x 2 grid, a copy per test."""
    out = tmp_path / "d"
    shutil.copytree(small_run, out)
    return out


def _victim(out):
    return sorted((out / "cache" / "point").glob("*.json"))[0]


def _edit(out, change):
    """Edit an entry and sign it again (its checksum recomputed, as by someone who knows
    the format): the schema must still catch what is wrong. An edit that is not signed
    again is caught by the checksum (tests/diagram/test_cache_keys.py)."""
    from fem_granular.diagram.cache import checksum

    victim = _victim(out)
    rec = json.loads(victim.read_text())
    change(rec)
    rec["checksum"] = checksum(rec)
    victim.write_text(json.dumps(rec))
    return victim


def _rerun(out, capsys):
    code = main([*SMALL, "--out", str(out)])
    stdout, stderr = capsys.readouterr()
    assert code == 0, stderr
    stats = json.loads(stdout)["stats"]
    assert (stats["computed"], stats["cached"]) == (1, 1), stderr
    notes = [line for line in stderr.splitlines() if line.startswith("note: cache entry")]
    assert len(notes) == 1 and notes[0].endswith("was damaged") is False
    assert "was damaged (" in notes[0] and notes[0].endswith("): recomputed")
    victim = _victim(out)
    rec = json.loads(victim.read_text())      # overwritten with a valid entry
    assert rec["status"] == "ok" and abs(rec["K0"]["re"]) < 10
    d = json.loads((out / "diagram.json").read_text())
    rows = list(csv.reader((out / "diagram.csv").open()))
    assert len(d["points"]) == 2 and len(rows) == 3
    assert not any(cell.lower() in ("nan", "inf", "-inf") for r in rows for cell in r)
    return rec


def _set(path, value):
    def change(rec):
        *parents, last = path
        for p in parents:
            rec = rec[p]
        rec[last] = value
    return change


@pytest.mark.contract
@pytest.mark.parametrize("change", [
    _set(["K0", "re"], 999.0),                  # valid JSON, matching inputs, a wrong value
    _set(["Mt"], 99.0),                         # the record's own operating point
    _set(["Qt"], -5.0),
    _set(["S"], {"set": "S", "K": 99.0, "re": 0.1, "im": 0.0, "error_estimate": 1e-6,
                 "converged": True, "kind": "standing"}),     # K outside the search range
    _set(["K0", "error_estimate"], -1.0),
    _set(["L_is_chief"], "yes"),                # a wrong type
    _set(["K0"], 3),
    lambda rec: rec.pop("H_over_dp"),           # a missing key
    lambda rec: rec.pop("K0"),
    lambda rec: rec.update(status="failed"),    # failed, without `error`
], ids=["K0.re=999", "Mt=99", "Qt=-5", "K_S-out-of-range", "negative-error", "bool-as-str",
        "K0-not-object", "missing-H", "missing-K0", "failed-no-error"])
@pytest.mark.slow
def test_damaged_entry_content_is_recomputed(small_cache, capsys, change):
    _edit(small_cache, change)
    _rerun(small_cache, capsys)


@pytest.mark.contract
@pytest.mark.parametrize("text", [b"[]", b"null", b"42", b"\xff\xfe{\"Mt\": 3.0}",
                                  b'{"Mt": 3.0, "Qt"'],
                         ids=["list", "null", "number", "invalid-utf8", "truncated"])
@pytest.mark.slow
def test_damaged_entry_text_is_recomputed(small_cache, capsys, text):
    _victim(small_cache).write_bytes(text)
    _rerun(small_cache, capsys)


@pytest.mark.contract
def test_nan_in_entry_is_recomputed_and_outputs_stay_whole(small_cache, capsys):
    victim = _victim(small_cache)
    rec = json.loads(victim.read_text())
    rec["K0"]["im"] = float("nan")
    victim.write_text(json.dumps(rec))            # Python writes NaN (the checksum cannot
    # even be computed: the parser refuses the number first)
    assert "NaN" in victim.read_text()
    _rerun(small_cache, capsys)
    d = json.loads((small_cache / "diagram.json").read_text())
    assert all(p["status"] == "ok" for p in d["points"])


@pytest.mark.contract
def test_directory_at_entry_path_is_recomputed(small_cache, capsys):
    victim = _victim(small_cache)
    victim.unlink()
    victim.mkdir()
    (victim / "junk").write_text("x")
    _rerun(small_cache, capsys)
    assert victim.is_file()


@pytest.mark.slow
@pytest.mark.contract
def test_outputs_replaced_together(small_cache, capsys, monkeypatch):
    """A failure while drawing never costs the data (issue 27): the new CSV and JSON are
    written together, the old figure (of other data) is removed, and one `error:` line
    says so (exit 1); no temporary file is left behind."""
    names = ("diagram.csv", "diagram.json", "fig08.png")
    before = {n: (small_cache / n).read_bytes() for n in names}

    def broken(*args, **kw):
        raise RuntimeError("plot failed")

    import fem_granular.diagram.figure as figure_module
    import fem_granular.diagram.line_figure as line_module

    monkeypatch.setattr(figure_module, "plot_fig08", broken)    # where write_outputs looks
    monkeypatch.setattr(line_module, "plot_line", broken)       # (this grid has one M_t)
    # A different grid: every output would change.
    code = main([*SMALL[:4], "20,35,50", *SMALL[5:], "--out", str(small_cache)])
    _, err = capsys.readouterr()
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert code == 1 and len(errors) == 1 and "plot failed" in errors[0]
    assert "diagram.csv and diagram.json written" in errors[0]
    for n in ("diagram.csv", "diagram.json"):
        assert (small_cache / n).read_bytes() != before[n]
    assert json.loads((small_cache / "diagram.json").read_text())["Qt"] == [20.0, 35.0, 50.0]
    assert not (small_cache / "fig08.png").exists()
    assert not list(small_cache.glob(".*"))       # no temporary file left behind


@pytest.mark.contract
@pytest.mark.parametrize("out", ["/proc/dg", "/proc/dg/sub", "FILE/sub"])
def test_unwritable_out_fails_before_computing(out, tmp_path, capsys, monkeypatch):
    import fem_granular.diagram as diagram_module

    (tmp_path / "FILE").write_text("x")
    out = out.replace("FILE", str(tmp_path / "FILE"))

    def no_sweep(*args, **kw):
        raise AssertionError("computed before checking --out")

    monkeypatch.setattr(diagram_module, "sweep", no_sweep)
    code = main(["diagram", "--Mt", "3", "--Qt", "20", "--cells", "8", "--out", out,
                 "--no-cache", "--no-progress"])
    _, err = capsys.readouterr()
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --out")


@pytest.mark.contract
def test_row_entries_validated(serial, tmp_path):
    from fem_granular.diagram import Damaged
    from fem_granular.diagram.cache import check_row

    Qt = list(QT)
    inputs = cache_inputs("row", Material(), COARSE, KSearch(), Mt=4.75, Qt=Qt, xtol=1e-3)
    good = {**serial.rows[1], "inputs": inputs}
    check_row(good, inputs)
    bad = json.loads(json.dumps(good))
    bad["mode_changes"][0]["Qt"] = 500.0          # outside the row
    with pytest.raises(Damaged):
        check_row(bad, inputs)
    bad = {**good, "Mt": 3.0}
    with pytest.raises(Damaged):
        check_row(bad, inputs)
