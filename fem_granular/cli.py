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


def add_resolution_args(p, cells_default, degree_default, grading_default=2.0):
    g = p.add_argument_group("resolution")
    g.add_argument("--cells", type=positive_int, default=cells_default,
                   help=f"cells of the 1D mesh ({cells_default})")
    g.add_argument("--degree", type=positive_int, default=degree_default,
                   help=f"Lagrange degree, 1-6 ({degree_default})")
    g.add_argument("--grading", type=finite_float, default=grading_default,
                   help=f"node clustering at plate and surface, 0 = uniform ({grading_default:g})")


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


def add_eigen_args(p):
    g = p.add_argument_group("eigenproblem")
    g.add_argument("--nev", type=positive_int, default=6, help="eigenvalues to compute (6)")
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
    spectrum = Spectrum(args.cells, args.degree, material, args.grading, three_d=three_d,
                        linearisation=args.linearisation,
                        atol=args.atol if args.atol is not None else DEFAULT_ATOL,
                        rtol=args.rtol if args.rtol is not None else DEFAULT_RTOL)
    state = spectrum.set_point(args.Mt, args.Qt, material)
    return spectrum, state


def _point_record(args, state):
    return {"Mt": args.Mt, "Qt": args.Qt, "parameters": state.material.as_dict(),
            "H_over_dp": state.H_over_dp}


def cmd_eig(args):
    if args.K < 0 or args.Kz < 0:
        raise InputError("wavenumbers --K and --Kz must be >= 0")
    t0 = time.perf_counter()
    spectrum, state = spectrum_from(args, three_d=args.Kz > 0)
    t1 = time.perf_counter()
    vals = spectrum.eigenvalues(args.K, args.Kz, nev=args.nev, target=args.target)
    good = [e for e in vals if e.converged]
    record = {"K": args.K, "Kz": args.Kz, **_point_record(args, state),
              "eigenvalues": [e.as_dict() for e in vals],
              "leading": ({"re": good[0].re, "im": good[0].im,
                           "error_estimate": good[0].error_estimate} if good else None),
              "runtime_s": time.perf_counter() - t1,
              "solver": {"cells": args.cells, "degree": args.degree, "grading": args.grading,
                         "coarse_cells": args.cells // 2, "linearisation": args.linearisation,
                         "setup_s": t1 - t0}}
    if args.json:
        emit_json(record)
    else:
        print(f"eigenvalues at M_t = {args.Mt:g}, Q_t = {args.Qt:g}, K = {args.K:g}"
              + (f", K_z = {args.Kz:g}" if args.Kz else "")
              + f" ({args.cells} cells, degree {args.degree}):")
        print("        Re Omega        Im Omega   error est.  converged")
        for e in vals:
            print(f"  {e.re:14.8f}  {e.im:14.8f}   {e.error_estimate:9.1e}  {'yes' if e.converged else 'NO'}")
        if good:
            print(f"  leading: {good[0].re:.8f} {good[0].im:+.8f}i "
                  f"({'unstable' if good[0].re > 0 else 'stable'})")
    if not good:
        raise SolverError(f"no converged eigenvalue among {len(vals)} at K = {args.K:g}: "
                          "raise --cells or --nev")
    return 0


def cmd_dispersion(args):
    from .dispersion import dispersion, k_grid

    Ks = k_grid(args.K)
    t0 = time.perf_counter()
    spectrum, state = spectrum_from(args)
    result = dispersion(spectrum, Ks, nev=args.nev, target=args.target)
    record = {**_point_record(args, state), **result.as_dict(),
              "runtime_s": time.perf_counter() - t0,
              "solver": {"cells": args.cells, "degree": args.degree, "grading": args.grading}}
    if args.png:
        from .plotting import plot_dispersion

        plot_dispersion(result, args.png, title=f"$M_t$ = {args.Mt:g}, $Q_t$ = {args.Qt:g}")
    if args.json:
        emit_json(record)
    else:
        dom = result.dominant
        print(f"dispersion at M_t = {args.Mt:g}, Q_t = {args.Qt:g}: {len(Ks)} wavenumbers")
        for c in result.chiefs:
            print(f"  chief ({c.set}, {c.kind}) at K = {c.K:.6f}: Omega = {c.eigenvalue.re:.8f} "
                  f"{c.eigenvalue.im:+.8f}i")
        if dom:
            print(f"  dominant: set {dom.set} at K = {dom.K:.6f}, Omega_r = {dom.eigenvalue.re:.8f}")
        for note in result.notes:
            print(f"  note: {note}")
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

    from .stability import DEFAULT_CELLS as EIG_CELLS, DEFAULT_DEGREE as EIG_DEGREE

    p = sub.add_parser("eig", help="leading eigenvalues at one wavenumber")
    add_point_args(p)
    p.add_argument("--K", type=finite_float, required=True, help="wavenumber K_x >= 0")
    p.add_argument("--Kz", type=finite_float, default=0.0, help="wavenumber K_z >= 0 (0)")
    add_material_args(p)
    add_resolution_args(p, EIG_CELLS, EIG_DEGREE)
    add_eigen_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_eig)

    p = sub.add_parser("dispersion", help="Omega(K_x), chief and dominant eigenvalues")
    add_point_args(p)
    p.add_argument("--K", default="0:4:0.05", help="K grid start:stop:step or list (0:4:0.05)")
    add_material_args(p)
    add_resolution_args(p, EIG_CELLS, EIG_DEGREE)
    add_eigen_args(p)
    p.add_argument("--png", default=None, help="also plot the dispersion relation to FILE")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_dispersion)

    p = sub.add_parser("reproduce", help="regenerate every figure and table, write report.md")
    p.add_argument("--out", default="results", help="output directory (results/)")
    p.add_argument("--only", default=None,
                   help="comma-separated scene names (e.g. fig02,table03); default all")
    p.add_argument("--quick", action="store_true",
                   help="coarse sweeps for a fast look (not the validated numbers)")
    p.set_defaults(func=cmd_reproduce)
    return parser


def main(argv=None):
    # PETSc's own signal handler turns a closed pipe (| head) into an MPI_ABORT banner.
    os.environ.setdefault("PETSC_OPTIONS", "-no_signal_handler")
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
    except BrokenPipeError:
        return 0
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
