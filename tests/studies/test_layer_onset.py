"""The measurements of the layer-onset study (figure 29) on histories with a known answer."""

import math

import numpy as np
import pytest

from fem_granular.studies import layer_onset


def _landau_history(sigma, g, h0, t_end, n=400):
    """h_1(t) of dh/dt = sigma h + g h^3, solved exactly: 1/h^2 = (1/h0^2 + g/sigma) e^(-2 sigma
    t) - g/sigma."""
    t = np.linspace(0.0, t_end, n)
    inv = (1 / h0**2 + g / sigma) * np.exp(-2 * sigma * t) - g / sigma
    # past the blow-up (g > 0) there is no solution: NaN, cut by the caller
    return {"t": t, "h_1": 1 / np.sqrt(np.where(inv > 0, inv, np.nan))}


@pytest.mark.consistency
@pytest.mark.parametrize("sigma,g", [(0.02, 3.9), (0.06, -2.0), (0.1, 0.5)])
def test_landau_fit_recovers_rate_and_coefficient(sigma, g):
    h = _landau_history(sigma, g, 1e-3, 140.0 if g > 0 else 200.0)
    h["t"], h["h_1"] = h["t"][np.isfinite(h["h_1"])], h["h_1"][np.isfinite(h["h_1"])]
    fit = layer_onset.landau_fit(h)
    assert fit is not None
    assert abs(fit["sigma"] - sigma) < 2e-3 * abs(sigma) + 3 * fit["sigma_err"]
    assert abs(fit["g"] - g) < 2e-2 * abs(g) + 3 * fit["g_err"]


@pytest.mark.consistency
def test_landau_fit_needs_samples_in_its_window():
    h = {"t": np.linspace(0, 1, 50), "h_1": np.full(50, 1e-5)}
    assert layer_onset.landau_fit(h) is None


@pytest.mark.consistency
def test_dominant_harmonic_is_the_largest_when_it_first_reaches_the_level():
    t = np.linspace(0, 10, 101)
    hist = {"t": t, "h_1": 1e-3 * np.exp(0.1 * t), "h_6": 1e-3 * np.exp(0.5 * t),
            "h_2": np.full(t.size, 1e-3)}
    sel = layer_onset.dominant_harmonic(hist, at=0.05)
    assert sel["n"] == 6
    assert abs(sel["t"] - math.log(50) / 0.5) < 0.1 + 1e-12
    assert sorted(sel["amplitudes"]) == [1, 2, 6]


@pytest.mark.contract
def test_a_cached_run_is_reused_only_for_its_own_command_line(tmp_path, monkeypatch):
    calls = []

    def fake_run(cmd, **kw):
        calls.append(cmd)
        out = tmp_path / "run"
        (out / "result.json").write_text('{"outcome": "decayed", "argv": %d}' % len(calls))
        (out / "history.csv").write_text("t,h_1\n0,1e-3\n1,2e-3\n")

        class Done:
            returncode, stderr = 0, ""
        return Done()

    monkeypatch.setattr(layer_onset.subprocess, "run", fake_run)
    first = layer_onset.run_case(["--Qt", "46"], tmp_path / "run")
    again = layer_onset.run_case(["--Qt", "46"], tmp_path / "run")
    other = layer_onset.run_case(["--Qt", "47"], tmp_path / "run")
    assert len(calls) == 2 and "--resume" not in calls[1]
    assert first["record"] == again["record"] != other["record"]
    assert list(first["history"]) == ["t", "h_1"]


@pytest.mark.consistency
def test_decay_of_the_surface_mode_from_its_peak():
    t = np.linspace(0, 60, 601)
    h = np.where(t < 1, 1e-3 * t, 1e-3 * np.exp(-0.4 * (t - 1)))
    d = layer_onset.decay_of_surface({"t": t, "h_1": h})
    assert d["t_peak"] == pytest.approx(1.0) and d["peak"] == pytest.approx(1e-3)
    assert d["rate"] == pytest.approx(-0.4, rel=1e-9) and not d["envelope"]
    assert d["end"] == pytest.approx(h[-1])
    # a damped oscillation, and below the floor a tail the rate must not see
    osc = 1e-3 * np.exp(-0.3 * t) * np.abs(np.cos(1.2 * t)) + 1e-12
    tail = np.where(t > 40, 1e-9 * np.exp(-0.01 * (t - 40)), osc)
    d = layer_onset.decay_of_surface({"t": t, "h_1": tail}, floor=1e-8)
    assert d["envelope"] and d["t_floor"] < 40
    assert d["rate"] == pytest.approx(-0.3, rel=2e-2)


@pytest.mark.contract
def test_cases_hold_the_fine_pair_and_the_box():
    c = layer_onset.cases(45.14, 2.27)
    small, fine = c["below_44.5_small"], c["below_44.5_small_fine"]
    arg = lambda argv, flag: argv[argv.index(flag) + 1]       # noqa: E731
    assert int(arg(fine, "--cells")) == 2 * int(arg(small, "--cells"))
    assert int(arg(fine, "--nx")) == 2 * int(arg(small, "--nx"))
    assert arg(fine, "--amplitude") == arg(small, "--amplitude")
    box = c[layer_onset.BOX]
    assert int(arg(box, "--waves")) == layer_onset.BOX_WAVES
    assert int(arg(box, "--nx")) == layer_onset.BOX_WAVES * int(arg(small, "--nx"))
    assert set(layer_onset.cases(45.14, 2.27, quick=True)) < set(c)


def _run(Qt, h0, h_end, rate=None, fit=None):
    return {"record": {"Qt": Qt, "growth_rate_fit": rate},
            "history": {"t": np.array([0.0, 1.0]), "h_1": np.array([h0, h_end])}, "fit": fit}


@pytest.mark.consistency
def test_the_landau_threshold_separates_decay_from_growth():
    fit = {"sigma": 0.02, "g": 4.0, "sigma_err": 0.0, "g_err": 0.0}
    runs = {"above_46": _run(46.0, 1e-3, 0.2, fit=fit),
            "below_44.5_small": _run(44.5, 0.03, 0.01, rate=-0.0125),
            "below_44.5_large": _run(44.5, 0.11, 0.2),
            "edge_44.5_lo": _run(44.5, 0.045, 0.04), "edge_44.5_hi": _run(44.5, 0.07, 0.1)}
    data = {"runs": runs, "below": ("below_44.5_small", "below_44.5_large")}
    th = layer_onset.landau_threshold(data)
    assert th["h"] == pytest.approx(math.sqrt(0.0125 / 4.0))
    assert [v.holds for v in layer_onset.threshold_verdicts(data)] == [True]
    runs["edge_44.5_lo"] = _run(44.5, 0.045, 0.05)          # grows below the threshold
    assert [v.holds for v in layer_onset.threshold_verdicts(data)] == [False]


@pytest.mark.consistency
def test_the_box_verdicts_name_the_selected_and_the_fastest_harmonic():
    t = np.linspace(0, 10, 101)
    w = layer_onset.BOX_WAVES
    hist = {"t": t, **{f"h_{n}": 1e-4 * np.exp((0.5 if n == w else 0.1) * t) for n in (1, w, 2 * w)}}
    box = {"record": {"L": w * 2 * math.pi / 2.0}, "history": hist}
    data = {"runs": {layer_onset.BOX: box}, "K_c": 2.0,
            "box_rates": {1: -0.1, w: 0.11, w + 1: 0.08}}
    assert [v.holds for v in layer_onset.verdicts(data)] == [True, True]
    data["box_rates"][w + 1] = 0.2            # linear theory would pick another harmonic
    assert [v.holds for v in layer_onset.verdicts(data)] == [True, False]
