"""The linear-stability demos (figures 9, 15, 18, tables 5-6) on small inputs: physical and
numerical properties of what their compute() functions return, and one scene end to end."""

import csv
import re

import numpy as np
import pytest
from conftest import POINT_A, POINT_B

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
def fig15(session):
    return load_demo("fig15_eigenvectors").compute(Y=Y_COARSE, cells=CELLS, session=session)


@pytest.mark.regression
@pytest.mark.paper
def test_fig15_vertical_velocity_vanishes_at_plate_and_peaks_at_top(fig15):
    V = np.abs(fig15["fields"]["V"])
    assert V[0] < 1e-10 * V.max()
    assert np.argmax(V) == len(V) - 1


@pytest.mark.regression
@pytest.mark.paper
def test_fig15_magnitudes_ordered_temperature_solids_velocity(fig15):
    mx = {k: np.max(np.abs(fig15["fields"][k])) for k in ("V", "nu", "T")}
    assert mx["T"] > mx["nu"] > mx["V"] > 0.0
    T = np.abs(fig15["fields"]["T"])
    assert np.all(np.diff(T) <= 0.0)                   # |T_e| falls from bottom to top
    assert fig15["checks"]["T_gt_v"][0] and fig15["checks"]["V_smallest"][0]


@pytest.mark.consistency
def test_fig15_horizontal_velocity_real_part_zero(fig15):
    f = fig15["fields"]
    assert np.max(np.abs(f["U"].real)) < 1e-10 * np.max(np.abs(f["T"]))
    assert fig15["eigenvalue"].im == 0.0 and fig15["K"] == 0.0


@pytest.mark.regression
@pytest.mark.paper
def test_fig18_four_curves_peak_grows_with_energy(session):
    data = load_demo("fig18_layer_eigenvectors").compute(Y=Y_COARSE, cells=CELLS,
                                                         session=session)
    curves = data["curves"]
    assert [c["Qt"] for c in curves] == [23.32, 29.15, 34.99, 46.65]
    for c in curves:
        assert c["v"].shape == Y_COARSE.shape and np.all(np.isfinite(c["v"]))
        assert c["eigenvalue"].converged and c["eigenvalue"].im == 0.0
        assert 0.0 < c["Y_max"] < 1.0
    # More energy input: the mode grows faster and |v_e| falls further toward the top.
    assert np.all(np.diff([c["eigenvalue"].re for c in curves]) > 0)
    assert np.all(np.diff([c["drop_to_top"] for c in curves]) > 0)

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
