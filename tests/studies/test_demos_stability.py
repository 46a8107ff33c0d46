"""The linear-stability demos (figures 9, 15, 18, tables 5-6) on small inputs: physical and
numerical properties of what their compute() functions return, and one scene end to end."""

import numpy as np
import pytest
from conftest import POINT_A, POINT_B

from fem_granular.core import Resolution
from fem_granular.studies.report import load_demo
from fem_granular.studies import Session

CELLS = 24
K_COARSE = np.round(np.arange(0.0, 4.01, 0.2), 10)
Y_COARSE = np.linspace(0.0, 1.0, 51)


@pytest.fixture(scope="module")
def session():
    return Session()


@pytest.fixture(scope="module")
def table05():
    demo = load_demo("table05_06_eigen_resolution")
    data = demo.compute(points={"A": (POINT_A, (0.5,))}, degrees=(3,), cells=(12, 24, 48),
                        uniform_degree=None, reference=(4, 96))
    return demo, data["points"]["A"]["K"][0.5]


@pytest.mark.consistency
def test_table_eigenvalue_error_decreases_with_cells_for_degree_3(table05):
    demo, sK = table05
    cells, err, times = demo.series(sK, 3, Resolution().grading)
    assert cells == [12, 24, 48]
    assert np.all(np.diff(err) < 0) and err[-1] < 1e-7
    assert np.all(times > 0)


@pytest.mark.regression
@pytest.mark.paper
def test_table05_paper_within_one_percent_of_converged_value(table05):
    # Paper's table 5 (n = 300) within 1 % of our converged value, not within 1e-4.
    _, sK = table05
    paper = sK["paper"][-1]
    assert 1e-4 < paper["error"] < 1e-2 * abs(sK["reference"])


@pytest.mark.consistency
def test_work_precision_signed_errors_floors_and_cpu_times():
    """fig_work_precision.compute on two coarse meshes: the signed error is the error's real
    part (|signed| <= error), the resolution floor (the reference's change on halving its
    cells) lies far below these errors, and the fastest timed repeat is the fastest."""
    demo = load_demo("fig_work_precision")
    data = demo.compute(points={"B": POINT_B}, base_runs={2: (10, 20)}, eigen_runs={3: (6, 12)})
    base, eig = data["base"]["B"], data["eigen"]["B"]
    for r in base["rows"]:
        assert abs(r["H_signed"]) == pytest.approx(r["H_error"])
        assert 0 < r["time_s"] <= r["slowest_s"]
        assert base["floor"]["H_error"] < 1e-3 * r["H_error"]
    for r in eig["rows"]:
        assert abs(r["signed"]) <= r["error"] * (1 + 1e-12)
        assert eig["floor"]["error"] < 1e-3 * r["error"]
    assert eig["rows"][1]["error"] < eig["rows"][0]["error"]     # refinement helps
