# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # The free surface that moves: figures 8, 9, the neutral curves and the dominant pattern
#
# The paper imposes the top conditions at the fixed height $Y = 1$ and has no kinematic
# condition, so a perturbation with $V(1) \ne 0$ carries mass $v_0(1) V(1)$ out through the
# surface as through a leaky lid. With a surface $Y = 1 + \eta$ that moves with the layer
# ($\eta_t = V(1)$, each top condition carried to the displaced surface: `--surface
# moving`, forms/surface.py, fem_granular/moving_surface.py) every mode conserves mass.
# This scene puts the two theories side by side, on the same operating points:
#
# 1. how far the flat surface's leading modes are from conserving mass (the lid flux
#    $|v_0(1) V(1)| / (|\Omega| \int |v'| dY)$, 1 when $v'$ has one sign at $K_x = 0$), and
#    the moving surface's residual of the same balance;
# 2. figure 8 (the $(M_t, Q_t)$ map of the chiefs) for both surfaces;
# 3. figure 9 (the leading $\Omega(K_x)$) at points A and B for both;
# 4. the neutral points along $M_t = 3$ and $4.75$ with their critical $K_x$;
# 5. the dominant mode's $(X, Y)$ pattern of $v'$ at B, with the surface line for the moving
#    surface.
#
# Every comparison sentence of the report is computed from these data (`claims`).
#
# Run: `.venv/bin/python demos/fig27_moving_surface.py [--out results/] [--quick]`: about
# 3 minutes on 2 cores (the two diagrams about two thirds of it, the neutral lines and the
# dispersion relations the rest); less when the flat diagram's points are in OUT/cache from
# figure 8. `--quick`: about 1 minute. Part of `fem-granular reproduce`.
#
# Grid: figure 8's grid (15 x 27 points, M_t step 0.25, Q_t step 5); `--quick` uses a
# 4 x 7 grid.
# Resolution: the diagram's (P4 on 16 cells, grading 3) with the error estimate of every
# chief against 8 cells, and a check of the moving chiefs against P4 on 48 cells at four
# points; the dispersion, mass balances and patterns use the CLI default (P3, 48 cells).
#
# K search of the moving surface: K_x is scanned on [0, 9] in steps of 0.25 without
# extension (the flat search: [0, 8], extended to 32 while Omega_r rises).
# A moving surface has a branch that rises toward 0 from below as K_x grows (the
# relaxation of a short surface wave, whose rate falls like 1/K_x): it would extend every
# scan to 32 without finding a maximum, and its S maxima are broad and lie up to K_x ~ 8
# (the dilute corner). The scene checks the moving chiefs at four points against the flat
# surface's search (step 0.25, extension to 32) and reports the largest difference.

# +
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.paper import POINT_A, POINT_B
from fem_granular.diagram import grid
from fem_granular.diagram import label_contours
from fem_granular.chiefs import k_grid
from fem_granular.core import SWEEP_RESOLUTION
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session
from fem_granular.studies.surface_compare import CHECK_POINTS, REFERENCE, SURFACES, compute

MT_GRID, QT_GRID = "2:5.5:0.25", "10:140:5"     # figure 8's grid
MT_QUICK, QT_QUICK = "2:5.5:1.0", "10:130:20"
K_GRID, K_QUICK = "0:4:0.05", "0:4:0.2"
LINES_QT = "10:140:10"
PAPER_B = {"Qt": 51.31, "K": 2.2}     # the paper's S-C zero at M_t = 4.75 (text), K_x near 2.2
# -


# ## Computation
#
# A pure function of the grids and resolutions: `compute`, in fem_granular/surface_compare.py
# with the surfaces' K searches (SEARCH), the neutral lines' M_t, the check points and the
# reference resolution. The diagrams are the package's sweep
# (fem_granular.diagram.sweep, `surface=`), the neutral points fem_granular.chiefs.crossings.neutral
# (brentq on the dominant chief's Omega_r, K_x maximised at every evaluation), the
# dispersion relations Session.dispersion, the mass balances
# fem_granular.eigen.moving_surface.mass_balance of the leading eigenvectors.


# ## What the comparison says
#
# Counts over the grid (where each set is chief, where the dominant is unstable), the
# neutral points per line, the chiefs at A and B; every verdict is a comparison of numbers.

def grid_counts(d):
    L, S, dom = d.field("L"), d.field("S"), d.field("dominant")
    unstable = np.ma.filled(dom > 0, False)
    return {"L": int(L.count()), "S": int(S.count()), "unstable": unstable,
            "n": len(d.Mt) * len(d.Qt)}


def _fmt_chief(c):
    if c is None:
        return ("no chief (no local maximum of Omega_r at K_x > 0 in the scan, and K_x = 0 is "
                "not one)")
    kind = "standing" if c.im == 0.0 else f"travelling, |Omega_i| = {abs(c.im):.4f}"
    return f"set {c.set} at K_x = {c.K:.3f}, Omega_r = {c.re:+.5f} ({kind})"


def _crossing_text(line):
    if not line.crossings:
        return "no zero of the dominant Omega_r"
    return ", ".join(f"Q_t = {c.Qt:.2f} (set {c.set}, K_x = {c.K:.3f})" for c in line.crossings)


def claims(data) -> list[str]:
    flat, moving = (grid_counts(data["diagrams"][s]) for s in SURFACES)
    uf, um = flat["unstable"], moving["unstable"]
    out = []
    out.append(
        f"Set L (the layer mode, K_x = 0 a maximum of Omega_r): chief at {flat['L']} of "
        f"{flat['n']} grid points with the flat surface, at {moving['L']} with the moving one"
        + (": it disappears." if moving["L"] == 0 and flat["L"] > 0 else
           (f" ({moving['L'] - flat['L']:+d})." if flat["L"] else "."))
        + f" Set S: chief at {flat['S']} (flat) and {moving['S']} (moving) points.")
    both, only_f, only_m = int((uf & um).sum()), int((uf & ~um).sum()), int((~uf & um).sum())
    out.append(
        f"Unstable (dominant Omega_r > 0): {int(uf.sum())} points flat, {int(um.sum())} moving; "
        f"{both} in both, {only_f} only flat (stabilised by the moving surface), {only_m} only "
        "moving (destabilised).")
    for Mt in sorted({m for _, m in data["lines"]}):
        lf, lm = data["lines"]["flat", Mt], data["lines"]["moving", Mt]
        text = (f"Along M_t = {Mt:g}: flat {_crossing_text(lf)}; moving {_crossing_text(lm)}")
        if lf.crossings and lm.crossings:
            a, b = lf.crossings[0], lm.crossings[0]
            text += (f". The first neutral point moves by {b.Qt - a.Qt:+.2f} in Q_t "
                     f"({100 * (b.Qt - a.Qt) / a.Qt:+.1f} %), its set "
                     + ("stays " + a.set if a.set == b.set else f"changes from {a.set} to {b.set}")
                     + f", its K_x from {a.K:.3f} to {b.K:.3f}")
            if Mt == 4.75:
                text += (f" (paper, flat: Q_t = {PAPER_B['Qt']:g}, K_x near {PAPER_B['K']:g}; ours "
                         f"flat {100 * (a.Qt - PAPER_B['Qt']) / PAPER_B['Qt']:+.2f} % from it)")
        out.append(text + ".")
    for name in ("A", "B"):
        cf, cm = data["chiefs"]["flat", name].dominant, data["chiefs"]["moving", name].dominant
        verdict = ("unstable with both" if cf and cm and cf.re > 0 and cm.re > 0 else
                   "stable with both" if (cf is None or cf.re <= 0) and (cm is None or cm.re <= 0)
                   else "unstable only with the " + ("flat" if cf and cf.re > 0 else "moving")
                   + " surface")
        out.append(f"Point {name}: flat dominant {_fmt_chief(cf)}; moving dominant "
                   f"{_fmt_chief(cm)}: {verdict}.")
    return out


def dispersion_claims(data) -> list[str]:
    out = []
    for name in ("A", "B"):
        parts = []
        for s in SURFACES:
            d = data["dispersion"][s, name]
            re = np.array([e.re for e in d.leading])
            k = int(np.argmax(re))
            e = d.leading[k]
            parts.append(f"{s}: largest Omega_r {re[k]:+.5f} at K_x = {d.K[k]:.2f} ("
                         + ("standing" if e.im == 0 else f"|Omega_i| = {abs(e.im):.3f}") + ")")
        text = f"Figure 9 at {name}: " + "; ".join(parts) + "."
        d = data["dispersion"]["moving", name]
        if len(d.K) > 1 and d.K[0] == 0.0:
            K1, e1, e0 = d.K[1], d.leading[1], d.leading[0]
            text += (f" Moving, long waves: at K_x = 0 the leading eigenvalue is {e0.re:+.5f}"
                     f"{e0.im:+.5f}i (the holdup mode is removed there), at K_x = {K1:g} "
                     f"Omega = {e1.re:+.5f}"
                     f"{e1.im:+.5f}i, i.e. Omega_r / K_x^2 = {e1.re / K1 ** 2:+.3f}: the holdup "
                     "mode, neutral at K_x = 0 (where a closed layer cannot change its mass), "
                     + ("damped" if e1.re < 0 else "NOT damped") + " at finite K_x.")
        out.append(text)
    return out


def mass_table(data) -> list[str]:
    rows = ["| point | K_x | flat: Omega | flat: mass balance defect | "
            "moving: Omega | moving: mass balance defect | moving: abs(eta) |",
            "|---|---|---|---|---|---|---|"]
    keys = sorted({(n, K) for (_, n, K) in data["mass"]})
    for name, K in keys:
        f = data["mass"].get(("flat", name, K))
        m = data["mass"].get(("moving", name, K))

        def omega(r):
            return f"{r['omega'].real:+.5f}{r['omega'].imag:+.4f}i" if r else "-"

        def defect(r):
            return "-" if r is None else f"{r['residual']:.2e}"

        rows.append(f"| {name} | {K:.3f} | {omega(f)} | {defect(f)} | {omega(m)} | {defect(m)} | "
                    + (f"{abs(m['eta']):.3f}" if m else "-") + " |")
    return rows


# ## Figures

def plot_diagrams(data, path):
    fig, axes = figure(ncols=2, width=5.2, height=4.6, constrained_layout=True)
    levels = [-0.4, -0.2, -0.1, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4]
    for ax, s in zip(axes[0], SURFACES):
        d = data["diagrams"][s]
        X, Y = np.meshgrid(d.Mt, d.Qt, indexing="ij")
        L, S, dom = d.field("L"), d.field("S"), d.field("dominant")
        labelled = []
        if L.count() > 3:
            labelled.append(ax.contour(X, Y, L, levels=levels, colors="0.45", linewidths=2.0))
        if S.count() > 3:
            labelled.append(ax.contour(X, Y, S, levels=levels, colors="C0", linewidths=0.8))
        if dom.count() > 3:
            ax.contour(X, Y, dom, levels=[0.0], colors="k", linewidths=2.2)
        avoid = []
        for Mt in sorted({m for _, m in data["lines"]}):
            for c in data["lines"][s, Mt].crossings:
                ax.plot([Mt], [c.Qt], "ko", ms=5, mfc="w")
                avoid.append((Mt, c.Qt))
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        for name, (Mt, Qt) in (("A", POINT_A), ("B", POINT_B)):
            ax.plot([Mt], [Qt], "k*", ms=10)
            ax.annotate(name, (Mt, Qt), xytext=(5, 4), textcoords="offset points")
            # the marker and its letter (up and right of it)
            avoid += [(Mt, Qt), (Mt + 0.03 * (x1 - x0), Qt + 0.03 * (y1 - y0))]
        label_contours(ax, labelled, avoid)
        ax.set_xlabel("$M_t$")
        ax.set_ylabel("$Q_t$")
        ax.set_title(f"{s} surface: L (grey), S (blue), neutral (black)", fontsize=9)
    files.save_figure(fig, path)
    close(fig)


def plot_dispersion(data, path):
    fig, axes = figure(ncols=2, nrows=2, width=4.6, height=3.2, constrained_layout=True)
    style = {"flat": ("C0", "-"), "moving": ("C3", "--")}
    for col, name in enumerate(("A", "B")):
        for s in SURFACES:
            d = data["dispersion"][s, name]
            color, ls = style[s]
            axes[0, col].plot(d.K, [e.re for e in d.leading], color=color, ls=ls, label=s)
            axes[1, col].plot(d.K, [abs(e.im) for e in d.leading], color=color, ls=ls, label=s)
            for c in d.chiefs:
                axes[0, col].plot([c.K], [c.re], "o" if c.set == "L" else "s", mfc="none",
                                  mec=color, ms=7)
        axes[0, col].axhline(0.0, color="0.5", lw=0.8)
        Mt, Qt = POINT_A if name == "A" else POINT_B
        axes[0, col].set_title(f"{name}: $M_t$ = {Mt:g}, $Q_t$ = {Qt:g}", fontsize=9)
        axes[0, col].set_ylabel(r"$\Omega_r$ of the leading mode")
        axes[1, col].set_ylabel(r"$|\Omega_i|$")
        axes[1, col].set_xlabel("$K_x$")
        axes[0, col].legend(title="chiefs: o L, [] S", fontsize=7, title_fontsize=7)
    files.save_figure(fig, path)
    close(fig)


def plot_patterns(data, path, lift=0.08):
    pats = data["patterns"]
    fig, axes = figure(ncols=len(pats), width=4.8, height=3.4, constrained_layout=True)
    for ax, (s, p) in zip(axes[0], pats.items()):
        lam = 2 * np.pi / p["K"]
        X = np.linspace(0.0, 2 * lam, 161)
        field = np.real(p["nu"][:, None] * np.exp(1j * p["K"] * X[None, :]))
        scale = np.max(np.abs(field))
        ax.grid(False)
        m = ax.pcolormesh(X / lam, p["Y"], field / scale, cmap="gray_r", vmin=-1, vmax=1,
                          shading="auto")
        if p["eta"] is not None:
            # the surface Y = 1 + eta(X), eta scaled with the same factor as v' and lifted
            surf = 1.0 + lift * np.real(p["eta"] * np.exp(1j * p["K"] * X)) / scale
            ax.plot(X / lam, surf, color="C3", lw=1.5, label=r"$1 + a\,\eta(X)$")
            ax.legend(loc="lower right", fontsize=7)
        ax.set_ylim(0.0, 1.0 + 2 * lift)
        ax.set_xlabel(r"$X / \lambda_x$")
        ax.set_ylabel("$Y$")
        kind = "standing" if p["omega"].imag == 0 else "travelling"
        ax.set_title(f"{s}: {p['set']}, $K_x$ = {p['K']:.3f} ({kind})", fontsize=9)
        fig.colorbar(m, ax=ax, label=r"Re $v'$ (scaled; dark = dense)")
    files.save_figure(fig, path)
    close(fig)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Mt = grid(MT_QUICK if quick else MT_GRID, "M_t")
    Qt = grid(QT_QUICK if quick else QT_GRID, "Q_t")
    Ks = k_grid(K_QUICK if quick else K_GRID)
    lines_Qt = list(grid(QT_QUICK if quick else LINES_QT, "Q_t"))
    data = compute(Mt, Qt, Ks, lines_Qt, check_points=CHECK_POINTS[:2] if quick else CHECK_POINTS,
                   cache_dir=out / "cache", session=session)
    plot_diagrams(data, out / "fig27_moving_surface_diagram.png")
    plot_dispersion(data, out / "fig27_moving_surface_dispersion.png")
    plot_patterns(data, out / "fig27_moving_surface_pattern.png")
    d = data["diagrams"]
    rows = []
    for s in SURFACES:
        for i, Mt_i in enumerate(d[s].Mt):
            for j, Qt_j in enumerate(d[s].Qt):
                c = d[s].chiefs(i, j)
                L = c.L if c else None
                S = c.S if c else None
                rows.append([s, Mt_i, Qt_j, L.re if L else "", S.re if S else "",
                             S.K if S else "", c.dominant.set if c and c.dominant else ""])
    files.write_csv(out / "fig27_moving_surface.csv",
                 ["surface", "Mt", "Qt", "L_re", "S_re", "S_K", "dominant"], rows)
    t = data["times"]
    errs = {s: d[s].max_error_estimate() for s in SURFACES}
    lines = [
        "## The moving free surface: figures 8 and 9, neutral curves, dominant pattern",
        "",
        "The paper's linear theory (flat surface, top conditions at Y = 1, no kinematic "
        "condition) beside the mass-conserving one (`--surface moving`: eta_t = V(1), top "
        "conditions carried to Y = 1 + eta), on the same operating points.",
        "",
        "**Mass.** The column mass balance Omega (int v' dY + v0(1) eta) + i K_x int v0 U dY "
        "= 0 of the leading mode that has a solids fraction (P3, 48 cells; eta = 0 for the "
        "flat surface), at K_x = 0 and at each surface's dominant K_x: its defect is the "
        "modulus of the sum over the sum of the terms' moduli, 0 when mass is conserved and 1 "
        "when nothing balances the flux through the lid (at K_x = 0, |int v' + v0(1) eta| / "
        "(int |v'| + v0(1) |eta|); a flat mode with v' of one sign has 1). Eigenvectors have "
        "unit L2 norm, so |eta| compares with the fields.",
        "",
        *mass_table(data),
        "",
        "![fig27 diagram](fig27_moving_surface_diagram.png)",
        "",
        f"Figure 8, both surfaces ({len(Mt)} x {len(Qt)} points, M_t {Mt[0]:g}-{Mt[-1]:g}, Q_t "
        f"{Qt[0]:g}-{Qt[-1]:g}"
        + ("; the --quick grid" if (len(Mt), len(Qt)) != (15, 27) else "; figure 8's grid")
        + f"); P{SWEEP_RESOLUTION.degree} on {SWEEP_RESOLUTION.cells} cells; black "
        "circles: neutral points found by root finding on the lines below. Data: "
        "`fig27_moving_surface.csv`.",
        "",
        *[f"- {c}" for c in claims(data)],
        "",
        "![fig27 dispersion](fig27_moving_surface_dispersion.png)",
        "",
        *[f"- {c}" for c in dispersion_claims(data)],
        "",
        "![fig27 pattern](fig27_moving_surface_pattern.png)",
        "",
        "Dominant mode at B, Re{v'(Y) exp(i K_x X)} over two wavelengths (each scaled to its "
        "largest |v'|); the red line is the moving surface 1 + a eta(X) with eta scaled by the "
        "same factor and a = 0.08 for visibility. "
        + " ".join(f"{s} ({p['set']} at K_x = {p['K']:.3f}): Omega = "
                   f"{p['omega'].real:+.5f}{p['omega'].imag:+.4f}i"
                   + (f", |eta| / max|v'| = {abs(p['eta']) / np.max(np.abs(p['nu'])):.3f}"
                      if p["eta"] is not None else "") + "."
                   for s, p in data["patterns"].items()),
        "",
        f"Resolution: largest error estimate of a chief over the grid (against "
        f"{SWEEP_RESOLUTION.cells // 2} cells) {errs['flat']:.1e} (flat), {errs['moving']:.1e} "
        "(moving).",
    ]
    what = {"resolution": f"P{REFERENCE.degree} on {REFERENCE.cells} cells",
            "search": "the flat surface's K search (step 0.25, extended to 32 while Omega_r rises)"}
    for key, checks in data["checks"].items():
        if not checks:
            continue
        worst = max(c["max_diff"] for c in checks)
        same = all(c["same_structure"] for c in checks)
        lines.append(
            f"Moving chiefs against {what[key]} at "
            + ", ".join(f"({c['Mt']:g}, {c['Qt']:g})" for c in checks)
            + f": largest |Delta Omega_r| {worst:.1e}; same chiefs present: "
            f"{'yes' if same else 'NO'}.")
    failed = sum(len(d[s].failures()) for s in SURFACES)
    if failed:
        lines.append(f"**Failed grid points: {failed}.**")
    lines.append(
        f"Run time {data['runtime_s']:.1f} s: diagrams {t['diagram_flat']:.1f} s (flat; "
        f"{d['flat'].stats['cached']} points from the cache) and {t['diagram_moving']:.1f} s "
        f"(moving; {d['moving'].stats['cached']} from the cache), neutral lines "
        f"{t['neutral']:.1f} s, dispersion, mass and patterns {t['dispersion_patterns']:.1f} s, "
        f"checks {t['checks']:.1f} s.")
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
