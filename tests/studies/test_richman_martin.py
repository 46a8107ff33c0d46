"""Figure 7 (fem_granular.studies.richman_martin): the scene run, its matching condition
checked in its CSV; the recorded numbers of the comparison; the verdicts follow the data."""

import json

import numpy as np
import pytest
from conftest import check_png, read_csv

from fem_granular.studies import Session
from fem_granular.studies import richman_martin as study
from fem_granular.studies.report import load_demo


@pytest.fixture(scope="module")
def session():
    return Session()


@pytest.mark.slow
@pytest.mark.consistency
def test_fig07_both_models_share_v_at_the_plate(tmp_path, session):
    """The zero-stress Q_t is found so that both models have the same v(0): the CSV's two
    profiles start at the same solids fraction."""
    load_demo("fig07_richman_martin").scene(tmp_path, session, quick=True)
    check_png(tmp_path / "fig07_richman_martin.png")
    rows = read_csv(tmp_path / "fig07_richman_martin.csv")
    for Mt, Qt in ((5.0, 27.7), (3.0, 19.8)):
        at0 = {r["model"]: r["v"] for r in rows
               if (r["Mt"], r["Qt"]) == (Mt, Qt) and r["y_over_dp"] == 0.0}
        assert at0["zero-stress"] == pytest.approx(at0["force-balance"], abs=1e-9)


# Recorded from this code (P3, 48 cells; zero stress with grading 5), not from the paper,
# which gives no numbers for figure 7: matched Q_t, largest relative T difference over the
# common height, the 90-10 % fall width of the zero-stress profile (d_p), its H/d_p.
FIG07_RECORDED = {(5.0, 27.7): (24.1061, 0.170, 0.89, 10.7305),
                  (3.0, 19.8): (16.6654, 0.106, 1.80, 9.9058)}


@pytest.mark.regression
def test_fig07_numbers_and_verdicts(session):
    data = study.compute(session)
    for c in data["points"]:
        Qt_zs, T_rel, width, H_zs = FIG07_RECORDED[(c["Mt"], c["Qt"])]
        assert c["v0_zs"] == pytest.approx(c["v0"], abs=1e-10)
        assert c["Qt_zs"] == pytest.approx(Qt_zs, abs=1e-4)
        assert c["T_rel_max"] == pytest.approx(T_rel, abs=1e-3)
        assert c["fall_zs"]["width"] == pytest.approx(width, abs=1e-2)
        assert c["H_zs"] == pytest.approx(H_zs, abs=1e-4)
    # the step at both points in our model; the zero-stress step only at (5, 27.7), as the
    # paper says of Richman's
    assert [study.is_step(c) for c in data["points"]] == [True, False]
    assert all(v.holds for v in study.verdicts(data))
    json.dumps({k: v for k, v in data.items() if k != "points"})


def _point(Mt, Qt, T_rel, v_at, width):
    y = np.linspace(0.0, 10.0, 11)
    return {"Mt": Mt, "Qt": Qt, "H_ours": 10.0, "H_zs": 11.0, "T_rel_max": T_rel,
            "T_rel_at": 5.0, "v_abs_max": 0.1, "v_abs_at": v_at, "v_abs_lower_half": 0.01,
            "v_rel_at_H": 0.2, "v_top_ours": 0.5, "v_max_ours": 0.6, "v_zs_at_H": 0.4,
            "scale_height_zs": 0.02, "y": y,
            "fall_zs": {"y90": 9.5, "y10": 9.5 + width, "width": width, "v_max": 0.6}}


@pytest.mark.contract
def test_fig07_verdicts_follow_the_measures():
    agree = {"points": [_point(5.0, 27.7, 0.1, 9.8, 0.5), _point(3.0, 19.8, 0.1, 9.8, 2.0)]}
    assert all(v.holds for v in study.verdicts(agree))
    # temperatures far apart, the largest v difference low in the bed, the steps swapped
    against = {"points": [_point(5.0, 27.7, 0.5, 2.0, 2.0), _point(3.0, 19.8, 0.5, 2.0, 0.5)]}
    holds = [v.holds for v in study.verdicts(against)]
    assert holds == [False, False, True, False] * 2
