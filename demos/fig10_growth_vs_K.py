# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 10: growth rate against wavenumber as the energy input rises
#
# $\Omega_r$ of the leading eigenvalue against $K_x$ at fixed mass holdup, (a) $M_t = 2.75$,
# (b) $M_t = 3.35$, (c) $M_t = 4.75$, for the energy inputs of the paper's figure 10 caption
# (curves a', b', ...). Circles mark the L chief ($K_x = 0$ where that is a local maximum),
# squares the S chief (largest local maximum at $K_x > 0$, located by Brent iteration), both
# from fem_granular.chiefs.crossings.ChiefSearch as in the stability diagram. The paper's text
# describes each curve (which chief exists, which dominates, where one reaches zero); the
# report sets our chiefs beside those statements.
#
# Run: `.venv/bin/python demos/fig10_growth_vs_K.py [--out results/]` (about 25 s: 18 curves
# of 81 wavenumbers, and the events located along Q_t).
# Part of `fem-granular reproduce`.
#
# Resolution: the diagram's (P4 on 16 cells, grading 3). Self-convergence: every plotted
# eigenvalue carries its error estimate against half the cells; the report gives the
# largest along all curves, and the largest for the chiefs.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.diagram import make_search
from fem_granular.chiefs import QtLine
from fem_granular.core import SWEEP_RESOLUTION, Material
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

CASES = {
    2.75: (11.66, 15.74, 29.15, 34.99, 46.65),
    3.35: (26.24, 30.32, 40.82, 49.56, 52.48, 58.31),
    4.75: (51.31, 68.80, 79.30, 99.13, 114.29, 126.45, 134.11),
}
K_GRID = np.round(np.arange(0.0, 4.0 + 1e-9, 0.05), 10)
K_QUICK = np.round(np.arange(0.0, 4.0 + 1e-9, 0.2), 10)


def _L(c):
    return c.L is not None


def _S(c):
    return c.S is not None


# The paper's statements about each curve (section 4), as checks on our chiefs at the
# paper's Q_t, and the event each names, which we locate ourselves along Q_t: ("zero", set),
# ("equal", None) for L-C = S-C, ("appears"/"vanishes", set), or None; a third entry "by"
# marks a statement that only bounds the event (the chief is gone by this Q_t).
PAPER = {
    (2.75, 11.66): ("growth rate negative for every K_x", lambda c: c.dominant.re < 0, None),
    (2.75, 15.74): ("L-C reaches zero (least-stable point)",
                    lambda c: _L(c) and abs(c.L.re) < 2e-3, ("zero", "L")),
    (2.75, 29.15): ("unstable, L-C dominant", lambda c: c.dominant.set == "L" and c.L.re > 0, None),
    (2.75, 34.99): ("unstable, L-C dominant", lambda c: c.dominant.set == "L" and c.L.re > 0, None),
    (2.75, 46.65): ("S-C has blended into L-C (gone)", lambda c: not _S(c),
                    ("vanishes", "S", "by")),
    (3.35, 26.24): ("L-C reaches zero", lambda c: _L(c) and abs(c.L.re) < 2e-3, ("zero", "L")),
    (3.35, 30.32): ("L-C = S-C", lambda c: _L(c) and _S(c) and abs(c.L.re - c.S.re) < 2e-3,
                    ("equal", None)),
    (3.35, 40.82): ("S-C dominant", lambda c: c.dominant.set == "S", None),
    (3.35, 49.56): ("L-C = S-C again (upper branch)",
                    lambda c: _L(c) and _S(c) and abs(c.L.re - c.S.re) < 2e-3, ("equal", None)),
    (3.35, 52.48): ("L-C dominant again", lambda c: c.dominant.set == "L", None),
    (3.35, 58.31): ("S-C gone", lambda c: not _S(c), ("vanishes", "S", "by")),
    (4.75, 51.31): ("S-C reaches zero, S dominant",
                    lambda c: c.dominant.set == "S" and abs(c.S.re) < 2e-3, ("zero", "S")),
    (4.75, 68.80): ("L-C also reaches zero, S still dominant",
                    lambda c: _L(c) and abs(c.L.re) < 2e-3 and c.dominant.set == "S",
                    ("zero", "L")),
    (4.75, 79.30): ("L-C begins to vanish", lambda c: c.dominant.set == "S", ("vanishes", "L")),
    (4.75, 99.13): ("one peak only (no L-C)", lambda c: not _L(c) and _S(c), None),
    (4.75, 114.29): ("L-C reappears", lambda c: _L(c) and _S(c), ("appears", "L")),
    (4.75, 126.45): ("L-C catches S-C: layer mode from here",
                     lambda c: c.dominant.set == "L" and (not _S(c) or abs(c.L.re - c.S.re) < 2e-3),
                     ("equal", None)),
    (4.75, 134.11): ("L-C the only chief", lambda c: _L(c) and not _S(c), None),
}
# Which curve the paper's text names as the first without a chief (figure 10(a): S-C "finally
# disappears" at e'; (b): S-C disappears at f'; (c): L-C "begins to vanish" at c'), and what
# it says about the S-C wavenumber as Q_t rises ((a): "appears at a smaller K_x for a higher
# energy input"; the other panels: nothing).
PAPER_VANISH = {2.75: ("S", 4), 3.35: ("S", 5), 4.75: ("L", 2)}
PAPER_S_K = {2.75: "falls"}
# -


# ## Computation

def compute(cases=CASES, Ks=K_GRID, resolution=SWEEP_RESOLUTION, material=Material()):
    t0 = time.perf_counter()
    search = make_search(resolution, material)
    panels = {}
    for Mt, Qts in cases.items():
        curves = []
        for Qt in Qts:
            chiefs = search.at(Mt, Qt, material)
            curve = search.curve(Mt, Qt, Ks, material)
            curves.append({"Qt": Qt, "chiefs": chiefs, **curve})
        panels[Mt] = curves
    events = {Mt: locate_events(search, Mt, curves, material) for Mt, curves in panels.items()}
    return {"panels": panels, "events": events, "resolution": resolution,
            "runtime_s": time.perf_counter() - t0, "solves": search.solves}


def locate_events(search, Mt, curves, material):
    """Our own Q_t of each kind of event along M_t, bracketed by the curves' Q_t: zeros of
    each chief, L-C = S-C (mode changes), chiefs appearing or vanishing."""
    line = QtLine(search, Mt, material)
    for c in curves:
        line.points[float(c["Qt"])] = c["chiefs"]
    Qts = [float(c["Qt"]) for c in curves]
    ev = []
    for w in ("L", "S"):
        ev += [(("zero", w), c.Qt) for c in line.crossings(Qts, w, xtol=1e-3)]
        ev += [((e["event"], w), e["Qt"]) for e in line.existence_changes(Qts, w)]
    ev += [(("equal", None), m.Qt) for m in line.mode_changes(Qts, xtol=1e-3)]
    return ev


def nearest_event(events, kind, Qt):
    hits = [q for k, q in events if k == kind]
    return min(hits, key=lambda q: abs(q - Qt)) if hits else None


def _letter(n: int) -> str:
    return f"{chr(ord('a') + n)}'"


def plot(data, path):
    panels = data["panels"]
    fig, axes = figure(ncols=len(panels), width=4.8, height=5.0, layout="constrained")
    for j, (ax, (Mt, curves)) in enumerate(zip(axes[0], panels.items())):
        for n, c in enumerate(curves):
            color = f"C{n}"
            ax.plot(c["K"], c["re"], color=color, label=f"{_letter(n)} $Q_t$ = {c['Qt']:g}")
            ch = c["chiefs"]
            if ch.L is not None:
                ax.plot([0.0], [ch.L.re], "o", color=color, mfc="none", ms=8)
            if ch.S is not None and ch.S.K <= c["K"][-1]:
                ax.plot([ch.S.K], [ch.S.re], "s", color=color, mfc="none", ms=8)
        ax.axhline(0.0, color="0.4", lw=0.8)
        ax.set_xlabel("$K_x$")
        ax.set_ylabel(r"$\Omega_r$")
        ax.set_title(f"({chr(ord('a') + j)}) $M_t$ = {Mt:g}")
        lo = min(np.min(c["re"]) for c in curves)
        hi = max(np.max(c["re"]) for c in curves)
        ax.set_ylim(max(lo, -1.0) - 0.05, hi + 0.1)
        ax.legend(fontsize=9, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
                  frameon=False)
    fig.suptitle("Figure 10: growth rate against $K_x$ (circles: L chief, squares: S chief)")
    files.save_figure(fig, path)
    close(fig)


def vanishing(curves, which):
    """Index of the first curve without the `which` chief after one that has it (None if it
    never vanishes along the curves)."""
    have = [(c["chiefs"].L if which == "L" else c["chiefs"].S) is not None for c in curves]
    return next((n for n in range(1, len(have)) if have[n - 1] and not have[n]), None)


def s_wavenumber_steps(curves):
    """[(curve letter, K_x)] of the S chief along the curves where it exists, and the sign of
    each step between neighbours (+1 rises, -1 falls)."""
    ks = [(_letter(n), c["chiefs"].S.K) for n, c in enumerate(curves) if c["chiefs"].S is not None]
    return ks, [int(np.sign(b[1] - a[1])) for a, b in zip(ks[:-1], ks[1:])]


def panel_claims(Mt, curves, events) -> list[str]:
    """Where a chief vanishes and which way the S-C wavenumber moves, against the paper."""
    out = []
    if Mt in PAPER_VANISH and PAPER_VANISH[Mt][1] < len(curves):
        which, paper_n = PAPER_VANISH[Mt]
        n = vanishing(curves, which)
        q = nearest_event(events, ("vanishes", which), curves[paper_n]["Qt"])
        if n is None:
            ours = f"{which}-C does not vanish along the curves"
        else:
            ours = (f"{which}-C is first missing at {_letter(n)} (Q_t = {curves[n]['Qt']:g})"
                    + (f", having vanished at Q_t = {q:.2f}" if q is not None else ""))
        same = n == paper_n
        verdict = ("as the paper" if same else
                   "not as the paper" + ("" if n is None else
                                         (": already at an earlier curve" if n < paper_n else
                                          ": only at a later curve")))
        out.append(f"{which}-C first missing at {_letter(paper_n)} (Q_t = "
                   f"{curves[paper_n]['Qt']:g}) in the paper's text; ours: {ours} ({verdict}).")
    ks, steps = s_wavenumber_steps(curves)
    if len(ks) >= 2:
        seq = ", ".join(f"{name} {K:.3f}" for name, K in ks)
        if all(d < 0 for d in steps):
            trend = "falls at every step"
        elif all(d > 0 for d in steps):
            trend = "rises at every step"
        else:
            moves = [f"{'rises' if d > 0 else 'falls'} from {a[0]} to {b[0]}"
                     for d, a, b in zip(steps, ks[:-1], ks[1:]) if d != 0]
            trend = "is not monotonic: it " + ", ".join(moves)
        text = f"S-C K_x along the curves ({seq}) {trend}"
        if PAPER_S_K.get(Mt) == "falls":
            ok = all(d < 0 for d in steps)
            text += (" (paper: it moves to smaller K_x as Q_t rises: "
                     + ("yes" if ok else "not") + ")")
        out.append(text + ".")
    return out


def describe(ch) -> str:
    L = f"{ch.L.re:+.5f}" if ch.L else "absent"
    S = f"{ch.S.re:+.5f} at K = {ch.S.K:.3f}" if ch.S else "absent"
    return f"{L} | {S} | {ch.dominant.set}"


def summary(agree, total, shifts, missing) -> str:
    """The closing sentence of the table, from its rows: how many statements hold, whether
    every named event was found (and where), and the largest shift."""
    text = (f"{agree} of {total} statements hold for our chiefs at the paper's Q_t ('zero' "
            "and 'equal' within 2e-3 in Omega_r).")
    if missing:
        text += (f" {len(missing)} event(s) the paper names are not found in ours where it places "
                 "them: " + "; ".join(missing) + ".")
    else:
        text += " Every event the paper names also happens in ours."
    if shifts:
        text += (f" Events it places at a Q_t: ours within {100 * max(shifts):.1f} % of the "
                 "paper's (largest shift; located by brentq or bisection between the curves' "
                 "Q_t to 1e-3).")
    return text


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = compute(Ks=K_QUICK if quick else K_GRID)
    plot(data, out / "fig10_growth_vs_K.png")
    rows = []
    for Mt, curves in data["panels"].items():
        for c in curves:
            rows += [[Mt, c["Qt"], K, r, i, e] for K, r, i, e in
                     zip(c["K"], c["re"], c["im"], c["error_estimate"])]
    files.write_csv(out / "fig10_growth_vs_K.csv",
                 ["Mt", "Qt", "K", "re", "im", "error_estimate"], rows)
    err_curves = max(float(np.max(c["error_estimate"])) for cs in data["panels"].values() for c in cs)
    err_chiefs = max(x.error_estimate for cs in data["panels"].values() for c in cs
                     for x in (c["chiefs"].L, c["chiefs"].S) if x is not None)
    res = data["resolution"]
    lines = [
        "## Figure 10: growth rate against wavenumber",
        "",
        "![fig10](fig10_growth_vs_K.png)",
        "",
        f"Data: `fig10_growth_vs_K.csv`. P{res.degree} on {res.cells} cells (grading "
        f"{res.grading:g}); {len(data['panels'][2.75][0]['K'])} wavenumbers per curve; "
        f"{data['solves']} eigen solves in {data['runtime_s']:.1f} s.",
        f"Self-convergence (against {res.cells // 2} cells): largest error estimate along "
        f"the curves {err_curves:.1e}, of the chiefs {err_chiefs:.1e}.",
        "",
        "| M_t | curve | Q_t | L-C Omega_r | S-C Omega_r | dominant | paper says | holds at "
        "the paper's Q_t | that event in ours at Q_t |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    agree, shifts, missing = 0, [], []
    for Mt, curves in data["panels"].items():
        for n, c in enumerate(curves):
            text, check, kind = PAPER[(Mt, c["Qt"])]
            ok = bool(check(c["chiefs"]))
            agree += ok
            where = "-"
            if kind is not None:
                q = nearest_event(data["events"][Mt], kind[:2], c["Qt"])
                if q is None:
                    where = "not found"
                    missing.append(text)
                elif kind[2:] == ("by",):
                    where = f"{q:.2f} (before {c['Qt']:g}: {'yes' if q < c['Qt'] else '**no**'})"
                    if q >= c["Qt"]:
                        missing.append(text)
                else:
                    where = f"{q:.2f} ({100 * (q - c['Qt']) / c['Qt']:+.1f} %)"
                    shifts.append(abs(q - c["Qt"]) / c["Qt"])
            lines.append(f"| {Mt:g} | {chr(ord('a') + n)}' | {c['Qt']:g} | {describe(c['chiefs'])} "
                         f"| {text} | {'yes' if ok else '**no**'} | {where} |")
    lines += ["", summary(agree, len(PAPER), shifts, missing), ""]
    for j, (Mt, curves) in enumerate(data["panels"].items()):
        claims = panel_claims(Mt, curves, data["events"][Mt])
        if claims:
            lines.append(f"- ({chr(ord('a') + j)}) M_t = {Mt:g}: " + " ".join(claims))
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
