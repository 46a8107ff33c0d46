"""fem_granular.studies.resolution: the timing/error harness, the three resolution studies
on small inputs, the verdicts' logic on synthetic data, and the scenes that use it (tables
3-4 and 5-6, work-precision) run into tmp_path with one computed number each checked."""

import numpy as np
import pytest
from conftest import POINT_A, POINT_B, check_png, read_csv

from fem_granular.base import BaseStateSolver
from fem_granular.core import Resolution, paper
from fem_granular.core.numerics import best_of, timings
from fem_granular.eigen import StabilityProblem
from fem_granular.studies import Session
from fem_granular.studies import resolution as study
from fem_granular.studies import work_precision
from fem_granular.studies.report import load_demo
from fem_granular.studies.verdicts import table


# ---- the harness ----------------------------------------------------------------------------
@pytest.mark.contract
def test_time_solve_calls_before_untimed_and_keeps_the_spread():
    calls = []
    t = study.time_solve(lambda: calls.append("solve") or len(calls), 3,
                         before=lambda: calls.append("before"), warm_up=True)
    assert calls == ["solve"] + ["before", "solve"] * 3
    assert t.result == 7 and 0 <= t.fastest <= t.slowest


@pytest.mark.contract
def test_best_of_and_timings_take_a_clock_and_an_untimed_before():
    ticks = iter(range(100))
    calls = []
    result, times = timings(lambda: calls.append("fn") or 42, 3, clock=lambda: next(ticks),
                            before=lambda: calls.append("before"))
    assert result == 42 and times == [1, 1, 1] and calls == ["before", "fn"] * 3
    assert best_of(lambda: 7, 2, clock=iter([0, 5, 10, 12]).__next__) == (7, 2)


@pytest.mark.contract
def test_data_tables_print_strings_as_given_and_numbers_through_fmt():
    text = table(["a", "b|c"], [["x|y", 0.123456789], [None, 3]])
    assert text.split("\n") == ["| a | b\\|c |", "|---|---|", "| x\\|y | 0.1235 |", "| - | 3 |"]


def _row(cells, err, signed):
    return {"degree": 2, "cells": cells, "error": err, "signed": signed}


@pytest.mark.contract
def test_a_rise_is_explained_by_a_sign_change_at_or_just_before_it_or_by_the_floor():
    at = [_row(48, 1.2e-6, 1.2e-6), _row(96, 1.3e-8, 1.3e-8), _row(192, 2.3e-8, -2.3e-8)]
    before = [_row(48, 1.2e-6, 1.2e-6), _row(96, 1.3e-8, -1.3e-8), _row(192, 2.3e-8, -2.3e-8)]
    none = [_row(48, 1.2e-6, 1.2e-6), _row(96, 1.3e-8, 1.3e-8), _row(192, 2.3e-8, 2.3e-8)]
    for rows, flip in ((at, (96, 192)), (before, (48, 96)), (none, None)):
        (r,) = study.rises(rows, "error", "signed", 1e-14)
        assert r["cells"] == (96, 192) and r["flip"] == flip
        assert study.rise_verdict("Omega", r).holds is (flip is not None)
    (r,) = study.rises(none, "error", "signed", 1e-8)             # both within 10 x floor
    assert study.rise_verdict("Omega", r).holds is True
    assert study.rises(none[:2], "error", "signed", 1e-14) == []   # falling: no rise


@pytest.mark.contract
def test_time_inversion_is_noise_only_when_the_repeats_spread_that_far():
    def r(cells, t, slow):
        return {"degree": 3, "cells": cells, "time_s": t, "slowest_s": slow}

    (noisy,) = work_precision.time_inversions([r(12, 9e-3, 2e-2), r(24, 3e-3, 1.5e-2)], "Omega", "A")
    (steady,) = work_precision.time_inversions([r(12, 9e-3, 9.1e-3), r(24, 3e-3, 3.1e-3)], "Omega", "A")
    assert noisy.holds is True and steady.holds is False


def _paper(omegas, ref):
    return [{"n": n, "omega": complex(w), "error": abs(complex(w) - ref)}
            for n, w in zip((50, 100, 150, 200, 250, 300), omegas)]


@pytest.mark.contract
def test_table5_verdicts_follow_the_paper_sequence():
    ref = 0.00129 + 0j
    away = _paper([0.00161, 0.00234, 0.00252, 0.00260, 0.00263, 0.00265], ref)
    h = 1.0 / np.array([50, 100, 150, 200, 250, 300])
    toward = _paper(0.00129 + 0.2 * h ** 2, ref)       # second order onto our value
    moves, accounts, within = study.paper_eigen_verdicts("A", 0.0,
                                                         {"paper": away, "reference": ref})
    assert (moves.holds, accounts.holds, within.holds) == (False, False, False)
    moves, accounts, within = study.paper_eigen_verdicts("A", 0.0,
                                                         {"paper": toward, "reference": ref})
    assert (moves.holds, accounts.holds, within.holds) == (True, True, True)


@pytest.mark.contract
def test_table3_verdicts_follow_the_difference_from_ours():
    H, v, T = paper.TABLE3[100]
    close = {"table": {"H": H * (1 - 1e-3), "v": np.array(v) * (1 + 1e-3),
                       "T": np.array(T) * (1 + 1e-3)}}
    far = {"table": {"H": H * 0.99, "v": np.array(v) * 1.01, "T": np.array(T) * 1.05}}
    assert all(v.holds for v in study.paper_base_verdicts(paper.TABLE3, close)[:3])
    assert not any(v.holds for v in study.paper_base_verdicts(paper.TABLE3, far)[:3])


# ---- the studies on small inputs ------------------------------------------------------------
@pytest.fixture(scope="module")
def base_small():
    return study.base_tables(points={"A": POINT_A}, degrees=(1, 2), cells=(10, 20, 40),
                             extra_cells={}, reference=(3, 80), repeats=1)


@pytest.mark.consistency
def test_base_convergence_orders(base_small):
    rates = base_small["points"]["A"]["rates"]
    assert 1.8 < rates[1]["H"] < 2.3 and 3.5 < rates[2]["H"] < 4.6, rates
    assert rates[1]["profile"] > 1.3 and rates[2]["profile"] > 2.3, rates
    verdicts = study.base_verdicts(base_small)
    assert [v.holds for v in verdicts[:4]] == [True] * 4


@pytest.mark.regression
@pytest.mark.paper
def test_base_point_A_height_matches_table3(base_small):
    H = base_small["points"]["A"]["reference"]["value"]["table"]["H"]
    assert H == pytest.approx(paper.TABLE3[100][0], rel=3e-3)          # both in 1e-2 m


@pytest.fixture(scope="module")
def eigen_small():
    data = study.eigen_tables(points={"A": (POINT_A, (0.5,))}, degrees=(3,), cells=(12, 24, 48),
                              uniform_degree=None, reference=(4, 96))
    return data["points"]["A"]["K"][0.5]


@pytest.mark.slow
@pytest.mark.consistency
def test_eigen_error_decreases_with_cells_for_degree_3(eigen_small):
    ser = study.series(eigen_small["rows"], 3)
    assert [r["cells"] for r in ser] == [12, 24, 48]
    err = [r["error"] for r in ser]
    assert np.all(np.diff(err) < 0) and err[-1] < 1e-7
    assert all(0 < r["time_s"] <= r["slowest_s"] for r in ser)


@pytest.mark.regression
@pytest.mark.paper
def test_table5_within_one_percent_of_our_converged_value(eigen_small):
    last = eigen_small["paper"][-1]
    assert 1e-4 < last["error"] < 1e-2 * abs(eigen_small["reference"])


@pytest.mark.slow
@pytest.mark.consistency
def test_work_precision_signed_errors_floors_and_spread():
    data = work_precision.work_precision(points={"B": POINT_B}, base_runs={2: (10, 20)},
                                eigen_runs={3: (6, 12)})
    base, eig = data["base"]["B"], data["eigen"]["B"]
    for r in base["rows"]:
        assert abs(r["H_signed"]) == pytest.approx(r["H"])
        assert 0 < r["time_s"] <= r["slowest_s"]
        assert base["floor"]["H"] < 1e-3 * r["H"]
    for r in eig["rows"]:
        assert abs(r["signed"]) <= r["error"] * (1 + 1e-12)
        assert eig["floor"]["error"] < 1e-3 * r["error"]
    assert eig["rows"][1]["error"] < eig["rows"][0]["error"]     # refinement helps


# ---- the scenes -------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.consistency
def test_table03_scene_reference_is_a_direct_solve(tmp_path):
    """The CSV's reference H (P3 on 320 cells) is what a solver built here computes."""
    load_demo("table03_04_base_resolution").scene(tmp_path, Session(), quick=True)
    check_png(tmp_path / "table03_convergence.png")
    rows = read_csv(tmp_path / "table03_base_A.csv", numeric=False)
    ref = next(r for r in rows
               if r["method"] == "FEM P3 (reference)" and r["quantity"] == "H_1e-2m")
    H = BaseStateSolver(Resolution(320, 3)).solve(*POINT_A).H
    assert float(ref["value"]) == pytest.approx(100 * H, rel=1e-10)
    assert read_csv(tmp_path / "table04_base_B.csv", numeric=False)


@pytest.mark.consistency
@pytest.mark.slow
def test_table05_scene_finest_is_a_direct_solve(tmp_path):
    """The CSV's finest eigenvalue at A, K_x = 0.5 (quick: P4 on 96 cells) is a direct solve's."""
    load_demo("table05_06_eigen_resolution").scene(tmp_path, Session(), quick=True)
    check_png(tmp_path / "table05_convergence.png")
    rows = read_csv(tmp_path / "table05_eigen_A.csv")
    finest = next(r for r in rows if r["note"] == "finest (reference)" and r["K"] == 0.5)
    problem = StabilityProblem(Resolution(96, 4))
    problem.base(*POINT_A)
    omega = problem.solve(0.5)[0].omega
    assert complex(finest["Omega_r"], finest["abs_Omega_i"]) == pytest.approx(
        complex(omega.real, abs(omega.imag)), abs=1e-10)
    assert read_csv(tmp_path / "table06_eigen_B.csv", numeric=False)


@pytest.mark.slow
@pytest.mark.consistency
def test_work_precision_scene_signed_errors_are_the_errors(tmp_path):
    """Quick scene: every base row's |signed error| is its error (H relative), eigen rows'
    |Re| at most it."""
    load_demo("fig_work_precision").scene(tmp_path, None, quick=True)
    check_png(tmp_path / "fig_work_precision.png")
    rows = read_csv(tmp_path / "fig_work_precision.csv")
    assert {r["problem"] for r in rows} == {"base", "eigen"}
    for r in rows:
        if r["problem"] == "base":
            assert abs(r["signed_error"]) == pytest.approx(r["error"], rel=1e-12)
        else:
            assert abs(r["signed_error"]) <= r["error"] * (1 + 1e-12)
