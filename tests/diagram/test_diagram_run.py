"""fem_granular.diagram.run_sweep, the mpirun-or-serial sweep of the scenes of figures 8 and
12: which route it takes, that the serial route gives the rows' roots and (when asked) the
curves, and that a parallel result without the asked curves is not taken."""

import pytest

from fem_granular.core import Resolution
from fem_granular.diagram import run as run_module
from fem_granular.diagram import run_sweep

pytestmark = pytest.mark.contract

COARSE = Resolution(cells=8, degree=4, grading=3.0)
MT, QT = [4.75], [45.0, 55.0]       # S-C crosses zero between the two (near B)


class _Diagram:
    def __init__(self, curves):
        self.curves = curves


def test_parallel_result_is_taken_as_it_is(monkeypatch):
    seen = {}

    def fake_mpirun(Mt, Qt, material, resolution, cache_dir, ranks, workdir, curves=False):
        seen.update(ranks=ranks, curves=curves)
        return _Diagram({"curve_points": {}} if curves else None)

    def no_serial(*args, **kwargs):
        raise AssertionError("the serial sweep ran after a parallel result")

    monkeypatch.setattr(run_module, "sweep_mpirun", fake_mpirun)
    monkeypatch.setattr(run_module, "sweep", no_serial)
    run = run_sweep(MT, QT, resolution=COARSE, ranks=2, workdir="w", curves=True)
    assert run.parallel and run.ranks == 2 and seen == {"ranks": 2, "curves": True}
    assert run_sweep(MT, QT, resolution=COARSE, ranks=2, workdir="w").parallel


@pytest.mark.slow
def test_serial_route_when_mpirun_fails_gives_roots_and_curves(monkeypatch, tmp_path):
    monkeypatch.setattr(run_module, "sweep_mpirun", lambda *a, **k: None)
    run = run_sweep(MT, QT, resolution=COARSE, cache_dir=tmp_path / "cache", ranks=2,
                    workdir=tmp_path, curves=True)
    assert not run.parallel and run.ranks == 1 and run.runtime_s > 0
    d = run.diagram
    assert d.rows[0] is not None and "crossings" in d.rows[0]
    (zero,) = d.curves["curve_points"]["S_zero"]
    assert 45.0 < zero["Qt"] < 55.0
    # the same call again reads every point from the cache
    again = run_sweep(MT, QT, resolution=COARSE, cache_dir=tmp_path / "cache", curves=True)
    assert again.diagram.stats["cached"] == len(QT)
    assert again.diagram.curves["curve_points"] == d.curves["curve_points"]


def test_scaled_curve_tolerance_and_missing_curves_go_serial(monkeypatch):
    calls = []

    def fake_mpirun(*args, curves=False, **kwargs):
        calls.append(curves)
        return _Diagram(None)           # a child that did not locate the curves

    monkeypatch.setattr(run_module, "sweep_mpirun", fake_mpirun)
    monkeypatch.setattr(run_module, "sweep", lambda *a, **k: _Diagram(None))
    monkeypatch.setattr(run_module, "locate", lambda d, **k: type(
        "C", (), {"as_dict": lambda self: {"scale": k["xtol_scale"]}})())
    scaled = run_sweep(MT, QT, ranks=2, workdir="w", curves=True, xtol_scale=10.0)
    assert calls == [] and not scaled.parallel and scaled.diagram.curves == {"scale": 10.0}
    missing = run_sweep(MT, QT, ranks=2, workdir="w", curves=True)
    assert calls == [True] and not missing.parallel and missing.diagram.curves == {"scale": 1.0}
