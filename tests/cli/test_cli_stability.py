"""Contracts of `fem-granular eig` and `fem-granular dispersion`."""

import json

import pytest
from conftest import cli_json

from fem_granular.cli.main import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err




@pytest.mark.contract
def test_eig_json_contract(capsys):
    code, out, _ = run(capsys, "eig", "--Mt", "3.0", "--Qt", "19.83", "--K", "0.5", "--nev", "6",
                       "--json")
    assert code == 0
    rec = json.loads(out)
    assert rec["K"] == 0.5
    vals = rec["eigenvalues"]
    assert len(vals) == 6
    for e in vals:
        assert set(("re", "im", "error_estimate", "converged")) <= set(e)
    # by Re descending; the two members of a conjugate pair (real parts equal up to
    # round-off) with Im >= 0 first
    for a, b in zip(vals, vals[1:]):
        tie = abs(a["re"] - b["re"]) <= 1e-9 * max(1.0, abs(a["re"]))
        assert a["re"] >= b["re"] or tie
        if tie and abs(a["im"] + b["im"]) <= 1e-9 * max(1.0, abs(a["im"])) and a["im"] != 0:
            assert a["im"] > 0 > b["im"]
    best = next(e for e in vals if e["converged"])
    assert rec["leading"]["re"] == best["re"] and rec["leading"]["im"] == best["im"]
    assert rec["runtime_s"] > 0


@pytest.mark.regression
@pytest.mark.paper
def test_eig_leading_at_A_matches_table5():
    rec = cli_json("eig", "--Mt", "3.0", "--Qt", "19.83", "--K", "0.5", "--nev", "6", "--json")
    assert rec["leading"]["re"] == pytest.approx(-0.12386, rel=1e-2)   # paper, table 5


@pytest.mark.slow
@pytest.mark.consistency
def test_eig_three_dimensional(capsys):
    code, out, _ = run(capsys, "eig", "--Mt", "3.0", "--Qt", "19.83", "--K", "0.3", "--Kz", "0.4",
                       "--cells", "24", "--json")
    rec = json.loads(out)
    code2, out2, _ = run(capsys, "eig", "--Mt", "3.0", "--Qt", "19.83", "--K", "0.5",
                         "--cells", "24", "--json")
    # |K| = 0.5 either way: isotropy (measured 4.9e-15; was abs=1e-9, the eigensolver's
    # relative tolerance is 1e-12)
    assert rec["leading"]["re"] == pytest.approx(json.loads(out2)["leading"]["re"], abs=1e-12)


@pytest.fixture(scope="module")
def dispersion_B(tmp_path_factory):
    png = tmp_path_factory.mktemp("disp") / "disp.png"
    rec = cli_json("dispersion", "--Mt", "4.75", "--Qt", "51.31", "--K", "0:3:0.25",
                   "--cells", "24", "--json", "--png", str(png))
    return rec, png


@pytest.mark.slow
@pytest.mark.contract
def test_dispersion_json_and_png(dispersion_B):
    rec, png = dispersion_B
    assert len(rec["K"]) == len(rec["leading"]) == 13
    assert rec["chiefs"]
    for c in rec["chiefs"]:
        assert set(("K", "re", "im", "set", "kind")) <= set(c)
    assert set(("K", "re", "im", "set", "kind")) <= set(rec["dominant"])
    assert png.stat().st_size > 10000


@pytest.mark.regression
@pytest.mark.paper
def test_dispersion_at_B_stationary_mode_near_K22(dispersion_B):
    dom = dispersion_B[0]["dominant"]
    assert dom["set"] == "S" and dom["kind"] == "standing" and 2.0 < dom["K"] < 2.4


@pytest.mark.contract
@pytest.mark.parametrize("argv", [
    ["eig", "--Mt", "3", "--Qt", "19.83", "--K", "-1"],
    ["eig", "--Mt", "3", "--Qt", "19.83", "--K", "inf"],
    ["eig", "--Mt", "3", "--Qt", "19.83"],
    ["eig", "--Mt", "3", "--Qt", "19.83", "--K", "1", "--degree", "1"],
    ["eig", "--Mt", "3", "--Qt", "19.83", "--K", "1", "--cells", "2"],
    ["eig", "--Mt", "3", "--Qt", "19.83", "--K", "1", "--nev", "0"],
    ["eig", "--Mt", "3", "--Qt", "19.83", "--K", "1", "--linearisation", "magic"],
    ["eig", "--Mt", "3", "--Qt", "19.83", "--K", "1", "--atol", "-1"],
    ["dispersion", "--Mt", "3", "--Qt", "19.83", "--K", "0:4:-1"],
    ["dispersion", "--Mt", "3", "--Qt", "19.83", "--K", "a:b:c"],
    ["dispersion", "--Mt", "3", "--Qt", "19.83", "--K", "-1,2"],
    ["dispersion", "--Mt", "-3", "--Qt", "19.83"],
    ["dispersion", "--Mt", "3", "--Qt", "19.83", "--ep", "2"],
])
def test_bad_input_contract(capsys, argv):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")


@pytest.fixture(scope="module")
def leading_A_K0():
    return cli_json("eig", "--Mt", "3", "--Qt", "19.83", "--K", "0", "--json")["leading"]


@pytest.mark.slow
@pytest.mark.contract
@pytest.mark.parametrize("target", ["-10", "0"])
def test_eig_target_left_of_the_spectrum_is_moved_right(capsys, target, leading_A_K0):
    """With shift-and-invert the leading eigenvalue must lie left of the target: a target
    inside the spectrum (-10) or on a singular shifted operator (0, a zero pivot at K = 0)
    is moved right, and the true leading eigenvalue is reported: the default target's
    (whose value, 0.00129040, tests/test_stability.py stores)."""
    code, out, err = run(capsys, "eig", "--Mt", "3", "--Qt", "19.83", "--K", "0",
                         f"--target={target}", "--json")
    assert code == 0
    lead = json.loads(out)["leading"]
    assert lead["re"] == pytest.approx(leading_A_K0["re"], abs=1e-10)  # was 0.0012904 +- 1e-6
    assert lead["target"] > lead["re"] + 0.5 and lead["cells"] == 48
    assert "moved to" in err and "Traceback" not in err and "[0]" not in err
