"""Command line: `fem-granular COMMAND ...` (commands in fem_granular/commands/).

Contracts: bad input prints one line starting with `error:` on stderr and exits with
status 2; a numerical failure prints one `error:` line naming its cause and exits with 1;
no traceback, no NaN in any output, no half-written file. FEM_GRANULAR_DEBUG=1 shows the
traceback of an internal error.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys

from .errors import InputError, SolverError

EXIT_INPUT, EXIT_NUMERICAL = 2, 1


class ArgumentParser(argparse.ArgumentParser):
    """argparse with the project's error contract: one `error:` line, exit status 2."""

    def error(self, message):
        raise InputError(message)


# ---- argument types -----------------------------------------------------------------------
def finite_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return x


def bounded_int(lo: int, hi: int):
    """An integer type for argparse within [lo, hi] (upper bounds keep any input finite in
    time and memory)."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"must be an integer from {lo} to {hi}: {text!r}")
        return n

    parse.__name__ = "integer"
    return parse


positive_int = bounded_int(1, 100_000)


def integer(text: str) -> int:
    """Any integer; its range is checked where it is used (e.g. Resolution)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def unit_list(text: str) -> list[float]:
    """Comma-separated heights Y in [0, 1]."""
    out = []
    for item in text.split(","):
        x = finite_float(item.strip())
        if not 0.0 <= x <= 1.0:
            raise argparse.ArgumentTypeError(f"height {x:g} is outside [0, 1]")
        out.append(x)
    if not out:
        raise argparse.ArgumentTypeError("empty list")
    return out


MATERIAL_FLAGS = [
    # flag, Material field, help
    ("--ep", "e_p", "particle-particle restitution e_p in (0, 1] (0.9)"),
    ("--ew", "e_w", "particle-wall restitution e_w in [0, 1] (0.5)"),
    ("--phi", "phi", "specularity coefficient phi' in [0, 1] (0.6)"),
    ("--alpha", "alpha", "alpha of eq (4) (1.6)"),
    ("--dp", "d_p", "particle diameter d_p in m (5e-4)"),
    ("--rhop", "rho_p", "particle density rho_p in kg/m^3 (2500)"),
    ("--vm", "v_m", "solids fraction at close packing v_m (0.65)"),
    ("--g", "g", "gravity g in m/s^2 (9.81)"),
]


def add_material_args(p):
    g = p.add_argument_group("material (table 1; defaults are the paper's)")
    for flag, field, text in MATERIAL_FLAGS:
        g.add_argument(flag, dest=field, type=finite_float, default=None, help=text)


def material_from(args):
    from .parameters import Material

    changes = {field: getattr(args, field) for _, field, _ in MATERIAL_FLAGS
               if getattr(args, field) is not None}
    return Material().replace(**changes)


def add_resolution_args(p, default=None):
    """--cells, --degree, --grading with the defaults of `default` (a Resolution; the
    single-solve default when None). Resolution validates them (resolution_from)."""
    from .parameters import Resolution

    r = default or Resolution()
    g = p.add_argument_group("resolution")
    g.add_argument("--cells", type=integer, default=r.cells, help=f"cells of the 1D mesh ({r.cells})")
    g.add_argument("--degree", type=integer, default=r.degree,
                   help=f"Lagrange degree, 1-6; 2-6 for the eigenproblem ({r.degree})")
    g.add_argument("--grading", type=finite_float, default=r.grading,
                   help=f"node clustering at plate and surface, 0 = uniform ({r.grading:g})")


def resolution_from(args, eigen: bool = False):
    """The validated Resolution of --cells/--degree/--grading; `eigen`: the eigenproblem's
    extra needs (degree >= 2 for the P_(p-1) solids fraction, cells >= 4 for the error
    estimate on cells/2)."""
    from .parameters import Resolution

    r = Resolution(args.cells, args.degree, args.grading)
    if eigen and r.degree < 2:
        raise InputError(f"--degree must be 2-6 for the eigenproblem (the solids fraction uses "
                         f"degree - 1), got {r.degree}")
    if eigen and r.cells < 4:
        raise InputError(f"--cells must be at least 4 for the eigenproblem (the error estimate "
                         f"also solves on cells/2), got {r.cells}")
    return r


def add_point_args(p):
    p.add_argument("--Mt", type=finite_float, required=True, help="mass holdup M_t > 0")
    p.add_argument("--Qt", type=finite_float, required=True, help="energy input Q_t > 0")


# ---- commands -----------------------------------------------------------------------------
def add_eigen_args(p):
    g = p.add_argument_group("eigenproblem")
    g.add_argument("--nev", type=bounded_int(1, 200), default=6,
                   help="eigenvalues to compute, 1-200 (6)")
    g.add_argument("--target", type=finite_float, default=1.0,
                   help="shift-and-invert target, right of the wanted eigenvalues (1.0)")
    g.add_argument("--linearisation", choices=("automatic", "appendix"), default="automatic",
                   help="ufl.derivative of the nonlinear residual, or appendix A written out")
    g.add_argument("--atol", type=finite_float, default=None,
                   help="converged if error estimate < atol + rtol |Omega| (1e-5)")
    g.add_argument("--rtol", type=finite_float, default=None, help="see --atol (1e-4)")


def spectrum_from(args, three_d=False):
    from .spectrum import DEFAULT_ATOL, DEFAULT_RTOL, Spectrum

    material = material_from(args)
    for name in ("atol", "rtol"):
        x = getattr(args, name)
        if x is not None and x <= 0:
            raise InputError(f"--{name} must be positive, got {x:g}")
    spectrum = Spectrum(resolution_from(args, eigen=True), material, three_d=three_d,
                        linearisation=args.linearisation,
                        atol=args.atol if args.atol is not None else DEFAULT_ATOL,
                        rtol=args.rtol if args.rtol is not None else DEFAULT_RTOL)
    state = spectrum.set_point(args.Mt, args.Qt, material)
    return spectrum, state


def point_record(args, state):
    return {"Mt": args.Mt, "Qt": args.Qt, "parameters": state.material.as_dict(),
            "H_over_dp": state.H_over_dp}


def emit_json(record):
    try:
        text = json.dumps(record, allow_nan=False)
    except ValueError as exc:
        raise SolverError(f"refusing to print a non-finite result ({exc})") from None
    print(text)


def build_parser():
    from . import commands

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


def _report(message: str):
    """One `error:` line for the whole run: under mpirun every rank reaches the same error
    (bad arguments are seen by all), so only rank 0 prints it."""
    rank = os.environ.get("OMPI_COMM_WORLD_RANK", os.environ.get("PMI_RANK", "0"))
    if rank == "0":
        print(f"error: {message}", file=sys.stderr)


def main(argv=None):
    # PETSc's own signal handler turns a closed pipe (| head) into an MPI_ABORT banner.
    os.environ.setdefault("PETSC_OPTIONS", "-no_signal_handler")
    # Form compilation logs through the root logger; keep stdout/stderr for results.
    logging.basicConfig(level=logging.WARNING)
    logging.getLogger().setLevel(logging.WARNING)
    try:
        args = build_parser().parse_args(argv)
        from .options import apply_user_options, remove_options

        applied = apply_user_options(args.petsc_option)
        try:
            return args.func(args)
        finally:
            remove_options(applied)  # main() may run many times in one process (tests)
    except InputError as exc:
        _report(str(exc))
        return EXIT_INPUT
    except SolverError as exc:
        _report(str(exc))
        return EXIT_NUMERICAL
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        _report("interrupted")
        return 130
    except Exception as exc:  # an internal error still gets the one-line contract
        if os.environ.get("FEM_GRANULAR_DEBUG"):
            raise
        _report(f"internal error ({type(exc).__name__}: {exc}); rerun with "
                "FEM_GRANULAR_DEBUG=1 for the traceback")
        return EXIT_NUMERICAL


if __name__ == "__main__":
    sys.exit(main())
