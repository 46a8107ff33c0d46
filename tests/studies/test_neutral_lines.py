"""fem_granular.studies.neutral_lines (figures 13-14): the scenes run, one computed number
checked against a property of the neutral line that holds for any physics, and the verdicts
follow the data they are given (True with the paper's trend, False against it)."""

from types import SimpleNamespace as NS

import numpy as np
import pytest
from conftest import check_png, read_csv

from fem_granular.studies import Session
from fem_granular.studies import neutral_lines as nl
from fem_granular.studies.report import load_demo


# ---- the scenes, run ---------------------------------------------------------------------------
@pytest.mark.consistency
@pytest.mark.slow
def test_fig13_scene_neutral_point_is_the_lower_of_the_two_zeros(tmp_path):
    """On every M_t the neutral Q_t is the first chief zero along Q_t: the lower of the L
    and S zeros, with the set of that chief."""
    load_demo("fig13_restitution").scene(tmp_path, Session(), quick=True)
    check_png(tmp_path / "fig13_restitution.png")
    rows = [r for r in read_csv(tmp_path / "fig13_restitution.csv")
            if r["Qt_L_zero"] != "" and r["Qt_S_zero"] != ""]
    assert rows
    for r in rows:
        assert r["Qt_neutral"] == min(r["Qt_L_zero"], r["Qt_S_zero"])
        assert r["set"] == ("L" if r["Qt_L_zero"] <= r["Qt_S_zero"] else "S")


@pytest.mark.slow
@pytest.mark.consistency
def test_fig14_scene_starts_where_the_S_chief_is_neutral(tmp_path):
    """The first point of figure 14 is Q_tc1, located as the S chief's zero: its growth rate
    there vanishes to the location tolerance (1e-4 in Q_t times a slope below 1)."""
    load_demo("fig14_wavelength").scene(tmp_path, Session(), quick=True)
    check_png(tmp_path / "fig14_wavelength.png")
    rows = read_csv(tmp_path / "fig14_wavelength.csv")
    assert abs(rows[0]["Omega_r"]) < 1e-4


# ---- the verdicts ------------------------------------------------------------------------------
def _curve(Qts, dividing_Mt, Mts=(3.0, 4.0)):
    return {"rows": [{"Mt": m, "Qt": q} for m, q in zip(Mts, Qts)],
            "dividing": [{"Mt": dividing_Mt, "Qt": 20.0}]}


def _fig13(scale, dividing):
    curves = {}
    for panel, values, _ in nl.PANELS:
        for k, e in enumerate(values):
            curves[(panel, e)] = _curve((20.0 * scale[k], 30.0 * scale[k]), dividing[k])
    return {"curves": curves, "Mt": [3.0, 4.0]}


@pytest.mark.contract
def test_fig13_verdicts_follow_the_neutral_lines_and_dividing_points():
    paper_like = nl.fig13_verdicts(_fig13((1.0, 0.8, 0.5), (3.4, 3.5, 3.7)))
    assert [v.holds for v in paper_like] == [True] * 4
    against = nl.fig13_verdicts(_fig13((0.5, 0.8, 1.0), (3.7, 3.5, 3.4)))
    assert [v.holds for v in against] == [False] * 4


def _fig14(lams, K_end=0.76):
    Q = np.linspace(51.0, 122.0, len(lams))
    dominant = [NS(Qt=q, S=NS(K=2 * np.pi / lam), H_over_dp=10.0) for q, lam in zip(Q, lams)]
    dominant[-1].S.K = K_end
    return {"dominant": dominant, "d_p": 5e-4, "S_vanishes": 122.7, "Qtc2_kind": "crossing"}


@pytest.mark.contract
def test_fig14_verdicts_follow_the_rise_and_the_last_wavenumber():
    slow_then_sharp = [2.9 + 0.001 * i for i in range(20)] + [3.0, 3.5, 5.0, 8.3]
    assert [v.holds for v in nl.fig14_verdicts(_fig14(slow_then_sharp))] == [True, False]
    assert [v.holds for v in nl.fig14_verdicts(_fig14(slow_then_sharp, K_end=0.01))] == [
        True, True]
    even = list(np.linspace(2.9, 8.3, 24))
    assert nl.fig14_verdicts(_fig14(even))[0].holds is False
    assert nl.fig14_verdicts(_fig14(even[::-1]))[0].holds is False
