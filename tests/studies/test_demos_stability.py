"""The linear-stability demos (figures 9, 15, 18, tables 5-6) on small inputs: physical and
numerical properties of what their compute() functions return, and one scene end to end."""

import csv
import re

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
def fig09(session):
    demo = load_demo("fig09_dispersion")
    return demo.compute(points={"A": POINT_A, "B": POINT_B}, Ks=K_COARSE, cells=CELLS,
                        session=session)


@pytest.mark.regression
@pytest.mark.paper
def test_fig09_point_A_layer_mode_dominant_and_unstable(fig09):
    dom = fig09["points"]["A"]["dispersion"].dominant
    assert dom.set == "L" and dom.K == 0.0
    assert dom.re > 0.0 and dom.im == 0.0


@pytest.mark.regression
@pytest.mark.paper
def test_fig09_point_B_stationary_mode_dominant_near_K22(fig09):
    d = fig09["points"]["B"]["dispersion"]
    dom = d.dominant
    assert dom.set == "S" and dom.kind == "standing"
    assert 2.0 < dom.K < 2.4
    assert d.chief("L").re < dom.re


@pytest.mark.regression
@pytest.mark.paper
def test_fig09_point_A_regimes_standing_travelling_standing(fig09):
    regs = fig09["points"]["A"]["regimes"]
    assert [r["name"] for r in regs] == ["I", "II", "III"]
    assert [r["kind"] for r in regs] == ["standing", "travelling", "standing"]
    II = regs[1]
    # Regime II lies around 0.3 < K_x < 0.9 and its boundaries were bisected between the
    # grid points (not left on them).
    assert 0.2 < II["K_lo"] < 0.45 and 0.75 < II["K_hi"] < 1.0
    assert II["K_lo"] not in K_COARSE and II["K_hi"] not in K_COARSE
    d = fig09["points"]["A"]["dispersion"]
    inside = [e for K, e in zip(d.K, d.leading) if II["K_lo"] < K < II["K_hi"]]
    assert inside and all(e.im != 0.0 for e in inside)
    assert fig09["points"]["A"]["max_error_estimate"] < 1e-4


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


@pytest.mark.contract
def test_fig09_scene_writes_its_files(tmp_path, session):
    text = load_demo("fig09_dispersion").scene(tmp_path, session, quick=True)
    assert text.startswith("## Figure 9") and not re.search(r"\b(nan|inf)\b", text.lower())
    data = (tmp_path / "fig09_dispersion.png").read_bytes()
    assert len(data) > 10_000 and data[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("fig09_dispersion.csv", "fig09_chiefs.csv"):
        with open(tmp_path / name) as f:
            rows = list(csv.reader(f))
        assert len(rows) > 2 and all(len(r) == len(rows[0]) for r in rows)
    assert not list(tmp_path.glob(".*"))            # no temporary files left behind


@pytest.mark.consistency
def test_fig20_21_rays_are_isotropic_and_contain_the_in_plane_mode():
    """Figure 20-21's compute() on a tiny grid: along a ray |K| = 1 the leading 3D
    eigenvalue does not depend on the direction, and with W included it is at least the
    in-plane problem's leading eigenvalue (the in-plane spectrum is part of the 3D one)."""
    data = load_demo("fig20_21_three_d").compute(Kx=[0.5], Kz_values=(0.0,), plane=[0.5],
                                                   ray_K=(1.0,), ray_angles=(0.0, 45.0))
    rays = data["rays"]
    assert len(rays) == 2 and all(r["eig"] is not None and r["in_plane"] is not None for r in rays)
    for r in rays:
        assert abs(r["eig"].omega - r["ref"].omega) < 1e-8
        assert r["eig"].re >= r["in_plane"].re - 1e-9


@pytest.mark.contract
def test_fig20_21_stability_sentence_follows_the_numbers():
    """The report's stability sentence is computed: it says 'NOT as the paper' when a K_z > 0
    point grows faster than the K_z = 0 maximum, and 'damped'/'growing' from the sign."""
    demo = load_demo("fig20_21_three_d")
    same = demo._stability_text({"flat": (0.0013, 0.0, 0.0, 1e-8),
                                 "three_d": (-0.005, 0.0, 0.1, 1e-8)})
    assert "0.00130 (growing)" in same and "(damped)" in same and "NOT" not in same
    worse = demo._stability_text({"flat": (-0.01, 0.0, 0.0, 1e-8),
                                  "three_d": (0.02, 0.5, 0.5, 1e-8)})
    assert "NOT as the paper concludes" in worse and "0.02000 (growing)" in worse
    off = demo._follow_text({"max_diff": 1e-3, "at": (0.5, 0.25), "max_estimate": 1e-8, "n": 3})
    assert "do NOT follow" in off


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
