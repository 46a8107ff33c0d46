"""Never a confident wrong answer: each test here reproduces one defect found by probing the
CLI and the API as a hostile user would (project issue 11) and checks the contract: the right
answer, or one `error:` line with the documented exit status, quickly, and no file left.
"""

import json
import time

import numpy as np
import pytest

from fem_granular.base import BaseStateSolver
from fem_granular.cli.main import main
from fem_granular.core import InputError, SolverError
from fem_granular.core import parse_grid
from fem_granular.core import Resolution, check_operating_point

pytestmark = pytest.mark.contract


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


# ---- 1: wrong physics with exit 0 ----------------------------------------------------------
@pytest.mark.parametrize("command", [["base"], ["eig", "--K", "0.5"]])
def test_degenerate_holdup_is_an_error_not_an_answer(capsys, command):
    """M_t = 1e-30 used to 'converge' in two Newton steps to the initial guess (energy
    imbalance 0.99) and eig called that state stable."""
    code, out, err = run(capsys, *command, "--Mt", "1e-30", "--Qt", "19.83", "--json")
    assert code == 1 and out == ""
    assert "energy" in one_error_line(err)


# test_every_returned_state_closes_its_energy_balance (a consistency test) is in
# tests/test_basestate.py.


def test_profiles_that_fail_the_mass_constraint_are_not_reported(capsys):
    """At M_t = 0.1 the bed is a gas (H/d_p ~ 1e7) whose profiles in Y the mesh cannot
    resolve: its record fails the mass constraint in Y."""
    code, out, err = run(capsys, "base", "--Mt", "0.1", "--Qt", "19.83", "--json")
    assert code == 1 and out == "" and "mass constraint" in one_error_line(err)


# ---- 4 and 5: bounded work, one-line errors -----------------------------------------------
@pytest.mark.parametrize("argv", [
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--out", "p.png",
     "--nx", "100000", "--ny", "100000"],
    ["dispersion", "--Mt", "3", "--Qt", "19.83", "--K", "0:99999:1"],
    ["dispersion", "--Mt", "3", "--Qt", "19.83", "--K", "1e300"],
    ["eig", "--Mt", "3", "--Qt", "19.83", "--K", "0.5", "--target", "1e308"],
    ["surface", "--Mt", "4.75", "--Qt", "51.31", "--pattern", "squares", "--out", "s.png",
     "--radius", "1e-300"],
])
def test_unbounded_or_absurd_requests_are_refused_at_once(capsys, tmp_path, monkeypatch, argv):
    monkeypatch.chdir(tmp_path)
    t0 = time.perf_counter()
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and time.perf_counter() - t0 < 5.0
    one_error_line(err)
    assert not list(tmp_path.iterdir())


def test_overflowing_material_is_one_line(capsys):
    code, out, err = run(capsys, "base", "--Mt", "3", "--Qt", "19.83", "--g", "1e308")
    assert code in (1, 2) and out == ""
    assert "internal error" not in one_error_line(err)


# ---- 6: output paths checked before computing ---------------------------------------------
@pytest.mark.parametrize("out", ["/proc/p.png", "afile/p.png", "adir", "p.jpg"])
def test_bad_output_paths_fail_before_any_work(capsys, tmp_path, monkeypatch, out):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())
    t0 = time.perf_counter()
    code, _, err = run(capsys, "pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2",
                       "--out", out)
    assert code == 2 and time.perf_counter() - t0 < 5.0
    one_error_line(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_reproduce_refuses_a_file_and_empty_selections(capsys, tmp_path):
    (tmp_path / "f").write_text("x")
    for argv in (["--out", tmp_path / "f"], ["--out", tmp_path / "r", "--only", ""],
                 ["--out", tmp_path / "r", "--only", ",,"]):
        code, _, err = run(capsys, "reproduce", *argv)
        assert code == 2
        one_error_line(err)
    assert not (tmp_path / "r").exists()


# ---- 7 and 8: small things -------------------------------------------------------------------
def test_listed_grid_values_are_kept_exactly():
    assert parse_grid("4e-13,0.5").tolist() == [4e-13, 0.5]       # was rounded to K = 0
    assert parse_grid("0:0.4:0.1").tolist() == [0.0, 0.1, 0.2, 0.3, 0.4]
    with pytest.raises(InputError, match="cap"):
        parse_grid("0:1e9:1")


def test_numpy_scalars_are_numbers():
    check_operating_point(np.int64(3), np.float32(19.83))
    with pytest.raises(InputError, match="M_t"):
        check_operating_point(np.bool_(True), 19.83)


def test_degree_message_states_the_real_range(capsys):
    code, _, err = run(capsys, "base", "--Mt", "3", "--Qt", "19.83", "--degree", "0")
    assert code == 2 and "from 1 to 6" in one_error_line(err)


def test_resolution_rejects_bad_values():
    for bad in (dict(cells=-1), dict(cells=2.5), dict(degree=9), dict(grading=float("nan"))):
        with pytest.raises(InputError):
            Resolution(**bad)


def test_json_is_printed_once_under_mpirun(capsys, monkeypatch):
    monkeypatch.setenv("OMPI_COMM_WORLD_RANK", "1")
    code, out, err = run(capsys, "base", "--Mt", "3", "--Qt", "19.83", "--json")
    assert code == 0 and out == "" and err == ""
    monkeypatch.setenv("OMPI_COMM_WORLD_RANK", "0")
    code, out, _ = run(capsys, "base", "--Mt", "3", "--Qt", "19.83", "--json")
    assert code == 0 and json.loads(out)["H_over_dp"] > 0


def test_api_failure_names_its_cause():
    with pytest.raises(SolverError, match="energy balance"):
        BaseStateSolver(Resolution(16, 2)).solve(1e-30, 19.83)
