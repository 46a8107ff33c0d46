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
# chiefs, the $K_x$ ranges of the regimes, and the paper's statements checked
# (fem_granular.studies.dispersion, which states the tolerances). Self-convergence: the same
# curves on half the cells; every eigenvalue also carries the Spectrum's own error estimate
# (fine against cells // 2), the report gives the largest along each curve.
#
# Run: `.venv/bin/python demos/fig09_dispersion.py [--out results/]` (about 5 s). Part of
# `fem-granular reproduce`. The dispersion relations come from `Session.dispersion`, so
# other scenes at the same points and grid reuse them.

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import dispersion as study
from fem_granular.studies.verdicts import markdown, summary
# -


# ## Figure
#
# One panel per point: $\Omega_r$ on the left axis, $|\Omega_i|$ on the right, travelling
# regimes shaded, regime names along the top.

def _panel(ax, pt, label):
    d = pt["dispersion"]
    re, im = [e.re for e in d.leading], [abs(e.im) for e in d.leading]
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
    (h1, l1), (h2, l2) = ax.get_legend_handles_labels(), twin.get_legend_handles_labels()
    # Below the frame: inside it the legend would cover the curves at one point or the other.
    ax.legend(h1 + h2, l1 + l2, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1,
              fontsize=9, frameon=False)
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

def point_section(pt, conv, coarse_cells) -> list[str]:
    d = pt["dispersion"]
    lines = [f"**Point {pt['name']}** $(M_t, Q_t)$ = ({pt['Mt']:g}, {pt['Qt']:g}):", "",
             "| set | K_x | Omega | kind | phase velocity | error estimate | |",
             "|---|---|---|---|---|---|---|"]
    for c in d.chiefs:
        pv = "-" if c.phase_velocity is None else f"{c.phase_velocity:.3g}"
        lines.append(f"| {c.set} | {c.K:.4f} | {c.re:+.6f} {'+' if c.im >= 0 else '-'} "
                     f"{abs(c.im):.6f}i | {c.kind} | {pv} | {c.error_estimate:.1e} | "
                     f"{'**dominant**' if c is d.dominant else ''} |")
    lines += ["", "Regimes found (K_x ranges): " + "; ".join(
        f"{r['name']} {r['kind']} {r['K_lo']:.4f}-{r['K_hi']:.4f}" for r in pt["regimes"]) + "."]
    lines += ["**No chief eigenvalue found on this grid.**"] if d.dominant is None else []
    lines += ["Notes: " + "; ".join(d.notes) + "."] if d.notes else []
    c = conv[pt["name"]]
    return lines + ["", (
        f"Self-convergence against {coarse_cells} cells: the dominant eigenvalue changes by "
        f"{c['dOmega']:.1e} and its K_x by {c['dK']:.1e}"
        f"{'' if c['same_set'] else ' (**the dominant changes set**)'}; largest error "
        f"estimate along the curve {pt['max_error_estimate']:.1e}. Run time "
        f"{pt['runtime_s']:.2f} s ({len(d.K)} wavenumbers, chief refinement and regime "
        "bisection).")]


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = study.compute(session, quick=quick)
    coarse_cells = data["cells"] // 2
    coarse = study.compute(session, cells=coarse_cells, quick=quick)
    conv = study.convergence(data, coarse)
    plot(data, out / "fig09_dispersion.png")
    files.write_csv(out / "fig09_dispersion.csv", study.CURVE_COLUMNS, study.curve_rows(data))
    files.write_csv(out / "fig09_chiefs.csv", study.CHIEF_COLUMNS, study.chief_rows(data))
    Ks = data["K"]
    lines = [
        "## Figure 9: dispersion relations at points A and B", "",
        "![fig09](fig09_dispersion.png)", "",
        f"Data: `fig09_dispersion.csv` (leading eigenvalue at {len(Ks)} wavenumbers "
        f"{Ks[0]:g}-{Ks[-1]:g}), `fig09_chiefs.csv`. Leading eigenvalue = largest real part "
        f"among the converged eigenvalues (Spectrum: P3/P2 elements on {data['cells']} cells "
        f"against {coarse_cells}); chiefs refined by bounded Brent iteration, regime "
        f"boundaries by bisection to {study.REGIME_XTOL:g}. Total {data['runtime_s']:.2f} s.",
        "",
    ]
    for pt in data["points"].values():
        lines += point_section(pt, conv, coarse_cells) + [""]
    verdicts = study.verdicts(data)
    return "\n".join(lines + ["Sections 4-5 on figure 9:", "", markdown(verdicts), "",
                              summary(verdicts) + "."])


if __name__ == "__main__":
    run_scene(scene)
