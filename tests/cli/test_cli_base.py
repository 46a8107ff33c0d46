"""The `fem-granular base` contract: JSON keys, profiles at --at, exit statuses, one-line
errors and no traceback."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from fem_granular.cli.main import main

pytestmark = pytest.mark.contract
EXE = Path(sys.executable).with_name("fem-granular")


def run_main(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_json_contract(capsys):
    code, out, err = run_main(capsys, "base", "--Mt", "3.0", "--Qt", "19.83",
                              "--at", "0,0.2,0.4,0.6,0.8,1", "--json")
    assert code == 0
    rec = json.loads(out)
    for key in ("H_over_dp", "H", "Y", "v", "T", "mass_residual", "energy_balance", "solver"):
        assert key in rec
    assert rec["Y"] == [0, 0.2, 0.4, 0.6, 0.8, 1]
    assert len(rec["v"]) == len(rec["T"]) == 6
    assert rec["H"] == pytest.approx(rec["H_over_dp"] * 5e-4)
    for key in ("input_flux", "wall_loss", "dissipation", "relative_imbalance"):
        assert key in rec["energy_balance"]
    for key in ("cells", "degree", "newton_iterations", "runtime_s"):
        assert key in rec["solver"]
    # The paper's H (table 3) from this command: tests/test_basestate.py (a regression test).


def test_default_profiles_at_mesh_nodes(capsys):
    code, out, _ = run_main(capsys, "base", "--Mt", "3", "--Qt", "20", "--cells", "12",
                            "--degree", "1", "--json")
    rec = json.loads(out)
    assert code == 0 and len(rec["Y"]) == 13
    assert rec["Y"][0] == 0.0 and rec["Y"][-1] == pytest.approx(1.0)


def test_material_flags_reach_the_solver(capsys):
    _, out, _ = run_main(capsys, "base", "--Mt", "3", "--Qt", "20", "--ew", "0.97", "--dp",
                         "1e-3", "--json")
    rec = json.loads(out)
    assert rec["parameters"]["e_w"] == 0.97
    assert rec["H"] == pytest.approx(rec["H_over_dp"] * 1e-3)


def test_human_summary(capsys):
    code, out, _ = run_main(capsys, "base", "--Mt", "3", "--Qt", "19.83")
    assert code == 0 and "H =" in out and "energy:" in out


@pytest.mark.parametrize("argv", [
    ["--Mt", "-3", "--Qt", "19.83"],
    ["--Mt", "abc", "--Qt", "19.83"],
    ["--Mt", "nan", "--Qt", "19.83"],
    ["--Mt", "3", "--Qt", "0"],
    ["--Mt", "3", "--Qt", "19.83", "--ep", "1.2"],
    ["--Mt", "3", "--Qt", "19.83", "--ep", "0"],
    ["--Mt", "3", "--Qt", "19.83", "--ew", "-0.1"],
    ["--Mt", "3", "--Qt", "19.83", "--vm", "0.9"],
    ["--Mt", "3", "--Qt", "19.83", "--dp", "-1"],
    ["--Mt", "3", "--Qt", "19.83", "--unknown-flag"],
    ["--Mt", "3"],
    ["--Mt", "3", "--Qt", "19.83", "--at", "0,1.5"],
    ["--Mt", "3", "--Qt", "19.83", "--at", "0,x"],
    ["--Mt", "3", "--Qt", "19.83", "--cells", "0"],
    ["--Mt", "3", "--Qt", "19.83", "--cells", "2.5"],
    ["--Mt", "3", "--Qt", "19.83", "--degree", "9"],
])
def test_bad_input_one_error_line_exit_2(capsys, argv):
    code, out, err = run_main(capsys, "base", *argv)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")


def test_no_base_state_exit_1(capsys):
    code, out, err = run_main(capsys, "base", "--Mt", "3", "--Qt", "19.83", "--ep", "1",
                              "--ew", "1")
    assert code == 1 and out == ""
    assert err.startswith("error: ") and "no steady base state" in err


@pytest.mark.slow
def test_installed_console_script_never_prints_a_traceback():
    """The real entry point, in a fresh interpreter: no traceback on bad input or on an
    unknown command."""
    for argv, status in ((["base", "--Mt", "x", "--Qt", "1"], 2), (["nosuchcommand"], 2),
                         (["base", "--Mt", "20", "--Qt", "1e-3", "--cells", "16"], 1)):
        r = subprocess.run([str(EXE), *argv], capture_output=True, text=True, timeout=120)
        assert r.returncode == status, (argv, r.stderr)
        assert "Traceback" not in r.stderr
        assert r.stderr.strip().splitlines()[-1].startswith("error: ")
