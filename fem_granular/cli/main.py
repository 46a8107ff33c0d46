"""Command line: `fem-granular COMMAND ...` (commands in fem_granular/cli/commands/).

Contracts: bad input prints one line starting with `error:` on stderr and exits with
status 2; a numerical failure prints one `error:` line naming its cause and exits with 1;
no traceback, no NaN in any output, no half-written file. FEM_GRANULAR_DEBUG=1 shows the
traceback of an internal error (and PETSc's own error stack).

Streams. While a command runs, what C libraries print to stdout (PETSc's viewers and
monitors, `-fem_granular_eps_view`, `..._snes_monitor`) goes to stderr, so stdout holds only
what the command prints: with `--json`, exactly one JSON object. PETSc's error printer is
silenced for the run: a PETSc failure is the one `error:` line that names it. After a
successful command, the user's `--petsc-option`s that no PETSc object read are reported as
one `warning:` line (a misspelt name, or an option of a solver the command did not build).
"""

from __future__ import annotations

import logging
import os
import sys
import warnings

from fem_granular.cli import launch


def build_parser():
    from fem_granular.cli import commands
    from fem_granular.cli.args import ArgumentParser

    parser = ArgumentParser(prog="fem-granular",
                            description="Kinetic-theory base state and linear stability of a "
                                        "uniformly driven granular layer (FEniCSx).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in commands.modules():
        module.register(sub)
    for command in sub.choices.values():
        command.add_argument("--petsc-option", action="append", default=[], metavar="-NAME[=VALUE]",
                             help="a PETSc/SLEPc option, repeatable (e.g. -eps_ncv=40, "
                                  "-fem_granular_base_snes_monitor); prefixes: README")
    return parser


def joined_petsc_options(argv: list[str]) -> list[str]:
    """`--petsc-option -NAME=VALUE` as `--petsc-option=-NAME=VALUE`: argparse takes a value
    that starts with a dash for an option of its own and refuses the spaced form."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] == "--petsc-option" and i + 1 < len(argv) and argv[i + 1].startswith("-") \
                and not argv[i + 1].startswith("--"):
            out.append(f"--petsc-option={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


# PETSc error codes a user's input can reach, and what they mean here.
_PETSC_CAUSES = {
    55: "out of memory",
    71: "zero pivot in the LU factorisation (the shift --target coincides with an "
        "eigenvalue, or the matrix is singular): move --target",
    72: "floating-point exception (the input overflows the operator)",
}


def _petsc_failure(exc) -> str | None:
    """One line for a PETSc/SLEPc error, or None if `exc` is not one."""
    try:
        from petsc4py import PETSc
    except ImportError:
        return None
    if not isinstance(exc, PETSc.Error):
        return None
    code = getattr(exc, "ierr", None)
    cause = _PETSC_CAUSES.get(code, f"PETSc error code {code}")
    return f"PETSc/SLEPc failed: {cause}"


def _warn_unused(items):
    """One `warning:` line naming the user's PETSc options that nothing read."""
    from fem_granular.cli.args import report_warning
    from fem_granular.core.options import unused_user_options

    unused = unused_user_options(items)
    if unused:
        report_warning(f"PETSc option{'s' if len(unused) > 1 else ''} never used by any "
                       f"solver of this command (misspelt, or for a solver it did not build): "
                       + " ".join(unused))


def _run(args):
    from fem_granular.core import petsc_runtime
    from fem_granular.core.options import apply_user_options, remove_options
    from fem_granular.core.streams import c_stdout_to_stderr

    applied = apply_user_options(args.petsc_option)
    silenced = not os.environ.get("FEM_GRANULAR_DEBUG") and petsc_runtime.silence_errors(True)
    try:
        with warnings.catch_warnings(), c_stdout_to_stderr():
            # A floating-point warning means a number went bad: an error, not a remark.
            warnings.simplefilter("error", RuntimeWarning)
            warnings.filterwarnings("ignore", category=UserWarning, module="matplotlib")
            code = args.func(args)
        if code == 0 and args.petsc_option:
            _warn_unused(args.petsc_option)
        return code
    finally:
        remove_options(applied)  # main() may run many times in one process (tests)
        if silenced:
            petsc_runtime.silence_errors(False)


def main(argv=None):
    raw = sys.argv[1:] if argv is None else list(argv)
    if not launch.on_real_build() and launch.needs_real_build(raw):
        # before anything imports dolfinx, which starts MPI (cli.launch)
        return launch.rerun_on_real_build(raw, in_process=argv is not None)
    # PETSc's own signal handler turns a closed pipe (| head) into an MPI_ABORT banner.
    os.environ.setdefault("PETSC_OPTIONS", "-no_signal_handler")
    from fem_granular.cli.args import EXIT_INPUT, EXIT_NUMERICAL, report_error
    from fem_granular.core import InputError, SolverError

    # Form compilation logs through the root logger; keep stdout/stderr for results.
    logging.basicConfig(level=logging.WARNING)
    logging.getLogger().setLevel(logging.WARNING)
    try:
        argv_list = joined_petsc_options(sys.argv[1:] if argv is None else list(argv))
        args = build_parser().parse_args(argv_list)
        real = getattr(args, "real_petsc", None)
        if real is not None and real(args) and not launch.on_real_build():
            # the flags spelt so that needs_real_build missed them (e.g. abbreviated)
            if launch.mpi_started() and launch.under_launcher():
                raise InputError("under mpirun, give the layer's flag as --dim 2 in full (or "
                                 "set FEM_GRANULAR_SCALAR=real): a rank that has started MPI "
                                 "cannot hand itself to the real PETSc build")
            return launch.rerun_on_real_build(argv_list, in_process=argv is not None)
        return _run(args)
    except InputError as exc:
        report_error(str(exc))
        return EXIT_INPUT
    except SolverError as exc:
        report_error(str(exc))
        return EXIT_NUMERICAL
    except BrokenPipeError:
        return 0
    except OSError as exc:    # a read or write the files module did not wrap
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        report_error(f"{exc.strerror or exc}{where}")
        return EXIT_NUMERICAL
    except (OverflowError, FloatingPointError, ZeroDivisionError, RuntimeWarning) as exc:
        report_error(f"numerical overflow or invalid value ({exc}): the input lies outside the range "
                "in which the model can be evaluated in double precision")
        return EXIT_NUMERICAL
    except KeyboardInterrupt:
        report_error("interrupted")
        return 130
    except Exception as exc:  # an internal error still gets the one-line contract
        if os.environ.get("FEM_GRANULAR_DEBUG"):
            raise
        petsc = _petsc_failure(exc)
        if petsc:
            report_error(petsc)
            return EXIT_NUMERICAL
        report_error(f"internal error ({type(exc).__name__}: {exc}); rerun with "
                "FEM_GRANULAR_DEBUG=1 for the traceback")
        return EXIT_NUMERICAL


if __name__ == "__main__":
    sys.exit(main())
