"""fem_granular.studies.vertical_patterns (figures 16, 17, 19, 25-26): the scenes run, one
computed number checked against a property of the mode that holds for any physics, the
paper's descriptions at its points, and the verdicts following the data they are given."""

from types import SimpleNamespace as NS

import numpy as np
import pytest
from conftest import check_png, read_csv

from fem_granular import patterns
from fem_granular.chiefs import k_grid
from fem_granular.studies import Session
from fem_granular.studies import vertical_patterns as vp
from fem_granular.studies.report import load_demo

SMALL = 16
needs_renderer = pytest.mark.skipif(not patterns.have_renderer(),
                                    reason=patterns.renderer_missing_reason() or "no renderer")


@pytest.fixture(scope="module")
def session():
    return Session()


def _profiles(path, K):
    rows = read_csv(path)
    return np.array([complex(r["re_v_e"], r["im_v_e"]) for r in rows if r["K"] == K])


# ---- the scenes, run ---------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.consistency
@needs_renderer
def test_fig16_scene_standing_panels_have_real_profiles(tmp_path, session):
    """A real eigenvalue has a real eigenvector (after the phase normalisation): the
    standing panels' v_e carry no imaginary part."""
    load_demo("fig16_patterns_A").scene(tmp_path, session, quick=True)
    check_png(tmp_path / "fig16_patterns_A.png")
    standing = [p for p in vp.fig16_compute(nx=80, ny=60, session=session)["panels"] if p["eigenvalue"].im == 0]
    assert standing
    for p in standing:
        v = _profiles(tmp_path / "fig16_profiles.csv", p["K"])
        assert np.max(np.abs(v.imag)) < 1e-10 * np.max(np.abs(v))


@pytest.mark.slow
@pytest.mark.consistency
@needs_renderer
def test_fig17_scene_periodic_2d_agrees_with_the_fourier_reduction(tmp_path, session):
    text = load_demo("fig17_patterns_B").scene(tmp_path, session, quick=True)
    check_png(tmp_path / "fig17_patterns_B.png")
    assert "fig17_profiles.csv" in text and "**FAILED**" not in text
    v = _profiles(tmp_path / "fig17_profiles.csv", 2.2)
    k = int(np.argmax(np.abs(v)))
    assert v[k].real > 0 and abs(v[k].imag) < 1e-12 * abs(v[k])


@pytest.mark.slow
@pytest.mark.consistency
@needs_renderer
def test_fig19_scene_draws_chiefs_of_the_scan(tmp_path, session):
    """Each panel's K_x is a maximum of Omega_r(K_x): the growth rate there is not below
    that of the neighbouring scan points."""
    load_demo("fig19_dominant_patterns").scene(tmp_path, session, quick=True)
    for name in ("fig19_dominant_patterns.png", "fig19_profiles.png"):
        check_png(tmp_path / name)
    Ks = sorted({r["K"] for r in read_csv(tmp_path / "fig19_profiles.csv")})
    assert len(Ks) == 6
    p = vp.fig19_compute(Qt_values=(99.13,), Ks=k_grid("0:4:0.2"), nx=20, ny=20,
                         session=session)["panels"][0]
    assert min(abs(K - p["K"]) for K in Ks) < 1e-9
    for dK in (-0.05, 0.05):
        assert session.leading(4.75, 99.13, p["K"] + dK).re <= p["eigenvalue"].re + 1e-10


@pytest.mark.slow
@pytest.mark.contract
@needs_renderer
def test_fig25_and_fig22_scenes_share_the_eigenvector(tmp_path):
    s = Session()
    load_demo("fig25_26_velocity_temperature").scene(tmp_path, s, quick=True)
    solves = s.stats["eigen_solves"]
    load_demo("fig22_24_surface").scene(tmp_path, s, quick=True)
    assert s.stats["eigen_solves"] == solves and s.stats["eigen_hits"] >= 1
    for name in ("fig25_velocity.png", "fig26_temperature.png"):
        check_png(tmp_path / name)
    for f in ("density", "velocity", "temperature"):
        assert (tmp_path / f"fig25_26_{f}.xdmf").exists() and (tmp_path / f"fig25_26_{f}.h5").exists()


@pytest.mark.consistency
def test_fig25_vertical_velocity_vanishes_at_the_plate(session):
    data = vp.fig25_compute(nx=20, ny=20, cells=SMALL, session=session)
    V = np.abs(data["profiles"]["V"])
    assert V[0] < 1e-10 * V.max()


# ---- the paper's descriptions at its points -----------------------------------------------------
@pytest.mark.regression
@pytest.mark.paper
def test_fig17_cores_as_the_paper_describes(session):
    data = vp.fig17_compute(nx=20, ny=40, cells=SMALL, session=session)
    held = [v.holds for v in vp.fig17_verdicts(data)]
    assert held == [True] * len(held) and len(held) == 7


# ---- the verdicts ------------------------------------------------------------------------------
def _prof(V, T, v, U):
    Y = np.linspace(0.0, 1.0, len(V))
    return {"profiles": {"V": np.asarray(V, complex), "T": np.asarray(T, complex),
                         "nu": np.asarray(v, complex), "U": np.asarray(U, complex)},
            "Y": Y, "eigenvalue": NS(im=0.0), "fields": {}}


@pytest.mark.contract
def test_fig25_verdicts_follow_the_profiles():
    Y = np.linspace(0.0, 1.0, 11)
    paper_like = _prof(V=-Y, T=1.0 + Y, v=0.5 + Y, U=1j * Y)
    assert [v.holds for v in vp.fig25_verdicts(paper_like)] == [True] * 5
    against = _prof(V=1.0 - Y ** 2 + Y, T=np.sin(6 * Y) - 2, v=0.5 + Y, U=1.0 + Y)
    assert [v.holds for v in vp.fig25_verdicts(against)] == [False] * 5


def _panel(K, kind, asym, cores, phase=None, im=0.0):
    return {"K": K, "kind": kind, "asymmetry": asym, "cores": cores, "upper_phase": phase,
            "eigenvalue": NS(im=im)}


@pytest.mark.contract
def test_fig17_verdicts_follow_the_cores():
    like = [_panel(0.1, "standing", 0.0, [(0.36, 1), (1.0, 1)], 0.0),
            _panel(0.5, "travelling", 0.5, [(0.4, 1), (1.0, 1)], 40.0, 0.04),
            _panel(0.7, "travelling", 0.9, [(0.5, -1), (1.0, 1)], 90.0, 0.07),
            _panel(0.8, "standing", 0.0, [(0.5, -1), (1.0, 1)], 180.0),
            _panel(2.2, "standing", 0.0, [(0.5, 1)]),
            _panel(4.0, "standing", 0.0, [(0.5, 1), (0.97, 1)])]
    assert all(v.holds for v in vp.fig17_verdicts({"panels": like}))
    unlike = [_panel(0.1, "standing", 0.0, [(0.36, 1), (1.0, -1)], 180.0),
              _panel(0.5, "standing", 0.0, [(0.4, 1)], 90.0),
              _panel(0.7, "standing", 0.0, [(0.5, 1)], 40.0),
              _panel(0.8, "travelling", 0.5, [(0.5, 1), (1.0, 1)], 0.0, 0.1),
              _panel(2.2, "standing", 0.0, [(0.5, 1), (0.9, -1)]),
              _panel(4.0, "standing", 0.0, [(0.5, 1)])]
    assert not any(v.holds for v in vp.fig17_verdicts({"panels": unlike}))
