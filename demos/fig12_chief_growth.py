# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 12: growth rates of the L and S chiefs against the energy input
#
# $\Omega_r$ of the L chief (solid) and of the S chief (dashed) against $Q_t$ for
# $M_t = 2.75$, 3.35, 4.25 and 4.75 (paper, section 4, figure 12); each curve is drawn where
# its chief exists. The dominant eigenvalue is whichever curve is on top. The paper: as
# $M_t$ grows the S-C curve's slope falls markedly while the L-C slope falls little, so L
# dominates at small $M_t$ (2.75), S at large (4.25, 4.75), and at $M_t = 3.35$ the two are
# of about the same size. The report gives the slopes (at each chief's zero) and the zeros
# and L/S exchanges located by root finding along $Q_t$ (circles, squares).
#
# Run: `.venv/bin/python demos/fig12_chief_growth.py [--out results/]` (about 20 s on 2
# cores, through `mpirun -n 2 fem-granular diagram` when available; the points share the
# on-disk cache with figure 8). Part of `fem-granular reproduce`.
#
# Resolution: the diagram's (P4 on 16 cells, grading 3); self-convergence: the chiefs'
# error estimates against half the cells.

# +
import tempfile
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.diagram import Diagram, sweep, sweep_mpirun
from fem_granular.core import SWEEP_RESOLUTION, Material
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

MT_VALUES = (2.75, 3.35, 4.25, 4.75)
QT_VALUES = np.round(np.arange(5.0, 150.0 + 1e-9, 2.5), 10)
QT_QUICK = np.round(np.arange(10.0, 150.0 + 1e-9, 10.0), 10)
# The paper's reading of figure 12: the set on top at small and large M_t, and the M_t where
# the two chiefs are "of about the same magnitude".
PAPER_ON_TOP = {2.75: "L", 4.25: "S", 4.75: "S"}
PAPER_EVEN = 3.35
# -


# ## Computation

def compute(Mt_values=MT_VALUES, Qt_values=QT_VALUES, resolution=None, material=None,
            cache_dir=None, ranks=1, workdir=None):
    resolution = resolution or SWEEP_RESOLUTION
    material = material or Material()
    t0 = time.perf_counter()
    diagram = None
    if ranks > 1:
        diagram = sweep_mpirun(Mt_values, Qt_values, material, resolution, cache_dir, ranks,
                               workdir)
    parallel = diagram is not None
    if diagram is None:
        diagram = sweep(Mt_values, Qt_values, material, resolution, cache_dir=cache_dir,
                        roots=True, progress=False)
    return {"diagram": diagram, "parallel": parallel, "runtime_s": time.perf_counter() - t0}


def slope_at_zero(Qt, values, Q0):
    """dOmega_r/dQ_t at Q0 from the grid neighbours bracketing it (secant)."""
    ok = ~np.ma.getmaskarray(values)
    for j in range(len(Qt) - 1):
        if ok[j] and ok[j + 1] and Qt[j] <= Q0 <= Qt[j + 1]:
            return float((values[j + 1] - values[j]) / (Qt[j + 1] - Qt[j]))
    return None


def _interp(Qt, values, q):
    """Linear interpolation of a masked grid row at q (None unless both neighbours exist)."""
    ok = ~np.ma.getmaskarray(values)
    for j in range(len(Qt) - 1):
        if Qt[j] <= q <= Qt[j + 1]:
            if ok[j] and ok[j + 1]:
                w = (q - Qt[j]) / (Qt[j + 1] - Qt[j])
                return float((1 - w) * values[j] + w * values[j + 1])
            return None
    return None


def summary(d: Diagram):
    L, S = d.field("L"), d.field("S")
    rows = []
    for i, Mt in enumerate(d.Mt):
        roots = d.rows[i] or {}
        zL = [c["Qt"] for c in roots.get("set_crossings", {}).get("L", [])]
        zS = [c["Qt"] for c in roots.get("set_crossings", {}).get("S", [])]
        gap = None
        if roots.get("crossings"):
            q = roots["crossings"][0]["Qt"]
            gap = _interp(d.Qt, L[i], q)
            s_val = _interp(d.Qt, S[i], q)
            gap = None if gap is None or s_val is None else gap - s_val
        rows.append({
            "Mt": float(Mt), "L_zero": zL[0] if zL else None, "S_zero": zS[0] if zS else None,
            "L_slope": slope_at_zero(d.Qt, L[i], zL[0]) if zL else None,
            "S_slope": slope_at_zero(d.Qt, S[i], zS[0]) if zS else None,
            "changes": roots.get("mode_changes", []), "crossings": roots.get("crossings", []),
            "max_gap": gap,
        })
    return rows


def plot(data, path):
    d = data["diagram"]
    L, S = d.field("L"), d.field("S")
    fig, axes = figure(width=6.8, height=5.0)
    ax = axes[0, 0]
    for i, Mt in enumerate(d.Mt):
        color = f"C{i}"
        ax.plot(d.Qt, L[i], color=color, lw=2.0, label=f"L-C, $M_t$ = {Mt:g}")
        ax.plot(d.Qt, S[i], color=color, lw=1.2, ls="--", label=f"S-C, $M_t$ = {Mt:g}")
        roots = d.rows[i] or {}
        for c in roots.get("crossings", []):
            ax.plot([c["Qt"]], [0.0], "o", color=color, mfc="w", ms=6)
        for m in roots.get("mode_changes", []):
            if m["re"] is not None:
                ax.plot([m["Qt"]], [m["re"]], "s", color=color, mfc="w", ms=6)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xlabel("$Q_t$")
    ax.set_ylabel(r"$\Omega_r$")
    # Limits from the data, so that no curve is clipped (the S chief is strongly damped at
    # small Q_t and large M_t).
    vals = np.ma.concatenate([np.ma.ravel(L), np.ma.ravel(S)]).compressed()
    lo, hi = float(np.min(vals)), float(np.max(vals))
    pad = 0.04 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_title("Figure 12: chief eigenvalues against $Q_t$ "
                 "(circles: neutral, squares: L/S exchange)")
    ax.legend(fontsize=8, ncol=2, loc="upper left")
    files.save_figure(fig, path)
    close(fig)


def _fmt(x, f=".3f"):
    return "-" if x is None else format(x, f)


def claims(rows) -> list[str]:
    """The paper's reading of figure 12 (section 4), each part with a verdict from `rows`
    (summary): slopes at the zeros, which set is on top at the neutral point, and where the
    two chiefs are closest there."""
    out = []
    have = [r for r in rows if r["S_slope"] is not None and r["L_slope"] is not None]
    if len(have) >= 2:
        fS, fL = have[-1]["S_slope"] / have[0]["S_slope"], have[-1]["L_slope"] / have[0]["L_slope"]
        sl = [r["S_slope"] for r in have]
        falls = all(b < a for a, b in zip(sl[:-1], sl[1:]))
        ok = fS < 1 and abs(1 - fL) < abs(1 - fS)
        out.append(
            f"Slopes at the zeros from M_t = {have[0]['Mt']:g} to {have[-1]['Mt']:g}: S-C "
            f"{have[0]['S_slope']:.4f} to {have[-1]['S_slope']:.4f} ({100 * (fS - 1):+.0f} %, "
            + ("falling at every step" if falls else "not falling at every step")
            + f"), L-C {have[0]['L_slope']:.4f} to {have[-1]['L_slope']:.4f} "
            f"({100 * (fL - 1):+.0f} %). Paper: the S-C slope decreases significantly, the L-C "
            "slope little: " + ("yes" if ok else "not") + ".")
    dom = {r["Mt"]: sorted({c["set"] for c in r["crossings"]}) for r in rows}
    parts = []
    for Mt, want in PAPER_ON_TOP.items():
        if Mt in dom:
            got = "/".join(dom[Mt]) or "-"
            parts.append(f"M_t = {Mt:g}: {got} (paper: {want}; "
                         f"{'yes' if dom[Mt] == [want] else 'not'})")
    if parts:
        out.append("The set on top at the neutral point: " + ", ".join(parts) + ".")
    gaps = {r["Mt"]: r["max_gap"] for r in rows if r["max_gap"] is not None}
    if PAPER_EVEN in gaps and len(gaps) >= 2:
        closest = min(gaps, key=lambda m: abs(gaps[m]))
        others = min(abs(g) for m, g in gaps.items() if m != PAPER_EVEN)
        out.append(
            f"Paper: at M_t = {PAPER_EVEN:g} the two are of about the same size. Ours: "
            f"|Omega_L - Omega_S| at the neutral point is {abs(gaps[PAPER_EVEN]):.4f} there, "
            f"against at least {others:.4f} at the other M_t: "
            + ("yes, the closest of the four" if closest == PAPER_EVEN else
               f"not the closest (that is M_t = {closest:g})") + ".")
    return out


def scene(out: Path, session: Session, quick: bool = False) -> str:
    # The mpirun child writes a whole diagram (CSV, JSON, PNG) to its --out directory; it is
    # only the transport of the result here, so it goes to a temporary directory, not `out`
    # (the points are resumable through the shared cache in out/cache).
    with tempfile.TemporaryDirectory(prefix="fem_granular_fig12_") as work:
        data = compute(Qt_values=QT_QUICK if quick else QT_VALUES, cache_dir=out / "cache",
                       ranks=2, workdir=Path(work))
    d = data["diagram"]
    plot(data, out / "fig12_chief_growth.png")
    files.write_csv(out / "fig12_chief_growth.csv", Diagram.CSV_HEADER, d.csv_rows())
    rows = summary(d)
    st = d.stats
    lines = [
        "## Figure 12: chief eigenvalues against the energy input",
        "",
        "![fig12](fig12_chief_growth.png)",
        "",
        f"Data: `fig12_chief_growth.csv`. {len(d.Mt)} M_t x {len(d.Qt)} Q_t "
        f"({d.Qt[0]:g}-{d.Qt[-1]:g}); P{d.resolution.degree} on {d.resolution.cells} cells; "
        f"{data['runtime_s']:.1f} s on {st['ranks']} rank(s) ({st['computed']} points "
        f"computed, {st['cached']} from the cache shared with figure 8). Self-convergence: "
        f"largest chief error estimate (against {d.resolution.cells // 2} cells) "
        f"{d.max_error_estimate():.1e}.",
        "",
        "| M_t | L-C zero Q_t | dOmega_L/dQ_t there | S-C zero Q_t | dOmega_S/dQ_t there | "
        "Omega_L - Omega_S at the neutral Q_t (grid interpolation) | L/S exchanges (Q_t) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ch = ", ".join(f"{m['Qt']:.2f} {m['from']}->{m['to']}" for m in r["changes"]) or "none"
        lines.append(f"| {r['Mt']:g} | {_fmt(r['L_zero'], '.2f')} | {_fmt(r['L_slope'], '.4f')} | "
                     f"{_fmt(r['S_zero'], '.2f')} | {_fmt(r['S_slope'], '.4f')} | "
                     f"{_fmt(r['max_gap'], '+.4f')} | {ch} |")
    lines += [""] + claims(rows)
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
