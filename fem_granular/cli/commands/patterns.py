"""`fem-granular pattern` and `fem-granular surface`: eigenvector patterns as PNG (and XDMF)."""

import math
import time
from pathlib import Path

from fem_granular.cli.args import add_eigen_args, add_material_args, add_point_args, add_resolution_args, emit_json, point_record, spectrum_from
from fem_granular.core.argtypes import finite_float, positive_int
from fem_granular.core import InputError, SolverError

ORDER = 40
FIELD_CHOICES = ("v", "V", "T", "U")
PATTERN_CHOICES = ("stripes", "squares", "hexagons")


def register(sub):
    p = sub.add_parser("pattern", help="one field of the leading mode in the (X, Y) plane, to PNG")
    add_point_args(p)
    p.add_argument("--K", type=finite_float, required=True, help="wavenumber K_x >= 0")
    p.add_argument("--field", choices=FIELD_CHOICES, default="v",
                   help="v (solids fraction, dark = dense), V, T or U (v)")
    p.add_argument("--out", required=True, help="the PNG file to write")
    p.add_argument("--xdmf", default=None, help="also write the 2D field to FILE.xdmf (+ .h5)")
    p.add_argument("--vtx", default=None,
                   help="also write the 2D field to DIR.bp with ADIOS2 (dolfinx io.VTXWriter; "
                        "Debian 13 and later)")
    p.add_argument("--nx", type=positive_int, default=160, help="cells of the (X, Y) mesh in X (160)")
    p.add_argument("--ny", type=positive_int, default=120, help="cells of the (X, Y) mesh in Y (120)")
    add_material_args(p)
    add_resolution_args(p)
    add_eigen_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_pattern)

    p = sub.add_parser("surface", help="stripes, squares or hexagons of the dominant mode, top view")
    add_point_args(p)
    p.add_argument("--pattern", choices=PATTERN_CHOICES, required=True,
                   help="1, 2 or 3 superposed modes (0; 0, 90; 0, 60, 120 degrees)")
    p.add_argument("--out", required=True, help="the PNG file to write")
    p.add_argument("--K", type=finite_float, default=None,
                   help="wavenumber (default: the dominant one of a dispersion scan)")
    p.add_argument("--scan", default="0:4:0.05",
                   help="K grid of the dispersion scan, start:stop:step or list (0:4:0.05)")
    p.add_argument("--radius", type=finite_float, default=4.0,
                   help="container radius in wavelengths of the mode (4)")
    add_material_args(p)
    add_resolution_args(p)
    add_eigen_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_surface)


def _check_outputs(args, names):
    """Every output path of the command, checked before any work (exit 2 if unwritable)."""
    from fem_granular.core.files import check_output

    suffix = {"out": ".png", "xdmf": ".xdmf", "vtx": ".bp"}
    paths = []
    for name in names:
        path = getattr(args, name, None)
        if path is not None:
            check_output(path, (suffix[name],), what=f"--{name}", directory=name == "vtx")
            paths.append(Path(path).resolve())
    if len(set(paths)) < len(paths):
        raise InputError("the output paths must differ from each other")


def _eigen_record(e):
    return {"re": e.re, "im": e.im, "error_estimate": e.error_estimate, "converged": e.converged,
            "true_residual": e.true_residual, "verdict": e.verdict}


def _leading_with_vector(spectrum, K, args):
    e = spectrum.leading(K, nev=args.nev, target=args.target, vectors=True)
    if e.mode is None or e.mode.vector is None:
        raise SolverError(f"no eigenvector for the leading eigenvalue at K = {K:g}")
    return e


def cmd_pattern(args):
    from fem_granular import patterns

    from fem_granular.core.budget import check_mesh_2d, check_wavenumber

    check_wavenumber(args.K, "--K")
    check_mesh_2d(args.nx, args.ny, "the (X, Y) pattern mesh")
    _check_outputs(args, ("out", "xdmf", "vtx"))
    if args.vtx:
        patterns.require_vtx()
    t0 = time.perf_counter()
    spectrum, state = spectrum_from(args)
    e = _leading_with_vector(spectrum, args.K, args)
    pat = patterns.vertical_pattern(e.mode, args.K, args.field, nx=args.nx, ny=args.ny,
                                    error_estimate=e.error_estimate)
    title = (f"{pat.label} at $M_t$ = {args.Mt:g}, $Q_t$ = {args.Qt:g}, $K_x$ = {args.K:g}\n"
             f"$\\Omega$ = {e.re:.5f} {e.im:+.5f}i ({pat.kind})")
    # The ParaView files first, the image last: a failed write leaves no partial set.
    written = []
    try:
        if args.xdmf:
            written += [pat.write_xdmf(args.xdmf), Path(args.xdmf).with_suffix(".h5")]
        if args.vtx:
            written.append(patterns.write_vtx(pat, args.vtx))
        patterns.render_vertical([pat], args.out, titles=[title], ncols=1)
    except BaseException:
        _remove(written)
        raise
    cores = patterns.profile_cores(pat.Y, pat.profile)
    record = {**point_record(args, state), "K": args.K, "field": args.field,
              "eigenvalue": _eigen_record(e), "kind": pat.kind,
              "asymmetry": pat.asymmetry(),
              "cores": [{"Y": y, "value": v} for y, v in cores],
              "png": str(args.out), "xdmf": args.xdmf, "vtx": args.vtx,
              "runtime_s": time.perf_counter() - t0}
    if pat.eta is not None:      # moving surface: the displacement the image draws
        record["eta"] = {"re": pat.eta.real, "im": pat.eta.imag}
    if args.json:
        emit_json(record)
    else:
        print(f"{pat.label} pattern at M_t = {args.Mt:g}, Q_t = {args.Qt:g}, K_x = {args.K:g}: "
              f"Omega = {e.re:.8f} {e.im:+.8f}i (error estimate {e.error_estimate:.1e}, {pat.kind}, "
              f"{e.verdict})")
        print(f"  asymmetry about x/2lambda = 0.5: {record['asymmetry']:.1e}; cores along Y: "
              + ", ".join(f"Y = {y:.3f} ({'+' if v > 0 else '-'})" for y, v in cores))
        print(f"  wrote {args.out}" + "".join(f" and {f}" for f in (args.xdmf, args.vtx) if f))
    return 0


def _remove(paths):
    import shutil

    for path in paths:
        path = Path(path)
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        elif path.exists():
            path.unlink()


def cmd_surface(args):
    from fem_granular import patterns
    from fem_granular.core.budget import check_wavenumber
    from fem_granular.chiefs import dispersion, k_grid

    if args.K is not None:
        check_wavenumber(args.K, "--K")
    # The container holds between a tenth and a hundred wavelengths: below, the image shows
    # no pattern at all; above, the pattern is finer than a pixel.
    if not 0.1 <= args.radius <= 100.0:
        raise InputError(f"--radius must lie in [0.1, 100] wavelengths, got {float(args.radius)!r}")
    _check_outputs(args, ("out",))
    grid = k_grid(args.scan) if args.K is None else None
    t0 = time.perf_counter()
    spectrum, state = spectrum_from(args)
    note = None
    if args.K is None:
        result = dispersion(spectrum, grid, nev=args.nev, target=args.target)
        dom = result.dominant
        if dom is None:
            raise SolverError(f"no chief eigenvalue on the scan {args.scan}: "
                              + "; ".join(result.notes or ["widen --scan"]))
        K, source = dom.K, f"dominant ({dom.set}, {dom.kind}) on the scan {args.scan}"
    else:
        K, source = args.K, "given"
    shear = []
    if K == 0.0:
        # At K = 0 the leading eigenvalue may be a U-shear mode (U alone, v' = 0), which
        # does not move the surface: the layer mode is the leading vertical one.
        from fem_granular.eigen import leading_layer_mode

        e, shear = leading_layer_mode(spectrum, nev=args.nev, target=args.target)
        note = ("the layer mode (K = 0, the leading vertical mode: v' != 0) has no horizontal "
                "structure: the surface is uniform")
        if shear and shear[0].re > e.re:
            note += (f"; a U-shear mode (U alone, v' = 0) lies above it at "
                     f"Omega = {shear[0].re:.6g} and is not drawn")
    else:
        e = _leading_with_vector(spectrum, K, args)
    radius = args.radius * 2 * math.pi / K if K > 0 else None
    surf = patterns.surface_pattern(e.mode, K, args.pattern, radius=radius,
                                    error_estimate=e.error_estimate)
    angles = ", ".join(f"{a:g}" for a in surf.directions)
    title = (f"{args.pattern} ({angles} deg) at $M_t$ = {args.Mt:g}, $Q_t$ = {args.Qt:g}, "
             f"$K$ = {K:.4g}\n$\\Omega$ = {e.re:.5f} {e.im:+.5f}i"
             + (", moving surface" if surf.drawn == "eta" else ""))
    patterns.render_surface(surf, args.out, title=title)
    record = {**point_record(args, state), "pattern": args.pattern, "K": K, "K_source": source,
              "directions_deg": list(surf.directions), "radius": surf.radius,
              "surface_amplitude": {"re": surf.amplitude.real, "im": surf.amplitude.imag},
              "drawn": surf.drawn, "eigenvalue": _eigen_record(e), "note": note, "png": str(args.out),
              "runtime_s": time.perf_counter() - t0}
    if K == 0.0:
        record["mode"] = "vertical"
        record["shear_modes"] = [{**_eigen_record(m), "mode": "U-shear"} for m in shear]
    if surf.eta is not None:
        record["eta"] = {"re": surf.eta.real, "im": surf.eta.imag}
    if args.json:
        emit_json(record)
    else:
        print(f"{args.pattern} at M_t = {args.Mt:g}, Q_t = {args.Qt:g}: K = {K:.6g} ({source}), "
              f"Omega = {e.re:.8f} {e.im:+.8f}i (error estimate {e.error_estimate:.1e}, "
              f"{e.verdict})")
        if note:
            print(f"  note: {note}")
        print(f"  wrote {args.out} (" + ("the moving surface's height eta" if surf.drawn == "eta"
                                          else "v' at the free surface") + ")")
    return 0
