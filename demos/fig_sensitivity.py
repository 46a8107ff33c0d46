# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Sensitivities: how far the onset moves when a material parameter changes
#
# Not a figure of the paper; the question the paper cannot answer quickly: how much does
# the onset of instability move if the wall is slightly more elastic ($e_w$) or the
# particles are ($e_p$)? Two parts:
#
# (a) *Sensitivity map*: along the neutral curve of figure 8 (the critical $Q_{tc}(M_t)$
# where the dominant chief reaches $\Omega_r = 0$), $dQ_{tc}/de_w$ and $dQ_{tc}/de_p$.
# At a neutral point the chief satisfies $\Omega_r(K^*, Q_{tc}, p) = 0$ and, being a
# maximum over $K_x$ (or $K_x = 0$ by symmetry for set L), $\partial\Omega_r/\partial K = 0$;
# the implicit function theorem gives
# $dQ_{tc}/dp = -(\partial\Omega_r/\partial p)/(\partial\Omega_r/\partial Q_t)$, with the
# exact eigenvalue derivatives of fem_granular.eigen.sensitivities (left and right eigenvectors,
# the base state's tangent), as every zero fem_granular.chiefs.crossings.follow_zero finds carries
# them. Checked in this run: $\partial\Omega_r/\partial K$ at the
# chiefs (should vanish), $dQ_{tc}/dM_t$ against the slope of the computed curve, and
# $dQ_{tc}/dp$ against the neutral point re-found at $p \pm h$ on two rows.
#
# (b) *Table* at the paper's points A $(3.0, 19.83)$, $K_x = 0.5$, and B $(4.75, 51.31)$,
# $K_x = 2.2$: $d\Omega/dp$ of the leading eigenvalue for $p$ = $K_x$, $M_t$, $Q_t$, $e_p$,
# $e_w$, $\phi'$, $\alpha$, $v_m$, beside a central finite difference (step $10^{-3}$
# relative, one Richardson extrapolation) and their relative difference.
#
# Run: `.venv/bin/python demos/fig_sensitivity.py [--out results/] [--quick]` (about 30 s,
# 15 s of it CPU time, up to 70 s when other work shares the two cores; `--quick` about
# 20 s). Part of `fem-granular reproduce`. Resolution: (a) the diagram's
# (P4 on 16 cells, grading 3; the zeros of each chief followed along $M_t$ with
# fem_granular.chiefs.crossings.follow_zero, to 1e-6 in $Q_t$); (b) the default of `eig` (P3 on 48
# cells).

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core import SolverError
from fem_granular.chiefs import follow_zero
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.eigen import MATERIAL_FIELDS, PARAMS, sensitivity
from fem_granular.studies import Session
from fem_granular.eigen import StabilityProblem
from fem_granular.diagram import make_search

MT_VALUES = np.round(np.arange(2.5, 5.5 + 1e-9, 0.25), 10)
MT_QUICK = np.round(np.arange(2.5, 5.5 + 1e-9, 0.5), 10)
QT_GUESS = 12.0
XTOL = 1e-6                  # neutral Q_t by brentq to this
MAP_PARAMS = ("ew", "ep")
FD_H = 0.01                  # step in e_w, e_p for re-finding the neutral point
FD_XTOL = 1e-9
TABLE_POINTS = {"A": ((3.0, 19.83), 0.5), "B": ((4.75, 51.31), 2.2)}
FD_STEP = 1e-3
LABELS = {"K": "K_x", "Mt": "M_t", "Qt": "Q_t", "ep": "e_p", "ew": "e_w", "phi": "phi'",
          "alpha": "alpha", "vm": "v_m"}
# -


# ## Computation
#
# (a) The neutral curve (both chiefs' zeros followed along $M_t$; the lower one is the
# neutral point; where the lower set changes, the L/S dividing point is interpolated
# linearly between the rows), each zero with its exact derivatives (follow_zero's Crossing:
# dQt, and dOmega_r with the chief's dOmega_r/dK_x and dOmega_r/dQ_t).

def neutral_sensitivities(Mt_values=MT_VALUES, resolution=SWEEP_RESOLUTION, material=Material(),
                          fd_rows=2):
    search = make_search(resolution, material)
    t0 = time.perf_counter()
    curve = zeros_along(search, Mt_values, material)
    t_curve = time.perf_counter() - t0
    rows = []
    for r in curve["rows"]:
        if r["Qt"] is None:
            rows.append({"Mt": r["Mt"], "Qt": None})
            continue
        chief = r[r["set"]]
        if chief.dQt is None:       # the newton search always gives them, unless dOmega_r/dQt = 0
            raise SolverError(f"no dQ_tc/dp at the neutral point M_t = {r['Mt']:g}, "
                              f"Q_t = {r['Qt']:.6g} (dOmega_r/dQ_t = 0?)")
        rows.append({"Mt": r["Mt"], "Qt": r["Qt"], "set": r["set"], "K": chief.K,
                     "dOmega_r_dK": chief.dOmega_r["K"], "dOmega_r_dQt": chief.dOmega_r["Qt"],
                     "dQt": {p: chief.dQt[p] for p in ("Mt", *MAP_PARAMS)}})
    checks = refound(search, rows, material, fd_rows)
    return {"rows": rows, "dividing": curve["dividing"], "checks": checks,
            "resolution": resolution, "runtime_curve_s": t_curve,
            "runtime_s": time.perf_counter() - t0}


def zeros_along(search, Mt_values, material):
    """The zeros of the L and S chiefs along Q_t at each M_t, each followed from the
    previous M_t's (as fem_granular.chiefs.crossings.neutral_curve), the neutral point the lower
    one; the L/S dividing points linearly interpolated where the lower set changes."""
    guess, K_hint, rows = {"L": QT_GUESS, "S": QT_GUESS}, None, []
    for Mt in Mt_values:
        z = {}
        for which in ("L", "S"):
            z[which] = follow_zero(search, which, float(Mt), guess[which], material,
                                   K_hint=K_hint if which == "S" else None, xtol=XTOL,
                                   derivatives=True)
            if z[which] is not None:
                guess[which] = z[which].Qt
                if which == "S":
                    K_hint = z[which].K
        found = [c for c in z.values() if c is not None]
        low = min(found, key=lambda c: c.Qt) if found else None
        rows.append({"Mt": float(Mt), **z, "Qt": low.Qt if low else None,
                     "set": low.set if low else None})
    dividing = []
    for a, b in zip(rows[:-1], rows[1:]):
        if not all(r[w] is not None for r in (a, b) for w in ("L", "S")):
            continue
        da, db = a["L"].Qt - a["S"].Qt, b["L"].Qt - b["S"].Qt
        if (da > 0) != (db > 0):
            w = da / (da - db)
            dividing.append({"Mt": a["Mt"] + w * (b["Mt"] - a["Mt"]),
                             "Qt": a["L"].Qt + w * (b["L"].Qt - a["L"].Qt)})
    return {"rows": rows, "dividing": dividing}


def refound(search, rows, material, n):
    """dQ_tc/dp against the neutral point re-found at p +- FD_H and p +- FD_H / 2 (central
    differences, Richardson-extrapolated) on `n` rows, one per set where possible."""
    found = [r for r in rows if r["Qt"] is not None]
    picks = []
    for s in ("L", "S"):
        of_set = [r for r in found if r["set"] == s]
        if of_set:
            picks.append(of_set[len(of_set) // 2])
    picks = (picks + [r for r in found if r not in picks])[:n]
    out = []
    for r in picks:
        for p in MAP_PARAMS:
            field = MATERIAL_FIELDS[p]
            x0 = getattr(material, field)
            qs = []
            for x in (x0 + FD_H, x0 - FD_H, x0 + FD_H / 2, x0 - FD_H / 2):
                z = follow_zero(search, r["set"], r["Mt"], r["Qt"],
                                material.replace(**{field: x}),
                                K_hint=r["K"] if r["set"] == "S" else None, xtol=FD_XTOL)
                qs.append(None if z is None else z.Qt)
            fd = None
            if None not in qs:     # central differences at h and h/2, Richardson: O(h^4)
                d1, d2 = (qs[0] - qs[1]) / (2 * FD_H), (qs[2] - qs[3]) / FD_H
                fd = (4 * d2 - d1) / 3
            out.append({"Mt": r["Mt"], "set": r["set"], "param": p, "exact": r["dQt"][p],
                        "fd": fd})
    return out


# (b) The table: exact derivatives from one two-sided solve, and central differences of
# the leading eigenvalue (nearest the unperturbed one), each parameter moved alone.

def table(points=TABLE_POINTS, resolution=Resolution(), material=Material(), params=PARAMS):
    P = StabilityProblem(resolution, material)
    t0 = time.perf_counter()
    out = {}
    for name, ((Mt, Qt), K) in points.items():
        P.base(Mt, Qt, material)
        mode = P.solve(K, left=True)[0]
        exact = sensitivity(P, K, params=params, mode=mode)
        fds = {p: central_difference(P, (Mt, Qt), K, material, p, mode.omega) for p in params}
        out[name] = {"Mt": Mt, "Qt": Qt, "K": K, "omega": mode.omega, "exact": exact, "fd": fds}
    return {"points": out, "resolution": resolution, "runtime_s": time.perf_counter() - t0}


def central_difference(P, point, K, material, name, ref):
    (Mt, Qt) = point
    x0 = {"K": K, "Mt": Mt, "Qt": Qt}.get(name)
    x0 = getattr(material, MATERIAL_FIELDS[name]) if x0 is None else x0

    def omega(x):
        args = {"K": K, "Mt": Mt, "Qt": Qt}
        changed = material
        if name in args:
            args[name] = x
        else:
            changed = material.replace(**{MATERIAL_FIELDS[name]: x})
        P.base(args["Mt"], args["Qt"], changed)
        return min((m.omega for m in P.solve(args["K"])), key=lambda w: abs(w - ref))

    h = FD_STEP * abs(x0)
    d1 = (omega(x0 + h) - omega(x0 - h)) / (2 * h)
    d2 = (omega(x0 + h / 2) - omega(x0 - h / 2)) / h
    P.base(Mt, Qt, material)
    return (4 * d2 - d1) / 3


def compute(Mt_values=MT_VALUES, resolution=SWEEP_RESOLUTION, table_resolution=Resolution(),
            material=Material(), fd_rows=2):
    return {"map": neutral_sensitivities(Mt_values, resolution, material, fd_rows),
            "table": table(resolution=table_resolution, material=material)}


# ## Checks and report text, every number from the data

def curve_slopes(rows):
    """(M_t, exact dQ_tc/dM_t, difference quotient of the computed curve, its order) at the
    rows whose neighbours are on the same set and equally spaced: the five-point stencil
    (O(h^4)) where two neighbours on each side exist, else the central difference (O(h^2))."""
    out = []
    for i, b in enumerate(rows):
        for width, order in ((2, 4), (1, 2)):
            win = rows[i - width:i + width + 1] if i >= width else []
            if len(win) != 2 * width + 1 or any(r["Qt"] is None or r.get("set") != b.get("set")
                                                for r in win):
                continue
            h = np.diff([r["Mt"] for r in win])
            if np.ptp(h) > 1e-9:
                continue
            q = [r["Qt"] for r in win]
            d = ((q[0] - 8 * q[1] + 8 * q[3] - q[4]) / (12 * h[0]) if width == 2
                 else (q[2] - q[0]) / (2 * h[0]))
            out.append((b["Mt"], b["dQt"]["Mt"], d, order))
            break
    return out


def rel(a, b) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def summary(data) -> list[str]:
    m = data["map"]
    rows = [r for r in m["rows"] if r["Qt"] is not None]
    lines = []
    if not rows:
        return ["No neutral point was found on the M_t range: no map."]
    dK = max(abs(r["dOmega_r_dK"]) for r in rows)
    lines.append(f"- Stationarity in K_x at the chiefs used: largest |dOmega_r/dK_x| "
                 f"{dK:.1e} (the theorem needs 0).")
    for p in MAP_PARAMS:
        vals = [r["dQt"][p] for r in rows]
        sign = ("negative at every neutral point" if all(v < 0 for v in vals) else
                "positive at every neutral point" if all(v > 0 for v in vals) else
                "of both signs along the curve")
        big = max(rows, key=lambda r: abs(r["dQt"][p]))
        lines.append(f"- dQ_tc/d{LABELS[p]} is {sign}: raising {LABELS[p]} "
                     + ("lowers" if all(v < 0 for v in vals) else
                        "raises" if all(v > 0 for v in vals) else "moves")
                     + f" the onset; range {min(vals):.3g} to {max(vals):.3g}, largest in size at "
                     f"M_t = {big['Mt']:g} (set {big['set']}, Q_tc = {big['Qt']:.3f}).")
    ratio = [r["dQt"]["ew"] / r["dQt"]["ep"] for r in rows if r["dQt"]["ep"] != 0]
    if ratio:
        lines.append(f"- Per unit change, e_p moves the onset {1 / max(np.abs(ratio)):.1f}-"
                     f"{1 / min(np.abs(ratio)):.1f} times as far as e_w "
                     "(|dQ_tc/de_p| / |dQ_tc/de_w| over the curve).")
    slopes = curve_slopes(m["rows"])
    step = m["rows"][1]["Mt"] - m["rows"][0]["Mt"] if len(m["rows"]) > 1 else 0.0
    for order in (4, 2):
        these = [s for s in slopes if s[3] == order]
        if not these:
            continue
        worst = max(these, key=lambda s: rel(s[1], s[2]))
        lines.append(f"- dQ_tc/dM_t by the theorem against the slope of the computed curve "
                     f"({'five-point' if order == 4 else 'central'} difference, step {step:g} "
                     f"in M_t, O(h^{order})) at {len(these)} points with neighbours on the same "
                     f"set: largest relative difference {rel(worst[1], worst[2]):.1e} "
                     f"(M_t = {worst[0]:g}: {worst[1]:.5g} against {worst[2]:.5g}).")
    for c in m["checks"]:
        if c["fd"] is None:
            lines.append(f"- Re-found neutral point at M_t = {c['Mt']:g}, {LABELS[c['param']]} "
                         f"+- {FD_H:g}: not found (the chief vanished), no check.")
            continue
        lines.append(f"- dQ_tc/d{LABELS[c['param']]} at M_t = {c['Mt']:g} (set {c['set']}): "
                     f"theorem {c['exact']:.6g}, neutral point re-found at "
                     f"{LABELS[c['param']]} +- {FD_H:g} and +- {FD_H / 2:g} (Richardson) "
                     f"{c['fd']:.6g}, "
                     f"relative difference {rel(c['exact'], c['fd']):.1e}.")
    return lines


def table_lines(t) -> list[str]:
    out = ["| point | p | dOmega/dp (exact) | central difference | relative difference |",
           "|---|---|---|---|---|"]
    worst = 0.0
    for name, d in t["points"].items():
        for p, v in d["exact"].items():
            fd = d["fd"][p]
            r = abs(v - fd) / max(abs(fd), 1e-300)
            worst = max(worst, r)
            out.append(f"| {name} | {LABELS[p]} | {v.real:+.6e} {v.imag:+.6e}i | "
                       f"{fd.real:+.6e} {fd.imag:+.6e}i | {r:.1e} |")
    verdict = "below" if worst < 1e-6 else "**not** below"
    out += ["", f"Largest relative difference {worst:.1e}: {verdict} the 1e-6 of "
            "tests/test_sensitivity.py."]
    return out


def segments(rows):
    """Runs of consecutive rows on the same set (the sensitivity jumps where the neutral
    point changes set, at the L/S dividing point)."""
    out = []
    for r in rows:
        if out and out[-1][-1]["set"] == r["set"]:
            out[-1].append(r)
        else:
            out.append([r])
    return out


def plot(data, path):
    m = data["map"]
    rows = [r for r in m["rows"] if r["Qt"] is not None]
    fig, axes = figure(ncols=2, width=5.2, height=4.4)
    ax = axes[0, 0]
    pts = sorted([(r["Mt"], r["Qt"]) for r in rows] + [(d["Mt"], d["Qt"]) for d in m["dividing"]])
    ax.plot([p[0] for p in pts], [p[1] for p in pts], "k-", lw=1.2)
    for s, marker in (("L", "o"), ("S", "s")):
        of_set = [r for r in rows if r["set"] == s]
        if of_set:
            ax.plot([r["Mt"] for r in of_set], [r["Qt"] for r in of_set], marker, mfc="w",
                    mec="k", ms=6, label=f"set {s} chief at $\\Omega_r = 0$")
    for i, d in enumerate(m["dividing"]):
        ax.plot([d["Mt"]], [d["Qt"]], "D", color="C3", ms=6,
                label="L/S dividing point (interpolated)" if i == 0 else None)
    ax.set_xlabel("$M_t$")
    ax.set_ylabel("$Q_{tc}$ (neutral, figure 8)")
    ax.set_title("(a) neutral curve")
    ax.legend(loc="upper left")
    ax = axes[0, 1]
    for p, color in (("ew", "C0"), ("ep", "C1")):
        for k, seg in enumerate(segments(rows)):
            marker = "o" if seg[0]["set"] == "L" else "s"
            ax.plot([r["Mt"] for r in seg], [r["dQt"][p] for r in seg], "-" + marker,
                    color=color, mfc="w", ms=5, lw=1.2,
                    label=f"$dQ_{{tc}}/d{LABELS[p].replace('_', '_{')}}}$" if k == 0 else None)
    for s, marker in (("L", "o"), ("S", "s")):
        ax.plot([], [], marker, mfc="w", mec="k", ms=5, label=f"set {s}")
    checked = [c for c in m["checks"] if c["fd"] is not None]
    for c in checked:
        ax.plot([c["Mt"]], [c["fd"]], "x", color="k", ms=8)
    if checked:
        ax.plot([], [], "x", color="k", label=f"neutral point re-found at $p \\pm {FD_H:g}$")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("$M_t$")
    ax.set_ylabel("$dQ_{tc}/dp$")
    ax.set_title("(b) sensitivity of the onset")
    ax.legend(loc="lower left")
    files.save_figure(fig, path)
    close(fig)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    t0 = time.perf_counter()
    data = compute(MT_QUICK if quick else MT_VALUES, fd_rows=1 if quick else 2)
    plot(data, out / "fig_sensitivity.png")
    m, t = data["map"], data["table"]
    files.write_csv(out / "fig_sensitivity.csv",
                 ["Mt", "Qt_c", "set", "K", "dOmega_r_dQt", "dQtc_dMt", "dQtc_dew", "dQtc_dep"],
                 [[r["Mt"], r["Qt"], r["set"], r["K"], r["dOmega_r_dQt"], r["dQt"]["Mt"],
                   r["dQt"]["ew"], r["dQt"]["ep"]] for r in m["rows"] if r["Qt"] is not None])
    res, tres = m["resolution"], t["resolution"]
    n = sum(r["Qt"] is not None for r in m["rows"])
    lines = [
        "## Sensitivities of the onset and of the leading eigenvalue (issue 14)",
        "",
        "![fig_sensitivity](fig_sensitivity.png)",
        "",
        f"Data: `fig_sensitivity.csv`. (a) Neutral curve on {len(m['rows'])} values of M_t "
        f"({m['rows'][0]['Mt']:g}-{m['rows'][-1]['Mt']:g}; {n} with a neutral point), zeros "
        f"by brentq to {XTOL:g} in Q_t, P{res.degree} on {res.cells} cells: "
        f"{m['runtime_curve_s']:.1f} s for the curve with the exact derivatives at every "
        f"zero (fem_granular.chiefs.crossings.follow_zero). dQ_tc/dp = -(dOmega_r/dp) / "
        f"(dOmega_r/dQ_t) at the chief (implicit function theorem). Checks in this run:",
        "",
        *summary(data),
        "",
        f"(b) dOmega/dp of the leading eigenvalue, P{tres.degree} on {tres.cells} cells, "
        f"{t['runtime_s']:.1f} s with the finite differences: A (M_t, Q_t) = "
        f"({t['points']['A']['Mt']:g}, {t['points']['A']['Qt']:g}) at K_x = "
        f"{t['points']['A']['K']:g} (Omega = {t['points']['A']['omega'].real:+.6f} "
        f"{t['points']['A']['omega'].imag:+.6f}i), B ({t['points']['B']['Mt']:g}, "
        f"{t['points']['B']['Qt']:g}) at K_x = {t['points']['B']['K']:g} (Omega = "
        f"{t['points']['B']['omega'].real:+.6f} {t['points']['B']['omega'].imag:+.6f}i). "
        f"Central differences: step {FD_STEP:g} relative, Richardson-extrapolated.",
        "",
        *table_lines(t),
        "",
        f"Scene total {time.perf_counter() - t0:.1f} s.",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
