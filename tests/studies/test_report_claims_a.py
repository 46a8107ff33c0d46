"""The comparison sentences of the report follow the data they are given (scenes fig02-fig14,
the work-precision study and tables 5-6): each claim function is fed the computed shape and
its opposite (synthetic numbers, no solver), and must say "yes" for one and "not" for the
other, with the numbers it was given."""

from types import SimpleNamespace as NS

import numpy as np
import pytest

from fem_granular.studies.report import load_demo

pytestmark = pytest.mark.contract


@pytest.fixture(scope="module")
def demo():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = load_demo(name)
        return cache[name]
    return get


# ---- figure 2: do the bed heights come together at large Q_t? --------------------------
def _fig02(H):
    return {"Mt": [2.75, 3.5, 4.25], "Qt": [5.0, 75.0, 150.0], "H_over_dp": np.array(H)}


def test_fig02_fanning_out_curves_are_said_not_to_come_together(demo):
    m = demo("fig02_bed_height")
    # Ours: ordered by M_t at small Q_t, spread grows, order reversed at large Q_t.
    text = m.claims(m.trends(_fig02([[6.0, 20.0, 50.0], [7.0, 18.0, 27.0], [8.0, 17.0, 20.0]])))
    assert "almost the same. Ours: not" in text
    assert "diverge (fan out)" in text and "converge " not in text
    assert "tallest bed is the one of M_t = 2.75" in text
    assert "33 % at Q_t = 5" in text and "150 % at Q_t = 150" in text


def test_fig02_converging_curves_are_said_to_come_together(demo):
    m = demo("fig02_bed_height")
    text = m.claims(m.trends(_fig02([[6.0, 20.0, 30.0], [7.0, 21.0, 30.5], [8.0, 22.0, 31.0]])))
    assert "almost the same. Ours: yes" in text
    assert "the curves converge at large Q_t" in text
    assert "larger M_t still gives the taller bed" in text


def test_fig02_unordered_small_Qt_and_falling_curve_say_not(demo):
    m = demo("fig02_bed_height")
    text = m.claims(m.trends(_fig02([[8.0, 20.0, 50.0], [7.0, 18.0, 17.0], [6.0, 17.0, 20.0]])))
    assert "Ours: not on every curve" in text
    assert "Ours at Q_t = 5: not" in text


# ---- figures 3 and 4: the profile trends ----------------------------------------------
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


def test_fig03_paper_trends_hold_when_the_data_have_them(demo):
    text = demo("fig03_04_profiles").comparison(_fig03(+1))
    assert "9 of 9 statements hold" in text
    assert "| not" not in text


def test_fig03_opposite_trends_are_each_said_not_to_hold(demo):
    text = demo("fig03_04_profiles").comparison(_fig03(-1))
    for claim in ("(a) more energy lowers the solids fraction | not",
                  "(a) Y_c shifts to a higher value with Q_t | not",
                  "(b) more mass raises the solids fraction | not",
                  "figure 4(a): more energy raises T* | not",
                  "figure 4(b): more mass lowers T* | not"):
        assert claim in text
    assert "Y_c falls monotonically" in text


# ---- figure 5: what the split of the energy depends on -----------------------------------
def _flux_curve(Mt, Qt, e_w, frac, Y):
    return {"Mt": Mt, "Qt": Qt, "e_w": e_w, "flux": Qt * frac * (1 - Y) ** 2,
            "wall_loss": Qt * (1 - frac), "transferred": frac}


def _fig05(frac_b, frac_c):
    Y = np.linspace(0.0, 1.0, 11)
    return {"Y": Y, "e_w": 0.5,
            "a": [_flux_curve(4.25, 58.31, 0.5, 0.27, Y), _flux_curve(4.25, 58.31, 0.97, 0.82, Y)],
            "b": [_flux_curve(4.75, q, 0.5, f, Y) for q, f in zip((46.65, 104.96), frac_b)],
            "c": [_flux_curve(m, 104.96, 0.5, f, Y) for m, f in zip((2.75, 5.5), frac_c)]}


def test_fig05_split_set_by_e_w_is_said_to_hold(demo):
    text = demo("fig05_energy_flux").summary(_fig05((0.27, 0.28), (0.26, 0.27)))
    assert "5 of 5 statements hold" in text


def test_fig05_split_moved_by_operating_point_is_said_not_to_hold(demo):
    text = demo("fig05_energy_flux").summary(_fig05((0.10, 0.60), (0.05, 0.70)))
    assert "almost the same at different Q_t | not" in text
    assert "varies little with M_t | not" in text
    assert "not on M_t, Q_t | not" in text


# ---- figure 6: the same profiles, the same flux -------------------------------------------
def test_fig06_verdicts_follow_the_measured_differences(demo):
    m = demo("fig06_source_sink")
    assert "not the same" in m.paper_same({"dv": 1e-2, "dT_rel": 0.1}, 2e-5)
    assert "holds" in m.paper_same({"dv": 1e-12, "dT_rel": 1e-12}, 2e-5)
    same = {"matched": {"into_bed": 18.1142}, "sink": {"into_bed": 18.1142}}
    other = {"matched": {"into_bed": 18.0}, "sink": {"into_bed": 19.0}}
    assert "as the equations imply" in m.flux_note(same, 2e-5)
    assert "not the same flux" in m.flux_note(other, 2e-5)


# ---- figure 9: the dominant chief and the regimes -----------------------------------------
def _pt(name, set_, K, re, kinds):
    dom = NS(set=set_, K=K, re=re, kind="standing")
    return {"name": name, "dispersion": NS(dominant=dom), "regimes": [{"kind": k} for k in kinds]}


def test_fig09_verdict_says_not_when_the_dominant_or_regimes_differ(demo):
    m = demo("fig09_dispersion")
    ok = m.verdict(_pt("B", "S", 2.19, -0.0014, ("standing", "travelling", "standing")))
    assert ok.count("yes") == 2 and "not" not in ok
    bad = m.verdict(_pt("B", "L", 0.0, -0.1, ("standing", "travelling")))
    assert bad.count("not") == 2
    assert "not" in m.verdict(_pt("A", "S", 1.9, 0.01, ("standing", "travelling", "standing")))


# ---- work-precision: why a series is not monotone ---------------------------------------
def _wp_row(cells, err, signed, t, slow=None):
    return {"degree": 2, "cells": cells, "error": err, "signed": signed, "time_s": t,
            "slowest_s": slow or t}


def test_work_precision_explains_a_rise_by_the_sign_change_before_it(demo):
    m = demo("fig_work_precision")
    rows = [_wp_row(48, 1.2e-6, 1.2e-6, 3e-3), _wp_row(96, 1.3e-8, -1.3e-8, 6e-3),
            _wp_row(192, 2.3e-8, -2.3e-8, 1.1e-2)]
    (it,) = m.irregularities(rows, "error", "signed", 1e-12)
    assert it["cells"] == (96, 192) and "changed sign just before" in it["why"]
    rows[1]["signed"] = 1.3e-8
    (it,) = m.irregularities(rows, "error", "signed", 1e-12)
    assert "changes sign" in it["why"] and "just before" not in it["why"]
    rows = [_wp_row(48, 1e-6, 1e-6, 3e-3), _wp_row(96, 2e-6, 2e-6, 6e-3)]
    assert "pre-asymptotic" in m.irregularities(rows, "error", "signed", 1e-12)[0]["why"]
    assert "resolution floor" in m.irregularities(rows, "error", "signed", 1e-6)[0]["why"]


def test_work_precision_time_inversions_are_noise_only_when_the_repeats_say_so(demo):
    m = demo("fig_work_precision")
    noisy = [_wp_row(12, 1e-4, 1e-4, 9e-3, 2e-2), _wp_row(24, 1e-6, 1e-6, 3e-3, 1.5e-2)]
    (it,) = m.irregularities(noisy, "error", "signed", 1e-12)
    assert it["kind"] == "time" and "within the timing noise" in it["why"]
    steady = [_wp_row(12, 1e-4, 1e-4, 9e-3, 9.1e-3), _wp_row(24, 1e-6, 1e-6, 3e-3, 3.1e-3)]
    assert "not timing noise" in m.irregularities(steady, "error", "signed", 1e-12)[0]["why"]


# ---- tables 5 and 6: does the paper's grid error explain the difference? ----------------
def _paper(errors, omegas):
    return [{"n": n, "error": e, "omega": w}
            for n, e, w in zip((50, 100, 150, 200, 250, 300), errors, omegas)]


def test_table05_note_says_not_when_the_paper_moves_away(demo):
    m = demo("table05_06_eigen_resolution")
    ref = 0.00129 + 0j
    away = [0.00161, 0.00234, 0.00252, 0.00260, 0.00263, 0.00265]
    data = {"points": {"A": {"K": {0.0: {"reference": ref, "paper": _paper(
        [abs(w - 0.00129) for w in away], [complex(w) for w in away])}}}}}
    (text, _) = m.comparison_note(data)
    assert "does not move toward ours: it moves away at every step" in text
    assert "does not account for the difference" in text


def test_table05_note_says_yes_when_the_extrapolation_lands_on_ours(demo):
    m = demo("table05_06_eigen_resolution")
    h = 1.0 / np.array([50, 100, 150, 200, 250, 300])
    toward = 0.00129 + 2.0 * h ** 2          # second order onto our value
    data = {"points": {"A": {"K": {0.0: {"reference": 0.00129 + 0j, "paper": _paper(
        [abs(w - 0.00129) for w in toward], [complex(w) for w in toward])}}}}}
    (text, _) = m.comparison_note(data)
    assert "moves toward ours at every step" in text
    assert "accounts for the difference" in text


def test_table05_rise_on_refinement_is_explained_by_the_signed_error(demo):
    m = demo("table05_06_eigen_resolution")
    ref = -0.0013911 + 0j

    def sK(errors):
        runs = [{"degree": 2, "grading": 3.0, "cells": n, "is_reference": False,
                 "omega": ref + e, "error": abs(e)} for n, e in zip((24, 48, 96, 192), errors)]
        return {"reference": ref, "reference_change": 1e-12, "runs": runs}

    (note,) = m.rises(sK((2e-5, 1.2e-6, -1.3e-8, -2.2e-8)), (2,), grading=3.0)
    assert "rises from 96 to 192" in note and "changes sign between 48 and 96" in note
    (note,) = m.rises(sK((2e-5, 1.2e-6, 1.3e-8, 2.2e-8)), (2,), grading=3.0)
    assert "no sign change" in note
    assert m.rises(sK((2e-5, 1.2e-6, 1.3e-8, 1e-9)), (2,), grading=3.0) == []
