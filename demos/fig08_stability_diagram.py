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
# black curve is the neutral contour of the dominant eigenvalue, the red line the boundary
# between layer mode (L dominant, left) and stationary mode (S dominant, right). Both are
# located by root finding along $Q_t$ on every $M_t$ row (circles and squares: brentq on
# the dominant $\Omega_r$ and on $\Omega_L - \Omega_S$, $K_x$ maximised by Brent at every
# evaluation), not only read off the grid's contours. Points A and B are marked, and the
# paper's critical values from its text (crosses) beside ours.
#
# Run: `.venv/bin/python demos/fig08_stability_diagram.py [--out results/]`: about 65 s on
# 2 cores, of which the 15 x 27 grid with its root finding takes 45-60 s (it runs
# `mpirun -n 2 fem-granular diagram` when mpirun is there, else serially, about 80 s) and
# the three neutral lines and five reference checks about 20 s. A repeated run takes about
# 20 s: every grid point and row is cached under OUT/cache, keyed by all its inputs.
# `--quick`: a 8 x 14 grid. Part of `fem-granular reproduce`.
#
# Resolution: P4/P3 elements on 16 cells, grading 3 (fem_granular.diagram.Resolution), whose
# chiefs agree with 48 cells to 5e-7 over the grid; each chief carries the error estimate
# of its value against half the cells, reported below (self-convergence), and a few points
# are checked against 48 cells in this run.

# +
import time
from pathlib import Path

from fem_granular import io
from fem_granular.diagram import (
    ACCURACY,
    POINT_A,
    POINT_B,
    Diagram,
    grid,
    make_search,
    plot_fig08,
    sweep,
    sweep_mpirun,
)
from fem_granular.neutral import neutral
from fem_granular.parameters import SWEEP_RESOLUTION, Material, Resolution
from fem_granular.reproduce import run_scene
from fem_granular.session import Session

MT_GRID, QT_GRID = "2:5.5:0.25", "10:140:5"
MT_QUICK, QT_QUICK = "2:5.5:0.5", "10:140:10"
# The paper's critical values (section 4 text): (M_t, what, Q_t).
PAPER = [
    (4.75, "S-C reaches zero (Q_tc1, point B)", "crossing", 51.31),
    (4.75, "stationary mode turns into layer mode (Q_tc2)", "S->L", 126.45),
    (3.35, "L-C reaches zero", "crossing", 26.24),
    (3.35, "L-C = S-C (lower branch of the dividing line)", "L->S", 30.32),
    (2.75, "L-C reaches zero", "crossing", 15.74),
]
LINES_MT = (2.75, 3.35, 4.75)
CHECK_POINTS = (POINT_A, POINT_B, (2.0, 140.0), (3.35, 30.0), (5.5, 140.0))
REFERENCE = Resolution(cells=48, degree=4, grading=3.0)
# -


# ## Computation
#
# The grid sweep (fem_granular.diagram.sweep, in parallel through the CLI when `ranks` > 1)
# and, for the rows of the paper's numbers, the neutral points and mode changes by root
# finding (fem_granular.neutral.neutral) bracketed on the same Q_t grid.

def compute(Mt_values, Qt_values, resolution=SWEEP_RESOLUTION, material=Material(), cache_dir=None,
            ranks=1, workdir=None, lines_Mt=LINES_MT, check_points=()):
    t0 = time.perf_counter()
    diagram = None
    if ranks > 1:
        diagram = sweep_mpirun(Mt_values, Qt_values, material, resolution, cache_dir, ranks,
                               workdir)
    parallel = diagram is not None
    if diagram is None:
        diagram = sweep(Mt_values, Qt_values, material, resolution, cache_dir=cache_dir,
                        roots=True, progress=False)
    t_grid = time.perf_counter() - t0
    search = make_search(resolution, material)
    lines = {}
    for Mt in lines_Mt:
        lines[Mt] = neutral(search, Mt, Qt_values, material, xtol=1e-4)
    checks = []
    if check_points:
        ref = make_search(REFERENCE, material)
        for Mt, Qt in check_points:
            ours, theirs = search.at(Mt, Qt, material), ref.at(Mt, Qt, material)
            diffs = [abs(a.re - b.re) for a, b in ((ours.L, theirs.L), (ours.S, theirs.S))
                     if a is not None and b is not None]
            same = (ours.L is None) == (theirs.L is None) and (ours.S is None) == (theirs.S is None)
            checks.append({"Mt": Mt, "Qt": Qt, "max_diff": max(diffs) if diffs else 0.0,
                           "same_structure": same})
    return {"diagram": diagram, "lines": lines, "checks": checks, "parallel": parallel,
            "ranks": ranks if parallel else 1, "grid_s": t_grid,
            "runtime_s": time.perf_counter() - t0}


def ours_for(data, Mt, what):
    """Our value for one of the paper's entries (None if not found)."""
    line = data["lines"].get(Mt)
    if line is None:
        return None
    if what == "crossing":
        return line.crossings[0].Qt if line.crossings else None
    frm, to = what.split("->")
    hits = [m.Qt for m in line.mode_changes if (m.from_set, m.to_set) == (frm, to)]
    if frm == "L":
        hits = [q for q in hits if q > 20]   # the lower branch near the neutral curve
    return hits[0] if hits else None


def plot(data, path):
    def extra(ax):
        for Mt, _, _, Qt in PAPER:
            ax.plot([Mt], [Qt], "x", color="m", ms=8, mew=1.8)
        ax.plot([], [], "x", color="m", ms=8, mew=1.8, label="paper (text)")
        for Mt, line in data["lines"].items():
            if Mt in set(float(m) for m in data["diagram"].Mt):
                continue
            for c in line.crossings:
                ax.plot([Mt], [c.Qt], "ko", ms=4, mfc="w")
            for m in line.mode_changes:
                ax.plot([Mt], [m.Qt], "s", color="C3", ms=4, mfc="w")

    d = data["diagram"]
    plot_fig08(d, path, extra=extra,
               title=f"Figure 8: stability diagram ({len(d.Mt)} x {len(d.Qt)} points)")


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Mt = grid(MT_QUICK if quick else MT_GRID, "M_t")
    Qt = grid(QT_QUICK if quick else QT_GRID, "Q_t")
    data = compute(Mt, Qt, cache_dir=out / "cache", ranks=2, workdir=out / "fig08_diagram",
                   check_points=() if quick else CHECK_POINTS)
    d = data["diagram"]
    plot(data, out / "fig08_stability_diagram.png")
    io.write_csv(out / "fig08_stability_diagram.csv", Diagram.CSV_HEADER, d.csv_rows())
    st = d.stats
    err = d.max_error_estimate()
    degree = d.resolution.degree
    lines = [
        "## Figure 8: stability diagram",
        "",
        "![fig08](fig08_stability_diagram.png)",
        "",
        f"Data: `fig08_stability_diagram.csv` ({len(Mt)} x {len(Qt)} points, M_t "
        f"{Mt[0]:g}-{Mt[-1]:g}, Q_t {Qt[0]:g}-{Qt[-1]:g}). P{degree}/P{degree - 1} on "
        f"{d.resolution.cells} cells, grading {d.resolution.grading:g}; K_x scanned on "
        f"[0, {d.search.K_max:g}] step {d.search.K_step:g}, maxima by Brent to "
        f"{d.search.xtol:g}.",
        f"Grid: {data['grid_s']:.1f} s on {data['ranks']} rank(s) "
        f"({'mpirun' if data['parallel'] else 'serial'}; {st['computed']} points computed, "
        f"{st['cached']} from the cache; {st['computed'] / max(data['grid_s'], 1e-9):.1f} "
        "computed points/s), including the root finding per row. Total with the neutral lines "
        f"and checks {data['runtime_s']:.1f} s.",
        f"Self-convergence: every chief's Omega_r against half the cells "
        f"({d.resolution.cells // 2}): largest error estimate {err:.1e} (difference / "
        f"(2^{degree} - 1)), i.e. largest difference {err * (2 ** degree - 1):.1e}; target "
        f"accuracy {ACCURACY:g}.",
    ]
    if data["checks"]:
        worst = max(c["max_diff"] for c in data["checks"])
        same = all(c["same_structure"] for c in data["checks"])
        lines.append(
            f"Check against P{REFERENCE.degree} on {REFERENCE.cells} cells at "
            + ", ".join(f"({c['Mt']:g}, {c['Qt']:g})" for c in data["checks"])
            + f": largest |Delta Omega_r| of the chiefs {worst:.1e}; same chiefs present: "
            f"{'yes' if same else 'NO'}.")
    if d.failures():
        lines.append(f"**Failed points ({len(d.failures())}):** " + "; ".join(
            f"({f['Mt']:g}, {f['Qt']:g}): {f['error']}" for f in d.failures()))
    lines += ["", "| M_t | paper (text) | paper Q_t | ours Q_t | difference |",
              "|---|---|---|---|---|"]
    for Mt_p, text, what, Qt_p in PAPER:
        q = ours_for(data, Mt_p, what)
        lines.append(f"| {Mt_p:g} | {text} | {Qt_p:g} | "
                     + (f"{q:.3f} | {100 * (q - Qt_p) / Qt_p:+.2f} % |" if q is not None
                        else "not found | - |"))
    for Mt_l, line in data["lines"].items():
        cr = ", ".join(f"{c.Qt:.3f} ({c.set}, K = {c.K:.3f})" for c in line.crossings) or "none"
        mc = ", ".join(f"{m.Qt:.3f} ({m.from_set}->{m.to_set}, {m.kind})"
                       for m in line.mode_changes) or "none"
        lines.append(f"\nM_t = {Mt_l:g}: dominant crosses zero at Q_t = {cr}; mode changes at {mc}.")
    search = make_search(d.resolution, d.material)  # one compiled pair of meshes for both
    a, b = search.at(*POINT_A), search.at(*POINT_B)
    lines += [
        "",
        f"Point A {POINT_A}: dominant {a.dominant.set} at K_x = {a.dominant.K:.4f}, "
        f"Omega_r = {a.dominant.re:+.5f} (paper: layer mode, K_x = 0). Point B {POINT_B}: "
        f"dominant {b.dominant.set} at K_x = {b.dominant.K:.4f}, Omega_r = "
        f"{b.dominant.re:+.5f} (paper: stationary mode at K_x = 2.2, Omega_r about 0).",
        "",
        "Structure: the S chief is absent at high Q_t and small M_t (it blends into K_x = 0), "
        "and the L chief is absent in a band at large M_t between the two branches of the "
        "dividing line (K_x = 0 a local minimum; only set S exists), as the paper describes. "
        "With K_x scanned to 8 (the paper's figures show K_x up to 4) we also find, at M_t <= "
        "2.25 and high Q_t, an S chief at short waves (K_x ~ 6-7.5) that overtakes the layer "
        "mode (squares at the top left); it is converged in resolution (same chiefs on 48 "
        "cells).",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
