"""`fem-granular evolve`: the nonlinear evolution of the layer (K_x = 0) from its base state."""

from fem_granular.cli.args import EXIT_NUMERICAL, add_material_args, add_point_args, add_resolution_args, emit_json, material_from, report_error, resolution_from
from fem_granular.core.argtypes import finite_float, integer
from fem_granular.core import InputError

ORDER = 90


def register(sub):
    p = sub.add_parser("evolve", help="integrate the nonlinear 1D layer in time from its base "
                                      "state plus a perturbation (PETSc TS)")
    add_point_args(p)
    add_material_args(p)
    add_resolution_args(p)
    p.add_argument("--surface", choices=("moving", "flat"), default="moving",
                   help="the free surface moves with the layer (the only one that conserves "
                        "mass; 'flat' is refused)")
    p.add_argument("--amplitude", type=finite_float, default=1e-4,
                   help="L2 norm of the initial departure in (logit v, log T*) (1e-4)")
    p.add_argument("--perturb", choices=("mode", "random"), default="mode",
                   help="leading moving-surface K_x = 0 mode, or smooth random (mode)")
    p.add_argument("--seed", type=integer, default=0, help="seed of --perturb random (0)")
    p.add_argument("--t-end", dest="t_end", type=finite_float, default=None,
                   help="final time in (H/g)^(1/2) (default: 12 / |Re Omega| of the leading "
                        "mode, within [20, 2e4])")
    p.add_argument("--tol", type=finite_float, default=1e-6,
                   help="relative error tolerance of the adaptive steps; absolute: tol * "
                        "amplitude (1e-6)")
    p.add_argument("--max-steps", dest="max_steps", type=integer, default=100_000,
                   help="stop after this many steps (100000)")
    p.add_argument("--resume", action="store_true",
                   help="continue from OUT/checkpoint.npz (same parameters)")
    p.add_argument("--no-images", dest="images", action="store_false",
                   help="history and checkpoint only (no XDMF/VTX, PNG, GIF)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    g = p.add_argument_group("the (X, Y) layer (--dim 2)")
    g.add_argument("--dim", type=integer, choices=(1, 2), default=1,
                   help="1: the K_x = 0 layer in its mass coordinate (default); 2: the layer "
                        "in (X, Y), periodic in X, its free surface moving")
    g.add_argument("--L", type=finite_float, default=None, help="the box's period in X (units of H)")
    g.add_argument("--K", type=finite_float, default=None,
                   help="a wavenumber K_x: the box holds --waves of its wavelengths")
    g.add_argument("--waves", type=integer, default=1, help="wavelengths 2 pi / K in the box (1)")
    g.add_argument("--nx", type=integer, default=None, help="cells in X (8 per wavelength)")
    p.set_defaults(func=cmd_evolve, real_petsc=_two_d)


def _two_d(args) -> bool:
    return args.dim == 2


def cmd_evolve(args):
    if args.dim == 2:
        from fem_granular.cli.evolve2d import cmd_evolve2d

        return cmd_evolve2d(args)
    given = [f"--{n}" for n in ("L", "K", "nx") if getattr(args, n) is not None]
    if given or args.waves != 1:
        raise InputError(f"{', '.join(given or ['--waves'])}: the box options need --dim 2")
    from fem_granular.core.files import check_output, locked_directory
    from fem_granular.evolve import EvolveConfig, check_config, check_resume

    if args.surface != "moving":
        raise InputError("--surface flat: the evolution needs the moving surface (a lid held "
                         "at Y = 1 lets mass through it and has no time-dependent problem)")
    if getattr(args, "top", "force-balance") != "force-balance":
        raise InputError(f"--top {args.top}: the evolution is written for the paper's force "
                         "balance at the surface only (forms/lagrangian.py)")
    resolution = resolution_from(args, eigen=True)
    material = material_from(args)
    out = check_output(args.out, what="--out", directory=True)
    if args.Mt <= 0 or args.Qt <= 0:
        raise InputError("--Mt and --Qt must be positive")
    cfg = EvolveConfig(Mt=args.Mt, Qt=args.Qt, material=material, resolution=resolution,
                       amplitude=args.amplitude, t_end=args.t_end, perturb=args.perturb,
                       seed=args.seed, tol=args.tol, max_steps=args.max_steps)
    check_config(cfg)
    # One run per directory, held to the last file (result.json): a second run into the
    # same --out is refused at once, not left to mix its files with this one's.
    with locked_directory(out, "--out"):
        if args.resume:
            if not (out / "checkpoint.npz").exists():
                raise InputError(f"--resume: {out / 'checkpoint.npz'} does not exist")
            check_resume(out, cfg)      # damaged, or another run's: refused before any work
        return _run(args, cfg, out)


def _run(args, cfg, out):
    import sys

    from tqdm import tqdm

    from fem_granular.core.files import write_json
    from fem_granular.evolve import evolve

    with tqdm(total=args.t_end, unit="t", file=sys.stderr, disable=None,
              bar_format="{l_bar}{bar}| t = {n:.4g}/{total:.4g} [{elapsed}<{remaining}]") as bar:
        record = evolve(cfg, out, resume=args.resume, progress=bar, images=args.images)
    write_json(out / "result.json", record)
    if args.json:
        emit_json(record)
    else:
        _summary(args, record, out)
    if record["outcome"] == "failed":
        # A numerical failure is an error, not an answer; the run up to it stays in the files.
        report_error(f"the evolution failed at t = {record['final_state']['t']:.6g}: "
                     f"{record['cause']} (the history up to there is in {out})")
        return EXIT_NUMERICAL
    return 0


def _summary(args, o, out):
    m, f = o["eigenvalue_moving_surface"], o["eigenvalue_flat_surface"]
    print(f"evolution at M_t = {args.Mt:g}, Q_t = {args.Qt:g}: {o['outcome']}"
          + (f" ({o['cause']})" if o["outcome"] == "failed" else "")
          + (f" ({o['reason']})" if o["outcome"] == "undecided" else "")
          + (f", period {o['period']:.6g}" if o["outcome"] == "periodic" else "")
          + (f", norm ratio {o['norm_ratio']:.6g}" if o.get("norm_ratio") is not None else ""))
    print(f"  leading vertical K_x = 0 eigenvalue: moving surface {m['re']:.8g} {m['im']:+.8g}i, "
          f"flat surface {f['re']:.8g} {f['im']:+.8g}i")
    if o["shear_modes_flat_surface"]:
        s = o["shear_modes_flat_surface"][0]
        print(f"  leading U-shear mode (flat surface; no vertical motion): {s['re']:.8g} "
              f"{s['im']:+.8g}i")
    if o["growth_rate_fit"] is not None:
        print(f"  fitted rate {o['growth_rate_fit']:.8g} over t in "
              f"[{o['fit_window'][0]:.4g}, {o['fit_window'][1]:.4g}]")
    i = o["integrator"]
    print(f"  {o['steps']} steps to t = {o['final_state']['t']:.6g} ({i['type']}, rtol "
          f"{i['rtol']:.3g}, atol {i['atol']:.3g}), {o['runtime_s']:.1f} s; energy residual "
          f"{o['energy_residual_max']:.1e}, mass drift {o['mass_drift']:.1e}")
    print(f"  files in {out}")
    for w in o["warnings"]:
        print(f"  warning: {w}")
