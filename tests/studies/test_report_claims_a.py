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
