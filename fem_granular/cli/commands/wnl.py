"""`fem-granular wnl`: the amplitude equations at the stationary onset along one M_t (stripes,
squares, hexagons), each coefficient with its mesh-convergence estimate."""

import math

from fem_granular.cli.args import (add_material_args, add_resolution_args, emit_json, material_from,
                                   resolution_from, top_from)
from fem_granular.cli.commands.diagram import (add_qt_line_args, add_search_args, qt_line_from,
                                               search_from)
from fem_granular.core import InputError

ORDER = 35


def register(sub):
    from fem_granular.amplitude import RESOLUTION as r

    p = sub.add_parser("wnl", help="weakly nonlinear coefficients at the stationary onset along "
                                   "M_t: which pattern (stripes, squares, hexagons) near onset")
    add_qt_line_args(p, 1e-7)
    p.add_argument("--surface", choices=("moving", "flat"), default="moving",
                   help="free surface moving with the layer (the closed layer; default) or the "
                        "paper's lid held flat")
    p.add_argument("--theta", default="15:165:15",
                   help="angles (degrees) of the cross-coupling table, start:stop:step or a "
                        "comma list in (0, 180); 90 and 120 are always added (15:165:15)")
    add_material_args(p)
    add_resolution_args(p, r)
    add_search_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_wnl)


def thetas_from(text: str) -> tuple:
    from fem_granular.core.grids import parse_grid

    values = [float(x) for x in parse_grid(text, "--theta")]
    bad = [x for x in values if not 0 < x < 180]
    if bad:
        raise InputError(f"bad --theta {text!r}: every angle must lie in (0, 180) degrees")
    if len(values) > 180:
        raise InputError(f"bad --theta {text!r}: at most 180 angles")
    return tuple(sorted(set(values) | {90.0, 120.0}))


def cmd_wnl(args):
    lo, hi, Qts = qt_line_from(args)
    thetas = thetas_from(args.theta)
    material = material_from(args)
    top_from(args, stability=True)
    resolution = resolution_from(args, eigen=True)
    search = search_from(args)
    from fem_granular.amplitude import compute
    from fem_granular.diagram import ACCURACY

    record = compute(args.Mt, args.surface, resolution, material, Qts, search, args.xtol, thetas,
                     ACCURACY)
    record.update({"Qt_range": [lo, hi], "Qt_step": args.Qt_step, "search": search.as_dict()})
    if args.json:
        emit_json(record)
        return 0
    conv = record["convergence"]
    print(f"M_t = {args.Mt:g}, surface {args.surface}: stationary onset Q_tc = {record['Qt_c']:.6f}, "
          f"K_c = {record['K_c']:.6f} (P{resolution.degree} on {resolution.cells} cells; "
          f"estimates against {conv['coarse_cells']} cells; {record['runtime_s']:.1f} s)")
    print(f"  normalisation: {record['normalisation']}")
    print(f"  sigma1 = dOmega/dQ_t   {record['sigma1']:+.6e}  (+- {conv['sigma1']:.1e})")
    print(f"  g (stripes)            {record['landau_stripes']:+.6e}  (+- {conv['landau_stripes']:.1e})")
    print(f"  mu (hexagons)          {record['quadratic_hexagons']:+.6e}  "
          f"(+- {conv['quadratic_hexagons']:.1e})")
    for (th, g), (_, e) in zip(record["cross_coupling"], conv["cross_coupling"]):
        resonant = " (resonant triad: projected)" if math.isclose(th, 60) or math.isclose(th, 120) else ""
        print(f"  g({th:5.1f} deg)          {g:+.6e}  (+- {e:.1e}){resonant}")
    if record["amplitude_slope"] is not None:
        print(f"  stripes: A^2 = {record['amplitude_slope']:+.6e} (Q_t - Q_tc)")
    print(f"  prediction: {record['prediction']}, {record['bifurcation']}")
    for reason in record["reasons"]:
        print(f"    {reason}")
    for note in record["notes"]:
        print(f"  note: {note}")
    return 0
