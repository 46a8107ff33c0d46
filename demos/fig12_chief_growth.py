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
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.diagram import Diagram
from fem_granular.studies import Session, run_scene
from fem_granular.studies import growth
from fem_granular.studies.verdicts import markdown
# -


# ## Figure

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


# ## Scene

def _fmt(x, f=".3f"):
    return "-" if x is None else format(x, f)


def table(rows) -> list[str]:
    lines = ["| M_t | L-C zero Q_t | dOmega_L/dQ_t there | S-C zero Q_t | dOmega_S/dQ_t there "
             "| Omega_L - Omega_S at the neutral Q_t (grid interpolation) "
             "| L/S exchanges (Q_t) |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        ch = ", ".join(f"{m['Qt']:.2f} {m['from']}->{m['to']}" for m in r["changes"]) or "none"
        lines.append(f"| {r['Mt']:g} | {_fmt(r['L_zero'], '.2f')} | {_fmt(r['L_slope'], '.4f')} "
                     f"| {_fmt(r['S_zero'], '.2f')} | {_fmt(r['S_slope'], '.4f')} | "
                     f"{_fmt(r['max_gap'], '+.4f')} | {ch} |")
    return lines


def scene(out: Path, session: Session, quick: bool = False) -> str:
    # The mpirun child writes a whole diagram to its --out directory; it is only the
    # transport of the result here, so it goes to a temporary directory, not `out` (the
    # points are resumable through the shared cache in out/cache).
    with tempfile.TemporaryDirectory(prefix="fem_granular_fig12_") as work:
        data = growth.fig12_compute(
            Qt_values=growth.FIG12_QT_QUICK if quick else growth.FIG12_QT,
            cache_dir=out / "cache", ranks=2, workdir=Path(work))
    d = data["diagram"]
    plot(data, out / "fig12_chief_growth.png")
    files.write_csv(out / "fig12_chief_growth.csv", Diagram.CSV_HEADER, d.csv_rows())
    rows = growth.fig12_rows(d)
    st = d.stats
    return "\n".join([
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
        *table(rows),
        "",
        "The paper's reading of figure 12 (section 4):",
        "",
        markdown(growth.fig12_verdicts(rows)),
    ])


if __name__ == "__main__":
    run_scene(scene)
