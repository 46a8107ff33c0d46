"""fem_granular.studies.growth (figures 10-12): the scenes run, one computed number checked
against an independent route, and the verdicts follow the data they are given (synthetic
chiefs and rows: True with the paper's trend, False against it)."""

from types import SimpleNamespace as NS

import pytest
from conftest import check_png, read_csv

from fem_granular.core import SWEEP_RESOLUTION, Material, paper
from fem_granular.diagram import make_search
from fem_granular.studies import Session
from fem_granular.studies import growth
from fem_granular.studies.report import load_demo
from fem_granular.studies.verdicts import Verdict

SWEEP = dict(cells=SWEEP_RESOLUTION.cells, degree=SWEEP_RESOLUTION.degree,
             grading=SWEEP_RESOLUTION.grading)


def _row_at(rows, **want):
    return next(r for r in rows if all(abs(r[k] - v) < 1e-9 for k, v in want.items()))


# ---- the scenes, run ---------------------------------------------------------------------------
@pytest.mark.consistency
@pytest.mark.slow
def test_fig10_scene_curves_are_the_leading_eigenvalue_of_the_spectrum(tmp_path):
    """The chief search's curve (fig10's CSV) and the Spectrum's leading-eigenvalue policy
    reached through the Session give one eigenvalue at the same resolution."""
    load_demo("fig10_growth_vs_K").scene(tmp_path, Session(), quick=True)
    check_png(tmp_path / "fig10_growth_vs_K.png")
    row = _row_at(read_csv(tmp_path / "fig10_growth_vs_K.csv"), Mt=3.35, Qt=40.82, K=1.8)
    e = Session().leading(3.35, 40.82, 1.8, **SWEEP)
    assert abs(row["re"] - e.re) < 1e-8 and abs(row["im"] - e.im) < 1e-8
    assert row["error_estimate"] < 1e-3


@pytest.mark.slow
@pytest.mark.consistency
def test_fig11_scene_events_are_roots(tmp_path):
    """The dominant Omega_r vanishes at the neutral M_t the study locates (to its xtol in
    M_t times the slope), whatever the physics puts it."""
    scene = load_demo("fig11_mass_holdup")
    text = scene.scene(tmp_path, Session(), quick=True)
    check_png(tmp_path / "fig11_mass_holdup.png")
    rows = read_csv(tmp_path / "fig11_mass_holdup.csv")
    assert {r["Mt"] for r in rows} == set(growth.FIG11_MT) and "fig11_mass_holdup.csv" in text
    data = growth.fig11_compute(Mt_values=(4.0,), Ks=growth.K_QUICK[:3],
                                Mt_scan=(4.25, 4.75))
    q = data["events"].get("neutral")
    if q is None:
        pytest.skip("this physics has no neutral M_t in 4.25-4.75 at figure 11's Q_t")
    line = growth.MtLine(make_search(SWEEP_RESOLUTION, Material()), paper.FIG11_QT, Material())
    assert abs(line.at(q).dominant.re) < growth.XTOL


@pytest.mark.consistency
@pytest.mark.slow
def test_fig12_scene_slopes_are_secants_of_its_csv(tmp_path):
    """fig12's slope at the L chief's zero is the secant of the CSV's L values around it."""
    load_demo("fig12_chief_growth").scene(tmp_path, Session(), quick=True)
    check_png(tmp_path / "fig12_chief_growth.png")
    rows = read_csv(tmp_path / "fig12_chief_growth.csv")
    d = growth.fig12_compute(Qt_values=growth.FIG12_QT_QUICK, cache_dir=tmp_path / "cache")
    r = next(x for x in growth.fig12_rows(d["diagram"]) if x["S_slope"] is not None)
    line = sorted((x["Qt"], x["S_re"]) for x in rows if x["Mt"] == r["Mt"] and x["S_re"] != "")
    (q0, a), (q1, b) = next((p, n) for p, n in zip(line[:-1], line[1:])
                            if p[0] <= r["S_zero"] <= n[0])
    assert abs(r["S_slope"] - (b - a) / (q1 - q0)) < 1e-9
    assert a <= 0.0 <= b or b <= 0.0 <= a


# ---- the verdicts ------------------------------------------------------------------------------
def _ch(L=None, S=None, S_K=2.0, dom=None):
    L_ = None if L is None else NS(re=L, K=0.0, set="L")
    S_ = None if S is None else NS(re=S, K=S_K, set="S")
    top = dom or max((c for c in (L_, S_) if c is not None), key=lambda c: c.re)
    return NS(L=L_, S=S_, dominant=top)


def _panels(S_Ks, Mt=2.75):
    Qts = paper.FIG10_CURVES[Mt]
    curves = [{"Qt": q, "chiefs": _ch(L=0.1, S=None if k is None else -0.1, S_K=k or 1.0)}
              for q, k in zip(Qts, S_Ks)]
    return {"panels": {Mt: curves}, "events": {Mt: [(("vanishes", "S"), 40.0)]}}


@pytest.mark.contract
def test_fig10_panel_verdicts_follow_the_S_chief():
    paper_like = growth.fig10_panel_verdicts(_panels((1.9, 1.8, 1.6, 1.4, None)))
    assert [v.holds for v in paper_like] == [True, True]
    against = growth.fig10_panel_verdicts(_panels((1.705, 1.796, 1.512, None, None)))
    assert [v.holds for v in against] == [False, False]


@pytest.mark.contract
def test_fig10_and_fig11_curve_rules_follow_the_chiefs():
    zero, equal = growth.FIG10_RULES[(2.75, 15.74)][0], growth.FIG10_RULES[(3.35, 30.32)][0]
    assert zero(_ch(L=1e-4, S=-0.2)) and not zero(_ch(L=0.01, S=-0.2))
    assert equal(_ch(L=0.07, S=0.0705)) and not equal(_ch(L=0.07, S=0.08))
    born = growth.FIG11_RULES[3.1]
    assert born(_ch(L=0.5, S=0.4)) and not born(_ch(L=0.5))


@pytest.mark.contract
def test_fig10_event_summary_counts_what_is_missing():
    data = {"panels": {2.75: [{"Qt": 15.74}]}, "events": {2.75: [(("zero", "L"), 15.9)]}}
    found = Verdict("x", 15.74, "15.90", None)
    held = growth.fig10_event_summary(data, [found])
    assert held[0].holds is True and held[1].ours == f"{100 * 0.16 / 15.74:.1f} %"
    missing = growth.fig10_event_summary(data, [Verdict("y", 1.0, "not found", False)])
    assert missing[0].holds is False


def _row(Mt, S_slope, L_slope, on_top, gap):
    return {"Mt": Mt, "S_slope": S_slope, "L_slope": L_slope, "max_gap": gap,
            "crossings": [{"set": on_top}]}


@pytest.mark.contract
def test_fig12_verdicts_follow_slopes_sets_and_gaps():
    ours = growth.fig12_verdicts([_row(2.75, 0.034, 0.021, "L", 0.17),
                                  _row(3.35, 0.026, 0.018, "L", 0.025),
                                  _row(4.25, 0.017, 0.017, "S", -0.11),
                                  _row(4.75, 0.014, 0.018, "S", -0.10)])
    assert [v.holds for v in ours] == [True] * 5
    opposite = growth.fig12_verdicts([_row(2.75, 0.014, 0.03, "S", 0.01),
                                      _row(3.35, 0.02, 0.02, "S", 0.3),
                                      _row(4.25, 0.03, 0.01, "L", 0.2),
                                      _row(4.75, 0.034, 0.005, "L", 0.2)])
    assert [v.holds for v in opposite] == [False] * 5
