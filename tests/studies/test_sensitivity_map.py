"""fem_granular.studies.sensitivity_map: the table's exact derivatives against central
differences, the verdicts' logic on synthetic curves, and the scene run quick."""

import numpy as np
import pytest
from conftest import check_png, read_csv

from fem_granular.core import SWEEP_RESOLUTION
from fem_granular.studies import Session
from fem_granular.studies import sensitivity_map as study
from fem_granular.studies.report import load_demo


@pytest.mark.consistency
def test_table_exact_derivatives_equal_central_differences():
    """At point B, two of its parameters, the sweep resolution to keep it short."""
    t = study.table(points={"B": study.TABLE_POINTS["B"]}, resolution=SWEEP_RESOLUTION,
                    params=("K", "ew"))
    row = t["points"]["B"]
    for p in ("K", "ew"):
        assert abs(row["exact"][p] - row["fd"][p]) <= 1e-6 * abs(row["fd"][p]), p


def _data(dQ_ew, dQ_ep):
    Mt = np.arange(2.5, 4.01, 0.25)
    Qt = 10 + 20 * (Mt - 2.5) + 2 * (Mt - 2.5) ** 2            # smooth, slope 20 + 4 (Mt - 2.5)
    rows = [{"Mt": m, "Qt": q, "set": "L", "K": 0.0, "dOmega_r_dK": 0.0, "dOmega_r_dQt": 0.1,
             "dQt": {"Mt": 20 + 4 * (m - 2.5), "ew": dQ_ew, "ep": dQ_ep}} for m, q in zip(Mt, Qt)]
    checks = [{"Mt": 3.0, "set": "L", "param": "ew", "exact": dQ_ew, "fd": dQ_ew * (1 + 1e-8)}]
    return {"map": {"rows": rows, "checks": checks, "dividing": []},
            "table": {"points": {"A": {"exact": {"K": 1 + 1j}, "fd": {"K": 1 + 1j}}}}}


@pytest.mark.contract
def test_verdicts_say_yes_for_the_paper_trend_and_no_against_it():
    holds = {v.claim: v.holds for v in study.verdicts(_data(-20.0, -200.0))}
    assert all(holds.values()), holds
    against = {v.claim: v.holds for v in study.verdicts(_data(+20.0, +2.0))}
    lowers = [c for c in against if c.startswith("Raising")]
    assert len(lowers) == 2 and not any(against[c] for c in lowers)
    assert against["Per unit change e_p moves the onset farther than e_w"] is False


@pytest.mark.consistency
@pytest.mark.slow
def test_scene_slopes_follow_the_curve(tmp_path):
    """Quick scene: at every interior row whose neighbours are on the same set, the theorem's
    dQ_tc/dM_t agrees with the central difference of the CSV's curve (step 0.5: O(h^2)
    = 25 %; 5 % asked)."""
    load_demo("fig_sensitivity").scene(tmp_path, Session(), quick=True)
    check_png(tmp_path / "fig_sensitivity.png")
    rows = read_csv(tmp_path / "fig_sensitivity.csv")
    checked = 0
    for a, b, c in zip(rows, rows[1:], rows[2:]):
        if a["set"] == b["set"] == c["set"]:
            slope = (c["Qt_c"] - a["Qt_c"]) / (c["Mt"] - a["Mt"])
            assert b["dQtc_dMt"] == pytest.approx(slope, rel=0.05), b
            checked += 1
    assert checked >= 2
