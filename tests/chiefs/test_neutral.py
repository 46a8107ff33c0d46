"""Chief eigenvalues along Q_t, neutral points and mode changes (paper section 4), and the
`fem-granular neutral` contract. Resolution: the diagram's default (P4, 16 cells, grading 3),
whose chiefs agree with P4 on 48 cells to 5e-7 over the paper's range."""

import json

import pytest

from fem_granular.cli.main import main
from fem_granular.diagram import make_search
from fem_granular.chiefs import KSearch, QtLine, neutral
from fem_granular.core import SWEEP_RESOLUTION, Material

from conftest import OTHER_MATERIAL, POINT_A, POINT_B


@pytest.fixture(scope="module")
def search():
    return make_search(SWEEP_RESOLUTION, Material())


@pytest.mark.regression
@pytest.mark.paper
def test_L_chief_zero_at_Mt_2_75_matches_paper(search):
    """Paper: at M_t = 2.75 the L-C eigenvalue reaches zero at Q_t = 15.74 (fig 10a, b')."""
    # Measured: 15.7389, 7e-5 below the paper's value (asserted 1e-3, was 1e-2).
    result = neutral(search, 2.75, [10.0, 15.0, 20.0])
    assert len(result.crossings) == 1
    c = result.crossings[0]
    assert c.set == "L" and c.K == 0.0
    assert c.Qt == pytest.approx(15.74, rel=1e-3)
    assert c.residual < 1e-6
    # Below it stable, above it unstable, and the L chief dominant throughout.
    assert [p.dominant.set for p in result.scan] == ["L", "L", "L"]
    assert result.scan[0].dominant.re < 0 < result.scan[-1].dominant.re


@pytest.mark.regression
@pytest.mark.paper
def test_L_equals_S_near_paper_value_at_Mt_3_35(search):
    """Paper: at M_t = 3.35, L-C = S-C at Q_t = 30.32 (fig 10b, b'); ours lies just above."""
    # Measured: 30.45, 0.43 % above the paper's value; the tolerance is that with margin.
    line = QtLine(search, 3.35)
    changes = line.mode_changes([25.0, 30.0, 35.0])
    assert len(changes) == 1
    m = changes[0]
    assert (m.from_set, m.to_set, m.kind) == ("L", "S", "crossing")
    assert m.Qt == pytest.approx(30.32, rel=0.006) and m.Qt > 30.32
    at = line.at(m.Qt)
    assert at.L.re == pytest.approx(at.S.re, abs=1e-6)
    assert 1.8 < at.S.K < 2.2 and at.S.im == 0.0


@pytest.mark.regression
@pytest.mark.paper
def test_S_crossing_at_Mt_4_75_near_B(search):
    """Paper: S-C reaches zero at Q_t = 51.31 (point B) with K_x near 2.2."""
    # Measured: 51.41.
    result = neutral(search, 4.75, [50.0, 55.0])
    (c,) = result.crossings
    assert c.set == "S" and 2.1 < c.K < 2.3
    assert c.Qt == pytest.approx(51.31, rel=0.01)
    assert c.Qt > 51.31  # our Omega_r at B is -0.00137: the zero lies just above


@pytest.mark.regression
def test_chiefs_at_reference_points(search):
    # Measured (SWEEP_RESOLUTION): L 0.0012904065 (error estimate 2.2e-7), S 2.1877187,
    # -0.0013707432 (1.5e-6). Was: abs 2e-5 around 0.00129 and -0.00137, K to 2e-3, error
    # estimates < 1e-4. K is Brent's maximum (xtol 1e-4); Omega_r at a maximum is flat in K.
    a = search.at(*POINT_A)
    assert a.L_is_chief and a.dominant.set == "L"
    assert a.L.re == pytest.approx(0.001290407, abs=1e-8)
    assert a.L.error_estimate < 2e-6 and a.L.converged
    b = search.at(*POINT_B)
    assert b.dominant.set == "S" and b.S.kind == "standing"
    assert b.S.K == pytest.approx(2.1877, abs=2e-4)
    assert b.S.re == pytest.approx(-0.00137074, abs=1e-8)
    assert b.S.error_estimate < 2e-5


@pytest.mark.regression
def test_S_chief_disappears_cleanly(search):
    """At M_t = 2.75 the S chief 'blends in' with the L chief at high Q_t (fig 10a, e'):
    no local maximum at K > 0 is left, which is reported as None, not as a number."""
    c = search.at(2.75, 46.65)
    assert c.S is None and c.L_is_chief and c.dominant.set == "L"
    assert c.as_dict()["S"] is None
    line = QtLine(search, 2.75)
    assert line.omega(46.65, "S") is None


@pytest.mark.regression
def test_L_chief_vanishes_where_only_S_exists(search):
    """At M_t = 4.75, Q_t = 99.13 there is one peak only (fig 10c, d'): K = 0 is a local
    minimum, so there is no L chief, while the leading eigenvalue at K = 0 is still kept."""
    c = search.at(4.75, 99.13)
    assert not c.L_is_chief and c.L is None
    assert c.S is not None and c.dominant.set == "S"
    assert c.K0.re < c.S.re


@pytest.mark.contract
def test_search_settings_validated():
    from fem_granular.core import InputError

    with pytest.raises(InputError):
        KSearch(K_step=0.0)
    with pytest.raises(InputError):
        KSearch(K_max=1.0, K_limit=0.5)


# ---- CLI ----------------------------------------------------------------------------------------
def _cli_json(*argv):
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(list(argv))
    return code, json.loads(buf.getvalue())


@pytest.fixture(scope="module")
def neutral_2_75():
    return _cli_json("neutral", "--Mt", "2.75", "--Qt-range", "10:20", "--json")


@pytest.fixture(scope="module")
def neutral_3_35():
    return _cli_json("neutral", "--Mt", "3.35", "--Qt-range", "25:35", "--json")


@pytest.mark.contract
def test_cli_neutral_json_contract(neutral_2_75):
    code, rec = neutral_2_75
    assert code == 0
    assert rec["Mt"] == 2.75
    assert set(rec) >= {"Mt", "crossings", "mode_changes"}
    assert rec["crossings"]
    for c in rec["crossings"]:
        assert set(c) >= {"Qt", "set", "K"} and 10 <= c["Qt"] <= 20
    assert rec["paper"]["crossings"][0]["Qt"] == 15.74


@pytest.mark.regression
@pytest.mark.paper
def test_cli_neutral_crossing_at_Mt_2_75(neutral_2_75):
    (c,) = neutral_2_75[1]["crossings"]
    assert c["set"] == "L" and c["Qt"] == pytest.approx(15.74, rel=1e-3)  # was 1e-2; 7e-5
    assert neutral_2_75[1]["mode_changes"] == []   # the keys of a mode change: the next test


@pytest.mark.contract
def test_cli_neutral_mode_change_keys(neutral_3_35):
    code, rec = neutral_3_35
    assert code == 0 and rec["mode_changes"]
    for m in rec["mode_changes"]:
        assert set(m) >= {"from", "to", "Qt"} and 25 <= m["Qt"] <= 35


@pytest.mark.regression
@pytest.mark.paper
def test_cli_neutral_mode_change_at_Mt_3_35(neutral_3_35):
    (m,) = neutral_3_35[1]["mode_changes"]
    assert (m["from"], m["to"]) == ("L", "S") and 29 < m["Qt"] < 32


@pytest.mark.contract
@pytest.mark.parametrize("argv", [
    ["neutral", "--Mt", "-1"],
    ["neutral", "--Mt", "nan"],
    ["neutral", "--Mt", "3", "--Qt-range", "20:10"],
    ["neutral", "--Mt", "3", "--Qt-range", "abc"],
    ["neutral", "--Mt", "3", "--Qt-step", "0"],
    ["neutral", "--Mt", "3", "--cells", "2"],
    ["neutral", "--Mt", "3", "--ew", "1.5"],
    ["neutral", "--Mt", "3", "--K-step", "-0.1"],
    ["neutral"],
])
def test_cli_neutral_bad_input(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:")


@pytest.mark.regression
def test_follow_zero_agrees_with_bracketed_root(search):
    """The zero followed from a distant guess (fig 13's method) is the one brentq finds on
    a scan (fig 8's method)."""
    from fem_granular.chiefs import follow_zero

    z = follow_zero(search, "L", 2.75, 30.0)
    assert z is not None and z.set == "L"
    assert z.Qt == pytest.approx(15.7389, abs=2e-3)
    s = follow_zero(search, "S", 4.75, 60.0, K_hint=2.2)
    assert s.Qt == pytest.approx(51.406, abs=2e-3) and 2.1 < s.K < 2.3


@pytest.mark.regression
@pytest.mark.paper
def test_neutral_curve_dividing_point_and_restitution_trend():
    """Between M_t = 3 (L reaches zero first) and 4 (S first) the neutral contour passes
    from layer to stationary mode where both zeros coincide; a more elastic plate (e_w 0.7)
    needs less energy to destabilise (paper, fig 13a)."""
    from fem_granular.chiefs import neutral_curve

    out = {}
    for e_w in (0.5, 0.7):
        material = Material(e_w=e_w)
        out[e_w] = neutral_curve(make_search(SWEEP_RESOLUTION, material), [3.0, 4.0], 15.0, material)
    rows = out[0.5]["rows"]
    assert [r["set"] for r in rows] == ["L", "S"]
    (d,) = out[0.5]["dividing"]
    assert 3.0 < d["Mt"] < 4.0 and d["gap"] < 1e-2
    assert rows[0]["Qt"] < d["Qt"] < rows[1]["Qt"]
    for r5, r7 in zip(out[0.5]["rows"], out[0.7]["rows"]):
        assert r7["Qt"] < r5["Qt"]


@pytest.mark.consistency
@pytest.mark.parametrize("point, material", [
    (POINT_A, Material()), (POINT_B, Material()), (POINT_B, Material(e_w=0.7)),
    ((2.5, 60.0), OTHER_MATERIAL), ((5.0, 27.7), OTHER_MATERIAL)],
    ids=["A", "B", "B-ew0.7", "2.5,60-other", "5,27.7-other"])
@pytest.mark.slow
def test_dispersion_and_chief_search_find_the_same_chiefs(point, material):
    """One definition of the chiefs: `dispersion` (figure 9) on the chief search's own K grid
    and ChiefSearch.at (figure 8, the diagram) agree on which chiefs exist, where, and
    which dominates, at any operating point and material."""
    import numpy as np

    from fem_granular.chiefs import dispersion

    search = make_search(SWEEP_RESOLUTION, material)
    cfg = search.search
    c = search.at(*point, material)
    grid = np.arange(0.0, cfg.K_max + 0.5 * cfg.K_step, cfg.K_step)
    d = dispersion(search.spectrum, grid, nev=cfg.nev, target=cfg.target, xtol=cfg.xtol,
                   delta=cfg.delta)
    assert (d.chief("L") is not None) == c.L_is_chief
    S = d.chief("S")
    assert (S is None) == (c.S is None)
    if S is not None:
        assert S.K == pytest.approx(c.S.K, abs=10 * cfg.xtol)
        assert S.re == pytest.approx(c.S.re, abs=c.S.error_estimate + 1e-9)
    if c.L_is_chief:
        # the same eigenproblem solved twice (its LU and Krylov start differ): round-off
        assert d.chief("L").re == pytest.approx(c.L.re, abs=1e-10)
    assert d.dominant.set == c.dominant.set

