"""fem_granular.studies.eigenvectors (figures 15, 18): the scenes run, one computed number
checked against the boundary conditions and the normalisation (true for any physics), the
paper's shapes at its points, and the verdicts following the data they are given."""

import numpy as np
import pytest
from conftest import check_png, read_csv

from fem_granular.studies import Session
from fem_granular.studies import eigenvectors as ev
from fem_granular.studies.report import load_demo

CELLS = 24
Y_COARSE = np.linspace(0.0, 1.0, 51)


@pytest.fixture(scope="module")
def session():
    return Session()


# ---- the scenes, run ---------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.consistency
def test_fig15_scene_vector_meets_the_plate_condition(tmp_path, session):
    """V_e = 0 at the plate (no flux through it), whatever the physics."""
    load_demo("fig15_eigenvectors").scene(tmp_path, session, quick=True)
    check_png(tmp_path / "fig15_eigenvectors.png")
    rows = read_csv(tmp_path / "fig15_eigenvectors.csv")
    top = max(abs(complex(r["Re_V"], r["Im_V"])) for r in rows)
    assert rows[0]["Y"] == 0.0 and abs(complex(rows[0]["Re_V"], rows[0]["Im_V"])) < 1e-10 * top


@pytest.mark.consistency
def test_fig18_scene_vectors_are_normalised_real_positive_at_their_maximum(tmp_path, session):
    load_demo("fig18_layer_eigenvectors").scene(tmp_path, session, quick=True)
    check_png(tmp_path / "fig18_layer_eigenvectors.png")
    rows = read_csv(tmp_path / "fig18_layer_eigenvectors.csv", numeric=False)
    for name in ev.CURVE_NAMES:
        v = np.array([complex(float(r["Re_nu"]), float(r["Im_nu"])) for r in rows
                      if r["curve"] == name])
        k = int(np.argmax(np.abs(v)))
        assert v[k].real > 0 and abs(v[k].imag) < 1e-12 * abs(v[k])


# ---- the paper's shapes at its points ------------------------------------------------------------
@pytest.mark.regression
@pytest.mark.paper
def test_fig15_paper_statements_hold_except_the_monotone_solids_fraction(session):
    data = ev.fig15_compute(Y=Y_COARSE, cells=CELLS, session=session)
    held = {v.claim: v.holds for v in ev.fig15_verdicts(data)}
    failing = [c for c, h in held.items() if not h]
    assert failing == ["|v_e| increases with height"]


@pytest.mark.regression
@pytest.mark.paper
def test_fig18_peak_grows_with_energy(session):
    data = ev.fig18_compute(Y=Y_COARSE, cells=CELLS, session=session)
    curves = data["curves"]
    assert np.all(np.diff([c["eigenvalue"].re for c in curves]) > 0)
    assert np.all(np.diff([c["drop_to_top"] for c in curves]) > 0)
    assert [v.holds for v in ev.fig18_verdicts(data)] == [True] * 4


# ---- the verdicts ------------------------------------------------------------------------------
def _fields(T, nu, V, U=None):
    Y = np.linspace(0.0, 1.0, len(T))
    f = {"T": np.asarray(T, complex), "nu": np.asarray(nu, complex),
         "V": np.asarray(V, complex), "U": np.zeros(len(T), complex) if U is None else U}
    return {"fields": f, "Y": Y}


@pytest.mark.contract
def test_fig15_verdicts_follow_the_fields():
    Y = np.linspace(0.0, 1.0, 11)
    paper_like = _fields(T=2.0 - Y, nu=0.05 + 0.05 * Y, V=1e-3 * Y)
    assert all(v.holds for v in ev.fig15_verdicts(paper_like))
    against = _fields(T=0.01 + 0.01 * Y, nu=0.1 - 0.05 * Y, V=0.5 + 0.0 * Y,
                      U=1j + 0.3 * np.ones(11))
    assert not any(v.holds for v in ev.fig15_verdicts(against))


def _curve(drop):
    return {"name": "x", "Qt": 1.0, "Y_max": 0.5, "drop_to_top": drop}


@pytest.mark.contract
def test_fig18_verdicts_follow_the_fall_to_the_top():
    paper_like = {"curves": [_curve(0.1), _curve(0.4), _curve(0.6), _curve(0.9)]}
    assert [v.holds for v in ev.fig18_verdicts(paper_like)] == [True] * 4
    against = {"curves": [_curve(0.5), _curve(0.01), _curve(0.1), _curve(0.0)]}
    assert [v.holds for v in ev.fig18_verdicts(against)] == [False] * 4
