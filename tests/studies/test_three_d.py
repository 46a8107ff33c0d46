"""Figures 20 and 21 (fem_granular.studies.three_d): the scene run, its plane checked for
isotropy in its CSV; rays and the in-plane spectrum on a tiny grid; the verdicts follow the
data."""

from types import SimpleNamespace as NS

import numpy as np
import pytest
from conftest import check_png, read_csv

from fem_granular.studies import Session
from fem_granular.studies import three_d as study
from fem_granular.studies.report import load_demo


@pytest.mark.slow
@pytest.mark.consistency
def test_fig21_plane_is_symmetric_about_the_diagonal(tmp_path):
    """Omega depends on |K| only, so the plane's Omega_r at (K_x, K_z) and (K_z, K_x) agree
    (two different eigenproblems, the one with K_z = 0 without its W coupling)."""
    load_demo("fig20_21_three_d").scene(tmp_path, Session(), quick=True)
    for png in ("fig20_kz_curves.png", "fig21_kx_kz_contours.png"):
        check_png(tmp_path / png)
    plane = {(r["Kx"], r["Kz"]): r for r in read_csv(tmp_path / "fig21_plane.csv")}
    pairs = [(a, plane[(k[1], k[0])]) for k, a in plane.items() if k[0] < k[1]]
    assert len(pairs) > 20
    worst = max(abs(a["re"] - b["re"]) for a, b in pairs)
    bound = max(max(a["error_estimate"], b["error_estimate"]) for a, b in pairs)
    assert worst <= max(bound, 1e-10)


@pytest.mark.slow
@pytest.mark.consistency
def test_rays_are_isotropic_and_contain_the_in_plane_mode():
    """On a tiny grid: along a ray |K| = 1 the leading 3D eigenvalue does not depend on the
    direction, and with W included it is at least the in-plane problem's leading eigenvalue
    (the in-plane spectrum is part of the 3D one)."""
    data = study.compute(Session(), Kx=[0.5], Kz_values=(0.0,), plane=[0.5], ray_K=(1.0,),
                         ray_angles=(0.0, 45.0))
    rays = data["rays"]
    assert len(rays) == 2 and all(r["eig"] is not None and r["in_plane"] is not None
                                  for r in rays)
    for r in rays:
        assert abs(r["eig"].omega - r["ref"].omega) < 1e-8
        assert r["eig"].re >= r["in_plane"].re - 1e-9


def _eig(re, im=0.0, est=1e-8):
    return NS(re=re, im=im, error_estimate=est, omega=complex(re, im))


def _data(flat_max, deep_max, follow=0.0):
    """A K_z = 0 row peaking at flat_max, a K_z = 0.5 row peaking at deep_max, whose dotted
    partners at |K| differ from it by `follow`."""
    Kx = np.array([0.0, 0.5, 1.0])
    flat = [_eig(flat_max), _eig(flat_max - 0.1), _eig(flat_max - 0.2)]
    deep = [_eig(deep_max), _eig(deep_max - 0.1), _eig(deep_max - 0.2)]
    radius = [_eig(e.re + follow) for e in deep]
    return {"Kx": Kx, "curves": {0.0: flat, 0.5: deep}, "at_radius": {0.5: radius},
            "in_plane": flat, "plane": np.array([0.0]), "grid": [[flat[0]]],
            "rays": [{"eig": _eig(0.1), "ref": _eig(0.1 + follow)}],
            "ray_K": (1.0,), "ray_angles": (45.0,)}


@pytest.mark.contract
def test_verdicts_follow_the_numbers():
    same = study.verdicts(_data(0.0013, -0.005))
    assert [v.holds for v in same] == [True, True, True, True]
    # K_z > 0 grows faster than K_z = 0, and the curves leave their K_z = 0 partners
    worse = study.verdicts(_data(-0.01, 0.02, follow=1e-3))
    assert [v.holds for v in worse] == [False, False, True, False]
