"""The moving free surface (forms/surface.py, fem_granular/moving_surface.py, --surface).

Consistency: every moving-surface eigenpair balances the mass of its column; the bordering
vectors equal finite differences of the base-state profiles at the surface; switching the
transferred terms off gives back the fixed-lid eigenvalues (plus Omega = 0); the K -> 0
limit; agreement with the independent Chebyshev solver (benchmarks/chebyshev_reference.py,
surface="free"); exact sensitivities against finite differences; isotropy in (K_x, K_z).
Contract: the flag, its default, the JSON keys, cache keys and the mpirun forwarding.
"""

import math

import numpy as np
import importlib

import pytest

from fem_granular.eigen import MovingSurface, mass_balance
from fem_granular.core import Material, Resolution
from fem_granular.eigen import StabilityProblem

from conftest import MATERIAL_IDS, MATERIALS, POINT_A, POINT_B, POINTS, cli_json

RESOLUTION = Resolution(32, 3)


@pytest.fixture(scope="module")
def moving():
    return StabilityProblem(RESOLUTION, surface="moving")


@pytest.fixture(scope="module")
def flat():
    return StabilityProblem(RESOLUTION)


def _at(problem, point, material=Material()):
    if problem.state is None or (problem.state.Mt, problem.state.Qt) != point \
            or problem.state.material != material:
        problem.base(*point, material)
    return problem.state


# ---- conservation ------------------------------------------------------------------------------
@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
@pytest.mark.parametrize("point", POINTS, ids=lambda p: f"{p[0]:g},{p[1]:g}")
def test_every_moving_eigenpair_balances_its_column_mass(moving, point, material):
    """int v' + v0(1) eta + i K int v0 U / Omega = 0 for every eigenpair with v' != 0, at
    K = 0 with the kinematic row (the mass row would impose it) and at K = 0.7; at K = 0 the
    kinematic version has exactly one more eigenvalue, the neutral mode (Omega ~ 0, mass
    changed), which the default mass row removes and nothing else."""
    _at(moving, point, material)
    checked = 0
    try:
        moving.moving.mass_constraint = False
        for K in (0.0, 0.7):
            modes = moving.solve(K, nev=8, vectors=True)
            for m in modes:
                r = mass_balance(m, K)["residual"]
                if r is None:           # a pure shear mode (v' = 0)
                    continue
                if K == 0.0 and abs(m.omega) < 1e-5:
                    assert r > 1e-2, "the neutral mode changes the column's mass"
                    continue
                assert r < 1e-8, (K, m.omega, r)
                checked += 1
        kinematic = np.array([m.omega for m in moving.solve(0.0, nev=8)])
    finally:
        moving.moving.mass_constraint = True
    constrained = np.array([m.omega for m in moving.solve(0.0, nev=7)])
    neutral = kinematic[np.abs(kinematic) < 1e-5]
    assert neutral.size == 1
    rest = kinematic[np.abs(kinematic) >= 1e-5][:6]
    for w in rest:
        assert np.min(np.abs(constrained - w)) < 1e-8 * max(1.0, abs(w))
    assert np.all(np.abs(constrained) > 1e-5)
    assert checked >= 6


@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
@pytest.mark.parametrize("point", POINTS, ids=lambda p: f"{p[0]:g},{p[1]:g}")
def test_flat_modes_pass_mass_through_the_lid(flat, point, material):
    """Every flat-surface K = 0 eigenpair that changes the column's mass (int v' != 0) does
    so through the fixed lid: Omega int v' = -v0(1) V(1), the mass balance of the column
    with the flux v0 V through Y = 1."""
    _at(flat, point, material)
    checked = 0
    for m in flat.solve(0.0, nev=4, vectors=True):
        b = mass_balance(m, 0.0)
        if b["residual"] is None or abs(b["mass"]) < 1e-6 * b["mass_abs"]:
            continue                       # a shear mode, or one that keeps the mass
        assert abs(m.omega * b["mass"] + b["v0_top"] * b["V_top"]) < 1e-9 * abs(m.omega * b["mass"])
        checked += 1
    assert checked >= 1


@pytest.mark.regression
def test_flat_leading_mode_at_A_passes_mass_through_the_lid(flat):
    """The issue's claim, where the paper's physics has it: at A, K = 0 the flat surface's
    leading mode grows and has v' of one sign (int v' = int |v'|: nothing balances the
    lid's flux, mass_balance's residual is 1)."""
    _at(flat, POINT_A)
    m = flat.solve(0.0, nev=4, vectors=True)[0]
    b = mass_balance(m, 0.0)
    assert m.omega.real > 0
    assert abs(abs(b["mass"]) - b["mass_abs"]) < 1e-9 * b["mass_abs"]
    assert abs(b["residual"] - 1.0) < 1e-9


# ---- the bordered operator -----------------------------------------------------------------------
def _top_values(problem, vec):
    """Values at Y = 1 of the fields of a vector of boundary-form entries (only the top
    node's basis functions are nonzero there, each 1)."""
    from dolfinx import fem

    fn = fem.Function(problem.space)
    fn.x.array[:] = vec
    return {f: complex(v[0]) for f, v in problem.fields_at(fn, [1.0]).items()}


@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
@pytest.mark.parametrize("point", [POINT_A, POINT_B], ids=["A", "B"])
def test_bordering_vectors_equal_finite_differences_of_the_base_state(moving, point, material):
    """c (the transferred terms) at the surface: +d/dY [sigma0_YY - p_top(v0)] in the V row,
    -d Phi0_Y/dY in the T row, against second-order one-sided differences of the base
    profiles (pressure, force balance) and of the integrated energy flux; d^T q = V(1)."""
    from forms import constitutive as law

    state = _at(moving, point, material)
    c, d, m, v0_top = moving.moving.vectors()
    top = _top_values(moving, c)
    p = material
    h = 1e-3
    Y = np.array([1.0, 1.0 - h, 1.0 - 2 * h])
    v, T = state.profiles(Y)
    F = law.pressure(v, T, p) - law.top_pressure(v, p)
    dF = (3 * F[0] - 4 * F[1] + F[2]) / (2 * h)
    # upward flux (units of Q_t) = -C Phi_Y
    up = state.upward_flux(Y)
    dPhi = -(3 * up[0] - 4 * up[1] + up[2]) / (2 * h) / state.C
    assert abs(top["V"] - dF) < 1e-4 * abs(dF)
    assert abs(top["T"] + dPhi) < 1e-4 * abs(dPhi)
    assert abs(top["U"]) == 0 and abs(top["nu"]) == 0
    assert abs(v0_top - state.profiles(np.array([1.0]))[0][0]) < 1e-12
    # d^T q = V(1) for an arbitrary q
    rng = np.random.default_rng(1)
    q = rng.standard_normal(d.size) + 1j * rng.standard_normal(d.size)
    q[moving.moving.bc_dofs] = 0.0
    assert abs(d @ q - _top_values(moving, q)["V"]) < 1e-12 * np.abs(q).max()


@pytest.mark.consistency
def test_bordered_matrices_hold_A_and_B_unchanged(moving):
    from fem_granular.eigen.solver import to_dense

    _at(moving, POINT_B)
    moving.K.value = 1.1
    moving.eig.assemble()
    A, B = to_dense(moving.eig.A), to_dense(moving.eig.B)
    A_ext, B_ext = (to_dense(M) for M in moving.moving.extend(moving.eig.A, moving.eig.B))
    n = A.shape[0]
    c, d, _, _ = moving.moving.vectors()
    assert np.array_equal(A_ext[:n, :n], A) and np.array_equal(B_ext[:n, :n], B)
    assert np.allclose(A_ext[:n, n], c, rtol=0, atol=0) and np.allclose(A_ext[n, :n], d, 0, 0)
    assert A_ext[n, n] == 0 and B_ext[n, n] == 1
    assert not B_ext[n, :n].any() and not B_ext[:n, n].any()


@pytest.mark.consistency
@pytest.mark.parametrize("K", [0.0, 0.7])
def test_fixed_lid_recovered_without_the_transferred_terms(flat, K):
    """c = 0: A_ext = [[A, 0], [d^T, 0]], whose eigenvalues are the fixed lid's and 0."""
    problem = StabilityProblem(RESOLUTION, surface="moving")
    problem.moving = MovingSurface(problem, transfer=False, mass_constraint=False)
    problem.eig.border = problem.moving.extend
    _at(problem, POINT_A)
    _at(flat, POINT_A)
    ext = np.array([m.omega for m in problem.solve(K, nev=7)])
    lid = np.array([m.omega for m in flat.solve(K, nev=6)])
    assert np.sum(np.abs(ext) < 1e-10) == 1
    for w in lid:
        assert np.min(np.abs(ext - w)) < 1e-10 * max(1.0, abs(w))


@pytest.mark.consistency
def test_small_K_limit(moving):
    """As K -> 0 the spectrum tends to the K = 0 (mass-conserving) spectrum plus the neutral
    branch, Omega ~ -a K^2 (a > 0 at A): the long-wave limit of the holdup mode."""
    _at(moving, POINT_A)
    at_rest = np.array([m.omega for m in moving.solve(0.0, nev=6)])
    w1 = np.array([m.omega for m in moving.solve(1e-3, nev=7)])
    w2 = np.array([m.omega for m in moving.solve(2e-3, nev=7)])
    n1, n2 = w1[np.argmin(np.abs(w1))], w2[np.argmin(np.abs(w2))]
    assert abs(n1) < 1e-5 and n1.real < 0
    assert abs(n2 / n1 - 4.0) < 1e-2
    others = w1[np.abs(w1) > 1e-5]
    for w in at_rest:
        assert np.min(np.abs(others - w)) < 1e-4


@pytest.mark.consistency
@pytest.mark.parametrize("point, Ks", [(POINT_A, (0.0, 0.5)), (POINT_B, (1.0, 2.2))],
                         ids=["A", "B"])
@pytest.mark.slow
def test_agrees_with_the_chebyshev_free_surface(point, Ks):
    """An independent discretisation (Chebyshev collocation in Y, strong form, dense QZ) of
    the same moving-surface problem: the three leading eigenvalues (the Chebyshev solver
    keeps the kinematic row at K = 0, so its neutral 0 is left out there)."""
    from fem_granular.eigen import Spectrum

    ch = importlib.import_module("benchmarks.chebyshev_reference")
    spectrum = Spectrum(Resolution(48, 3), surface="moving")
    spectrum.set_point(*point)
    ref = ch.Solver(*point, guess=ch.bvp.seed_from(spectrum.state))
    for K in Ks:
        fem_vals = [e for e in spectrum.eigenvalues(K, nev=6) if e.converged]
        cheb = ref.eigenvalues(48, K, surface="free")
        if K == 0.0:
            cheb = cheb[np.abs(cheb) > 1e-8]
        for e in fem_vals[:3]:
            assert np.min(np.abs(cheb - e.omega)) < 1e-6 * max(1.0, abs(e.omega)), (K, e.omega)


@pytest.mark.consistency
def test_sensitivity_against_finite_differences():
    """dOmega/dp on the bordered matrices (dc/dp by ufl) at B, K = 2.2, the leading
    (travelling) moving-surface mode: real part and |imaginary part| against central
    differences with one Richardson step."""
    from fem_granular.eigen import sensitivity
    from fem_granular.eigen import Spectrum

    spectrum = Spectrum(RESOLUTION, surface="moving")
    spectrum.set_point(*POINT_B)
    K = 2.2
    d = sensitivity(spectrum, K, params=("K", "Mt"))
    lead = spectrum.leading(K).omega

    def omega(Mt, KK):
        spectrum.set_point(Mt, POINT_B[1])
        w = np.array([e.omega for e in spectrum.eigenvalues(KK)])
        return w[np.argmin(np.abs(w - lead))]

    def central(f, h):
        return (f(h) - f(-h)) / (2 * h)

    for name, f in (("K", lambda h: omega(POINT_B[0], K + h)),
                    ("Mt", lambda h: omega(POINT_B[0] + h, K))):
        fd1, fd2 = central(f, 2e-3), central(f, 1e-3)
        fd = fd2 + (fd2 - fd1) / 3
        assert abs(d[name].real - fd.real) < 1e-5 * abs(fd), name
        assert abs(abs(d[name].imag) - abs(fd.imag)) < 1e-5 * abs(fd), name


@pytest.mark.consistency
def test_isotropic_in_K_x_and_K_z():
    from fem_granular.eigen import Spectrum

    three = Spectrum(RESOLUTION, three_d=True, surface="moving")
    three.set_point(*POINT_B)
    for Kx, Kz in ((1.3, 0.9), (0.0, 2.2)):
        w3 = three.leading(Kx, Kz).omega
        w1 = three.leading(math.hypot(Kx, Kz), 0.0).omega
        assert abs(w3.real - w1.real) < 1e-9 and abs(abs(w3.imag) - abs(w1.imag)) < 1e-9


# ---- contract ----------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.contract
def test_eig_json_keys_flat_and_moving():
    args = ["eig", "--Mt", 3.0, "--Qt", 19.83, "--cells", 16, "--json"]
    flat = cli_json(*args, "--K", 0.0)
    assert flat["solver"]["surface"] == "flat"
    assert set(flat["leading"]) >= {"re", "im", "error_estimate", "mass_flux_defect"}
    assert "eta" not in flat["leading"]
    assert set(flat["eigenvalues"][0]) == {"re", "im", "error_estimate", "drift", "converged",
                                           "residual", "cells", "true_residual"}
    assert flat["leading"]["verdict"] in ("stable", "neutral", "unstable")
    moving = cli_json(*args, "--K", 0.5, "--surface", "moving")
    assert moving["solver"]["surface"] == "moving"
    lead = moving["leading"]
    assert set(lead["eta"]) == {"re", "im"} and isinstance(lead["mass_residual"], float)
    assert "mass_flux_defect" not in lead
    assert flat["leading"]["mass_flux_defect"] > 0.5 and lead["mass_residual"] < 1e-8


@pytest.mark.contract
def test_surface_flag_on_every_command_and_bad_value(capsys):
    from fem_granular.cli.main import build_parser, main

    parser = build_parser()
    commands = {"eig": ["--Mt", "3", "--Qt", "20", "--K", "0"],
                "dispersion": ["--Mt", "3", "--Qt", "20"],
                "pattern": ["--Mt", "3", "--Qt", "20", "--K", "1", "--out", "x.png"],
                "surface": ["--Mt", "3", "--Qt", "20", "--pattern", "stripes", "--out", "x.png"],
                "neutral": ["--Mt", "3"], "diagram": ["--out", "d"]}
    for command, rest in commands.items():
        assert parser.parse_args([command, *rest]).surface == "flat"
        assert parser.parse_args([command, *rest, "--surface", "moving"]).surface == "moving"
    assert main(["eig", "--Mt", "3", "--Qt", "20", "--K", "0", "--surface", "wobbly"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")


@pytest.mark.contract
def test_cache_keys_and_mpirun_forwarding(monkeypatch, tmp_path):
    from fem_granular.diagram import distribute
    from fem_granular.diagram import cache_inputs
    from fem_granular.diagram.cache import surface_key
    from fem_granular.chiefs import KSearch

    res, mat, search = Resolution(16, 4), Material(), KSearch()
    flat = cache_inputs("point", mat, res, search, Mt=3.0, Qt=20.0, **surface_key("flat"))
    assert flat == cache_inputs("point", mat, res, search, Mt=3.0, Qt=20.0)
    moving = cache_inputs("point", mat, res, search, Mt=3.0, Qt=20.0, **surface_key("moving"))
    assert moving["surface"] == "moving" and moving != flat
    seen = {}

    class Done:
        returncode = 1

    def run(argv, **kw):
        seen["argv"] = argv
        return Done()

    monkeypatch.setattr("shutil.which", lambda name: "/usr/bin/mpirun")
    monkeypatch.setattr("subprocess.run", run)
    assert distribute.sweep_mpirun([3.0], [20.0], workdir=tmp_path, surface="moving") is None
    i = seen["argv"].index("--surface")
    assert seen["argv"][i + 1] == "moving"
    distribute.sweep_mpirun([3.0], [20.0], workdir=tmp_path)
    assert "--surface" not in seen["argv"]


@pytest.mark.contract
def test_unknown_surface_is_an_input_error():
    from fem_granular.core import InputError

    with pytest.raises(InputError):
        StabilityProblem(RESOLUTION, surface="free")


@pytest.mark.contract
def test_dispersion_and_neutral_run_with_the_moving_surface():
    d = cli_json("dispersion", "--Mt", 4.75, "--Qt", 51.31, "--K", "0,1,2,3", "--cells", 16,
                 "--surface", "moving", "--json")
    assert len(d["leading"]) == 4 and all(math.isfinite(e["re"]) for e in d["leading"])

@pytest.mark.slow
@pytest.mark.contract
def test_diagram_json_records_the_surface(tmp_path):
    """diagram.json says which top it was computed with ("surface"), and reads back. (16
    cells: on 8 the chiefs at (3, 30) miss the diagram's accuracy, and the command exits 1.)"""
    import json

    from fem_granular.cli.main import main
    from fem_granular.diagram import Diagram

    for surface in ("flat", "moving"):
        out = tmp_path / surface
        assert main(["diagram", "--Mt", "3.0", "--Qt", "20,30", "--cells", "16", "--no-cache",
                     "--no-curves", "--no-roots", "--no-progress", "--files", "json",
                     "--surface", surface, "--out", str(out)]) == 0
        d = json.loads((out / "diagram.json").read_text())
        assert d["surface"] == surface
        assert Diagram.from_dict(d).surface == surface
