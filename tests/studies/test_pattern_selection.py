"""Figure 30's fits and extrapolation on synthetic histories with known coefficients (the
layer runs themselves are the report's, hours long)."""

import numpy as np
import pytest

from fem_granular.studies import pattern_selection as study

pytestmark = pytest.mark.consistency


def _history(sigma, g, g5, h0=1e-3, t_end=None, n=4000):
    """h_1(t) of dh/dt = (sigma + g h^2 + g5 h^4) h, integrated finely (RK4)."""
    def f(h):
        return (sigma + g * h * h + g5 * h**4) * h
    t_end = t_end or np.log(0.04 / h0) / sigma
    dt = t_end / n
    t, h = [0.0], [h0]
    for _ in range(n):
        x = h[-1]
        k1 = f(x); k2 = f(x + dt * k1 / 2); k3 = f(x + dt * k2 / 2); k4 = f(x + dt * k3)
        h.append(x + dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6)
        t.append(t[-1] + dt)
    return {"t": np.array(t), "h_1": np.array(h)}


@pytest.mark.parametrize("sigma,g,g5", [(0.02, 4.8, -140.0), (0.1, 3.7, -100.0), (0.05, -2.0, 0.0)])
def test_quintic_fit_recovers_the_coefficients(sigma, g, g5):
    fit = study.quintic_fit(_history(sigma, g, g5))
    assert fit["sigma"] == pytest.approx(sigma, rel=1e-4)
    assert fit["g"] == pytest.approx(g, rel=1e-3, abs=1e-3)


def test_onset_values_extrapolate_a_line():
    Qt_c = 45.0
    runs = {}
    for i, Qt in enumerate((45.5, 46.0, 47.0, 50.0)):
        eps = Qt - Qt_c
        runs[f"above_{Qt:g}"] = {"record": {"Qt": Qt},
                                 "quintic": {"sigma": 0.025 * eps, "g": 5.0 - 0.25 * eps,
                                             "g_err": 1e-4, "g5": 0.0}}
    out = study.layer_onset_values({"runs": runs, "Qt_c": Qt_c})
    assert out["g_h"] == pytest.approx(5.0)
    assert out["sigma1"] == pytest.approx(0.025)
    assert out["slope_h1"] == pytest.approx(-0.005)
