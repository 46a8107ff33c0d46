"""fem_granular.studies.evolution: the verdicts against the paper's conjecture on synthetic
records, the integrator's work-precision on a short interval, and the scene run quick."""

import dataclasses
import functools

import pytest
from conftest import check_png, read_csv

from fem_granular.studies import evolution as study
from fem_granular.studies.report import load_demo


def _record(v_top, v_base=0.5231, flat=0.0355, moving=-0.397 + 1.63j, fit=-0.397):
    return {"eigenvalue_moving_surface": {"re": moving.real, "im": moving.imag},
            "eigenvalue_flat_surface": {"re": flat, "im": 0.0}, "growth_rate_fit": fit,
            "outcome": "decayed", "final_state": {"v_top": v_top, "t": 30.0},
            "base_state": {"v_top": v_base}}


def _data(v_top):
    recs = {name: _record(v_top) for name in study.cases()}
    wp = {"reference_error": 1e-9, "rows": [{"error": 1e-3}, {"error": 1e-6}]}
    return {"cases": study.cases(), "records": recs, "work_precision": wp}


@pytest.mark.contract
def test_conjecture_holds_only_when_the_surface_empties():
    def conjecture(data):
        return [v.holds for v in study.verdicts(data) if "conjecture" in v.claim]

    assert conjecture(_data(1e-5)) == [True, True]          # B80 and its random start
    assert conjecture(_data(0.5231)) == [False, False]
    back = [v.holds for v in study.verdicts(_data(0.5231)) if "returns to" in v.claim]
    assert back == [True, True, True]
    assert not any(v.holds for v in study.verdicts(_data(1e-5)) if "returns to" in v.claim)


@pytest.mark.slow
@pytest.mark.consistency
def test_work_precision_error_falls_with_the_tolerance():
    wp = study.work_precision((1e-3, 1e-5), t_end=0.5, n_ref=100)
    e = [r["error"] for r in wp["rows"]]
    assert e[1] < e[0] and wp["reference_error"] < e[1]


@pytest.mark.consistency
@pytest.mark.slow
def test_scene_runs_balance_energy(tmp_path, monkeypatch):
    """The scene with its runs cut to t = 2 (work-precision to t = 0.5): along every run from the
    leading mode the energy balance closes (the history's residual); its images are written."""
    short = {n: dataclasses.replace(c, t_end=2.0) for n, c in study.cases(quick=True).items()}
    monkeypatch.setattr(study, "cases", lambda quick=False: short)
    monkeypatch.setattr(study, "TOLERANCES", (1e-3, 1e-4))
    monkeypatch.setattr(study, "work_precision", functools.partial(
        study.work_precision, t_end=0.5, n_ref=100))
    load_demo("fig28_evolution").scene(tmp_path, None, quick=True)
    check_png(tmp_path / "fig28_work_precision.png")
    for name in ("B80", "A"):
        check_png(tmp_path / study.RUNS / name / "space_time.png")
        history = read_csv(tmp_path / study.RUNS / name / "history.csv")
        assert max(abs(r["energy_residual"]) for r in history) < 1e-6, name
