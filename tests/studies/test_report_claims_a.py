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


# ---- figure 10: where S-C vanishes and which way its K_x moves -----------------------------
def _chiefs(L, S_K):
    return NS(L=None if L is None else NS(re=L),
              S=None if S_K is None else NS(K=S_K, re=0.0))


def _panel(S_Ks):
    return [{"Qt": q, "chiefs": _chiefs(0.1, k)}
            for q, k in zip((11.66, 15.74, 29.15, 34.99, 46.65), S_Ks)]


def test_fig10a_ours_vanishing_early_and_rising_K_are_said_not_as_the_paper(demo):
    m = demo("fig10_growth_vs_K")
    curves = _panel((1.705, 1.796, 1.512, None, None))
    text = " ".join(m.panel_claims(2.75, curves, [(("vanishes", "S"), 29.88)]))
    assert "first missing at d' (Q_t = 34.99)" in text and "29.88" in text
    assert "not as the paper: already at an earlier curve" in text
    assert "rises from a' to b'" in text and "falls from b' to c'" in text
    assert "moves to smaller K_x as Q_t rises: not" in text


def test_fig10a_paper_behaviour_is_said_to_hold(demo):
    m = demo("fig10_growth_vs_K")
    curves = _panel((1.9, 1.8, 1.6, 1.4, None))
    text = " ".join(m.panel_claims(2.75, curves, [(("vanishes", "S"), 40.0)]))
    assert "(as the paper)" in text
    assert "falls at every step" in text and "as Q_t rises: yes" in text


def test_fig10_summary_counts_missing_events(demo):
    m = demo("fig10_growth_vs_K")
    assert "Every event the paper names also happens" in m.summary(14, 18, [0.06], [])
    text = m.summary(14, 18, [0.06], ["L-C reappears"])
    assert "1 event(s) the paper names are not found" in text
    assert "Every event" not in text


# ---- figure 11: the paper's statement per curve -------------------------------------------
def test_fig11_curve_checks_follow_the_chiefs(demo):
    checks = demo("fig11_mass_holdup").PAPER_CURVES
    born = NS(L=NS(re=0.5), S=None, dominant=NS(set="L", re=0.5))
    assert not checks[3.1][1](born)
    assert checks[3.1][1](NS(L=NS(re=0.5), S=NS(re=0.4), dominant=NS(set="L", re=0.5)))
    assert not checks[4.56][1](NS(L=None, S=NS(re=-0.009), dominant=NS(set="S", re=-0.009)))


# ---- figure 12: slopes and the set on top ----------------------------------------------
def _row(Mt, S_slope, L_slope, on_top, gap):
    return {"Mt": Mt, "S_slope": S_slope, "L_slope": L_slope, "max_gap": gap,
            "crossings": [{"set": on_top}]}


def test_fig12_claims_follow_slopes_and_sets(demo):
    m = demo("fig12_chief_growth")
    ours = m.claims([_row(2.75, 0.034, 0.021, "L", 0.17), _row(3.35, 0.026, 0.018, "L", 0.025),
                     _row(4.25, 0.017, 0.017, "S", -0.11), _row(4.75, 0.014, 0.018, "S", -0.10)])
    assert "the L-C slope little: yes" in ours[0]
    assert "(paper: S; yes)" in ours[1] and "not" not in ours[1]
    assert "yes, the closest of the four" in ours[2]
    opposite = m.claims([_row(2.75, 0.014, 0.03, "S", 0.01), _row(3.35, 0.02, 0.02, "S", 0.3),
                         _row(4.25, 0.03, 0.01, "L", 0.2), _row(4.75, 0.034, 0.005, "L", 0.2)])
    assert "the L-C slope little: not" in opposite[0]
    assert opposite[1].count("not") == 3
    assert "not the closest (that is M_t = 2.75)" in opposite[2]


# ---- figure 14: slow-then-sharp rise, finite wavelength ---------------------------------
def _fig14(K_last, vanish=122.7):
    return {"dominant": [NS(S=NS(K=2.19)), NS(S=NS(K=K_last))], "d_p": 5e-4,
            "S_vanishes": vanish, "Qtc2_kind": "crossing"}


def test_fig14_texts_follow_the_slopes_and_the_last_wavenumber(demo):
    m = demo("fig14_wavelength")
    lam, mm = np.array([2.9, 3.5, 8.3]), np.array([16.5, 20.0, 66.0])
    assert "near Q_tc2: yes" in m.wavelength_text(_fig14(0.76), lam, mm, 0.005, 1.5)
    assert "near Q_tc2: not" in m.wavelength_text(_fig14(0.76), lam, mm, 0.005, 0.01)
    falling = np.array([8.3, 3.5, 2.9])
    assert "is not monotonic" in m.wavelength_text(_fig14(0.76), np.array([2.9, 9.0, 8.3]), mm,
                                                   0.005, 1.5)
    assert "falls monotonically" in m.wavelength_text(_fig14(0.76), falling, mm, 0.005, 1.5)
    assert "not so in ours" in m.tail_text(_fig14(0.76))[0]
    assert "so in ours too" in m.tail_text(_fig14(0.01))[0]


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
