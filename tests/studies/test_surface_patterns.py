"""fem_granular.studies.surface_patterns (figures 22-24): the scene runs and the symmetries
its superpositions must have hold on the computed fields (for any physics: they follow from
the directions alone)."""

import pytest
from conftest import check_png

from fem_granular import patterns
from fem_granular.studies import Session
from fem_granular.studies import surface_patterns as sp
from fem_granular.studies.report import load_demo

SMALL = 16


@pytest.mark.consistency
@pytest.mark.skipif(not patterns.have_renderer(),
                    reason=patterns.renderer_missing_reason() or "no renderer")
@pytest.mark.slow
def test_fig22_24_scene_writes_the_three_patterns(tmp_path):
    text = load_demo("fig22_24_surface").scene(tmp_path, Session(), quick=True)
    for name in ("fig22_stripes.png", "fig23_squares.png", "fig24_hexagons.png"):
        check_png(tmp_path / name)
        assert name in text


@pytest.mark.slow
@pytest.mark.consistency
def test_squares_are_four_fold_and_hexagons_six_fold():
    data = sp.compute(cells=SMALL, session=Session())
    sym = {name: sp.symmetries(s) for name, s in data["surfaces"].items()}
    assert sym["squares"]["rotation by 90 deg"] < sp.SYMMETRY_TOL
    assert sym["hexagons"]["rotation by 60 deg"] < sp.SYMMETRY_TOL
    assert sym["hexagons"]["rotation by 30 deg"] > 0.1
    assert all(v.holds for v in sp.verdicts(data))
