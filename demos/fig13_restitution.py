# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 13: the neutral contour for several restitution coefficients
#
# Neutral contours ($\Omega_r = 0$ of the dominant eigenvalue) in the $(M_t, Q_t)$ plane,
# (a) for particle-wall restitution $e_w = 0.5$, 0.7, 0.9 at $e_p = 0.9$ and (b) for
# particle-particle restitution $e_p = 0.85$, 0.9, 0.95 at $e_w = 0.5$ (paper, section 4,
# figure 13). Circles: the dividing points where the neutral contour passes from the layer
# mode (L chief reaching zero, small $M_t$) to the stationary mode (S chief, large $M_t$),
# joined by a thin dash-dotted line as in the paper. The paper: a lower $e_w$ needs more
# energy to reach the least-stable state and enlarges the range of the stationary mode;
# $e_p$ acts the same way.
#
# Method (fem_granular.chiefs.contour.neutral_curve): on each $M_t$ the zeros of the L chief and of
# the S chief along $Q_t$ are located by brentq, each followed from the previous $M_t$'s
# (bracketed by doubling steps; $K_x$ of the S chief maximised by Brent at every evaluation,
# starting from the previous $K_x$); the neutral $Q_t$ is the lower of the two. The dividing
# point is the $M_t$ where the two zeros coincide, by brentq along $M_t$.
#
# Run: `.venv/bin/python demos/fig13_restitution.py [--out results/]` (about 40 s; results
# are cached per material under OUT/cache, a repeated run takes a second). Part of
# `fem-granular reproduce`. Resolution: the diagram's (P4 on 16 cells, grading 3);
# self-convergence: the error estimates (against half the cells) of the chiefs at the zeros.

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import neutral_lines as nl
from fem_granular.studies.verdicts import markdown

STYLES = ("-", "--", ":")
# -


# ## Figure

def plot(data, path):
    fig, axes = figure(ncols=2, width=5.2, height=4.6)
    for ax, (panel, values, name) in zip(axes[0], nl.PANELS):
        dividing = []
        for style, e in zip(STYLES, values):
            c = data["curves"][(panel, e)]
            # The dividing points lie on the contour, at its corner (L zero meets S zero).
            pts = sorted([(r["Mt"], r["Qt"]) for r in c["rows"] if r["Qt"] is not None]
                         + [(d["Mt"], d["Qt"]) for d in c["dividing"]])
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "k" + style, lw=1.6,
                    label=f"${name}$ = {e:g}")
            for dvd in c["dividing"]:
                dividing.append((dvd["Mt"], dvd["Qt"]))
                ax.plot([dvd["Mt"]], [dvd["Qt"]], "o", color="C3", mfc="w", ms=7)
        if len(dividing) > 1:
            dividing.sort()
            ax.plot([p[0] for p in dividing], [p[1] for p in dividing], color="C3", lw=0.8,
                    ls="-.", label="L/S dividing points")
        ax.set_xlabel("$M_t$")
        ax.set_ylabel("$Q_t$ at $\\Omega_r = 0$")
        ax.set_title(f"({panel}) effect of ${name}$")
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle("Figure 13: neutral contours (stable below, unstable above)")
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def write_csv(data, path):
    rows = []
    for (panel, e), c in data["curves"].items():
        for r in c["rows"]:
            rows.append([panel, e, r["Mt"], r["Qt"] if r["Qt"] is not None else "",
                         r["set"] or "", r["L"]["Qt"] if r["L"] else "",
                         r["S"]["Qt"] if r["S"] else ""])
    files.write_csv(path, ["panel", "value", "Mt", "Qt_neutral", "set", "Qt_L_zero",
                           "Qt_S_zero"], rows)


def table(data) -> list[str]:
    Mts = data["Mt"]
    lines = ["| panel | value | neutral Q_t at M_t = " + " / ".join(f"{m:g}" for m in Mts)
             + " | dividing point (M_t, Q_t) |", "|---|---|---|---|"]
    for (panel, e), c in data["curves"].items():
        qs = " / ".join("-" if nl.neutral_at(c, m) is None else f"{nl.neutral_at(c, m):.2f}"
                        for m in Mts)
        dv = ", ".join(f"({d['Mt']:.3f}, {d['Qt']:.2f})" for d in c["dividing"]) or "none in range"
        lines.append(f"| ({panel}) | {'e_w' if panel == 'a' else 'e_p'} = {e:g} | {qs} | {dv} |")
    return lines


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = nl.fig13_compute(nl.FIG13_MT_QUICK if quick else nl.FIG13_MT,
                            cache_dir=out / "cache")
    plot(data, out / "fig13_restitution.png")
    write_csv(data, out / "fig13_restitution.csv")
    res, Mts = data["resolution"], data["Mt"]
    err = max(c.get("max_error_estimate", 0.0) for c in data["curves"].values())
    return "\n".join([
        "## Figure 13: neutral contours for several restitution coefficients",
        "",
        "![fig13](fig13_restitution.png)",
        "",
        f"Data: `fig13_restitution.csv`. {len(Mts)} values of M_t "
        f"({Mts[0]:g}-{Mts[-1]:g}) per material, zeros by brentq to 1e-3 in Q_t; "
        f"P{res.degree} on {res.cells} cells. {data['runtime_s']:.1f} s "
        f"({data['cached']} of 5 materials from the cache). Self-convergence: largest error "
        f"estimate of a chief at its zero (against {res.cells // 2} cells) {err:.2e}.",
        "",
        *table(data),
        "",
        "The paper's reading of figure 13 (section 4); it gives no numbers for figure 13 in "
        "its text:",
        "",
        markdown(nl.fig13_verdicts(data)),
    ])


if __name__ == "__main__":
    run_scene(scene)
