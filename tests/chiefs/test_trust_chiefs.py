"""No confident wrong answer from the chief searches (issue 27): `neutral` and `diagram`
apply the convergence rule of `eig` (a result resting on a chief whose error estimate
misses the accuracy is an error naming the resolution to raise; the diagram writes its data
first), the jacobi probe in every command that solves eigenproblems gives an error line,
never the wrong numbers, the chiefs Newton reports pass the true-residual rule, the scan
method (the reference) finds a shallow S chief between its grid points, and the verdicts
follow the one rule (fem_granular.eigen.spectrum.verdict)."""

import json

import numpy as np
import pytest

from fem_granular.chiefs import KSearch, interior_maxima
from fem_granular.chiefs.definitions import TURN_DEPTH, resolve_turns, turn_candidates
from fem_granular.cli.main import main
from fem_granular.core import SWEEP_RESOLUTION
from fem_granular.diagram import make_search
from fem_granular.eigen import TRUE_RESIDUAL_BOUND, VERDICTS

from conftest import MATERIAL_IDS, MATERIALS, POINTS, read_csv

JACOBI = "--petsc-option=-st_pc_type=jacobi"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith(("WARNING", "  "))]
    assert len(lines) == 1 and lines[0].startswith("error:"), err
    return lines[0]


# ---- the convergence rule of the sweeps --------------------------------------------------------
@pytest.mark.slow
@pytest.mark.contract
def test_neutral_refuses_unconverged_chiefs(capsys):
    """Probe: `neutral --Mt 4.75 --Qt-range 45:60 --cells 4 --degree 2` reported a crossing
    at 57.5521 and a false L -> S change at 48.2756, exit 0, no warning, error estimate
    0.124. Now one error line naming the resolution to raise, exit 1, no crossing printed
    (also with --json: no JSON object)."""
    argv = ("neutral", "--Mt", "4.75", "--Qt-range", "45:60", "--cells", "4", "--degree", "2")
    code, out, err = run(capsys, *argv)
    assert code == 1 and "crosses zero" not in out and "->" not in out
    line = one_error_line(err)
    assert "raise --cells" in line and "miss the accuracy" in line
    code, out, err = run(capsys, *argv, "--json")
    assert code == 1 and out == ""


@pytest.mark.contract
def test_diagram_writes_unconverged_points_then_fails(capsys, tmp_path):
    """The diagram's form of the rule: the points are computed and written (CSV and JSON,
    flagged converged false), then one error line says how many and where, exit 1."""
    out = tmp_path / "d"
    code, stdout, err = run(capsys, "diagram", "--Mt", "4.75", "--Qt", "45,50", "--cells", 4,
                            "--degree", 2, "--out", out, "--no-progress", "--no-curves",
                            "--no-cache", "--files", "csv,json", "--json")
    assert code == 1
    line = one_error_line(err)
    assert "miss the accuracy" in line and "(4.75, 45)" in line and "raise --cells" in line
    summary = json.loads(stdout)
    assert summary["unconverged"] and {"Mt", "Qt", "chiefs"} <= set(summary["unconverged"][0])
    data = json.loads((out / "diagram.json").read_text())
    assert any(p["S"] and not p["S"]["converged"] for p in data["points"])
    rows = read_csv(out / "diagram.csv")
    assert [r["converged"] for r in rows] == [0.0, 0.0]
    assert all(r["verdict"] in VERDICTS for r in rows)


# ---- the jacobi probe in every command -----------------------------------------------------------
@pytest.mark.contract
@pytest.mark.parametrize("argv", [
    ["dispersion", "--Mt", "4.75", "--Qt", "51.31", "--K", "0:3:0.5"],
    ["neutral", "--Mt", "4.75", "--Qt-range", "50:52", "--Qt-step", "1"],
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--out", "{tmp}/p.png"],
    ["surface", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--pattern", "stripes",
     "--out", "{tmp}/s.png"],
    ["evolve", "--Mt", "3", "--Qt", "19.83", "--cells", "16", "--t-end", "1.5", "--no-images",
     "--out", "{tmp}/e"],
], ids=["dispersion", "neutral", "pattern", "surface", "evolve"])
@pytest.mark.slow
def test_inexact_transformation_is_an_error_in_every_command(capsys, tmp_path, argv):
    """Probe: -st_pc_type=jacobi breaks `neutral` (no crossing where it is 51.406, false
    L <-> S changes), `evolve` and `diagram`, silently. Now every command that solves an
    eigenproblem ends with one error line naming the true residual, exit 1, and writes no
    result."""
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    code, out, err = run(capsys, *argv, JACOBI)
    assert code == 1
    line = one_error_line(err)
    assert "true residual" in line and "st_pc_type" in line
    assert "crosses zero" not in out and "->" not in out
    assert not (tmp_path / "p.png").exists() and not (tmp_path / "s.png").exists()


@pytest.mark.slow
@pytest.mark.contract
def test_inexact_transformation_in_the_diagram(capsys, tmp_path):
    """The diagram under -st_pc_type=jacobi: every point fails (written as failed rows, not
    numbers, and never cached), one error line, exit 1."""
    out = tmp_path / "d"
    code, _, err = run(capsys, "diagram", "--Mt", "4.75", "--Qt", "50,52", "--out", out,
                       "--no-progress", "--no-curves", "--files", "json", JACOBI)
    assert code == 1
    assert "true residual" in one_error_line(err)
    data = json.loads((out / "diagram.json").read_text())
    assert all(p["status"] == "failed" for p in data["points"])
    assert not list((out / "cache").glob("*.json"))
    # the same directory without the option computes every point afresh
    code, _, _ = run(capsys, "diagram", "--Mt", "4.75", "--Qt", "50,52", "--out", out,
                     "--no-progress", "--no-curves", "--files", "json")
    assert code == 0
    data = json.loads((out / "diagram.json").read_text())
    assert data["stats"]["computed"] == 2 and all(p["status"] == "ok" for p in data["points"])


# ---- the chiefs pass the same rules ----------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("point", POINTS)
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
def test_newton_chiefs_pass_the_true_residual_rule(point, material):
    """The eigenpairs behind the newton search's chiefs (its corrected Points at K = 0 and at
    K_S) satisfy A(K) q = Omega B q to the bound, and the chiefs carry a verdict of the one
    rule, consistent with their sign and error estimate."""
    search = make_search(SWEEP_RESOLUTION, material, KSearch(method="newton"))
    c = search.at(*point, material)
    for p in (search.newton.points.get("L"), search.newton.points.get("S")):
        if p is not None:
            assert p.true_residual <= TRUE_RESIDUAL_BOUND
    for chief in (c.K0, c.S):
        if chief is None:
            continue
        assert chief.eigenvalue is None or chief.eigenvalue.verified
        v = chief.verdict
        assert v in VERDICTS and chief.as_dict()["verdict"] == v
        if abs(chief.re) > chief.error_estimate + 1e-10:
            assert v == ("unstable" if chief.re > 0 else "stable")
        else:
            assert v == "neutral"


# ---- the scan method finds a shallow maximum between its grid points -----------------------------
# Omega_r' = S0 - C (K - K0)^2: falling everywhere except within sqrt(S0 / C) = 0.025 of
# K0, where a minimum and a maximum 2.7e-6 apart sit inside one 0.25 step (the shape of
# the (2.75, 30) probe, whose slopes vary over about the same width), in closed form.
S0, C = 8e-5, 0.128


def _hidden_turn(K, K0):
    x = np.asarray(K, dtype=float) - K0
    return 0.3 + S0 * x - C * x**3 / 3


@pytest.mark.consistency
@pytest.mark.parametrize("K0", [1.25, 1.30, 1.36, 1.43, 0.8, 2.1])
def test_resolve_turns_finds_a_maximum_hidden_inside_one_step(K0):
    """A model problem with a known answer (the maximum at K0 + sqrt(S0 / C)): the plain
    0.25 grid shows no bracket wherever K0 lies between its points; after resolve_turns the
    maximum is bracketed and Brent locates it; the samples added stay few."""
    def re(K):
        return float(_hidden_turn(K, K0))

    want = K0 + np.sqrt(S0 / C)
    grid = list(np.arange(0.0, 3.0 + 1e-9, 0.25))
    values = [re(K) for K in grid]
    assert not interior_maxima(re, grid, values, 1e-6, True)      # the plain grid misses it
    assert turn_candidates(grid, values)
    calls = []

    def counted(K):
        calls.append(K)
        return re(K)

    g, v = resolve_turns(counted, grid, values, 0.25 / 2**TURN_DEPTH)
    found = interior_maxima(re, g, v, 1e-7, True)
    assert len(found) == 1 and abs(found[0] - want) < 1e-5
    assert len(calls) <= 3 * TURN_DEPTH


@pytest.mark.consistency
def test_resolve_turns_adds_nothing_to_a_curve_without_hidden_turns():
    """The refinement costs nothing where the grid's slopes are far from zero at their
    extrema (a Gaussian bump and a monotone fall, each resolved by the grid)."""
    def re(K):
        return float(np.exp(-(K - 1.5) ** 2) - 0.2 * K)

    grid = list(np.arange(0.0, 8.0 + 1e-9, 0.25))
    values = [re(K) for K in grid]
    g, v = resolve_turns(re, grid, values, 0.25 / 2**TURN_DEPTH)
    assert g == grid


@pytest.mark.regression
def test_scan_method_finds_the_shallow_S_chief_at_2_75_30():
    """Probe: `diagram --method scan` at (2.75, 30) reported no S chief, where a dense
    dispersion scan shows a maximum of depth 5e-6 at K_x = 1.388 (the newton method finds
    it). Now the scan method finds the same chief (measured K_S 1.38810, Omega_r 0.2997500)."""
    scan = make_search(SWEEP_RESOLUTION, MATERIALS[0], KSearch(method="scan")).at(2.75, 30.0)
    newton = make_search(SWEEP_RESOLUTION, MATERIALS[0], KSearch(method="newton")).at(2.75, 30.0)
    assert newton.S is not None and scan.S is not None
    assert abs(scan.S.K - newton.S.K) < 1e-4 and abs(scan.S.re - newton.S.re) < 1e-9
    assert any("refined" in n for n in scan.notes)


# ---- verdicts in the sweeps' records -------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.contract
def test_dispersion_and_neutral_records_carry_the_verdict(capsys):
    code, out, _ = run(capsys, "dispersion", "--Mt", "3", "--Qt", "19.83", "--K", "0:1:0.5",
                       "--cells", 16, "--json")
    assert code == 0
    rec = json.loads(out)
    assert all(c["verdict"] in VERDICTS for c in rec["chiefs"])
    assert rec["dominant"] is None or rec["dominant"]["verdict"] in VERDICTS
    code, out, _ = run(capsys, "neutral", "--Mt", "3", "--Qt-range", "18:22", "--Qt-step", "2",
                       "--xtol", "1e-3", "--json")
    assert code == 0
    rec = json.loads(out)
    assert all(s["verdict"] in VERDICTS for s in rec["scan"] if s["dominant"])
    assert rec["unconverged"] == []
