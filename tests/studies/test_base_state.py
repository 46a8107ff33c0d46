"""Figures 2-6 (fem_granular.studies.base_state): each scene run quick into a fresh
directory, one computed number checked against an independent expectation, its images
checked; and the verdicts of each figure follow the data (synthetic numbers, no solver)."""

import numpy as np
import pytest
from conftest import MATERIAL_IDS, MATERIALS, check_png, read_csv

from fem_granular.core import Material
from fem_granular.studies import Session
from fem_granular.studies import base_state as study
from fem_granular.studies.report import load_demo


@pytest.fixture(scope="module")
def session():
    return Session()


# ---- the scenes, run -----------------------------------------------------------------------
@pytest.mark.consistency
def test_fig02_heights_on_a_continuation_path_equal_a_fresh_solve(tmp_path, session,
                                                                  base_solver):
    """A point of figure 2's continuation paths is the state a fresh solver finds there."""
    load_demo("fig02_bed_height").scene(tmp_path, session, quick=True)
    check_png(tmp_path / "fig02_bed_height.png")
    row = read_csv(tmp_path / "fig02_bed_height.csv")[-1]
    fresh = base_solver.solve(row["Mt"], row["Qt"], Material()).H_over_dp
    assert row["H_over_dp"] == pytest.approx(fresh, rel=1e-8)


@pytest.mark.slow
@pytest.mark.consistency
def test_fig03_the_point_on_both_paths_has_one_maximum(tmp_path, session):
    """(M_t, Q_t) = (3.5, 34.99) lies on both continuation paths, in Q_t and in M_t: its
    solids-fraction maximum and height are the same from either."""
    load_demo("fig03_04_profiles").scene(tmp_path, session, quick=True)
    for png in ("fig03_solids_fraction.png", "fig04_temperature.png"):
        check_png(tmp_path / png)
    rows = [r for r in read_csv(tmp_path / "fig03_maxima.csv")
            if (r["Mt"], r["Qt"]) == (3.5, 34.99)]
    assert sorted(r["panel"] for r in rows) == ["a", "b"]
    a, b = rows
    assert a["Y_c"] == pytest.approx(b["Y_c"], abs=1e-7)
    assert a["H_over_dp"] == pytest.approx(b["H_over_dp"], rel=1e-8)


@pytest.mark.consistency
def test_fig05_flux_left_at_the_top_vanishes(tmp_path, session):
    """The flux is the input minus the wall loss and the dissipation below Y: at the top it
    vanishes only if the discrete state conserves energy."""
    load_demo("fig05_energy_flux").scene(tmp_path, session, quick=True)
    check_png(tmp_path / "fig05_energy_flux.png")
    rows = read_csv(tmp_path / "fig05_energy_flux.csv")
    top = [r for r in rows if r["Y"] == 1.0]
    assert len(top) == 12
    assert max(abs(r["flux_over_Qt"]) for r in top) < 1e-9


@pytest.mark.consistency
def test_fig06_plates_carrying_the_same_bed_have_the_same_profiles(tmp_path, session):
    """e_w enters only the plate condition: the nearly elastic plate at the Q_t of equal
    height carries the dissipative plate's profiles."""
    load_demo("fig06_source_sink").scene(tmp_path, session, quick=True)
    check_png(tmp_path / "fig06_source_sink.png")
    rows = read_csv(tmp_path / "fig06_source_sink.csv")
    sink = [r for r in rows if r["case"] == "sink"]
    matched = [r for r in rows if r["case"] == "matched"]
    assert len(sink) == len(matched) > 10
    assert max(abs(a["v"] - b["v"]) for a, b in zip(sink, matched)) < 1e-7
    assert max(abs(a["T"] / b["T"] - 1) for a, b in zip(sink, matched)) < 1e-6


# ---- the studies on small inputs, other materials ----------------------------------------------
SMALL = {"cells": 16, "degree": 2}
Y_COARSE = np.linspace(0.0, 1.0, 21)


@pytest.mark.regression
@pytest.mark.paper
def test_fig03_04_the_papers_trends_hold_on_a_coarse_mesh(session):
    data = study.profiles(session, Qt_values=(23.32, 46.65, 69.97), Mt_values=(2.75, 4.75),
                          Y=Y_COARSE, **SMALL)
    assert [v.holds for v in study.profiles_verdicts(data)] == [True] * 9


@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
def test_fig05_energy_budget_closes(session, material):
    """Above the plate the flux is what the plate lets through (input - wall loss), it
    falls up the bed and nothing is left at the top, for any material."""
    data = study.energy_flux(session, Qt_b_values=(46.65, 81.63), Mt_c_values=(2.75, 5.5),
                             Y=Y_COARSE, material=material, **SMALL)
    for _, c in study.flux_curves(data):
        assert np.all(np.diff(c["flux"]) < 0)
        assert c["flux"][0] == pytest.approx(c["Qt"] * c["transferred"], rel=1e-12)
        assert abs(c["imbalance"]) < 1e-9
    assert data["top"] < 1e-9


@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
def test_fig06_equal_height_is_the_same_bed(session, material):
    data = study.source_sink(session, Y=Y_COARSE, material=material, **SMALL)
    m = data["matched_pair"]
    assert m["dH_rel"] < 1e-9 and m["dv"] < 1e-7 and m["dT_rel"] < 1e-6
    assert 0.0 < data["matched"]["Qt"] < data["sink"]["Qt"]


# ---- the verdicts, on synthetic data ---------------------------------------------------------
def _holds(verdicts):
    return [v.holds for v in verdicts]


def _fig02(H):
    return {"Mt": [2.75, 3.5, 4.25], "Qt": [5.0, 75.0, 150.0], "H_over_dp": np.array(H)}


@pytest.mark.contract
def test_fig02_verdicts_follow_the_heights():
    # rising, ordered at small Q_t, coming together at large Q_t: the paper's picture
    same = study.bed_height_verdicts(_fig02([[6.0, 20.0, 30.0], [7.0, 21.0, 30.5],
                                            [8.0, 22.0, 31.0]]))
    assert _holds(same) == [True, True, True]
    # a falling curve, the order reversed at small Q_t, fanning out at large Q_t
    other = study.bed_height_verdicts(_fig02([[8.0, 20.0, 50.0], [7.0, 18.0, 17.0],
                                             [6.0, 17.0, 20.0]]))
    assert _holds(other) == [False, False, False]


def _curve(Mt, Qt, v, T, Yc):
    v, T = np.asarray(v, float), np.asarray(T, float)
    return {"Mt": Mt, "Qt": Qt, "v": v, "T": T, "Yc": Yc, "v_max": float(v.max())}


def _fig03(sign):
    """Families whose v, T and Y_c move with the parameter as the paper says (sign +1) or
    the opposite way (-1)."""
    a = [_curve(3.5, q, [0.2 - sign * 0.01 * i, 0.5 - sign * 0.01 * i, 0.4 - sign * 0.01 * i],
                [8 + sign * i, 1 + sign * 0.1 * i, 0.2 + sign * 0.01 * i], 0.8 + sign * 0.02 * i)
         for i, q in enumerate((20.0, 40.0, 60.0))]
    b = [_curve(m, 35.0, [0.1 + sign * 0.05 * i, 0.4 + sign * 0.05 * i, 0.3 + sign * 0.05 * i],
                [10 - sign * i, 1 - sign * 0.1 * i, 0.2 - sign * 0.01 * i], 0.8 + sign * 0.005 * i)
         for i, m in enumerate((2.75, 3.5, 4.25))]
    return {"a": a, "b": b}


@pytest.mark.contract
def test_fig03_verdicts_hold_with_the_trends_and_not_against_them():
    assert all(_holds(study.profiles_verdicts(_fig03(+1))))
    against = study.profiles_verdicts(_fig03(-1))
    # the peak and T* falling up the bed do not depend on the sign; every trend does
    assert _holds(against) == [True, True, False, False, False, False, True, False, False]


def _flux_curve(Mt, Qt, e_w, frac, Y):
    return {"Mt": Mt, "Qt": Qt, "e_w": e_w, "flux": Qt * frac * (1 - Y) ** 2,
            "wall_loss": Qt * (1 - frac), "transferred": frac}


def _fig05(frac_b, frac_c):
    Y = np.linspace(0.0, 1.0, 11)
    return {"Y": Y, "e_w": 0.5, "top": 0.0,
            "a": [_flux_curve(4.25, 58.31, 0.5, 0.27, Y), _flux_curve(4.25, 58.31, 0.97, 0.82, Y)],
            "b": [_flux_curve(4.75, q, 0.5, f, Y) for q, f in zip((46.65, 104.96), frac_b)],
            "c": [_flux_curve(m, 104.96, 0.5, f, Y) for m, f in zip((2.75, 5.5), frac_c)]}


@pytest.mark.contract
def test_fig05_split_set_by_e_w_holds_and_split_moved_by_the_operating_point_does_not():
    assert all(_holds(study.energy_flux_verdicts(_fig05((0.27, 0.28), (0.26, 0.27)))))
    moved = study.energy_flux_verdicts(_fig05((0.10, 0.60), (0.05, 0.70)))
    assert _holds(moved) == [True, True, False, False, False]


@pytest.mark.contract
def test_fig06_verdicts_follow_the_measured_differences():
    def data(paper_dv, matched_dv, into):
        diff = {"dv": paper_dv, "dT_rel": paper_dv, "dH_rel": 0.03}
        return {"paper_pair": diff, "matched_pair": {**diff, "dv": matched_dv,
                                                     "dT_rel": matched_dv},
                "source": {"e_w": 0.97, "Qt": 23.32}, "sink": {"e_w": 0.5, "Qt": 69.97,
                                                              "into_bed": 18.1142},
                "matched": {"Qt": 22.2, "into_bed": into}}

    same = study.source_sink_verdicts(data(1e-12, 1e-12, 18.1142), 2e-5)
    assert _holds(same) == [True, None, True, True]
    differ = study.source_sink_verdicts(data(1e-2, 1e-2, 17.0), 2e-5)
    assert _holds(differ) == [False, None, False, False]
