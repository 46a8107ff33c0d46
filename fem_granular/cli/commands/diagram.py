"""`fem-granular neutral` (critical Q_t along one M_t) and `fem-granular diagram` (the
stability map of fig 8, parallel under mpirun, cached and resumable)."""

import sys
import time

from fem_granular.cli.args import add_material_args, add_resolution_args, add_surface_arg, emit_json, material_from, resolution_from, top_from
from fem_granular.core.argtypes import finite_float
from fem_granular.core import InputError, SolverError

ORDER = 30

# The paper's critical values (section 4, text), for comparison in the output.
PAPER = {
    4.75: {"crossings": [{"Qt": 51.31, "set": "S"}], "mode_changes": [{"Qt": 126.45, "from": "S", "to": "L"}]},
    3.35: {"crossings": [{"Qt": 26.24, "set": "L"}], "mode_changes": [{"Qt": 30.32, "from": "L", "to": "S"}]},
    2.75: {"crossings": [{"Qt": 15.74, "set": "L"}], "mode_changes": []},
}


def add_search_args(p):
    from fem_granular.chiefs import KSearch

    d = KSearch()
    g = p.add_argument_group("wavenumber search (S chief)")
    g.add_argument("--K-max", dest="K_max", type=finite_float, default=d.K_max,
                   help=f"scan K_x over [0, K_max], extended while Omega_r rises ({d.K_max:g})")
    g.add_argument("--K-step", dest="K_step", type=finite_float, default=d.K_step,
                   help=f"scan step; Brent refines each maximum ({d.K_step:g})")
    g.add_argument("--method", choices=("newton", "scan"), default=d.method,
                   help="chiefs and roots by Newton with exact derivatives, continued from "
                        "the neighbouring point (newton, the default), or by the K scan "
                        "with Brent and brentq at every point (scan, the reference)")


def search_from(args):
    from fem_granular.chiefs import KSearch

    return KSearch(K_max=args.K_max, K_step=args.K_step, K_limit=max(32.0, args.K_max),
                   method=args.method)


def qt_range(text: str):
    try:
        a, b = (float(x) for x in text.split(":"))
    except ValueError:
        raise InputError(f"bad --Qt-range {text!r}: use LOW:HIGH, e.g. 5:150") from None
    import math

    if not (math.isfinite(a) and math.isfinite(b)) or a <= 0 or b <= a:
        raise InputError(f"bad --Qt-range {text!r}: need 0 < LOW < HIGH")
    return a, b


def output_files(text: str) -> tuple:
    """--files: the output names (fem_granular.diagram.figure.OUTPUT_NAMES) it selects."""
    from fem_granular.diagram import OUTPUT_NAMES

    by_kind = {name.rsplit(".", 1)[1]: name for name in OUTPUT_NAMES}
    kinds = [k.strip() for k in text.split(",") if k.strip()]
    bad = [k for k in kinds if k not in by_kind]
    if bad or not kinds:
        raise InputError(f"bad --files {text!r}: use a comma list of {', '.join(by_kind)}")
    return tuple(name for kind, name in by_kind.items() if kind in kinds)


def register(sub):
    from fem_granular.core import SWEEP_RESOLUTION as r

    p = sub.add_parser("neutral", help="Q_t where the dominant eigenvalue crosses zero and "
                                       "where L and S exchange dominance, at fixed M_t")
    add_qt_line_args(p, 1e-4)
    add_material_args(p)
    add_resolution_args(p, r)
    add_search_args(p)
    add_surface_arg(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_neutral)

    p = sub.add_parser("diagram", help="stability diagram on an (M_t, Q_t) grid (fig 8); run "
                                       "under mpirun for parallel rows")
    p.add_argument("--Mt", default="2:5.5:0.25", help="M_t grid start:stop:step or list")
    p.add_argument("--Qt", default="10:140:5", help="Q_t grid start:stop:step or list")
    p.add_argument("--out", required=True, help="directory for diagram.csv/.json, fig08.png")
    p.add_argument("--cache", default=None,
                   help="directory of the per-point cache (default OUT/cache)")
    p.add_argument("--no-cache", action="store_true", help="compute every point afresh")
    p.add_argument("--no-roots", action="store_true",
                   help="skip root finding of the neutral and dividing points per row")
    p.add_argument("--xtol", type=finite_float, default=None,
                   help="root tolerance in Q_t of the rows' roots and of the curves (default "
                        "1e-3 for the rows, 1e-4 for the curves; the curves' M_t tolerance "
                        "is a tenth of theirs)")
    p.add_argument("--no-curves", action="store_true",
                   help="skip locating the curves of fig 8 (zero contours of L-C and S-C, the "
                        "L/S divide, the set-S boundary, the only-S zone) by root finding "
                        "between grid neighbours: diagram.json then has empty \"curves\"")
    p.add_argument("--files", default="csv,json,png",
                   help="which outputs to write in OUT: a comma list of csv, json, png "
                        "(diagram.csv, diagram.json, fig08.png; default all three)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_material_args(p)
    add_resolution_args(p, r)
    add_search_args(p)
    add_surface_arg(p)
    p.add_argument("--json", action="store_true", help="print a JSON summary")
    p.set_defaults(func=cmd_diagram)


def _only_rank0_reports(fn):
    """Under mpirun every rank runs the command; only rank 0 prints an error line."""

    def wrapped(args):
        try:
            return fn(args)
        except Exception:
            from mpi4py import MPI

            if MPI.COMM_WORLD.Get_rank() != 0:
                import os

                sys.stderr = open(os.devnull, "w")
            raise

    return wrapped


def add_qt_line_args(p, xtol: float):
    """--Mt and the Q_t line searched along it (`qt_line_from` reads them)."""
    p.add_argument("--Mt", type=finite_float, required=True, help="mass holdup M_t > 0")
    p.add_argument("--Qt-range", dest="Qt_range", default="5:150",
                   help="Q_t interval LOW:HIGH scanned for brackets (5:150)")
    p.add_argument("--Qt-step", dest="Qt_step", type=finite_float, default=5.0,
                   help="bracketing scan step in Q_t (5)")
    p.add_argument("--xtol", type=finite_float, default=xtol,
                   help=f"root-finding tolerance in Q_t ({xtol:g})")


def qt_line_from(args) -> tuple:
    """(LOW, HIGH, the bracketing Q_t values) of --Mt, --Qt-range, --Qt-step and --xtol, checked:
    the Q_t line `neutral` and `wnl` search."""
    import numpy as np

    if not args.Mt > 0:
        raise InputError(f"--Mt must be positive, got {float(args.Mt)!r}")
    lo, hi = qt_range(args.Qt_range)
    if args.Qt_step <= 0 or (hi - lo) / args.Qt_step > 1000:
        raise InputError(f"--Qt-step must be positive and give at most 1000 steps, got "
                         f"{float(args.Qt_step)!r}")
    if not 0 < args.xtol < args.Qt_step:
        raise InputError("--xtol must lie between 0 and --Qt-step")
    n = int(np.floor((hi - lo) / args.Qt_step + 1e-9))
    Qts = list(lo + args.Qt_step * np.arange(n + 1))
    if Qts[-1] < hi - 1e-9:
        Qts.append(hi)
    return lo, hi, Qts


def cmd_neutral(args):
    lo, hi, Qts = qt_line_from(args)
    material = material_from(args)
    top_from(args, stability=True)   # the force balance only (the linear theory needs a top)
    resolution = resolution_from(args, eigen=True)
    search = search_from(args)
    from fem_granular.diagram import make_search
    from fem_granular.chiefs import neutral

    t0 = time.perf_counter()
    chief_search = make_search(resolution, material, search, surface=args.surface)
    result = neutral(chief_search, args.Mt, Qts, material, xtol=args.xtol)
    # the rule of `eig`: nothing is reported from chiefs that miss the accuracy
    spectrum = chief_search.spectrum
    accuracy = f"{spectrum.atol:g}" + (f" + {spectrum.rtol:g} |Omega|" if spectrum.rtol else "")
    result.check_converged(resolution, accuracy)
    record = {**result.as_dict(), "Qt_range": [lo, hi], "Qt_step": args.Qt_step,
              "parameters": material.as_dict(), "resolution": resolution.as_dict(),
              "search": search.as_dict(), "runtime_s": time.perf_counter() - t0}
    if args.surface != "flat":
        record["surface"] = args.surface
    paper = PAPER.get(args.Mt)
    # the paper's critical values are of the flat surface
    if paper is not None and material == type(material)() and args.surface == "flat":
        record["paper"] = paper
    if args.json:
        emit_json(record)
        return 0
    print(f"M_t = {args.Mt:g}, Q_t in [{lo:g}, {hi:g}] (brackets every {args.Qt_step:g}; "
          f"P{resolution.degree} on {resolution.cells} cells, {record['runtime_s']:.1f} s)")
    for c in result.crossings:
        print(f"  dominant crosses zero at Q_t = {c.Qt:.4f} (set {c.set}, K = {c.K:.4f})")
    for w, cs in result.set_crossings.items():
        for c in cs:
            print(f"  {w}-C eigenvalue crosses zero at Q_t = {c.Qt:.4f} (K = {c.K:.4f})")
    for m in result.mode_changes:
        print(f"  dominant set {m.from_set} -> {m.to_set} at Q_t = {m.Qt:.4f} ({m.kind})")
    if not result.crossings and not result.mode_changes:
        print("  no crossing of zero and no mode change in this range")
    for note in result.notes:
        print(f"  note: {note}")
    if "paper" in record:
        print(f"  paper: {paper}")
    return 0


@_only_rank0_reports
def cmd_diagram(args):
    import contextlib

    from fem_granular.core.files import locked_directory

    with contextlib.ExitStack() as held:
        # Rank 0 checks the outputs and holds the lock on --out for the whole run: a second
        # run into the same directory is refused at once (exit 2, naming this run's pid).
        def lock(out):
            held.enter_context(locked_directory(out, "--out"))

        return _diagram(args, lock)


def _diagram(args, lock):
    from pathlib import Path

    from mpi4py import MPI

    from fem_granular.diagram import check_writable, grid, sweep, write_outputs

    from fem_granular.core.budget import MAX_DIAGRAM_POINTS

    Mt = grid(args.Mt, "--Mt")
    Qt = grid(args.Qt, "--Qt")
    if Mt.size * Qt.size > MAX_DIAGRAM_POINTS:
        raise InputError(f"the diagram grid has {Mt.size} x {Qt.size} = {Mt.size * Qt.size:,} "
                         f"points, above the cap of {MAX_DIAGRAM_POINTS:,} "
                         "(fem_granular/budget.py): use a coarser grid")
    files = output_files(args.files)
    material = material_from(args)
    top = top_from(args, stability=True)
    resolution = resolution_from(args, eigen=True)
    search = search_from(args)
    if args.xtol is not None and not 0 < args.xtol <= 1.0:
        raise InputError(f"--xtol must lie in (0, 1], got {float(args.xtol)!r}")
    # Unwritable outputs fail now, before any computation (exit 2). Rank 0 checks (and
    # creates the directories) and locks --out; every rank raises, so none waits in the sweep.
    out = Path(args.out)
    cache = None if args.no_cache else Path(args.cache) if args.cache else out / "cache"
    problem = None
    if MPI.COMM_WORLD.Get_rank() == 0:
        try:
            check_writable(args.out, "--out")       # the text: an empty --out is refused
            if cache is not None:
                check_writable(cache, "--cache")
            lock(out)
        except InputError as exc:
            problem = str(exc)
    problem = MPI.COMM_WORLD.bcast(problem, root=0)
    if problem:
        raise InputError(problem)
    roots_xtol = {} if args.xtol is None else {"xtol": args.xtol}
    diagram = sweep(Mt, Qt, material, resolution, search, cache_dir=cache,
                    roots=not args.no_roots, progress=not args.no_progress,
                    surface=args.surface, top=top, **roots_xtol)
    if not args.no_curves:
        from fem_granular.diagram import XTOL, locate

        scale = {} if args.xtol is None else {"xtol_scale": args.xtol / XTOL}
        diagram.curves = locate(diagram, cache_dir=cache, comm=MPI.COMM_WORLD,
                                surface=args.surface, **scale).as_dict()
    if MPI.COMM_WORLD.Get_rank() != 0:
        return 0
    figure_notes = []
    paths = write_outputs(diagram, out, files, notes=figure_notes)
    st = diagram.stats
    summary = {"out": str(out), "files": [str(p) for p in paths], "points": len(Mt) * len(Qt),
               "Mt": [float(x) for x in Mt], "Qt": [float(x) for x in Qt],
               "max_error_estimate": diagram.max_error_estimate(),
               "failed": [{"Mt": f["Mt"], "Qt": f["Qt"], "error": f["error"]}
                          for f in diagram.failures()],
               "unconverged": diagram.unconverged(),
               "stats": st,
               "curves": {k: len(v) for k, v in diagram.as_dict()["curves"].items()}}
    if figure_notes:
        summary["notes"] = figure_notes
    if args.surface != "flat":
        summary["surface"] = args.surface
    for note in figure_notes:
        print(f"note: {note}", file=sys.stderr)
    if args.json:
        emit_json(summary)
    else:
        print(f"diagram: {len(Mt)} x {len(Qt)} points on {st['ranks']} rank(s) in "
              f"{st['runtime_s']:.1f} s ({st['computed']} computed, {st['cached']} from the "
              f"cache, {st['failed']} failed); largest chief error estimate "
              f"{summary['max_error_estimate']:.1e}")
        for p in paths:
            print(f"  wrote {p}")
    if summary["failed"]:
        f = summary["failed"][0]
        raise SolverError(f"{len(summary['failed'])} point(s) failed (their rows are in the "
                          f"outputs, empty); first at (M_t, Q_t) = ({f['Mt']:g}, {f['Qt']:g}): "
                          f"{f['error']}")
    if summary["unconverged"]:
        raise SolverError(unconverged_message(summary["unconverged"], resolution))
    return 0


def unconverged_message(found, resolution, shown: int = 4) -> str:
    """One line: how many points or roots of a diagram have chiefs that miss the accuracy,
    the first few of them, and the resolution to raise (the data are written, flagged)."""
    from fem_granular.diagram import ACCURACY

    where = ", ".join(f"({u['Mt']:g}, {u['Qt']:g}) {'+'.join(u['chiefs'])}" for u in found[:shown])
    more = f" and {len(found) - shown} more" if len(found) > shown else ""
    return (f"{len(found)} point(s) or root(s) have chiefs that miss the accuracy {ACCURACY:g} "
            f"on P{resolution.degree} with {resolution.cells} cells (written with converged "
            f"false): (M_t, Q_t) = {where}{more}: raise --cells (or --degree)")
