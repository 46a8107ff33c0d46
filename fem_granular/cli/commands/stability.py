"""`fem-granular eig` and `fem-granular dispersion`: linear stability at one point."""

import sys
import time

from fem_granular.cli.args import add_eigen_args, add_material_args, add_point_args, add_resolution_args, emit_json, point_record, spectrum_from
from fem_granular.core.argtypes import wavenumber
from fem_granular.core import InputError, SolverError
from fem_granular.eigen import ShiftError


ORDER = 20


def register(sub):
    p = sub.add_parser("eig", help="leading eigenvalues at one wavenumber")
    add_point_args(p)
    p.add_argument("--K", type=wavenumber, required=True, help="wavenumber K_x in [0, 1000]")
    p.add_argument("--Kz", type=wavenumber, default=0.0, help="wavenumber K_z in [0, 1000] (0)")
    add_material_args(p)
    add_resolution_args(p)
    add_eigen_args(p)
    p.add_argument("--sensitivity", action="store_true",
                   help="also dOmega/dp of the leading eigenvalue for K_x, M_t, Q_t and the "
                        "material (exact: left eigenvectors and the base state's tangent)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_eig)

    p = sub.add_parser("dispersion", help="Omega(K_x), chief and dominant eigenvalues")
    add_point_args(p)
    p.add_argument("--K", default="0:4:0.05", help="K grid start:stop:step or list (0:4:0.05)")
    add_material_args(p)
    add_resolution_args(p)
    add_eigen_args(p)
    p.add_argument("--png", default=None, help="also plot the dispersion relation to FILE")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_dispersion)


def cmd_eig(args):
    if args.K < 0 or args.Kz < 0:
        raise InputError("wavenumbers --K and --Kz must be >= 0")
    t0 = time.perf_counter()
    spectrum, state = spectrum_from(args, three_d=args.Kz > 0)
    t1 = time.perf_counter()
    try:
        vals = spectrum.eigenvalues(args.K, args.Kz, nev=args.nev, target=args.target)
    except ShiftError:
        vals = None         # a singular shifted operator: the leading eigenvalue moves the target
    lead_error = None
    try:
        # Spectrum.leading: the package's one leading-eigenvalue policy; it moves the target
        # right while an eigenvalue computed lies less than SAFE_MARGIN left of it.
        lead = spectrum.leading(args.K, args.Kz, nev=args.nev, target=args.target, vals=vals)
    except SolverError as exc:
        if vals is None:
            raise
        lead, lead_error = None, exc
    if lead_error is not None:
        raise lead_error    # no leading eigenvalue: an error, not a record without one
    if vals is None:
        vals = spectrum.eigenvalues(args.K, args.Kz, nev=args.nev, target=lead.target)
    moved = lead is not None and lead.target != args.target
    if moved:
        print(f"note: target {args.target:g} moved to {lead.target:g} for the leading "
              "eigenvalue (it must lie right of every eigenvalue computed)", file=sys.stderr)
    record = {"K": args.K, "Kz": args.Kz, **point_record(args, state),
              "eigenvalues": [e.as_dict() for e in vals],
              "leading": ({"re": lead.re, "im": lead.im, "error_estimate": lead.error_estimate,
                           "cells": lead.cells, "unconverged_above": lead.unconverged_above,
                           "target": lead.target, "true_residual": lead.true_residual,
                           "verdict": lead.verdict}
                          if lead else None),
              "runtime_s": time.perf_counter() - t1,
              "solver": {"cells": args.cells, "degree": args.degree,
                         "grading": state.resolution.grading, "coarse_cells": args.cells // 2,
                         "linearisation": args.linearisation, "setup_s": t1 - t0}}
    if lead is not None:
        # the column mass balance of the leading mode (fem_granular.eigen.moving_surface)
        from fem_granular.eigen import leading_mass_record

        record["leading"].update(leading_mass_record(spectrum, lead, args.K, args.Kz, args.nev))
        record["solver"]["surface"] = spectrum.surface
    if getattr(args, "sensitivity", False):
        from fem_granular.eigen import sensitivity

        derivs = sensitivity(spectrum, args.K, Kz=args.Kz, nev=args.nev, target=lead.target)
        record["sensitivity"] = {k: {"re": v.real, "im": v.imag} for k, v in derivs.items()}
        record["runtime_s"] = time.perf_counter() - t1
    if args.json:
        emit_json(record)
    else:
        print(f"eigenvalues at M_t = {args.Mt:g}, Q_t = {args.Qt:g}, K = {args.K:g}"
              + (f", K_z = {args.Kz:g}" if args.Kz else "")
              + f" ({args.cells} cells, degree {args.degree}):")
        print("        Re Omega        Im Omega   error est.  converged  true residual")
        for e in vals:
            print(f"  {e.re:14.8f}  {e.im:14.8f}   {e.error_estimate:9.1e}  "
                  f"{'yes' if e.converged else 'NO ':9s}  {e.true_residual:9.1e}")
        if lead:
            where = "" if lead.cells == args.cells else f", resolved on {lead.cells} cells"
            # the one verdict (fem_granular.eigen.spectrum.verdict): neutral within the error
            print(f"  leading: {lead.re:.8f} {lead.im:+.8f}i ({lead.verdict}{where})")
        for name, d in record.get("sensitivity", {}).items():
            print(f"  dOmega/d{name}: {d['re']:.8g} {d['im']:+.8g}i")
    return 0


def cmd_dispersion(args):
    from fem_granular.chiefs import dispersion, k_grid

    Ks = k_grid(args.K)
    if args.png is not None:     # an empty --png is refused, not ignored
        from fem_granular.core.files import check_output

        check_output(args.png, (".png",), what="--png")
    t0 = time.perf_counter()
    spectrum, state = spectrum_from(args)
    result = dispersion(spectrum, Ks, nev=args.nev, target=args.target)
    record = {**point_record(args, state), **result.as_dict(),
              "runtime_s": time.perf_counter() - t0,
              "solver": {"cells": args.cells, "degree": args.degree,
                         "grading": state.resolution.grading}}
    if args.png:
        from fem_granular.core.plotting import plot_dispersion

        plot_dispersion(result, args.png, title=f"$M_t$ = {args.Mt:g}, $Q_t$ = {args.Qt:g}")
    if args.json:
        emit_json(record)
    else:
        dom = result.dominant
        print(f"dispersion at M_t = {args.Mt:g}, Q_t = {args.Qt:g}: {len(Ks)} wavenumbers")
        for c in result.chiefs:
            print(f"  chief ({c.set}, {c.kind}) at K = {c.K:.6f}: Omega = {c.re:.8f} {c.im:+.8f}i")
        if dom:
            print(f"  dominant: set {dom.set} at K = {dom.K:.6f}, Omega_r = {dom.re:.8f} "
                  f"({dom.verdict})")
        for note in result.notes:
            print(f"  note: {note}")
    return 0
