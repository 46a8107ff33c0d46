"""`fem-granular base`: the base state at one operating point."""

import time

from fem_granular.cli.args import add_material_args, add_point_args, add_resolution_args, emit_json, material_from, resolution_from, top_from
from fem_granular.core.argtypes import unit_list
from fem_granular.core import SolverError

ORDER = 10

def register(sub):
    p = sub.add_parser("base", help="solve the base state at (M_t, Q_t)")
    add_point_args(p)
    add_material_args(p)
    add_resolution_args(p)
    p.add_argument("--at", type=unit_list, default=None,
                   help="comma-separated heights Y for the profiles (default: mesh nodes)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_base)


def cmd_base(args):
    from fem_granular.base import BaseStateSolver, error_estimate
    from fem_granular.base import estimate_warnings

    material = material_from(args)
    resolution = resolution_from(args)
    top = top_from(args)
    t0 = time.perf_counter()
    solver = BaseStateSolver(resolution, material, top=top)
    state = solver.solve(args.Mt, args.Qt, material)
    record = state.as_dict(at=args.at)
    record["error_estimate"] = None
    if args.cells >= 2:
        coarse = BaseStateSolver(resolution.with_cells(resolution.cells // 2), material, top=top)
        try:
            record["error_estimate"] = error_estimate(state, coarse.solve(args.Mt, args.Qt, material))
            record["warnings"] += estimate_warnings(state, record["error_estimate"])
        except SolverError as exc:
            record["warnings"].append(f"no error estimate: the solve on {args.cells // 2} "
                                      f"cells failed ({exc})")
    record["solver"]["setup_s"] = time.perf_counter() - t0 - state.runtime_s
    if args.json:
        emit_json(record)
    else:
        eb = record["energy_balance"]
        print(f"base state at M_t = {args.Mt:g}, Q_t = {args.Qt:g} "
              f"({args.cells} cells, degree {args.degree})")
        print(f"  H = {record['H']:.6g} m  (H/d_p = {record['H_over_dp']:.8g}, C = {record['C']:.6g})")
        if "height" in record:
            h = record["height"]
            print(f"  top {top}: the surface is empty and the true height infinite; H is the "
                  f"height with a fraction {h['mass_fraction_above_H']:g} of the mass above it "
                  f"(scale height of the tail {h['scale_height_over_dp']:.4g} d_p)")
        print(f"  densest at Y = {record['v_max']['Y']:.4f}: v = {record['v_max']['v']:.6f}")
        print("        Y          v         T*")
        for Y, v, T in zip(record["Y"], record["v"], record["T"]):
            print(f"  {Y:8.4f} {v:10.6f} {T:10.6g}")
        # "wall loss": all the plate takes back (forms.constitutive.plate_energy_loss), so
        # the sentence adds up whatever terms the plate condition of forms/ holds.
        print(f"  energy: input {eb['input_flux']:.6g} = wall loss {eb['wall_loss']:.6g} + "
              f"dissipation {eb['dissipation']:.6g} (imbalance {eb['relative_imbalance']:.1e}; "
              "wall loss: all the plate takes back)")
        for w in record["warnings"]:
            print(f"  warning: {w}")
        print(f"  mass residual {record['mass_residual']:.1e}; "
              f"{record['solver']['newton_iterations']} Newton iterations, "
              f"{record['solver']['runtime_s'] * 1e3:.1f} ms")
    return 0
