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
# Method (fem_granular.chiefs.crossings.neutral_curve): on each $M_t$ the zeros of the L chief and of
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
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.diagram import Cache, cache_inputs, make_search
from fem_granular.chiefs import KSearch, neutral_curve
from fem_granular.core import SWEEP_RESOLUTION, Material
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

E_W = (0.5, 0.7, 0.9)
E_P = (0.85, 0.9, 0.95)
MT_VALUES = np.round(np.arange(2.5, 5.5 + 1e-9, 0.5), 10)
MT_QUICK = np.round(np.arange(2.5, 5.5 + 1e-9, 1.0), 10)
QT_GUESS = 12.0
STYLES = ("-", "--", ":")
# -


# ## Computation

def materials():
    base = Material()
    out = {("a", e): base.replace(e_w=e) for e in E_W}
    out.update({("b", e): base.replace(e_p=e) for e in E_P})
    return out


def _as_dict(curve):
    rows = []
    for r in curve["rows"]:
        rows.append({"Mt": r["Mt"], "Qt": r["Qt"], "set": r["set"],
                     **{w: (None if r[w] is None else r[w].as_dict()) for w in ("L", "S")}})
    return {"rows": rows, "dividing": curve["dividing"]}


def one_material(material, Mt_values, resolution, cache):
    inputs = cache_inputs("neutral_curve", material, resolution, KSearch(),
                          Mt=list(Mt_values), Qt_guess=QT_GUESS)
    found = cache.load(inputs) if cache else None
    if found is not None:
        return {k: v for k, v in found.items() if k != "inputs"}, True
    search = make_search(resolution, material)
    t0 = time.perf_counter()
    curve = _as_dict(neutral_curve(search, Mt_values, QT_GUESS, material))
    curve["runtime_s"] = time.perf_counter() - t0
    curve["solves"] = search.solves
    # Error estimates of the chiefs at the zeros (their Omega_r is ~0 there).
    curve["max_error_estimate"] = max(
        [r[w]["error_estimate"] for r in curve["rows"] for w in ("L", "S") if r.get(w) and
         "error_estimate" in r[w]] + [0.0])
    if cache:
        cache.store(inputs, curve)
    return curve, False


def compute(Mt_values=MT_VALUES, resolution=None, cache_dir=None):
    resolution = resolution or SWEEP_RESOLUTION
    cache = Cache(cache_dir) if cache_dir is not None else None
    t0 = time.perf_counter()
    curves, cached = {}, 0
    memo = {}
    for key, material in materials().items():
        if material not in memo:
            memo[material] = one_material(material, Mt_values, resolution, cache)
            cached += memo[material][1]
        curves[key] = memo[material][0]
    return {"curves": curves, "resolution": resolution, "cached": cached,
            "runtime_s": time.perf_counter() - t0}


def plot(data, path):
    fig, axes = figure(ncols=2, width=5.2, height=4.6)
    for ax, panel, values, name in ((axes[0, 0], "a", E_W, "e_w"), (axes[0, 1], "b", E_P, "e_p")):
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


def neutral_at(curve, Mt):
    for r in curve["rows"]:
        if abs(r["Mt"] - Mt) < 1e-9:
            return r["Qt"]
    return None


def monotone(values, increasing):
    pairs = list(zip(values[:-1], values[1:]))
    return all((b > a) if increasing else (b < a) for a, b in pairs)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Mt_values = MT_QUICK if quick else MT_VALUES
    data = compute(Mt_values, cache_dir=out / "cache")
    plot(data, out / "fig13_restitution.png")
    rows = []
    for (panel, e), c in data["curves"].items():
        for r in c["rows"]:
            rows.append([panel, e, r["Mt"], r["Qt"] if r["Qt"] is not None else "",
                         r["set"] or "", r["L"]["Qt"] if r["L"] else "",
                         r["S"]["Qt"] if r["S"] else ""])
    files.write_csv(out / "fig13_restitution.csv",
                 ["panel", "value", "Mt", "Qt_neutral", "set", "Qt_L_zero", "Qt_S_zero"], rows)
    res = data["resolution"]
    err = max(c.get("max_error_estimate", 0.0) for c in data["curves"].values())
    lines = [
        "## Figure 13: neutral contours for several restitution coefficients",
        "",
        "![fig13](fig13_restitution.png)",
        "",
        f"Data: `fig13_restitution.csv`. {len(Mt_values)} values of M_t "
        f"({Mt_values[0]:g}-{Mt_values[-1]:g}) per material, zeros by brentq to 1e-3 in Q_t; "
        f"P{res.degree} on {res.cells} cells. {data['runtime_s']:.1f} s "
        f"({data['cached']} of 5 materials from the cache). Self-convergence: largest error "
        f"estimate of a chief at its zero (against {res.cells // 2} cells) {err:.2e}.",
        "",
        "| panel | value | neutral Q_t at M_t = " + " / ".join(f"{m:g}" for m in Mt_values)
        + " | dividing point (M_t, Q_t) |",
        "|---|---|---|---|",
    ]
    for (panel, e), c in data["curves"].items():
        qs = " / ".join("-" if neutral_at(c, m) is None else f"{neutral_at(c, m):.2f}"
                        for m in Mt_values)
        dv = ", ".join(f"({d['Mt']:.3f}, {d['Qt']:.2f})" for d in c["dividing"]) or "none in range"
        lines.append(f"| ({panel}) | {'e_w' if panel == 'a' else 'e_p'} = {e:g} | {qs} | {dv} |")
    checks = []
    for panel, values, name in (("a", E_W, "e_w"), ("b", E_P, "e_p")):
        curves = [data["curves"][(panel, e)] for e in values]
        both = [m for m in Mt_values if all(neutral_at(c, m) is not None for c in curves)]
        lower = bool(both) and all(
            monotone([neutral_at(c, m) for c in curves], increasing=False) for m in both)
        div = [c["dividing"][0]["Mt"] if c["dividing"] else None for c in curves]
        shrinks = None not in div and monotone(div, increasing=True)
        checks.append(
            f"- ({panel}) Paper: a lower {name} needs more energy to reach the least-stable "
            "state and enlarges the range of the stationary mode. Ours: raising "
            f"{name} lowers the neutral Q_t at every M_t: {'yes' if lower else '**not**'} "
            f"({len(both)} of {len(Mt_values)} M_t have a neutral point for every {name}); "
            "the dividing point moves to larger M_t (the stationary mode's range shrinks): "
            f"{'yes' if shrinks else '**not**'} (M_t = "
            + ", ".join("-" if d is None else f"{d:.3f}" for d in div) + ").")
    lines += [""] + checks + ["", "The paper gives no numbers for figure 13 in its text."]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
