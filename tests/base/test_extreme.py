"""Stiff and extreme cases (demos/table_extreme_cases.py): each converges with its error
estimate or fails naming its cause; no NaN or infinity is ever reported; Newton stays in
the physical range."""

import math

import pytest

from fem_granular.studies.report import load_demo
from fem_granular.eigen import Spectrum

from conftest import POINT_A

demo = load_demo("table_extreme_cases")


def _finite(x):
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(_finite(v) for v in x)
    return not isinstance(x, float) or math.isfinite(x)


@pytest.fixture(scope="module")
def rows():
    wanted = [c for c in demo.CASES if c.cells <= 64]
    return dict(zip(wanted, demo.compute(wanted)))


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


@pytest.mark.regression
def test_eigenvalue_at_exactly_zero_and_large_wavenumbers():
    s = Spectrum()
    s.set_point(*POINT_A)
    zero = s.leading(0.0)
    assert zero.converged and zero.im == 0.0
    assert zero.re == pytest.approx(0.00129040, abs=2e-8)   # measured 0.0012904019 (was 1e-6)
    # Short waves damp, more strongly the shorter; both solves converge on the default mesh
    # (measured: -2.8125841 at K = 10 and -4.1046341 at K = 20, error estimates <= 1e-5;
    # asserted to 2e-6, was 1e-4 around -2.81258 and -4.10463).
    leads = [s.leading(K) for K in (10.0, 20.0)]
    for lead, want in zip(leads, (-2.812584, -4.104634)):
        assert lead.converged and lead.cells == s.cells and math.isfinite(lead.re)
        assert lead.re == pytest.approx(want, abs=2e-6)
    assert leads[1].re < leads[0].re < 0
