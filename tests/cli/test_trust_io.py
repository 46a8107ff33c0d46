"""Output files and error paths (issue 27, "not one line"): each test reproduces a probe that
failed before and checks the contract: stdout holds exactly the command's output (one JSON
object with --json), every failure is one `error:` line, unused PETSc options are reported,
messages quote the offending value exactly, an empty --out is refused. Physics-free: the
commands run on tiny meshes, and only their interface is checked."""

import json

import pytest

from fem_granular.cli.main import main
from fem_granular.core import OutputError

from fulldisk import cli, full_disk, one_error_line

pytestmark = pytest.mark.contract

POINT = ["--Mt", "3", "--Qt", "19.83"]
EIG = ["eig", *POINT, "--K", "0.5", "--cells", "8"]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


# ---- 6: --json stays one object ----------------------------------------------------------
@pytest.mark.parametrize("argv", [
    [*EIG, "--petsc-option=-fem_granular_eps_view"],
    ["base", *POINT, "--cells", "8", "--petsc-option=-fem_granular_base_snes_monitor"],
])
@pytest.mark.slow
def test_json_is_one_object_with_petsc_viewers_and_monitors(argv):
    """Probe: PETSc's viewer and monitor printed to stdout, so `--json` output was no longer
    one JSON object. Their text now goes to stderr."""
    code, out, err = cli(*argv, "--json")
    assert code == 0, err
    assert isinstance(json.loads(out), dict)          # the whole of stdout is one object
    assert "EPS Object" in err or "SNES Function norm" in err     # the viewer still printed


@pytest.mark.slow
def test_human_output_keeps_stdout_for_the_summary():
    code, out, err = cli(*EIG, "--petsc-option=-fem_granular_eps_view")
    assert code == 0 and out.startswith("eigenvalues at") and "EPS Object" not in out


# ---- 7: unused PETSc options ----------------------------------------------------------------
def test_misspelt_petsc_option_is_one_warning(capsys):
    """Probe: `--petsc-option=-fem_granular_eps_nvc=40` was silently ignored."""
    code, out, err = run(capsys, *EIG, "--json", "--petsc-option=-fem_granular_eps_nvc=40",
                         "--petsc-option=-eps_tol=1e-9")
    assert code == 0 and json.loads(out)
    warnings = [line for line in err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and "-fem_granular_eps_nvc=40" in warnings[0]
    assert "eps_tol" not in warnings[0]     # a shorthand read under one of its prefixes


def test_used_petsc_options_give_no_warning(capsys):
    code, _, err = run(capsys, *EIG, "--petsc-option=-fem_granular_eps_ncv=20",
                       "--petsc-option=-fem_granular_st_pc_factor_mat_solver_type=mumps")
    assert code == 0 and "warning:" not in err


@pytest.mark.slow
def test_option_of_a_solver_the_command_never_builds_is_reported(capsys):
    code, _, err = run(capsys, *EIG, "--petsc-option=-fem_granular_evolve_ts_rtol=1e-2")
    assert code == 0
    assert [line for line in err.splitlines() if line.startswith("warning:")
            and "fem_granular_evolve_ts_rtol" in line]


# ---- 5: PETSc failures, one line --------------------------------------------------------------
@pytest.mark.slow
def test_petsc_failure_is_one_line_also_at_exit():
    """Probe: an iterative ST solve that fails inside SLEPc left its EPS inconsistent; its
    destruction at exit printed PETSc's 20-line error stack after the `error:` line."""
    code, out, err = cli(*EIG, "--petsc-option=-fem_granular_st_ksp_type=cg",
                         "--petsc-option=-fem_granular_st_pc_type=jacobi",
                         "--petsc-option=-fem_granular_st_ksp_max_it=2")
    assert code == 1 and out == ""
    one_error_line(err)
    assert "PETSC ERROR" not in err and "PetscFinalize" not in err


# ---- 5: a full disk -----------------------------------------------------------------------------
@pytest.mark.slow
def test_xdmf_on_a_full_disk_is_one_line(tmp_path):
    """Probe: `pattern --xdmf` on a full disk printed 42 lines of HDF5-DIAG and an internal
    error. Now: one line naming the file and the cause, exit 1, nothing left behind."""
    with full_disk(tmp_path / "full", "64k") as full:
        code, out, err = cli("pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2",
                             "--cells", "8", "--nx", "40", "--ny", "30",
                             "--out", tmp_path / "p.png", "--xdmf", full / "p.xdmf")
        line = one_error_line(err)
        assert code == 1 and "p.xdmf" in line and "No space left on device" in line
        assert "HDF5" not in err and "internal error" not in err
        assert list(full.iterdir()) == []
    assert not (tmp_path / "p.png").exists()


@pytest.mark.parametrize("argv", [
    ["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--cells", "8", "--nx", "40",
     "--ny", "30", "--out", "{full}/p.png"],
    ["dispersion", *POINT, "--K", "0:1:0.5", "--cells", "8", "--png", "{full}/d.png"],
    ["base", *POINT, "--cells", "8"],          # nothing to write: unaffected
])
@pytest.mark.slow
def test_images_on_a_full_disk_are_one_line(tmp_path, argv):
    with full_disk(tmp_path / "full", "8k") as full:
        code, out, err = cli(*[a.format(full=full) for a in argv])
        if argv[0] == "base":
            assert code == 0
            return
        line = one_error_line(err)
        assert code == 1 and str(full) in line and "No space left on device" in line
        assert list(full.iterdir()) == []


def test_enospc_inside_the_files_module_is_an_output_error(tmp_path, monkeypatch):
    """The same without a tmpfs: os.replace failing with ENOSPC (where mount is not allowed)."""
    import errno
    import os

    from fem_granular.core import files

    def full(*args, **kw):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(files.os, "replace", full)
    with pytest.raises(OutputError, match="could not write .*x.json: No space left on device"):
        files.write_json(tmp_path / "x.json", {"a": 1})
    assert list(tmp_path.iterdir()) == []


# ---- 8: exact values; an empty --out ----------------------------------------------------------
@pytest.mark.parametrize("argv, text", [
    ([*EIG, "--rtol", "1.0000001"], "got 1.0000001"),
    ([*EIG, "--atol", "1.0000001"], "got 1.0000001"),
    (["base", *POINT, "--at", "0.5,1.0000001"], "height 1.0000001"),
    (["evolve", *POINT, "--amplitude", "1.0000001", "--out", "{tmp}/e"], "got 1.0000001"),
    (["evolve", *POINT, "--tol", "0.1000000001", "--out", "{tmp}/e"], "got 0.1000000001"),
    (["eig", *POINT, "--K", "1e6", "--cells", "8"], "K = 1000000.0"),
    (["surface", *POINT, "--pattern", "stripes", "--radius", "100.00000001",
      "--out", "{tmp}/s.png"], "got 100.00000001"),
    (["diagram", "--Mt", "3", "--Qt", "20", "--xtol", "1.0000001", "--out", "{tmp}/d"],
     "got 1.0000001"),
])
def test_range_messages_quote_the_value_exactly(capsys, tmp_path, argv, text):
    """Probe: "must lie in [1e-14, 1], got 1" for 1.0000001."""
    code, out, err = run(capsys, *[a.format(tmp=tmp_path) for a in argv])
    assert code == 2 and out == "" and text in one_error_line(err)


@pytest.mark.parametrize("argv", [
    ["evolve", *POINT, "--out", ""],
    ["diagram", "--Mt", "3", "--Qt", "20", "--out", ""],
    ["pattern", *POINT, "--K", "1", "--out", ""],
    ["surface", *POINT, "--pattern", "stripes", "--out", ""],
    ["reproduce", "--out", "", "--only", "fig02"],
    ["dispersion", *POINT, "--K", "0:1:0.5", "--png", ""],
])
def test_empty_out_is_refused(capsys, tmp_path, monkeypatch, argv):
    """Probe: `--out ""` wrote into the current directory."""
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and "empty path" in one_error_line(err)
    assert list(tmp_path.iterdir()) == []


# ---- 9: the layer mode of `surface --K 0` ------------------------------------------------------
@pytest.mark.slow
def test_surface_at_K0_draws_the_vertical_layer_mode(capsys, tmp_path):
    """Probe: `surface --K 0 --surface moving` at (5.0, 27.7) called the U-shear mode (U
    alone: it does not move the surface) "the layer mode". Now the layer mode is the
    leading vertical one, and the shear modes are reported apart, named as such."""
    from fem_granular.core import Resolution
    from fem_granular.eigen import Spectrum, family

    code, out, err = run(capsys, "surface", "--Mt", "5.0", "--Qt", "27.7", "--K", "0",
                         "--surface", "moving", "--pattern", "stripes", "--cells", "16",
                         "--out", tmp_path / "s.png", "--json")
    assert code == 0, err
    rec = json.loads(out)
    assert rec["mode"] == "vertical" and rec["shear_modes"]
    assert all(m["mode"] == "U-shear" for m in rec["shear_modes"])
    assert "vertical" in rec["note"]
    # the drawn eigenvalue is a vertical mode of that spectrum, the shear ones are not
    sp = Spectrum(Resolution(cells=16), surface="moving")
    sp.set_point(5.0, 27.7)
    vals = sp.eigenvalues(0.0, nev=8, vectors=True)

    def nearest(re, im):
        return min(vals, key=lambda e: abs(e.omega - complex(re, im)))

    assert family(nearest(rec["eigenvalue"]["re"], rec["eigenvalue"]["im"]).mode) == "vertical"
    for m in rec["shear_modes"]:
        assert family(nearest(m["re"], m["im"]).mode) == "shear"
