"""Richman & Martin's top condition (zero normal stress, `--top zero-stress`) as a model
variant: the empty surface it makes (v(1) = 0, an atmosphere without a top), its residual,
balances, height map and self-convergence in the height y; the CLI contract (the flag, the
JSON's "height" record, the refusal of the stability commands). The figure-7 numbers are
tests/studies/test_richman_martin.py's."""

import math

import numpy as np
import pytest

from fem_granular.base import BaseStateSolver
from fem_granular.cli.main import main
from fem_granular.core import InputError
from fem_granular.core import EMPTYING_TOP_GRADING, Material, Resolution
from fem_granular.base.state import MASS_ABOVE_H
from fem_granular.base import error_estimate, estimate_warnings

from conftest import MATERIAL_IDS, MATERIALS, cli_json

FIG07_POINTS = [(5.0, 27.7), (3.0, 19.8)]
ZS_POINTS = FIG07_POINTS + [(2.5, 60.0)]
ZS = "zero-stress"


def zs_state(Mt, Qt, material=Material(), cells=48, degree=3, grading=5.0):
    return BaseStateSolver(Resolution(cells, degree, grading), material, top=ZS).solve(Mt, Qt)


# ---- consistency ------------------------------------------------------------------------------
@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
@pytest.mark.parametrize("Mt,Qt", ZS_POINTS)
def test_zero_stress_residual_vanishes_and_surface_is_empty(Mt, Qt, material):
    """At the converged state: the assembled residual is at round-off, v(1) = 0, the
    hydrostatic balance P = f1(v) T* = M_t (1 - s) holds at interior points (the integrated
    statement the form projects), and the energy balance closes."""
    from dolfinx import fem
    from dolfinx.fem.petsc import assemble_vector

    from forms import constitutive as law
    from fem_granular.base import residual_form

    solver = BaseStateSolver(Resolution(48, 3, 5.0), material, top=ZS)
    state = solver.solve(Mt, Qt)
    c = solver.const
    F = residual_form(state.function, c["Mt"], c["Qt"], solver.params, solver.imesh, 3, ZS)
    vec = assemble_vector(fem.form(F))
    vec.assemble()
    assert vec.norm() < 1e-9     # round-off of terms of size Q_t (Newton stops on the increment)
    assert state.v_of_s(np.array([1.0]))[0] == 0.0
    # pointwise, the projected balance holds to the discretisation error, which falls
    # faster than h^3 under refinement
    s = np.linspace(0.0, 1.0, 401)[1:-1]

    def hydrostatic(st):
        P = law.pressure(st.v_of_s(s), st.T_of_s(s), material.bundle(float))
        return np.max(np.abs(P / (Mt * (1 - s)) - 1))

    assert hydrostatic(state) < 1e-4
    assert hydrostatic(zs_state(Mt, Qt, material, cells=96)) < hydrostatic(state) / 8
    assert abs(state.energy_balance()["relative_imbalance"]) < 1e-12
    state.validate()


@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
def test_height_map_against_adaptive_quadrature(material):
    """H/d_p (the height with 1e-4 of the mass above it) by the sigma-substituted Gauss
    quadrature of fem_granular.base.profile.AtmosphereMap against scipy's adaptive quad of
    M_t / v(s), and the inverse map y -> sigma = -ln(1 - s) round trip far above H, where
    the tail is exponential."""
    from scipy.integrate import quad

    state = zs_state(5.0, 27.7, material)
    ev, Mt = state.evaluator, state.Mt
    s_top = 1 - MASS_ABOVE_H
    nodes = [x for x in ev.nodes if 0 < x < s_top]
    h, _ = quad(lambda s: Mt / state.v_of_s(np.array([s]))[0], 0.0, s_top, points=nodes,
                limit=1000, epsabs=0, epsrel=1e-13)
    assert state.H_over_dp == pytest.approx(h, rel=1e-11)
    ell = state.height_record()["scale_height_over_dp"]
    y = np.linspace(0, state.H_over_dp + 100 * ell, 60)
    sigma = state.map.sigma_of_y(y)
    assert np.allclose(state.map.y_of_sigma(sigma), y, rtol=1e-13, atol=1e-13)
    # high in the atmosphere (1 - s = exp(-sigma) far below the doubles' spacing near 1)
    # v keeps falling like exp(-y / T*(1))
    v, T = state.profiles_y(state.H_over_dp + ell * np.array([80.0, 81.0]))
    assert 0 < v[1] < 1e-30 and v[1] == pytest.approx(v[0] / math.e, rel=1e-10)
    assert T[1] == pytest.approx(ell, rel=1e-12)
    assert state.mass_residual() < 1e-12


@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
def test_isothermal_exponential_tail(material):
    """Above H the layer is an isothermal atmosphere: d ln v / dy -> -1 / T*(1), the scale
    height the record reports."""
    state = zs_state(3.0, 19.8, material)
    ell = state.height_record()["scale_height_over_dp"]
    y = state.H_over_dp + ell * np.array([10.0, 10.5])
    v, T = state.profiles_y(y)
    slope = (math.log(v[1]) - math.log(v[0])) / (y[1] - y[0])
    assert slope * ell == pytest.approx(-1.0, abs=1e-3)
    assert T[1] == pytest.approx(ell, rel=1e-4)


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
@pytest.mark.parametrize("Mt,Qt", FIG07_POINTS)
def test_profiles_in_y_self_converge(Mt, Qt, material):
    """Profiles at the same heights y converge under refinement: with grading 5 at the
    rate p + 1 = 4 of the force balance (observed > 3 from 48 to 96 cells against 384), H
    at 2p = 6 (observed > 5); and the record's estimate (the drift against half the cells, no
    rate assumed) bounds the true error wherever the error at least halves from the coarse
    to the fine mesh and the record does not warn (the estimate's premise, error_estimate;
    the paper's physics meets it at grading 5 at every point here). Where the premise fails
    the estimate promises nothing: after the closure swap of tests/forms/test_extension_loop.py
    the H error at (5.0, 27.7), grading 3, is 5.3e-7 against a drift of 2.5e-7 (the coarse
    mesh's error is the smaller one), with no warning (docs/reliability.md)."""
    ref = zs_state(Mt, Qt, material, cells=384)
    y = np.linspace(0, ref.H_over_dp, 301)
    vr, Tr = ref.profiles_y(y)

    def errors(state):
        v, T = state.profiles_y(y)
        return (float(np.max(np.abs(v - vr) / vr)), float(np.max(np.abs(T - Tr) / Tr)),
                abs(state.H_over_dp - ref.H_over_dp) / ref.H_over_dp)

    e = {n: errors(zs_state(Mt, Qt, material, cells=n)) for n in (24, 48, 96)}
    for k in (0, 1):
        assert math.log2(e[48][k] / e[96][k]) > 3.0
    assert math.log2(e[48][2] / e[96][2]) > 5.0
    for grading in (5.0, 3.0):
        fine = zs_state(Mt, Qt, material, cells=48, grading=grading)
        coarse = zs_state(Mt, Qt, material, cells=24, grading=grading)
        est = error_estimate(fine, coarse)
        true = dict(zip(("v_rel", "T_rel", "H_rel"), errors(fine)))
        halves = dict(zip(("v_rel", "T_rel", "H_rel"),
                          (c >= 2 * f for c, f in zip(errors(coarse), true.values()))))
        warned = bool(estimate_warnings(fine, est))
        for k in ("v_rel", "T_rel", "H_rel"):
            if halves[k] and not warned:
                assert est[k] >= true[k], (k, grading)


@pytest.mark.consistency
def test_force_balance_is_unchanged_by_the_default():
    """top= defaults to the paper's force balance: the same state, whatever is passed."""
    a = BaseStateSolver().solve(3.0, 19.83)
    b = BaseStateSolver(top="force-balance").solve(3.0, 19.83)
    assert a.top == b.top == "force-balance"
    assert np.array_equal(a.function.x.array, b.function.x.array)
    assert a.map.__class__.__name__ == "MassCoordinateMap"


# ---- contract ----------------------------------------------------------------------------------
# regression, not contract: it needs a crossing / a resolved top layer where this physics has
# them (a physics edit may move them; the keys alone are checked elsewhere)
@pytest.mark.regression
def test_base_zero_stress_json():
    rec = cli_json("base", "--Mt", 5.0, "--Qt", 27.7, "--top", ZS, "--at", "0,0.5,1", "--json")
    assert rec["top"] == ZS and rec["top_pressure"] == 0.0
    h = rec["height"]
    assert h["infinite"] is True and h["mass_fraction_above_H"] == MASS_ABOVE_H
    assert h["H_over_dp"] == rec["H_over_dp"] and h["scale_height_over_dp"] > 0
    assert "mass_fraction_above_H" in h["definition"]
    assert rec["Y"] == [0, 0.5, 1] and all(0 < v < 0.65 for v in rec["v"])
    assert rec["error_estimate"]["coarse_cells"] == 24
    assert "not divided" in rec["error_estimate"]["method"]
    # grading 3 (the force balance's default) leaves the thin top layer under-resolved
    # here: said; the emptying top's default, 5, resolves it
    assert rec["solver"]["grading"] == EMPTYING_TOP_GRADING == 5.0
    assert rec["warnings"] == [] and rec["error_estimate"]["v_rel"] < 1e-3
    coarse = cli_json("base", "--Mt", 5.0, "--Qt", 27.7, "--top", ZS, "--grading", 3, "--json")
    assert coarse["solver"]["grading"] == 3.0
    assert len(coarse["warnings"]) == 1 and "--grading" in coarse["warnings"][0]
    default = cli_json("base", "--Mt", 5.0, "--Qt", 27.7, "--json")
    assert default["top"] == "force-balance" and "height" not in default
    assert default["solver"]["grading"] == 3.0


STABILITY_ARGS = {
    "eig": ["--Mt", "3", "--Qt", "20", "--K", "1"],
    "dispersion": ["--Mt", "3", "--Qt", "20"],
    "neutral": ["--Mt", "3"],
    "diagram": ["--Mt", "3", "--Qt", "20", "--out", "{tmp}/d"],
    "pattern": ["--Mt", "3", "--Qt", "20", "--K", "1", "--field", "v", "--out", "{tmp}/p.png"],
    "surface": ["--Mt", "3", "--Qt", "20", "--pattern", "stripes", "--out", "{tmp}/s.png"],
}


@pytest.mark.contract
@pytest.mark.parametrize("command", sorted(STABILITY_ARGS))
def test_stability_commands_refuse_zero_stress(command, tmp_path, capsys):
    argv = [a.format(tmp=tmp_path) for a in STABILITY_ARGS[command]]
    assert main([command, *argv, "--top", ZS]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith("error: --top zero-stress has no linear stability problem")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.contract
def test_unknown_top_is_an_input_error(capsys):
    assert main(["base", "--Mt", "3", "--Qt", "20", "--top", "lid"]) == 2
    _, err = capsys.readouterr()
    assert err.startswith("error:") and err.count("\n") == 1 and "--top" in err
    with pytest.raises(InputError):
        BaseStateSolver(Resolution(8, 2), top="lid")


@pytest.mark.contract
def test_library_refuses_and_forwards_the_top(monkeypatch, tmp_path):
    """Spectrum and the sweep refuse an emptying top; sweep_mpirun forwards --top to its
    children; Session keys base states and solvers by the top."""
    import shutil
    import subprocess

    from fem_granular.diagram import distribute
    from fem_granular.studies import Session
    from fem_granular.eigen import Spectrum

    with pytest.raises(InputError, match="no linear stability problem"):
        Spectrum(Resolution(8, 3), top=ZS)
    with pytest.raises(InputError, match="no linear stability problem"):
        distribute.sweep([3.0], [20.0], top=ZS, progress=False)
    seen = {}

    def fake_run(argv, **kw):
        seen["argv"] = argv
        return subprocess.CompletedProcess(argv, 2, "", "")

    monkeypatch.setattr(shutil, "which", lambda name: "/usr/bin/" + name)
    monkeypatch.setattr(subprocess, "run", fake_run)
    assert distribute.sweep_mpirun([3.0], [20.0], workdir=tmp_path, top=ZS) is None
    assert seen["argv"][-2:] == ["--top", ZS]
    distribute.sweep_mpirun([3.0], [20.0], workdir=tmp_path)
    assert "--top" not in seen["argv"]
    session = Session()
    a = session.base(3.0, 19.8, cells=8)
    b = session.base(3.0, 19.8, cells=8, top=ZS)
    assert a.top == "force-balance" and b.top == ZS
    assert session.base(3.0, 19.8, cells=8, top=ZS) is b
    assert session.stats["base_solves"] == 2
