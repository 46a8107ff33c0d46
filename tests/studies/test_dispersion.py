"""Figure 9 (fem_granular.studies.dispersion): the scene run, its chiefs checked as maxima of
its own curves; the paper's dominant modes and regimes at A and B on a coarser mesh; the
verdicts follow the data."""

from types import SimpleNamespace as NS

import numpy as np
import pytest
from conftest import POINT_A, POINT_B, check_png, read_csv

from fem_granular.studies import Session
from fem_granular.studies import dispersion as study
from fem_granular.studies.report import load_demo

CELLS = 24
K_COARSE = np.round(np.arange(0.0, 4.01, 0.2), 10)


@pytest.fixture(scope="module")
def session():
    return Session()


@pytest.mark.slow
@pytest.mark.consistency
def test_fig09_chiefs_are_maxima_of_the_curves(tmp_path, session):
    """Every chief of fig09_chiefs.csv, refined between grid points, lies at or above the
    leading Omega_r of the grid points around it in fig09_dispersion.csv."""
    load_demo("fig09_dispersion").scene(tmp_path, session, quick=True)
    check_png(tmp_path / "fig09_dispersion.png")
    curve = read_csv(tmp_path / "fig09_dispersion.csv")
    chiefs = read_csv(tmp_path / "fig09_chiefs.csv")
    assert {c["point"] for c in chiefs} == {"A", "B"}
    for c in chiefs:
        K = np.array([r["K"] for r in curve if r["point"] == c["point"]])
        re = np.array([r["Omega_r"] for r in curve if r["point"] == c["point"]])
        j = int(np.searchsorted(K, c["K"]))
        around = re[max(j - 1, 0):j + 1]
        assert c["Omega_r"] >= around.max() - 1e-10, (c, around)


@pytest.fixture(scope="module")
def fig09(session):
    return study.compute(session, points={"A": POINT_A, "B": POINT_B}, Ks=K_COARSE,
                         cells=CELLS)


@pytest.mark.regression
@pytest.mark.paper
def test_fig09_point_A_layer_mode_dominant_and_unstable(fig09):
    dom = fig09["points"]["A"]["dispersion"].dominant
    assert dom.set == "L" and dom.K == 0.0
    assert dom.re > 0.0 and dom.im == 0.0


@pytest.mark.regression
@pytest.mark.paper
def test_fig09_point_B_stationary_mode_dominant_near_K22(fig09):
    d = fig09["points"]["B"]["dispersion"]
    dom = d.dominant
    assert dom.set == "S" and dom.kind == "standing"
    assert 2.0 < dom.K < 2.4
    assert d.chief("L").re < dom.re


@pytest.mark.regression
@pytest.mark.paper
def test_fig09_point_A_regimes_standing_travelling_standing(fig09):
    regs = fig09["points"]["A"]["regimes"]
    assert [r["name"] for r in regs] == ["I", "II", "III"]
    assert [r["kind"] for r in regs] == ["standing", "travelling", "standing"]
    II = regs[1]
    # Regime II lies around 0.3 < K_x < 0.9 and its boundaries were bisected between the
    # grid points (not left on them).
    assert 0.2 < II["K_lo"] < 0.45 and 0.75 < II["K_hi"] < 1.0
    assert II["K_lo"] not in K_COARSE and II["K_hi"] not in K_COARSE
    d = fig09["points"]["A"]["dispersion"]
    inside = [e for K, e in zip(d.K, d.leading) if II["K_lo"] < K < II["K_hi"]]
    assert inside and all(e.im != 0.0 for e in inside)
    assert fig09["points"]["A"]["max_error_estimate"] < 1e-4


def _pt(set_, K, re, kinds, name="B"):
    dom = NS(set=set_, K=K, re=re, kind="standing", verdict="neutral")
    return {"points": {name: {"name": name, "Mt": 4.75, "Qt": 51.31,
                              "dispersion": NS(dominant=dom),
                              "regimes": [{"kind": k} for k in kinds]}}}


@pytest.mark.contract
def test_fig09_verdicts_say_no_when_the_dominant_or_regimes_differ():
    paper = ("standing", "travelling", "standing")
    assert [v.holds for v in study.verdicts(_pt("S", 2.19, -0.0014, paper))] == [True, True]
    assert [v.holds for v in study.verdicts(_pt("L", 0.0, -0.1, paper[:2]))] == [False, False]
    # B's dominant too far from K_x = 2.2, or growing too fast to be "about 0"
    assert not study.verdicts(_pt("S", 2.4, -0.0014, paper))[0].holds
    assert not study.verdicts(_pt("S", 2.19, 0.05, paper))[0].holds
    assert [v.holds for v in study.verdicts(_pt("S", 1.9, 0.01, paper, "A"))] == [False, True]
    assert study.verdicts(_pt("L", 0.0, 0.001, paper, "A"))[0].holds
