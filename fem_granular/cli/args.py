"""The command line's shared pieces: the parser with the error contract, the material,
resolution, point and eigen flags (derived from `Material` and `Resolution`), and the one-JSON
output. Every command module of fem_granular.cli.commands builds on these."""

from __future__ import annotations

import argparse
import json
import os
import sys

from fem_granular.core.argtypes import bounded_int, finite_float, integer, target_float
from fem_granular.core import InputError, SolverError

EXIT_INPUT, EXIT_NUMERICAL = 2, 1


class ArgumentParser(argparse.ArgumentParser):
    """argparse with the project's error contract: one `error:` line, exit status 2."""

    def error(self, message):
        raise InputError(message)


def _material_flags():
    from fem_granular.core import Material

    return Material.cli_fields()


# flag, Material field, help: derived from the Material fields (parameters.parameter).
MATERIAL_FLAGS = _material_flags()


def add_material_args(p):
    g = p.add_argument_group("material (table 1; defaults are the paper's)")
    for flag, field, text in _material_flags():
        g.add_argument(flag, dest=field, type=finite_float, default=None, help=text)
    # The whole Material (class and every field, flag or not) as JSON: how sweep_mpirun
    # forwards it to its mpirun children. The flags above override its fields.
    g.add_argument("--material-json", dest="material_json", default=None,
                   help=argparse.SUPPRESS)
    from forms.constitutive import DEFAULT_TOP, TOP_CONDITIONS

    g.add_argument("--top", choices=tuple(TOP_CONDITIONS), default=DEFAULT_TOP,
                   help="top condition: the paper's force balance (eq 9) or Richman & Martin's "
                        "zero normal stress (base state only) (force-balance)")


def top_from(args, stability: bool = False) -> str:
    """The --top of a command; `stability`: refused (exit 2) where the linear theory has no
    meaning for it (fem_granular.base.tops.check_stability_top)."""
    from forms.constitutive import DEFAULT_TOP

    from fem_granular.base import check_stability_top, check_top

    top = getattr(args, "top", DEFAULT_TOP)
    return check_stability_top(top) if stability else check_top(top)


def material_from(args):
    from fem_granular.core import Material

    text = getattr(args, "material_json", None)
    base = Material.from_json(text) if text else Material()
    changes = {field: getattr(args, field) for _, field, _ in type(base).cli_fields()
               if getattr(args, field, None) is not None}
    return base.replace(**changes)


def add_resolution_args(p, default=None):
    """--cells, --degree, --grading with the defaults of `default` (a Resolution; the
    single-solve default when None). Resolution validates them (resolution_from)."""
    from fem_granular.core import EMPTYING_TOP_GRADING, Resolution

    r = default or Resolution()
    g = p.add_argument_group("resolution")
    g.add_argument("--cells", type=integer, default=r.cells, help=f"cells of the 1D mesh ({r.cells})")
    g.add_argument("--degree", type=integer, default=r.degree,
                   help=f"Lagrange degree, 1-6; 2-6 for the eigenproblem ({r.degree})")
    g.add_argument("--grading", type=finite_float, default=None,
                   help=f"node clustering at plate and surface, 0 = uniform ({r.grading:g}; "
                        f"{EMPTYING_TOP_GRADING:g} with an emptying --top)")
    p.set_defaults(default_grading=r.grading)


def resolution_from(args, eigen: bool = False):
    """The validated Resolution of --cells/--degree/--grading; `eigen`: the eigenproblem's
    extra needs (degree >= 2 for the P_(p-1) solids fraction, cells >= 4 for the error
    estimate on cells/2). Without --grading: the command's default, or EMPTYING_TOP_GRADING
    with an emptying --top."""
    from fem_granular.core import EMPTYING_TOP_GRADING, Resolution
    from fem_granular.base import empties

    grading = args.grading
    if grading is None:
        top = getattr(args, "top", None)
        grading = (EMPTYING_TOP_GRADING if isinstance(top, str) and empties(top)
                   else args.default_grading)
    r = Resolution(args.cells, args.degree, grading)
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
    g.add_argument("--target", type=target_float, default=1.0,
                   help="shift-and-invert target, right of the wanted eigenvalues (1.0)")
    g.add_argument("--linearisation", choices=("automatic", "appendix"), default="automatic",
                   help="ufl.derivative of the nonlinear residual, or appendix A written out")
    g.add_argument("--atol", type=finite_float, default=None,
                   help="converged if error estimate < atol + rtol |Omega| (1e-5)")
    g.add_argument("--rtol", type=finite_float, default=None, help="see --atol (1e-4)")
    add_surface_arg(g)


def add_surface_arg(g):
    g.add_argument("--surface", choices=("flat", "moving"), default="flat",
                   help="free surface held flat at Y = 1 (the paper's model) or moving with the "
                        "layer (eta_t = V(1), top conditions at Y = 1 + eta; mass conserved)")


MIN_TOLERANCE = 1e-14


def spectrum_from(args, three_d=False):
    from fem_granular.eigen import DEFAULT_ATOL, DEFAULT_RTOL, Spectrum

    material = material_from(args)
    top = top_from(args, stability=True)
    for name in ("atol", "rtol"):
        x = getattr(args, name)
        if x is not None and not MIN_TOLERANCE <= x <= 1.0:
            raise InputError(f"--{name} must lie in [{MIN_TOLERANCE:g}, 1] (a tolerance below "
                             f"round-off can never be met), got {float(x)!r}")
    spectrum = Spectrum(resolution_from(args, eigen=True), material, three_d=three_d,
                        linearisation=args.linearisation,
                        surface=getattr(args, "surface", "flat"),
                        atol=args.atol if args.atol is not None else DEFAULT_ATOL,
                        rtol=args.rtol if args.rtol is not None else DEFAULT_RTOL, top=top)
    state = spectrum.set_point(args.Mt, args.Qt, material)
    return spectrum, state


def point_record(args, state):
    return {"Mt": args.Mt, "Qt": args.Qt, "parameters": state.material.as_dict(),
            "H_over_dp": state.H_over_dp}


def rank() -> str:
    return os.environ.get("OMPI_COMM_WORLD_RANK", os.environ.get("PMI_RANK", "0"))


def emit_json(record):
    """Print the command's one JSON object (once under mpirun: rank 0)."""
    try:
        text = json.dumps(record, allow_nan=False)
    except ValueError as exc:
        raise SolverError(f"refusing to print a non-finite result ({exc})") from None
    if rank() == "0":
        print(text)


def report_warning(message: str):
    """One `warning:` line (rank 0 only under mpirun)."""
    if rank() == "0":
        print(f"warning: {message.splitlines()[0] if message else 'warning'}", file=sys.stderr)


def report_error(message: str):
    """One `error:` line for the whole run: under mpirun every rank reaches the same error
    (bad arguments are seen by all), so only rank 0 prints it."""
    if rank() == "0":
        print(f"error: {message.splitlines()[0] if message else 'failed'}", file=sys.stderr)
