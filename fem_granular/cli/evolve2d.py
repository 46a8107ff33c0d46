"""`fem-granular evolve --dim 2`: the nonlinear (X, Y) layer with its free surface moving.

The layer runs on the real PETSc build (Debian's dolfinx_mpc is real only); the command line
starts on the complex one, so `main` hands a --dim 2 run to a fresh interpreter on the real
build before MPI starts (cli.launch: exec, under mpirun in every rank; a subprocess when
main() is called in a running Python). That process asks a complex one for the Fourier
route's eigenvalue at the box's K_x (fem_granular.eigen.fourier_point) and integrates.
"""

from __future__ import annotations

import contextlib
import math
import sys
from pathlib import Path

from fem_granular.cli.args import EXIT_NUMERICAL, emit_json, material_from, report_error, resolution_from
from fem_granular.core import InputError, SolverError


def wants_real(args) -> bool:
    return getattr(args, "dim", 1) == 2


def box_from(args) -> tuple[float, float]:
    """(period L, the box's fundamental wavenumber) from --L, or --K with --waves."""
    if args.L is not None and args.K is not None:
        raise InputError("give either --L or --K (with --waves), not both")
    if args.L is None and args.K is None:
        raise InputError("--dim 2 needs the box: --L (its period) or --K (a wavenumber, with "
                         "--waves wavelengths in the box)")
    waves = args.waves
    if not (isinstance(waves, int) and 1 <= waves <= 64):
        raise InputError(f"--waves must be an integer from 1 to 64, got {waves!r}")
    if args.L is not None:
        if not (math.isfinite(args.L) and args.L > 0):
            raise InputError(f"--L must be a positive number, got {args.L!r}")
        return float(args.L), 2 * math.pi / float(args.L)
    if not (math.isfinite(args.K) and args.K > 0):
        raise InputError(f"--K must be a positive number, got {args.K!r}")
    length = waves * 2 * math.pi / float(args.K)
    return length, 2 * math.pi / length


def cmd_evolve2d(args) -> int:
    from mpi4py import MPI

    from fem_granular.core.budget import check_layer
    from fem_granular.core.files import check_output, locked_directory
    from fem_granular.evolve.layer2d_run import LayerConfig, check_config

    if args.surface != "moving":
        raise InputError("--surface flat: the (X, Y) layer's surface moves with it (a lid held "
                         "at Y = 1 lets mass through it and has no time-dependent problem)")
    if getattr(args, "top", "force-balance") != "force-balance":
        raise InputError(f"--top {args.top}: the (X, Y) layer is written for the paper's force "
                         "balance at the surface only")
    length, K_box = box_from(args)
    resolution = resolution_from(args, eigen=True)
    material = material_from(args)
    nx = args.nx if args.nx is not None else 8 * max(1, round(length * K_box / (2 * math.pi)))
    out = check_output(Path(args.out), what="--out", directory=True)
    check_layer(nx, resolution.cells, resolution.degree, args.max_steps)
    t_end = args.t_end if args.t_end is not None else 50.0
    cfg = LayerConfig(Mt=args.Mt, Qt=args.Qt, length=length, nx=int(nx), material=material,
                      resolution=resolution, amplitude=args.amplitude, perturb=args.perturb,
                      seed=args.seed, t_end=t_end, tol=args.tol, max_steps=args.max_steps)
    check_config(cfg)                    # before any solve: bad input is one error line
    comm = MPI.COMM_WORLD
    if args.resume and not (out / "checkpoint.npz").exists():
        raise InputError(f"--resume: {out / 'checkpoint.npz'} does not exist")
    # One run per directory (rank 0 holds the lock; the other ranks learn whether it did).
    lock = locked_directory(out, "--out") if comm.rank == 0 else contextlib.nullcontext()
    failure = None
    try:
        if comm.rank == 0:
            lock.__enter__()
    except InputError as exc:
        failure = str(exc)
    failure = comm.bcast(failure, root=0)
    if failure:
        raise InputError(failure)
    try:
        return _run(args, cfg, out, K_box, resolution, material, comm)
    finally:
        if comm.rank == 0:
            lock.__exit__(None, None, None)


def _run(args, cfg, out, K_box, resolution, material, comm) -> int:
    from fem_granular.core.files import write_json
    from fem_granular.eigen.fourier_point import fourier_spectrum
    from fem_granular.evolve.layer2d_record import evolve_layer

    t_end = cfg.t_end
    fourier, failure = None, None
    if comm.rank == 0:
        try:
            f = fourier_spectrum(args.Mt, args.Qt, K_box, resolution, material)
            fourier = {"re": f["leading"][0], "im": f["leading"][1],
                       "error_estimate": f["leading"][2], "K": K_box, "cells": f["cells"]}
        except SolverError as exc:
            failure = str(exc)
    fourier, failure = comm.bcast((fourier, failure), root=0)
    if failure:
        raise SolverError(failure)
    from tqdm import tqdm

    with tqdm(total=t_end, unit="t", file=sys.stderr, disable=None if comm.rank == 0 else True,
              bar_format="{l_bar}{bar}| t = {n:.4g}/{total:.4g} [{elapsed}<{remaining}]") as bar:
        res = evolve_layer(cfg, out, resume=args.resume, progress=bar, fourier=fourier,
                           series=args.images)
    record = res["record"]
    if args.images and comm.rank == 0:
        from fem_granular.patterns.layer import write_images

        record["files"].update(write_images(out, res["frames"], title=f"M_t = {cfg.Mt:g}, "
                                                                      f"Q_t = {cfg.Qt:g}"))
    if comm.rank == 0:
        write_json(out / "result.json", record)
    if args.json:
        emit_json(record)
    elif comm.rank == 0:
        _summary(record, out)
    if record["outcome"] == "failed":
        report_error(f"the evolution failed at t = {record['t_final']:.6g}: "
                     f"{record['cause']} (the history up to there is in {out})")
        return EXIT_NUMERICAL
    return 0


def _summary(o: dict, out: Path):
    lin, f = o["eigenvalue_2d_linear"], o["eigenvalue_fourier"]
    print(f"(X, Y) layer at M_t = {o['Mt']:g}, Q_t = {o['Qt']:g}, L = {o['L']:.6g} "
          f"({o['nx']} cells in X, {o['dofs']} dofs, {o['ranks']} rank(s)): {o['outcome']}"
          + (f" ({o['cause']})" if o["outcome"] == "failed" else ""))
    print(f"  eigenvalue at K_x = {o['K_box']:.6g}: linearised 2D {lin['re']:.8g} "
          f"{lin['im']:+.8g}i, Fourier {f['re']:.8g} {f['im']:+.8g}i")
    if o["growth_rate_fit"] is not None:
        print(f"  fitted rate {o['growth_rate_fit']:.8g} over t in "
              f"[{o['fit_window'][0]:.4g}, {o['fit_window'][1]:.4g}]")
    print(f"  {o['steps']} steps ({o['integrator']['type']}), {o['runtime_s']:.1f} s; energy "
          f"residual {o['energy_residual_max']:.1e}, mass drift {o['mass_drift']:.1e}")
    print(f"  files in {out}")
    for w in o["warnings"]:
        print(f"  warning: {w}")
