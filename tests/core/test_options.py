"""PETSc options prefixes: the defaults of fem-granular, overridden by the user's options."""

import pytest
from mpi4py import MPI
from petsc4py import PETSc

from fem_granular.cli.main import joined_petsc_options, main
from fem_granular.eigen import EPS_PREFIX
from fem_granular.eigen.eps import make_eps, subspace_size
from fem_granular.core.options import apply_user_options, parse_user_options, remove_options

pytestmark = pytest.mark.contract


def test_defaults_configure_the_eigensolver():
    eps = make_eps(MPI.COMM_SELF)
    assert eps.getOptionsPrefix() == EPS_PREFIX
    assert eps.getST().getType() == "sinvert"
    assert eps.getST().getKSP().getPC().getType() == "lu"
    assert eps.getTolerances() == (1e-12, 500)
    assert not PETSc.Options().hasName(EPS_PREFIX + "eps_tol")      # defaults not left behind


def test_user_options_win_and_are_removed():
    applied = apply_user_options(["-eps_tol=1e-9", "-fem_granular_st_pc_type=lu",
                                  "-eps_ncv=37"])
    try:
        assert applied[EPS_PREFIX + "eps_tol"] == "1e-9"
        eps = make_eps(MPI.COMM_SELF)
        assert eps.getTolerances()[0] == 1e-9
        assert subspace_size(EPS_PREFIX, 6, 30) == 37
    finally:
        remove_options(applied)
    assert subspace_size(EPS_PREFIX, 6, 30) == 30


def test_parse_forms_and_errors(capsys):
    assert parse_user_options(["-a=1", "-b", "-c 2"]) == {"a": "1", "b": "", "c": "2"}
    code = main(["base", "--Mt", "3", "--Qt", "19.83", "--petsc-option", "no_dash"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("error: --petsc-option") and len(err.splitlines()) == 1


def test_cli_option_reaches_the_base_state_solver(capsys):
    code = main(["base", "--Mt", "3", "--Qt", "19.83", "--json",
                 "--petsc-option=-snes_max_it=1"])
    # One Newton step cannot converge from the initial guess: the failure names the path.
    err = capsys.readouterr().err
    assert code == 1 and err.startswith("error: ") and len(err.strip().splitlines()) == 1
    assert not PETSc.Options().hasName("fem_granular_base_snes_max_it")


def test_spaced_option_form_as_the_help_shows_it(capsys):
    """`--petsc-option -NAME=VALUE` (with a space, as --help writes it) is the same option as
    `--petsc-option=-NAME=VALUE`, not an argparse error."""
    code = main(["base", "--Mt", "3", "--Qt", "19.83", "--json",
                 "--petsc-option", "-snes_max_it=1"])
    err = capsys.readouterr().err
    assert code == 1 and err.startswith("error: ") and "argument" not in err
    assert joined_petsc_options(["--petsc-option", "-a=1", "--petsc-option", "--json"]) == \
        ["--petsc-option=-a=1", "--petsc-option", "--json"]
