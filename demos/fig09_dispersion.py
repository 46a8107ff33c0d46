# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 9: dispersion relations at points A and B
#
# The leading eigenvalue (largest converged real part) against the horizontal wavenumber
# $K_x$ over $0 \le K_x \le 4$ (step 0.05), (a) at point A $(M_t, Q_t) = (3.0, 19.83)$ and
# (b) at point B $(4.75, 51.31)$ (paper, sections 4-5, figure 9). The solid curve is
# $\Omega_r$, the dashed one $|\Omega_i|$; the chief eigenvalues (local maxima of $\Omega_r$,
# refined between grid points) are marked with a circle (set L, $K_x = 0$) or a square
# (set S, $K_x > 0$). Where the leading eigenvalue is complex the wave travels (regime II,
# shaded); where it is real it stands (regimes I and III). Regime boundaries are located
# by bisection in $K_x$ to 1e-4.
#
# The paper: at A the dominant eigenvalue is at $K_x = 0$ (layer mode); at B it is near
# $K_x = 2.2$ with $\Omega_r$ about 0 (B lies on the neutral curve, stationary mode); at
# both, regimes I and III are standing waves and II travelling. The report prints our
# chiefs, the $K_x$ ranges of the regimes, and the paper's statements beside them.
#
# Run: `.venv/bin/python demos/fig09_dispersion.py [--out results/]` (about 5 s). Part of
# `fem-granular reproduce`. The dispersion relations come from `Session.dispersion`, so
# other scenes at the same points and grid reuse them.
#
# Self-convergence: the same curves on half the cells. Every eigenvalue also carries the
# Spectrum's own error estimate (fine against cells // 2); the report gives the largest
# along each curve.

# +
import itertools
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.chiefs import k_grid
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session
from fem_granular.core import Resolution

POINTS = {"A": (3.0, 19.83), "B": (4.75, 51.31)}
K_GRID = "0:4:0.05"
# Regime boundaries are bisected to this width in K_x.
REGIME_XTOL = 1e-4
ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII")
PAPER = {
    "A": "dominant eigenvalue at K_x = 0 (layer mode); regimes I and III standing, II travelling",
    "B": "dominant eigenvalue near K_x = 2.2 with Omega_r about 0 (stationary mode, standing "
         "wave); regimes I and III standing, II travelling",
}
# "About 0" and "near 2.2" read as these tolerances (B lies on the paper's neutral curve; the
# paper prints K_x to one decimal).
OMEGA_ABOUT_ZERO = 5e-3
K_NEAR = 0.05
PAPER_REGIMES = ("standing", "travelling", "standing")
# -


# ## Computation
#
# Resolution keywords are passed to the Session only when given, so that the default
# resolution shares its memo entry with any other scene that asks for the default.

def _resolution(cells, degree):
    return {k: v for k, v in (("cells", cells), ("degree", degree)) if v is not None}


def _dispersion(session, Mt, Qt, Ks, resolution):
    return session.dispersion(Mt, Qt, Ks, **resolution)


def _leading(session, Mt, Qt, K, resolution):
    return session.leading(Mt, Qt, K, **resolution)


def _travelling(eigenvalue) -> bool:
    return eigenvalue.im != 0.0


def regimes(Mt, Qt, d, session, resolution, xtol=REGIME_XTOL):
    """Maximal K_x intervals of standing (real leading eigenvalue) or travelling (complex)
    waves, with the boundaries between grid points bisected to `xtol`."""
    kinds = [_travelling(e) for e in d.leading]
    edges = []
    for i in range(len(d.K) - 1):
        if kinds[i] != kinds[i + 1]:
            lo, hi = float(d.K[i]), float(d.K[i + 1])
            while hi - lo > xtol:
                mid = 0.5 * (lo + hi)
                if _travelling(_leading(session, Mt, Qt, mid, resolution)) == kinds[i]:
                    lo = mid
                else:
                    hi = mid
            edges.append(0.5 * (lo + hi))
    bounds = [float(d.K[0])] + edges + [float(d.K[-1])]
    starts = [0] + [int(np.searchsorted(d.K, e)) for e in edges]
    out = []
    for j, (a, b) in enumerate(itertools.pairwise(bounds)):
        out.append({"name": ROMAN[j] if j < len(ROMAN) else str(j + 1),
                    "kind": "travelling" if kinds[starts[j]] else "standing",
                    "K_lo": a, "K_hi": b})
    return out


def point_result(name, Mt, Qt, Ks, session, resolution):
    t0 = time.perf_counter()
    d = _dispersion(session, Mt, Qt, Ks, resolution)
    regs = regimes(Mt, Qt, d, session, resolution)
    return {"name": name, "Mt": Mt, "Qt": Qt, "dispersion": d, "regimes": regs,
            "max_error_estimate": max(e.error_estimate for e in d.leading),
            "runtime_s": time.perf_counter() - t0}


def compute(points=POINTS, Ks=None, cells=None, degree=None, session=None):
    """Dispersion relation, chiefs and regimes per point; cells/degree None = the
    Spectrum defaults."""
    session = session or Session()
    Ks = k_grid(K_GRID) if Ks is None else np.asarray(Ks, dtype=float)
    resolution = _resolution(cells, degree)
    t0 = time.perf_counter()
    out = {name: point_result(name, Mt, Qt, Ks, session, resolution)
           for name, (Mt, Qt) in points.items()}
    return {"points": out, "K": Ks, "cells": cells or Resolution().cells, "resolution": resolution,
            "runtime_s": time.perf_counter() - t0}


def self_convergence(fine, coarse) -> dict:
    """Change of the dominant eigenvalue and its K_x on halving the cells, per point."""
    out = {}
    for name, f in fine["points"].items():
        df, dc = f["dispersion"].dominant, coarse["points"][name]["dispersion"].dominant
        out[name] = {"dOmega": abs(df.omega - dc.omega),
                     "dK": abs(df.K - dc.K), "same_set": df.set == dc.set}
    return out


# ## Figure
#
# One panel per point: $\Omega_r$ on the left axis, $|\Omega_i|$ on the right, travelling
# regimes shaded, regime names along the top.

def _panel(ax, pt, label):
    d = pt["dispersion"]
    re = [e.re for e in d.leading]
    im = [abs(e.im) for e in d.leading]
    for r in pt["regimes"]:
        if r["kind"] == "travelling":
            ax.axvspan(r["K_lo"], r["K_hi"], color="C1", alpha=0.12, lw=0)
    ax.plot(d.K, re, color="C0", label=r"$\Omega_r$ (leading eigenvalue)")
    ax.axhline(0.0, color="0.4", lw=0.8)
    for c in d.chiefs:
        marker = "o" if c.set == "L" else "s"
        ax.plot([c.K], [c.re], marker, mfc="none", mec="k", mew=1.4, ms=10,
                label=f"chief, set {c.set} ({c.kind}): $K_x$ = {c.K:.3f}, "
                      f"$\\Omega_r$ = {c.re:.4f}")
    ax.set_xlabel("$K_x$")
    ax.set_ylabel(r"$\Omega_r$", color="C0")
    # A little room on the left so the set-L circle at K_x = 0 is not clipped.
    ax.set_xlim(d.K[0] - 0.02 * (d.K[-1] - d.K[0]), d.K[-1])
    twin = ax.twinx()
    twin.plot(d.K, im, color="C1", ls="--", label=r"$|\Omega_i|$")
    twin.set_ylabel(r"$|\Omega_i|$", color="C1")
    top = max(max(im) * 1.6, 1e-3)
    # A margin below zero so |Omega_i| = 0 (standing regimes) is not drawn on the frame.
    twin.set_ylim(bottom=-0.03 * top, top=top)
    twin.grid(False)
    ymin, ymax = ax.get_ylim()
    ax.set_ylim(ymin, ymax + 0.12 * (ymax - ymin))
    for r in pt["regimes"]:
        ax.text(0.5 * (r["K_lo"] + r["K_hi"]), ymax + 0.05 * (ymax - ymin), r["name"],
                ha="center", va="center", fontsize=11, fontweight="bold")
    lines, labels = ax.get_legend_handles_labels()
    l2, lab2 = twin.get_legend_handles_labels()
    # Below the frame: inside it the legend would cover the curves at one point or the other.
    ax.legend(lines + l2, labels + lab2, loc="upper center", bbox_to_anchor=(0.5, -0.16),
              ncol=1, fontsize=9, frameon=False)
    ax.set_title(f"({label}) point {pt['name']}: $(M_t, Q_t)$ = ({pt['Mt']:g}, {pt['Qt']:g})")


def plot(data, path):
    pts = list(data["points"].values())
    fig, axes = figure(ncols=len(pts), width=6.4, height=5.6)
    for j, pt in enumerate(pts):
        _panel(axes[0, j], pt, "ab"[j] if j < 2 else str(j))
    fig.suptitle("Figure 9: dispersion relations (shaded: travelling waves; I, II, III: "
                 "regimes; circle: set L, square: set S)")
    fig.tight_layout()
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def write_csv(data, out):
    rows = []
    for name, pt in data["points"].items():
        for K, e in zip(pt["dispersion"].K, pt["dispersion"].leading):
            rows.append([name, pt["Mt"], pt["Qt"], float(K), e.re, abs(e.im), e.error_estimate,
                         "travelling" if _travelling(e) else "standing"])
    files.write_csv(out / "fig09_dispersion.csv",
                 ["point", "Mt", "Qt", "K", "Omega_r", "abs_Omega_i", "error_estimate", "kind"],
                 rows)
    rows = [[name, c.set, c.kind, c.K, c.re, abs(c.im),
             "" if c.phase_velocity is None else c.phase_velocity, c.error_estimate,
             c is pt["dispersion"].dominant]
            for name, pt in data["points"].items() for c in pt["dispersion"].chiefs]
    files.write_csv(out / "fig09_chiefs.csv",
                 ["point", "set", "kind", "K", "Omega_r", "abs_Omega_i", "phase_velocity",
                  "error_estimate", "dominant"], rows)


def _chief_row(c, dominant):
    pv = "-" if c.phase_velocity is None else f"{c.phase_velocity:.3g}"
    om = c.omega
    return (f"| {c.set} | {c.K:.4f} | {om.real:+.6f} {'+' if om.imag >= 0 else '-'} "
            f"{abs(om.imag):.6f}i | {c.kind} | {pv} | {c.error_estimate:.1e} | "
            f"{'**dominant**' if c is dominant else ''} |")


def verdict(pt) -> str:
    """Whether the paper's statements about the point hold for our dominant chief and
    regimes (each part says "not" when it does not)."""
    dom = pt["dispersion"].dominant
    kinds = tuple(r["kind"] for r in pt["regimes"])
    if pt["name"] == "A":
        ok_dom = dom.set == "L" and dom.K == 0.0
        dom_text = f"dominant at K_x = 0 in set L: {'yes' if ok_dom else 'not'}"
    else:
        near, zero = abs(dom.K - 2.2) <= K_NEAR, abs(dom.re) <= OMEGA_ABOUT_ZERO
        ok_dom = dom.set == "S" and near and zero and dom.kind == "standing"
        dom_text = (f"dominant in set S, standing, near K_x = 2.2 (within {K_NEAR:g}) with "
                    f"|Omega_r| <= {OMEGA_ABOUT_ZERO:g}: {'yes' if ok_dom else 'not'} "
                    f"(K_x - 2.2 = {dom.K - 2.2:+.4f}, Omega_r = {dom.re:+.5f})")
    ok_reg = kinds == PAPER_REGIMES
    reg_text = ("regimes standing, travelling, standing: "
                + ("yes" if ok_reg else f"not (ours: {', '.join(kinds)})"))
    return f"As the paper? {dom_text}; {reg_text}."


def point_section(pt, conv, coarse_cells) -> list[str]:
    d = pt["dispersion"]
    dom = d.dominant
    lines = [f"**Point {pt['name']}** $(M_t, Q_t)$ = ({pt['Mt']:g}, {pt['Qt']:g}):", "",
             "| set | K_x | Omega | kind | phase velocity | error estimate | |",
             "|---|---|---|---|---|---|---|"]
    lines += [_chief_row(c, dom) for c in d.chiefs]
    regs = "; ".join(f"{r['name']} {r['kind']} {r['K_lo']:.4f}-{r['K_hi']:.4f}"
                     for r in pt["regimes"])
    lines += ["", f"Regimes found (K_x ranges): {regs}.", "",
              f"Paper: {PAPER.get(pt['name'], '-')}."]
    if dom is None:
        lines.append("Ours: **no chief eigenvalue found on this grid**.")
    else:
        lines.append(f"Ours: dominant eigenvalue at K_x = {dom.K:.4f}, set {dom.set}, "
                     f"{dom.kind}, Omega = {dom.re:+.6f}"
                     f" ({dom.verdict}).")
    if dom is not None:
        lines.append(verdict(pt))
    if d.notes:
        lines.append("Notes: " + "; ".join(d.notes) + ".")
    c = conv[pt["name"]]
    lines += ["", (f"Self-convergence against {coarse_cells} cells: the dominant eigenvalue "
              f"changes by {c['dOmega']:.1e} and its K_x by {c['dK']:.1e}"
              f"{'' if c['same_set'] else ' (**the dominant changes set**)'}; largest error "
              f"estimate along the curve {pt['max_error_estimate']:.1e}. Run time "
              f"{pt['runtime_s']:.2f} s ({len(d.K)} wavenumbers, chief refinement and regime "
              "bisection).")]
    return lines


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Ks = k_grid("0:4:0.2") if quick else k_grid(K_GRID)
    data = compute(Ks=Ks, session=session)
    coarse_cells = data["cells"] // 2
    coarse = compute(Ks=Ks, cells=coarse_cells, session=session)
    conv = self_convergence(data, coarse)
    plot(data, out / "fig09_dispersion.png")
    write_csv(data, out)
    lines = [
        "## Figure 9: dispersion relations at points A and B",
        "",
        "![fig09](fig09_dispersion.png)",
        "",
        (f"Data: `fig09_dispersion.csv` (leading eigenvalue at {len(Ks)} wavenumbers "
        f"{Ks[0]:g}-{Ks[-1]:g}), `fig09_chiefs.csv`. Leading eigenvalue = largest real part "
        f"among the converged eigenvalues (Spectrum: P3/P2 elements on {data['cells']} cells "
        f"against {coarse_cells}); chiefs refined by bounded Brent iteration, regime "
        f"boundaries by bisection to {REGIME_XTOL:g}. Total {data['runtime_s']:.2f} s."),
        "",
    ]
    for pt in data["points"].values():
        lines += point_section(pt, conv, coarse_cells) + [""]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
