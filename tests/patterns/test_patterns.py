"""Patterns (paper sections 5-6): the 2D (X, Y) mesh fields, images, the periodic 2D check of
the Fourier reduction, isotropy of 3D perturbations, surface patterns, CLI contracts."""

import json
import math

import numpy as np
import pytest

from fem_granular.core import compat
from fem_granular import patterns
from fem_granular.studies import periodic_check
from fem_granular.cli.main import main
from fem_granular.core import InputError
from fem_granular.studies import Session
from fem_granular.core import Resolution
from fem_granular.eigen import Spectrum

from conftest import MATERIAL_IDS, MATERIALS, POINT_A, POINT_B, POINTS

SMALL = 16  # cells of the 1D eigenproblem in these tests
# The images need pyvista/VTK, which may lack a binary wheel for a new Python: then only
# they are skipped, with the reason, and the fields, XDMF and eigenvalue checks still run.
needs_renderer = pytest.mark.skipif(not patterns.have_renderer(),
                                    reason=patterns.renderer_missing_reason("not installed"))


@pytest.fixture(scope="module")
def session():
    return Session()


def mode_at(session, point, K):
    return patterns.leading_with_vector(session, *point, K, cells=SMALL)


def _image(path):
    import matplotlib.image as mpimg

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return mpimg.imread(str(path))[..., :3]


# ---- vertical patterns on the 2D mesh ------------------------------------------------------
@pytest.mark.slow
@pytest.mark.consistency
def test_pattern_function_is_the_mode_on_the_mesh(session):
    """The dolfinx Function holds Re{phi_e(Y) exp(i K X)} at its dof coordinates, over
    [0, 2 lambda_x] x [0, 1]."""
    K = 2.2
    e = mode_at(session, POINT_B, K)
    pat = patterns.vertical_pattern(e.mode, K, "T", nx=24, ny=20)
    xy = pat.function.function_space.tabulate_dof_coordinates()
    assert pat.width == pytest.approx(4 * math.pi / K)
    assert xy[:, 0].max() == pytest.approx(pat.width) and xy[:, 1].max() == pytest.approx(1.0)
    exact = np.real(e.mode.fields(xy[:, 1])["T"] * np.exp(1j * K * xy[:, 0]))
    assert np.max(np.abs(pat.function.x.array - exact)) <= 1e-12 * np.max(np.abs(exact))


@pytest.mark.regression
@pytest.mark.paper
def test_point_A_regimes_I_and_II(session):
    """Paper, section 5: at point A, K_x = 0.1 lies in regime I (standing), 0.55 in regime
    II (travelling)."""
    assert mode_at(session, POINT_A, 0.1).im == 0.0 and mode_at(session, POINT_A, 0.55).im != 0.0


@pytest.mark.consistency
def test_standing_wave_symmetric_travelling_not(session):
    """Standing waves (real Omega) are symmetric about x / 2 lambda_x = 0.5, travelling
    ones are not."""
    standing = mode_at(session, POINT_A, 0.1)
    travelling = mode_at(session, POINT_A, 0.55)
    ps = patterns.vertical_pattern(standing.mode, 0.1, "v", nx=40, ny=30)
    pt = patterns.vertical_pattern(travelling.mode, 0.55, "v", nx=40, ny=30)
    assert ps.kind == ("standing" if standing.im == 0.0 else "travelling")
    assert pt.kind == ("standing" if travelling.im == 0.0 else "travelling")
    assert ps.kind == "standing" and pt.kind == "travelling"
    assert ps.asymmetry() < 1e-10
    assert pt.asymmetry() > 0.1


@pytest.mark.consistency
def test_layer_mode_has_no_x_dependence(session):
    e = mode_at(session, POINT_A, 0.0)
    pat = patterns.vertical_pattern(e.mode, 0.0, "v", nx=10, ny=12)
    assert pat.width == patterns.LAYER_MODE_WIDTH
    _, _, f = pat.grid()
    assert np.max(np.abs(f - f[:, :1])) <= 1e-14 * np.max(np.abs(f))


@pytest.mark.slow
@pytest.mark.contract
@needs_renderer
def test_images_are_written_and_not_blank(session, tmp_path):
    e = mode_at(session, POINT_B, 2.2)
    pats = [patterns.vertical_pattern(e.mode, 2.2, f, nx=40, ny=30) for f in ("v", "V")]
    png = patterns.render_vertical(pats, tmp_path / "panels.png", titles=["a", "b"], ncols=2)
    surf = patterns.surface_pattern(e.mode, 2.2, "hexagons")
    png2 = patterns.render_surface(surf, tmp_path / "hex.png", pixels=200)
    for path in (png, png2):
        img = _image(path)
        assert img.shape[0] > 200 and img.shape[1] > 200
        assert float(np.var(img)) > 1e-3           # not blank
        grey = img.mean(axis=2)
        assert grey.min() < 0.2 and grey.max() > 0.9  # dark dense zones, bright dilute ones
    assert not list(tmp_path.glob(".*"))            # no temporary files left behind


@pytest.mark.contract
def test_xdmf_pair_written_atomically(session, tmp_path):
    e = mode_at(session, POINT_B, 2.2)
    pat = patterns.vertical_pattern(e.mode, 2.2, "v", nx=8, ny=6)
    path = pat.write_xdmf(tmp_path / "sub" / "v.xdmf")
    text = path.read_text()
    assert "v.h5:/Function/v_pattern" in text and "Quadrilateral" in text
    assert (tmp_path / "sub" / "v.h5").stat().st_size > 1000
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["v.h5", "v.xdmf"]
    with pytest.raises(InputError):
        pat.write_xdmf(tmp_path / "v.vtu")


@pytest.mark.contract
@pytest.mark.skipif(not compat.has_adios2(), reason="this dolfinx has no ADIOS2 (VTXWriter)")
def test_vtx_directory_written_whole(session, tmp_path):
    e = mode_at(session, POINT_B, 2.2)
    pat = patterns.vertical_pattern(e.mode, 2.2, "v", nx=8, ny=6)
    path = patterns.write_vtx(pat, tmp_path / "v.bp")
    assert path.is_dir() and any(path.iterdir())
    assert [p.name for p in tmp_path.iterdir()] == ["v.bp"]     # no scratch left


@pytest.mark.contract
@pytest.mark.skipif(compat.has_adios2(), reason="this dolfinx has ADIOS2")
def test_vtx_without_adios2_is_one_input_error(capsys, tmp_path):
    code, out, err = run(capsys, "pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2",
                         "--out", str(tmp_path / "v.png"), "--vtx", str(tmp_path / "v.bp"))
    assert code == 2 and err.startswith("error: ") and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


# ---- the Fourier reduction --------------------------------------------------------------
_PERIODIC = {}


def _periodic(material):
    key = material.to_json()
    if key not in _PERIODIC:
        _PERIODIC[key] = periodic_check.check(*POINT_B, K=2.2, cells=SMALL, nx=6, material=material)
    return _PERIODIC[key]


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("material", MATERIALS, ids=MATERIAL_IDS)
def test_periodic_2d_eigenvalue_equals_1d(material):
    """On a 2D (X, s) mesh periodic over one wavelength (dolfinx_mpc, real PETSc in a
    subprocess), the eigenvalue nearest the 1D one at K_x is it, twice (cos and sin), to the
    X-discretisation error, which falls at a high rate; the 2D leading eigenvalue is the
    largest 1D one over K = n K_x (measured 1.2e-6 at table 1, 4e-13 where n = 0 leads)."""
    chk = _periodic(material)
    assert chk.agrees
    assert chk.multiplicity == [2, 2]
    d = chk.difference
    assert d[1] < d[0] / 16                     # X order > 4 (Q3 in X)
    assert d[1] < 1e-5 * max(1.0, abs(chk.omega_1d)) + chk.error_1d
    assert chk.leading_difference[-1] < 1e-5
    assert chk.H_2d == pytest.approx(chk.H_1d, rel=1e-12)  # same base state in both builds


@pytest.mark.regression
def test_periodic_2d_leading_eigenvalue_is_the_first_harmonic_at_B():
    """At B (table 1) the stationary mode at K_x, not the layer mode, leads in 2D."""
    assert _periodic(MATERIALS[0]).best_n == 1


# ---- 3D perturbations ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def spectra():
    return Spectrum(Resolution(SMALL)), Spectrum(Resolution(SMALL), three_d=True)


@pytest.fixture(params=[(pt, m) for m in MATERIALS for pt in POINTS],
                ids=[f"{pt[0]:g},{pt[1]:g}-{i}" for i in MATERIAL_IDS for pt in POINTS])
def spectra_at(request, spectra):
    """The in-plane and 3D spectra at each consistency point and material."""
    (Mt, Qt), material = request.param
    for s in spectra:
        s.set_point(Mt, Qt, material)
    return spectra


def _canonical(vals, n=4):
    """The first n eigenvalues as (re, |im|), sorted: conjugate partners compare equal."""
    w = sorted((round(e.re, 7), round(abs(e.im), 7)) for e in vals[:n])
    return np.array(w)


# Measured over POINTS x MATERIALS: leading eigenvalue under rotation <= 8.6e-12 (asserted
# 1e-10, was 1e-9); the first four, rounded to 7 digits, identical (asserted one rounding unit,
# 2e-7, was 1e-6); in-plane within 3D <= 1.8e-12 (asserted 2e-11, was 1e-8).
@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("K", [0.4, 0.9, 2.0])
def test_three_d_eigenvalues_depend_on_modulus_of_K_only(spectra_at, K):
    _, s3 = spectra_at
    ref = s3.eigenvalues(K, 0.0)
    for deg in (20.0, 45.0, 70.0, 90.0):
        t = math.radians(deg)
        vals = s3.eigenvalues(K * math.cos(t), K * math.sin(t))
        assert abs(vals[0].re - ref[0].re) < 1e-10
        assert abs(abs(vals[0].im) - abs(ref[0].im)) < 1e-10
        assert np.max(np.abs(_canonical(vals) - _canonical(ref))) < 2e-7


@pytest.mark.consistency
def test_in_plane_spectrum_is_part_of_the_three_d_one(spectra_at):
    """At K_z = 0 the five-field problem is the in-plane one plus decoupled W modes."""
    s2, s3 = spectra_at
    three = np.array([e.omega for e in s3.eigenvalues(0.9, 0.0, nev=10)])
    for e in s2.eigenvalues(0.9, nev=3):
        assert np.min(np.abs(three - e.omega)) < 2e-11


# ---- surface patterns ---------------------------------------------------------------------
@pytest.mark.consistency
def test_surface_patterns_symmetries(session):
    e = mode_at(session, POINT_B, 2.2)
    hexa = patterns.surface_pattern(e.mode, 2.2, "hexagons")
    assert abs(hexa.amplitude.imag) < 1e-10 * abs(hexa.amplitude)  # standing mode: real v_e(1)
    assert patterns.rotation_asymmetry(hexa, 60.0) < 1e-10         # six-fold
    assert patterns.rotation_asymmetry(hexa, 30.0) > 0.5           # not twelve-fold
    squares = patterns.surface_pattern(e.mode, 2.2, "squares")
    assert patterns.rotation_asymmetry(squares, 90.0) < 1e-10
    assert patterns.rotation_asymmetry(squares, 60.0) > 0.5
    stripes = patterns.surface_pattern(e.mode, 2.2, "stripes")
    X = np.linspace(-3, 3, 50)
    assert np.allclose(stripes.values(X, 0.0 * X), stripes.values(X, 0.7 + 0.0 * X), atol=1e-14)
    # the centre of the hexagon pattern carries all three modes in phase
    assert hexa.values(np.array(0.0), np.array(0.0)) == pytest.approx(3 * hexa.amplitude.real)
    # nothing outside the round container
    R = hexa.radius
    assert np.isnan(hexa.values(np.array(1.01 * R), np.array(0.0)))
    assert np.isfinite(hexa.values(np.array(0.99 * R), np.array(0.0)))


@pytest.mark.contract
def test_unknown_pattern_and_field_are_input_errors(session):
    e = mode_at(session, POINT_B, 2.2)
    with pytest.raises(InputError):
        patterns.surface_pattern(e.mode, 2.2, "circles")
    with pytest.raises(InputError):
        patterns.vertical_pattern(e.mode, 2.2, "rho")
    with pytest.raises(InputError):
        patterns.vertical_pattern(e.mode, -1.0, "v")


# ---- CLI contracts -------------------------------------------------------------------------
def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _cli_once(tmp_path_factory, *argv):
    """One CLI run shared by its contract and its regression test: (status, record, dir)."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp(argv[0])
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main([a.replace("OUT", str(out)) for a in argv])
    return code, json.loads(buf.getvalue()), out


@pytest.fixture(scope="module")
def cli_pattern_run(tmp_path_factory):
    return _cli_once(tmp_path_factory, "pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2",
                     "--field", "v", "--out", "OUT/v.png", "--xdmf", "OUT/v.xdmf",
                     "--cells", str(SMALL), "--nx", "40", "--ny", "30", "--json")


@pytest.mark.slow
@pytest.mark.contract
@needs_renderer
def test_cli_pattern(cli_pattern_run):
    code, rec, out = cli_pattern_run
    png, xdmf = out / "v.png", out / "v.xdmf"
    assert code == 0
    assert rec["kind"] in ("standing", "travelling") and rec["asymmetry"] >= 0
    assert rec["eigenvalue"]["converged"] and isinstance(rec["cores"], list)
    assert png.stat().st_size > 10000 and xdmf.exists() and xdmf.with_suffix(".h5").exists()


@pytest.mark.slow
@pytest.mark.contract
@needs_renderer
def test_cli_pattern_moving_surface_draws_and_reports_eta(tmp_path_factory, cli_pattern_run):
    """With --surface moving the record has the mode's surface displacement "eta" (that
    of `eig --json`'s leading eigenpair) and the image draws it; the flat surface has none."""
    code, rec, out = _cli_once(tmp_path_factory, "pattern", "--Mt", "4.75", "--Qt", "51.31",
                               "--K", "2.2", "--surface", "moving", "--out", "OUT/m.png",
                               "--cells", str(SMALL), "--nx", "40", "--ny", "30", "--json")
    assert code == 0 and (out / "m.png").stat().st_size > 10000
    assert set(rec["eta"]) == {"re", "im"} and abs(complex(rec["eta"]["re"], rec["eta"]["im"])) > 0
    assert "eta" not in cli_pattern_run[1]
    lead = _cli_once(tmp_path_factory, "eig", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2",
                     "--surface", "moving", "--cells", str(SMALL), "--json")[1]["leading"]
    assert abs(lead["eta"]["re"] - rec["eta"]["re"]) < 1e-9
    assert abs(lead["eta"]["im"] - rec["eta"]["im"]) < 1e-9


@pytest.mark.regression
@pytest.mark.paper
@needs_renderer
def test_cli_pattern_at_B_is_one_standing_core(cli_pattern_run):
    _, rec, _ = cli_pattern_run
    assert rec["kind"] == "standing" and rec["asymmetry"] < 1e-10
    assert abs(rec["eigenvalue"]["re"]) < 5e-3
    assert len(rec["cores"]) == 1                    # paper, fig 17(e): one core


@pytest.fixture(scope="module")
def cli_surface_run(tmp_path_factory):
    return _cli_once(tmp_path_factory, "surface", "--Mt", "4.75", "--Qt", "51.31", "--pattern",
                     "hexagons", "--out", "OUT/hex.png", "--scan", "1.8:2.6:0.2",
                     "--cells", str(SMALL), "--json")


@pytest.mark.slow
@pytest.mark.contract
@needs_renderer
def test_cli_surface_moving_draws_the_height(tmp_path_factory, cli_surface_run):
    """`surface --surface moving` draws the surface's height: "drawn" is "eta" and the
    record has the mode's eta (that of `eig --json`); the flat surface draws v' ("v", no
    eta). "surface_amplitude" stays v' at Y = 1 in both."""
    args = ("--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--surface", "moving",
            "--cells", str(SMALL), "--json")
    code, rec, out = _cli_once(tmp_path_factory, "surface", "--pattern", "squares",
                               "--out", "OUT/sq.png", *args)
    assert code == 0 and (out / "sq.png").stat().st_size > 10000
    assert rec["drawn"] == "eta" and set(rec["surface_amplitude"]) == {"re", "im"}
    lead = _cli_once(tmp_path_factory, "eig", *args)[1]["leading"]
    assert abs(complex(lead["eta"]["re"], lead["eta"]["im"])
               - complex(rec["eta"]["re"], rec["eta"]["im"])) < 1e-9
    flat = cli_surface_run[1]
    assert flat["drawn"] == "v" and "eta" not in flat


@pytest.mark.contract
@needs_renderer
def test_cli_surface_scan(cli_surface_run):
    code, rec, out = cli_surface_run
    assert code == 0
    assert 1.8 <= rec["K"] <= 2.6 and rec["directions_deg"] == [0.0, 60.0, 120.0]
    assert rec["radius"] == pytest.approx(4 * 2 * math.pi / rec["K"])
    assert (out / "hex.png").stat().st_size > 10000


@pytest.mark.regression
@pytest.mark.paper
@needs_renderer
def test_cli_surface_scan_finds_the_dominant_wavenumber(cli_surface_run):
    assert 2.0 < cli_surface_run[1]["K"] < 2.4       # paper: K_x near 2.2 at B


@pytest.mark.contract
@pytest.mark.parametrize("argv", [
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "-1", "--out", "x.png"],
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "nan", "--out", "x.png"],
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--field", "rho", "--out", "x.png"],
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--out", "x.jpg"],
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--out", "x.png", "--xdmf", "x.vtu"],
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2"],
    ["pattern", "--Mt", "-4.75", "--Qt", "51.31", "--K", "2.2", "--out", "x.png"],
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--out", "x.png", "--nx", "0"],
    ["surface", "--Mt", "4.75", "--Qt", "51.31", "--pattern", "circles", "--out", "x.png"],
    ["surface", "--Mt", "4.75", "--Qt", "51.31", "--pattern", "squares"],
    ["surface", "--Mt", "4.75", "--Qt", "51.31", "--pattern", "squares", "--out", "x.png",
     "--radius", "0"],
    ["surface", "--Mt", "4.75", "--Qt", "51.31", "--pattern", "squares", "--out", "x.png",
     "--scan", "4:0:1"],
    ["surface", "--Mt", "4.75", "--Qt", "51.31", "--pattern", "squares", "--out", "x.png",
     "--K", "-2"],
    ["surface", "--Mt", "4.75", "--Qt", "51.31", "--pattern", "squares", "--out", "x.png",
     "--ep", "2"],
])
def test_cli_bad_input_contract(capsys, argv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert not list(tmp_path.iterdir())             # nothing written


# ---- scenes --------------------------------------------------------------------------------
def _superposition_range(pattern: str, phase: float) -> tuple[float, float]:
    """Range of Re{e^(i phase) sum_j e^(i psi_j)} over the phases psi_j = K x . d_j the
    directions d_j allow, on a fine grid of the phase torus (independent of the container's
    pixels): stripes one free phase, squares two; hexagons (0, 60, 120 deg: d_60 = d_0 + d_120)
    two, psi_60 = psi_0 + psi_120."""
    psi = np.linspace(0.0, 2 * np.pi, 1201)
    if pattern == "stripes":
        f = np.cos(psi + phase)
    else:
        a, b = np.meshgrid(psi, psi)
        f = np.cos(a + phase) + np.cos(b + phase)
        if pattern == "hexagons":
            f = f + np.cos(a + b + phase)
    return float(f.min()), float(f.max())


@pytest.mark.consistency
def test_surface_colour_range_is_the_range_of_the_superposition(session):
    """The colour bars of figures 22-24 span p / |v_e(1)| over the container: the range of
    the superposed cosines over all the phases their directions allow, shifted by the phase
    of v_e(1). For a real v_e(1) > 0 the sum of N unit cosines reaches N where all crests
    meet and its minimum is -1 for stripes, -2 for squares, -3/2 for hexagons (three cosines
    of directions 60 deg apart cannot all be -1); for v_e(1) < 0 it is mirrored."""
    from fem_granular.patterns import PATTERNS, surface_range

    assert PATTERNS["hexagons"] == (0.0, 60.0, 120.0)      # the relation used above
    e = mode_at(session, POINT_B, 2.2)
    for name in ("stripes", "squares", "hexagons"):
        surface = patterns.surface_pattern(e.mode, 2.2, name)
        lo, hi = _superposition_range(name, float(np.angle(surface.drawn_amplitude)))
        got = surface_range(surface, pixels=801)
        # Grid sampling misses the exact extremes by O(h^2): 801 points over 8 wavelengths.
        assert got[0] == pytest.approx(lo, abs=5e-3) and got[1] == pytest.approx(hi, abs=5e-3)


@pytest.mark.consistency
def test_superposition_range_of_a_real_positive_amplitude():
    """The known ranges (phase 0) and their mirror (phase pi), of the helper above."""
    assert _superposition_range("hexagons", 0.0) == pytest.approx((-1.5, 3.0), abs=1e-4)
    assert _superposition_range("hexagons", np.pi) == pytest.approx((-3.0, 1.5), abs=1e-4)
    assert _superposition_range("squares", 0.3) == pytest.approx((-2.0, 2.0), abs=1e-4)


@pytest.mark.consistency
def test_vertical_pattern_on_a_common_width_is_the_same_field(session):
    """Figure 19 draws modes of different wavelengths over one X range: the field on
    [0, width] is Re{phi_e(Y) exp(i K X)} there too."""
    e = mode_at(session, POINT_B, 2.2)
    pat = patterns.vertical_pattern(e.mode, 2.2, "v", nx=60, ny=20, width=10.0)
    xy = pat.function.function_space.tabulate_dof_coordinates()
    assert pat.width == 10.0 and xy[:, 0].max() == pytest.approx(10.0)
    exact = np.real(e.mode.fields(xy[:, 1])["nu"] * np.exp(1j * 2.2 * xy[:, 0]))
    assert np.max(np.abs(pat.function.x.array - exact)) <= 1e-12 * np.max(np.abs(exact))
    with pytest.raises(InputError, match="width"):
        patterns.vertical_pattern(e.mode, 2.2, "v", nx=4, ny=4, width=-1.0)
