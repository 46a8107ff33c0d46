"""Command line: `fem-granular base|reproduce ...`.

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
import time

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


def positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer: {text!r}")
    return n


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


def add_resolution_args(p, cells_default, degree_default):
    g = p.add_argument_group("resolution")
    g.add_argument("--cells", type=positive_int, default=cells_default,
                   help=f"cells of the 1D mesh ({cells_default})")
    g.add_argument("--degree", type=positive_int, default=degree_default,
                   help=f"Lagrange degree, 1-6 ({degree_default})")
    g.add_argument("--grading", type=finite_float, default=0.0,
                   help="node clustering toward the free surface, 0 = uniform (0)")


def add_point_args(p):
    p.add_argument("--Mt", type=finite_float, required=True, help="mass holdup M_t > 0")
    p.add_argument("--Qt", type=finite_float, required=True, help="energy input Q_t > 0")


# ---- commands -----------------------------------------------------------------------------
def cmd_base(args):
    from .basestate import BaseStateSolver

    material = material_from(args)
    t0 = time.perf_counter()
    solver = BaseStateSolver(args.cells, args.degree, material, args.grading)
    state = solver.solve(args.Mt, args.Qt, material)
    record = state.as_dict(at=args.at)
    record["solver"]["setup_s"] = time.perf_counter() - t0 - state.runtime_s
    if args.json:
        emit_json(record)
    else:
        eb = record["energy_balance"]
        print(f"base state at M_t = {args.Mt:g}, Q_t = {args.Qt:g} "
              f"({args.cells} cells, degree {args.degree})")
        print(f"  H = {record['H']:.6g} m  (H/d_p = {record['H_over_dp']:.8g}, C = {record['C']:.6g})")
        print(f"  densest at Y = {record['v_max']['Y']:.4f}: v = {record['v_max']['v']:.6f}")
        print("        Y          v         T*")
        for Y, v, T in zip(record["Y"], record["v"], record["T"]):
            print(f"  {Y:8.4f} {v:10.6f} {T:10.6g}")
        print(f"  energy: input {eb['input_flux']:.6g} = wall loss {eb['wall_loss']:.6g} + "
              f"dissipation {eb['dissipation']:.6g} (imbalance {eb['relative_imbalance']:.1e})")
        print(f"  mass residual {record['mass_residual']:.1e}; "
              f"{record['solver']['newton_iterations']} Newton iterations, "
              f"{record['solver']['runtime_s'] * 1e3:.1f} ms")
    return 0


def cmd_reproduce(args):
    from .reproduce import reproduce

    reproduce(args.out, only=args.only, quick=args.quick)
    return 0


def emit_json(record):
    try:
        text = json.dumps(record, allow_nan=False)
    except ValueError as exc:
        raise SolverError(f"refusing to print a non-finite result ({exc})") from None
    print(text)


def build_parser():
    from .basestate import DEFAULT_CELLS, DEFAULT_DEGREE

    parser = ArgumentParser(prog="fem-granular",
                            description="Kinetic-theory base state and linear stability of a "
                                        "uniformly driven granular layer (FEniCSx).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("base", help="solve the base state at (M_t, Q_t)")
    add_point_args(p)
    add_material_args(p)
    add_resolution_args(p, DEFAULT_CELLS, DEFAULT_DEGREE)
    p.add_argument("--at", type=unit_list, default=None,
                   help="comma-separated heights Y for the profiles (default: mesh nodes)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_base)

    p = sub.add_parser("reproduce", help="regenerate every figure and table, write report.md")
    p.add_argument("--out", default="results", help="output directory (results/)")
    p.add_argument("--only", default=None,
                   help="comma-separated scene names (e.g. fig02,table03); default all")
    p.add_argument("--quick", action="store_true",
                   help="coarse sweeps for a fast look (not the validated numbers)")
    p.set_defaults(func=cmd_reproduce)
    return parser


def main(argv=None):
    # Form compilation logs through the root logger; keep stdout/stderr for results.
    logging.basicConfig(level=logging.WARNING)
    logging.getLogger().setLevel(logging.WARNING)
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except SolverError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_NUMERICAL
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # an internal error still gets the one-line contract
        if os.environ.get("FEM_GRANULAR_DEBUG"):
            raise
        print(f"error: internal error ({type(exc).__name__}: {exc}); "
              "rerun with FEM_GRANULAR_DEBUG=1 for the traceback", file=sys.stderr)
        return EXIT_NUMERICAL


if __name__ == "__main__":
    sys.exit(main())
