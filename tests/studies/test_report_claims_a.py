"""The comparison sentences of the report follow the data they are given (scenes fig02-fig14,
the work-precision study and tables 5-6): each claim function is fed the computed shape and
its opposite (synthetic numbers, no solver), and must say "yes" for one and "not" for the
other, with the numbers it was given."""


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
