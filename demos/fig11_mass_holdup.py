# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 11: mode evolution with the mass holdup at fixed energy input
#
# $\Omega_r$ of the leading eigenvalue against $K_x$ at $Q_t = 46.67$ for $M_t = 2.5$, 3.1,
# 3.32, 4.0, 4.56 and 5.0 (paper, section 4, figure 11), chiefs marked (circle: L, square:
# S). The paper: the layer mode alone at small $M_t$; the S chief is born at $M_t = 3.1$,
# dominates after $M_t = 3.32$ (stationary mode), and the dominant $\Omega_r$ falls to zero
# at $M_t = 4.56$; stable beyond. We locate the same three events ourselves along $M_t$ at
# this $Q_t$: the birth of the S chief by bisection on its existence, the L/S exchange by
# brentq on $\Omega_L - \Omega_S$, the neutral point by brentq on the dominant $\Omega_r$
# ($K_x$ maximised at every evaluation).
#
# Run: `.venv/bin/python demos/fig11_mass_holdup.py [--out results/]` (about 10 s).
# Part of `fem-granular reproduce`.
#
# Resolution: the diagram's (P4 on 16 cells, grading 3); self-convergence: the error
# estimates (against half the cells) of every plotted eigenvalue.

# +
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from fem_granular.core import files
from fem_granular.diagram import make_search
from fem_granular.core import SWEEP_RESOLUTION, Material
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

QT = 46.67
MT_VALUES = (2.5, 3.1, 3.32, 4.0, 4.56, 5.0)
K_GRID = np.round(np.arange(0.0, 4.0 + 1e-9, 0.05), 10)
K_QUICK = np.round(np.arange(0.0, 4.0 + 1e-9, 0.2), 10)
PAPER = {"S_born": 3.1, "S_dominant": 3.32, "neutral": 4.56}
XTOL = 1e-3
# 'Equal' and 'zero' in the paper's curve statements, in Omega_r (as for figure 10).
CLOSE = 2e-3
# The paper's statement about each curve (section 4), as a check on our chiefs there.
PAPER_CURVES = {
    2.5: ("layer mode, L-C the only chief", lambda c: c.dominant.set == "L" and c.S is None),
    3.1: ("S-C newborn", lambda c: c.S is not None),
    3.32: ("L-C = S-C (S dominant after)",
           lambda c: c.L is not None and c.S is not None and abs(c.L.re - c.S.re) < CLOSE),
    4.0: ("stationary mode (S dominant)", lambda c: c.dominant.set == "S"),
    4.56: ("dominant Omega_r reaches zero", lambda c: abs(c.dominant.re) < CLOSE),
    5.0: ("stable", lambda c: c.dominant.re < 0),
}
# -


# ## Computation

class MtLine:
    """Chiefs along M_t at fixed Q_t, memoised, the S search starting from the nearest
    evaluated K_S (the base state continues in M_t)."""

    def __init__(self, search, Qt, material):
        self.search, self.Qt, self.material = search, Qt, material
        self.points = {}

    def at(self, Mt):
        Mt = float(Mt)
        if Mt not in self.points:
            known = [(abs(m - Mt), c.S.K) for m, c in self.points.items() if c.S is not None]
            hint = min(known)[1] if known else None
            self.points[Mt] = self.search.at(Mt, self.Qt, self.material, K_hint=hint)
        return self.points[Mt]


def locate_events(line, Mt_scan):
    """Birth of the S chief, L -> S dominance and the dominant's zero, bracketed on Mt_scan."""
    scan = [line.at(m) for m in Mt_scan]
    events = {}
    for a, b in zip(scan[:-1], scan[1:]):
        if "S_born" not in events and a.S is None and b.S is not None:
            lo, hi = a.Mt, b.Mt
            while hi - lo > XTOL:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if line.at(mid).S is None else (lo, mid)
            events["S_born"] = 0.5 * (lo + hi)
        if ("S_dominant" not in events and a.dominant.set == "L" and b.dominant.set == "S"
                and a.S is not None and b.L is not None):
            try:
                events["S_dominant"] = brentq(lambda m: line.at(m).L.re - line.at(m).S.re,
                                              a.Mt, b.Mt, xtol=XTOL)
            except AttributeError:
                pass    # a chief vanishes inside the bracket: no crossing to locate here
        if "neutral" not in events and (a.dominant.re > 0) != (b.dominant.re > 0):
            events["neutral"] = brentq(lambda m: line.at(m).dominant.re, a.Mt, b.Mt, xtol=XTOL)
    return events


def compute(Mt_values=MT_VALUES, Qt=QT, Ks=K_GRID, resolution=SWEEP_RESOLUTION,
            material=Material(), Mt_scan=np.arange(2.5, 5.01, 0.1)):
    t0 = time.perf_counter()
    search = make_search(resolution, material)
    curves = []
    for Mt in Mt_values:
        curves.append({"Mt": Mt, "chiefs": search.at(Mt, Qt, material),
                       **search.curve(Mt, Qt, Ks, material)})
    line = MtLine(search, Qt, material)
    events = locate_events(line, np.round(Mt_scan, 10))
    return {"curves": curves, "events": events, "Qt": Qt, "resolution": resolution,
            "runtime_s": time.perf_counter() - t0, "solves": search.solves}


def plot(data, path):
    fig, axes = figure(width=6.5, height=4.8)
    ax = axes[0, 0]
    for n, c in enumerate(data["curves"]):
        color = f"C{n}"
        ax.plot(c["K"], c["re"], color=color,
                label=f"{chr(ord('a') + n)}' $M_t$ = {c['Mt']:g}")
        ch = c["chiefs"]
        if ch.L is not None:
            # Shrinking sizes: circles of neighbouring curves at nearly the same Omega_r
            # (e', f') nest instead of hiding each other.
            ax.plot([0.0], [ch.L.re], "o", color=color, mfc="none", ms=11 - n)
        if ch.S is not None and ch.S.K <= c["K"][-1]:
            ax.plot([ch.S.K], [ch.S.re], "s", color=color, mfc="none", ms=8)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xlabel("$K_x$")
    ax.set_ylabel(r"$\Omega_r$")
    lo = min(float(np.min(c["re"])) for c in data["curves"])
    ax.set_ylim(max(lo, -1.0) - 0.05, None)
    ax.set_title(f"Figure 11: modes at $Q_t$ = {data['Qt']:g} as $M_t$ rises")
    ax.legend(fontsize=8, loc="best")
    files.save_figure(fig, path)
    close(fig)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = compute(Ks=K_QUICK if quick else K_GRID,
                   Mt_scan=np.arange(2.5, 5.01, 0.25 if quick else 0.1))
    plot(data, out / "fig11_mass_holdup.png")
    rows = [[c["Mt"], data["Qt"], K, r, i, e] for c in data["curves"]
            for K, r, i, e in zip(c["K"], c["re"], c["im"], c["error_estimate"])]
    files.write_csv(out / "fig11_mass_holdup.csv", ["Mt", "Qt", "K", "re", "im", "error_estimate"],
                 rows)
    err = max(float(np.max(c["error_estimate"])) for c in data["curves"])
    res = data["resolution"]
    lines = [
        "## Figure 11: mode evolution with the mass holdup",
        "",
        "![fig11](fig11_mass_holdup.png)",
        "",
        f"Data: `fig11_mass_holdup.csv`. Q_t = {data['Qt']:g}; P{res.degree} on {res.cells} "
        f"cells; {data['solves']} eigen solves in {data['runtime_s']:.1f} s. "
        f"Self-convergence (against {res.cells // 2} cells): largest error estimate "
        f"{err:.1e}.",
        "",
        "| curve | M_t | L-C Omega_r | S-C Omega_r (K_x) | dominant | paper says | holds |",
        "|---|---|---|---|---|---|---|",
    ]
    held, said = 0, 0
    for n, c in enumerate(data["curves"]):
        ch = c["chiefs"]
        text, check = PAPER_CURVES.get(c["Mt"], ("-", None))
        ok = None if check is None else bool(check(ch))
        held += bool(ok)
        said += ok is not None
        lines.append(f"| {chr(ord('a') + n)}' | {c['Mt']:g} | "
                     + (f"{ch.L.re:+.5f}" if ch.L else "absent") + " | "
                     + (f"{ch.S.re:+.5f} ({ch.S.K:.3f})" if ch.S else "absent") + " | "
                     + f"{ch.dominant.set} ({ch.dominant.re:+.5f}) | {text} | "
                     + ("-" if ok is None else "yes" if ok else "**no**") + " |")
    lines += ["", f"{held} of {said} statements hold at the paper's M_t ('equal' and 'zero' "
              f"within {CLOSE:g} in Omega_r); the events themselves, located in ours:"]
    names = {"S_born": "S chief born", "S_dominant": "S chief becomes dominant (L-C = S-C)",
             "neutral": "dominant Omega_r reaches zero"}
    lines += ["", "| event along M_t | paper M_t | ours M_t | difference |", "|---|---|---|---|"]
    for key, text in names.items():
        ours = data["events"].get(key)
        lines.append(f"| {text} | {PAPER[key]:g} | "
                     + (f"{ours:.3f} | {100 * (ours - PAPER[key]) / PAPER[key]:+.1f} % |"
                        if ours is not None else "not found | - |"))
    lines += ["", "Events located along M_t at fixed Q_t (bisection on the S chief's "
              f"existence, brentq on Omega_L - Omega_S and on the dominant Omega_r) to {XTOL:g}."]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
