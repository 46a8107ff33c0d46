# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 8: the stability diagram in the $(M_t, Q_t)$ plane
#
# Contours of $\Omega_r$ of the two chief eigenvalues over $2 \le M_t \le 5.5$,
# $10 \le Q_t \le 140$ (paper, section 4, figure 8): set L (the leading eigenvalue at
# $K_x = 0$ where that is a local maximum of $\Omega_r(K_x)$; thick grey) and set S (the
# largest local maximum at $K_x > 0$; thin blue), each drawn only where it exists. The
# paper's curves are located by root finding between grid neighbours
# (fem_granular.diagram.curves), not read off the grid: the zero contours of L-C (thick)
# and S-C (thin), the L/S divide (thin dashed), the curve where set S begins (heavy dashed)
# and the edge of the zone where only set S exists (heavy dash-dotted). Points A and B and
# the critical points the paper quotes in section 4 are marked and compared in a table
# (fem_granular.studies.stability_diagram).
#
# Run: `.venv/bin/python demos/fig08_stability_diagram.py [--out results/]`. The first run
# computes the 15 x 27 grid and about 150 grid edges' curve points (`mpirun -n 2 fem-granular
# diagram` when mpirun is there, else serially), the M_t = 3.35 neutral line, five
# reference checks on 48 cells and the short-wave points again with K_x <= 4: a few minutes
# on 2 cores. A repeated run reads every grid point, row and curve edge from OUT/cache
# (keyed by all its inputs). `--quick`: an 8 x 14 grid, curves to a 10x coarser tolerance.
# Part of `fem-granular reproduce`.
#
# Resolution: P4/P3 elements on 16 cells, grading 3 (fem_granular.core.parameters.SWEEP_RESOLUTION);
# each chief carries the error estimate of its value against half the cells, and the chiefs
# at five points and three curve points are computed again on 48 cells in this run
# (self-convergence, printed below).

# +
import time
from pathlib import Path

from fem_granular.core import files, paper
from fem_granular.diagram import ACCURACY, Diagram, plot_fig08, write_outputs
from fem_granular.studies import Session, run_scene
from fem_granular.studies import stability_diagram as study
from fem_granular.studies.verdicts import markdown, summary
# -


def scene(out: Path, session: Session, quick: bool = False) -> str:
    t_scene = time.perf_counter()
    workdir = out / "fig08_diagram"
    data = study.compute(session, quick=quick, cache_dir=out / "cache", ranks=2,
                         workdir=workdir)
    d = data["diagram"]
    workdir.mkdir(parents=True, exist_ok=True)
    write_outputs(d, workdir, ("diagram.json",))
    plot_fig08(d, out / "fig08_stability_diagram.png",
               paper=[(m, q, t) for m, q, t, _, _ in paper.FIG08_CRITICAL],
               title=f"Figure 8: stability diagram ({len(d.Mt)} x {len(d.Qt)} points)")
    files.write_csv(out / "fig08_stability_diagram.csv", Diagram.CSV_HEADER, d.csv_rows())
    return report(data, time.perf_counter() - t_scene)


# ## The report section
#
# What was computed and how well (data lines), the paper's critical points against our
# curves, and the verdicts.

def report(data, runtime) -> str:
    d, Mt, Qt = data["diagram"], data["Mt"], data["Qt"]
    st, cst, cset = d.stats, d.curves.get("curve_stats", {}), d.curves["curve_settings"]
    cur, pts = d.curves["curves"], d.curves["curve_points"]
    degree = d.resolution.degree
    lines = [
        "## Figure 8: stability diagram", "",
        "![fig08](fig08_stability_diagram.png)", "",
        f"Data: `fig08_stability_diagram.csv` ({len(Mt)} x {len(Qt)} points, M_t "
        f"{Mt[0]:g}-{Mt[-1]:g}, Q_t {Qt[0]:g}-{Qt[-1]:g}); the located curves in "
        "`fig08_diagram/diagram.json` (\"curves\": L_zero, S_zero, divide, S_boundary, only_S; "
        "\"curve_points\" with each point's bracket, method and residual). "
        f"P{degree}/P{degree - 1} on {d.resolution.cells} cells, grading "
        f"{d.resolution.grading:g}; K_x scanned on [0, {d.search.K_max:g}] step "
        f"{d.search.K_step:g}, maxima to {d.search.xtol:g} in K_x.",
        f"Curves: located between grid neighbours on {cst.get('edges', 0)} grid edges "
        f"({cst.get('located', 0)} computed, {cst.get('cached', 0)} from the cache): zeros "
        "and L = S crossings by brentq, existence boundaries by bisection or, where the L "
        "chief appears or vanishes, by brentq on the L test's margin, to "
        f"{cset['xtol_Qt']:g} in Q_t along Q_t lines and {cset['xtol_Mt']:g} in M_t along "
        "M_t lines. Points (by brentq): " + ", ".join(
            f"{k} {len(v)} ({sum(p['method'] == 'brentq' for p in pts.get(k, []))})"
            for k, v in cur.items()) + ".",
        f"Time: grid and curves {data['grid_s']:.1f} s on {data['ranks']} rank(s) "
        f"({'mpirun' if data['parallel'] else 'serial'}; {st['computed']} points computed, "
        f"{st['cached']} from the cache); scene {runtime:.1f} s.",
        f"Self-convergence: every chief's Omega_r against half the cells "
        f"({d.resolution.cells // 2}): largest error estimate {d.max_error_estimate():.1e}; "
        f"target accuracy {ACCURACY:g}.",
    ]
    if data["checks"]:
        worst = max(c["max_diff"] for c in data["checks"])
        same = all(c["same_structure"] for c in data["checks"])
        lines.append(
            f"Against P{study.REFERENCE.degree} on {study.REFERENCE.cells} cells at "
            + ", ".join(f"({c['Mt']:g}, {c['Qt']:g})" for c in data["checks"])
            + f": largest |Delta Omega_r| of the chiefs {worst:.1e}; the same chiefs exist on "
            f"both meshes at {'every point' if same else 'NOT every point'}.")
    if data["curve_checks"]:
        lines.append("Curve points located again on 48 cells: " + "; ".join(
            f"{c['curve']} at M_t = {c['Mt']:g}: Q_t {c['Qt']:.4f} vs {c['Qt_ref']:.4f} "
            f"(|Delta| {abs(c['Qt'] - c['Qt_ref']):.1e})" for c in data["curve_checks"]) + ".")
    if d.failures():
        lines.append(f"**Failed points ({len(d.failures())}):** " + "; ".join(
            f"({f['Mt']:g}, {f['Qt']:g}): {f['error']}" for f in d.failures()))
    lines += [f"Note (curves): {note}" for note in d.curves.get("curve_notes", [])[:5]]
    for name, text in (("S_boundary", "set S begins"), ("only_S", "only set S exists")):
        c = cur[name]
        lines.append(f"Curve where {text}: {len(c)} located points" + (
            f", M_t {min(p[0] for p in c):.3f}-{max(p[0] for p in c):.3f}, "
            f"Q_t {min(p[1] for p in c):.2f}-{max(p[1] for p in c):.2f}."
            if c else " (none in this range)."))
    verdicts = study.verdicts(data)
    return "\n".join(lines + [
        "", "Critical points the paper quotes (diamonds in the figure; B is one of them). The "
        "entries from figs 10-11 (a', b', ...) are the Q_t or M_t of the curves the paper "
        "drew at each stage (its captions), not located events, so no tolerance is stated:",
        "", markdown(study.critical_points(data), digits=5), "",
        "Section 4 on figure 8, and our checks of the diagram:", "",
        markdown(verdicts), "", summary(verdicts) + "."])


if __name__ == "__main__":
    run_scene(scene)
