"""Figure 8 (fem_granular.studies.stability_diagram): the scene run quick, its CSV's dominant
checked against its chiefs; reading the located curves; the verdicts follow the data."""

from types import SimpleNamespace as NS

import numpy as np
import pytest
from conftest import check_png, read_csv

from fem_granular.studies import Session
from fem_granular.studies import stability_diagram as study
from fem_granular.studies.report import load_demo


@pytest.mark.consistency
@pytest.mark.slow
def test_fig08_quick_dominant_is_the_larger_chief(tmp_path):
    """Every grid point's dominant Omega_r in the CSV is the larger of its chiefs (the L
    chief's where K_x = 0 is one)."""
    text = load_demo("fig08_stability_diagram").scene(tmp_path, Session(), quick=True)
    assert "fig08_diagram/diagram.json" in text
    check_png(tmp_path / "fig08_stability_diagram.png")
    rows = [r for r in read_csv(tmp_path / "fig08_stability_diagram.csv") if r["status"] == "ok"]
    assert len(rows) == 8 * 14
    for r in rows:
        chiefs = ([r["K0_re"]] if r["L_is_chief"] else []) + ([r["S_re"]] if r["S_K"] != "" else [])
        if chiefs:
            assert r["dominant_re"] == max(chiefs)


CURVES = {"curve_settings": {"xtol_Qt": 1e-4, "xtol_Mt": 1e-5},
          "curve_points": {"L_zero": [{"along": "Qt", "bracket": [10.0, 20.0], "Mt": 2.0,
                                       "Qt": 12.0},
                                      {"along": "Qt", "bracket": [10.0, 20.0], "Mt": 3.0,
                                       "Qt": 16.0}]},
          "curve_paths": {"L_zero": [[[2.0, 12.0], [3.0, 16.0]]]}}


class _Grid:
    Mt, Qt = np.array([2.0, 3.0]), np.array([10.0, 20.0, 30.0])

    def __init__(self, rows, curves=CURVES):
        self.rows_values, self.curves = rows, curves

    def field(self, what):
        return np.ma.masked_invalid(np.array(self.rows_values))


@pytest.mark.consistency
def test_curves_are_read_where_located_or_interpolated_and_growth_per_row():
    """A curve's crossing of a grid line is the located point there ("root found") or the
    interpolation between the two points around it; a row whose dominant Omega_r falls
    somewhere is reported as not rising."""
    assert study.crossing(CURVES, "L_zero", "Qt", 2.0, 15.0) == (12.0, "root found")
    q, how = study.crossing(CURVES, "L_zero", "Qt", 2.5, 15.0)
    assert how == "interpolated" and q == pytest.approx(14.0)
    m, how = study.crossing(CURVES, "L_zero", "Mt", 15.0, 2.5)
    assert how == "interpolated" and m == pytest.approx(2.75)
    assert study.crossing(CURVES, "L_zero", "Qt", 3.5, 15.0) is None
    rows = study.growth_along_Qt(_Grid([[1.0, 1.6, 1.4], [0.1, 0.2, 0.3]]))
    assert [r["rises"] for r in rows] == [False, True]
    assert rows[0]["max"] == 1.6 and rows[0]["Qt_max"] == 20.0 and rows[0]["last"] == 1.4


def _data(rows, Qt_located, A, B):
    at = [{**p, "Qt": Qt_located} for p in CURVES["curve_points"]["L_zero"][:1]]
    curves = {**CURVES, "curve_points": {"L_zero": at}}
    return {"diagram": _Grid(rows, curves), "short": [],
            "points": {"A": NS(dominant=NS(set=A[0], K=A[1], re=A[2])),
                       "B": NS(dominant=NS(set=B[0], K=B[1], re=B[2]))}}


@pytest.mark.contract
def test_verdicts_follow_the_data():
    good = study.verdicts(_data([[1.0, 1.2, 1.4], [0.1, 0.2, 0.3]], 12.0,
                                ("L", 0.0, 0.0013), ("S", 2.19, -0.0014)))
    assert [v.holds for v in good] == [True, True, True, True]
    # a falling row, a point converged onto its bracket's end, A and B in the wrong sets
    bad = study.verdicts(_data([[1.0, 1.6, 1.4], [0.1, 0.2, 0.3]], 10.0 + 1e-5,
                               ("S", 1.9, 0.01), ("L", 0.0, -0.1)))
    assert [v.holds for v in bad] == [False, False, False, False]


@pytest.mark.contract
def test_critical_points_are_read_off_the_curves_without_a_tolerance():
    data = {"line": None, "diagram": NS(curves={
        **CURVES, "curve_points": {n: [] for n in ("L_zero", "S_zero", "divide",
                                                   "S_boundary", "only_S")},
        "curve_paths": {n: [] for n in ("L_zero", "S_zero", "divide", "S_boundary",
                                        "only_S")}})}
    data["diagram"].curves["curve_paths"]["S_zero"] = [[[4.5, 50.0], [5.0, 53.0]]]
    found = study.critical_points(data)
    assert all(v.holds is None for v in found)
    qtc1 = found[0]
    assert qtc1.paper == 51.31 and qtc1.ours.startswith("51.500 (+0.37 %, interpolated)")
    assert sum(v.ours == "not found" for v in found) == len(found) - 1
