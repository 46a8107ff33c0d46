"""fem_granular.studies.moving_surface (figure 27): the verdicts' logic on synthetic data,
the comparison on a 2 x 2 grid (mass conserved by the moving surface), and the scene on that
grid (its CSV's chiefs are what a chief search finds at those points). Named apart from
tests/eigen/test_moving_surface.py: pytest takes test files of one basename for one module."""

from types import SimpleNamespace as NS

import numpy as np
import pytest
from conftest import check_png, read_csv

from fem_granular.core import SWEEP_RESOLUTION, Material
from fem_granular.diagram import make_search
from fem_granular.studies import Session
from fem_granular.studies import moving_surface as study
from fem_granular.studies.report import load_demo

TINY = {"Mt": "3:4:1", "Qt": "30:60:30", "K": "0:2:1", "lines_Qt": "30:60:30"}


class _Diagram:
    def __init__(self, L, S, dominant):
        self.Mt, self.Qt = [3.0, 4.0], [30.0, 60.0]
        self._fields = {k: np.ma.masked_invalid(np.array(v, float))
                        for k, v in (("L", L), ("S", S), ("dominant", dominant))}

    def field(self, what):
        return self._fields[what]

    def max_error_estimate(self):
        return 1e-5

    def failures(self):
        return []


def _chief(set_, re, K=0.0, im=0.0):
    return NS(set=set_, re=re, K=K, im=im)


def _synthetic(moving_dominant):
    nan = np.nan
    diagrams = {"flat": _Diagram([[0.1, 0.2], [nan, -0.1]], [[nan, 0.1], [-0.2, 0.1]],
                                 [[0.1, 0.2], [-0.2, 0.1]]),
                "moving": _Diagram([[nan, nan], [nan, nan]], [[-0.1, 0.1], [-0.3, -0.1]],
                                   moving_dominant)}
    line = {"flat": [NS(Qt=20.0, set="L", K=0.0)], "moving": [NS(Qt=45.0, set="S", K=2.27)]}
    ones = {"flat": _chief("L", 0.001), "moving": _chief("S", -0.3, 1.6, 1.1)}
    disp = NS(K=[0.0, 0.05], leading=[_chief("-", -0.15), _chief("-", -0.008)])
    return {"diagrams": diagrams,
            "lines": {(s, 3.0): NS(crossings=line[s]) for s in study.SURFACES},
            "chiefs": {(s, n): NS(dominant=ones[s]) for s in study.SURFACES for n in "AB"},
            "dispersion": {(s, n): disp for s in study.SURFACES for n in "AB"},
            "mass": {("moving", "A", 0.0): {"residual": 1e-14},
                     ("flat", "A", 0.0): {"residual": 1.0}},
            "checks": {"resolution": [{"Mt": 3.0, "Qt": 19.83, "max_diff": 2e-6,
                                       "same_structure": True}], "search": []}}


@pytest.mark.contract
def test_verdicts_say_yes_with_the_trend_and_no_against_it():
    good = study.verdicts(_synthetic([[-0.1, 0.1], [-0.3, -0.1]]))
    assert all(v.holds for v in good), [v.claim for v in good if not v.holds]
    # a point unstable with the moving surface alone (4, 30: flat -0.2, moving +0.1)
    bad = {v.claim: v.holds for v in study.verdicts(_synthetic([[-0.1, 0.1], [0.1, -0.1]]))}
    assert [h for c, h in bad.items() if c.startswith("The moving surface stabilises")] == [False]


@pytest.fixture(scope="module")
def session():
    return Session()


@pytest.mark.consistency
@pytest.mark.slow
def test_moving_modes_conserve_mass_on_a_small_grid(session):
    data = study.compare_surfaces([3.0, 4.0], [30.0, 60.0], [0.0, 1.0, 2.0], [30.0, 60.0],
                                  lines_Mt=(3.0,), check_points=(), session=session)
    assert set(data["diagrams"]) == {"flat", "moving"}
    moving = [m["residual"] for (s, _, _), m in data["mass"].items() if s == "moving" and m]
    assert moving and max(moving) < 1e-8


@pytest.mark.consistency
@pytest.mark.slow
def test_scene_chiefs_are_what_the_search_finds(tmp_path, monkeypatch, session):
    monkeypatch.setitem(study.GRIDS, True, TINY)
    monkeypatch.setattr(study, "CHECK_POINTS", ())
    load_demo("fig27_moving_surface").scene(tmp_path, session, quick=True)
    for name in ("diagram", "dispersion", "pattern"):
        check_png(tmp_path / f"fig27_moving_surface_{name}.png")
    rows = read_csv(tmp_path / "fig27_moving_surface.csv")
    assert len(rows) == 2 * 4
    row = next(r for r in rows if r["surface"] == "moving" and r["S_re"] != "")
    c = make_search(SWEEP_RESOLUTION, Material(), study.SEARCH["moving"],
                    surface="moving").at(row["Mt"], row["Qt"])
    assert row["S_re"] == pytest.approx(c.S.re, abs=1e-8)
