"""fem_granular.studies.extreme_cases: each case converges with its error estimate or fails
naming its cause; no NaN or infinity is ever reported; Newton stays in the physical range;
the verdicts follow the rows; the scene run quick."""

import math

import pytest
from conftest import POINT_A, read_csv

from fem_granular.base import BaseStateSolver
from fem_granular.studies import extreme_cases as study
from fem_granular.studies.report import load_demo


def _finite(x):
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(_finite(v) for v in x)
    return not isinstance(x, float) or math.isfinite(x)


@pytest.fixture(scope="module")
def rows():
    wanted = [c for c in study.CASES if c.cells <= 64]
    return dict(zip(wanted, study.compute(wanted)))


@pytest.mark.slow
@pytest.mark.contract
def test_every_case_converges_or_names_its_cause(rows):
    assert len(rows) >= 15
    for case, row in rows.items():
        assert _finite(row), case
        if row["status"] == "converged":
            assert row["base_error"] > 0, case  # an estimate is always reported
            nr = row["newton_range"]
            v_m = dict(case.changes).get("v_m", 0.65)
            assert 0 < nr["v_min"] <= nr["v_max"] < v_m and 0 < nr["T_min"] <= nr["T_max"], case
            # an eigenvalue (or its failure) per K, on meshes the eigenproblem accepts
            assert len(row["eigen"]) == (len(case.K) if case.cells >= 8 else 0), case
            for e in row["eigen"]:
                # measured <= 2.0e-5 (was 1e-3)
                assert "failed" in e or e["error_estimate"] < 2e-4, (case, e)
        else:
            assert row["status"] == "failed" and len(row["reason"]) > 20, case
    assert all(v.holds for v in study.verdicts(list(rows.values()), list(rows)))


@pytest.mark.regression
def test_expected_outcomes(rows):
    by_group = {}
    for case, row in rows.items():
        by_group.setdefault(case.group, []).append(row)
    assert all(r["status"] == "failed" and "close packing" in r["reason"]
               for r in by_group["dense, beyond the closures"])
    assert all(r["status"] == "failed" and "no steady base state" in r["reason"]
               for r in by_group["no dissipation at all"])
    for group in ("dense, near close packing", "e_p = 1 (elastic particles)",
                  "e_w = 1 (elastic plate)", "small e_p", "very coarse mesh", "very dilute"):
        assert all(r["status"] == "converged" for r in by_group[group]), group
    # at the default resolution, accurate wherever the bed has no thin dilute top layer
    for group in ("paper's point A", "dense, near close packing", "small e_p", "e_w -> 1",
                  "e_w = 1 (elastic plate)"):
        assert all(r["base_error"] < 1e-5 for r in by_group[group]), group


@pytest.mark.contract
def test_verdicts_say_no_when_an_elastic_bed_converges_or_newton_leaves_the_range(rows):
    cases, found = list(rows), list(rows.values())
    elastic = next(i for i, c in enumerate(cases) if c.group == "no dissipation at all")
    point_A = next(i for i, c in enumerate(cases) if c.group == "paper's point A")
    wrong = [dict(r) for r in found]
    wrong[elastic] = dict(found[point_A])
    wrong[point_A]["newton_range"] = {**found[point_A]["newton_range"], "v_max": 0.7}
    holds = {v.claim: v.holds for v in study.verdicts(wrong, cases)}
    assert holds["With e_p = e_w = 1 no steady base state exists"] is False
    assert [h for c, h in holds.items() if c.startswith("Newton")] == [False]


@pytest.mark.slow
@pytest.mark.consistency
def test_scene_point_A_row_is_a_direct_solve(tmp_path):
    """Quick scene: the CSV's H/d_p at point A is what a default solver computes there."""
    load_demo("table_extreme_cases").scene(tmp_path, None, quick=True)
    rows = read_csv(tmp_path / "table_extreme_cases.csv")
    row = next(r for r in rows if r["group"] == "paper's point A")
    assert row["status"] == "converged"
    assert row["H_over_dp"] == pytest.approx(BaseStateSolver().solve(*POINT_A).H_over_dp,
                                             rel=1e-10)
