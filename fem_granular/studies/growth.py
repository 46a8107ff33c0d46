"""Growth rates of the chief eigenvalues (paper section 4): the curves Omega_r(K_x) with their
chiefs as Q_t rises (figure 10) and as M_t rises (figure 11), and the chiefs against Q_t on
a diagram grid (figure 12); the paper's statements about each, as verdicts.

The paper's statements are checked on our chiefs at the paper's parameters, and the events
they name (a chief's zero, L-C = S-C, a chief appearing or vanishing) are located in ours by
root finding, so that a shifted event is reported as shifted, not as absent.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import brentq

from fem_granular.chiefs import QtLine
from fem_granular.core import SWEEP_RESOLUTION, Material, paper
from fem_granular.diagram import make_search, run_sweep
from fem_granular.studies.verdicts import Verdict, shifted

K_GRID = np.round(np.arange(0.0, 4.0 + 1e-9, 0.05), 10)
K_QUICK = np.round(np.arange(0.0, 4.0 + 1e-9, 0.2), 10)
# 'Zero' and 'equal' in the paper's curve statements, in Omega_r.
CLOSE = 2e-3
# Events along Q_t or M_t are located to this tolerance.
XTOL = 1e-3
CURVE_RULE = f"at the paper's parameter; 'zero' and 'equal' within {CLOSE:g} in Omega_r"


def letter(n: int) -> str:
    return f"{chr(ord('a') + n)}'"


def chiefs_text(ch) -> str:
    """The chiefs of one curve in a sentence: L, S (with its K_x) and the dominant set."""
    L = f"{ch.L.re:+.5f}" if ch.L else "absent"
    S = f"{ch.S.re:+.5f} at K = {ch.S.K:.3f}" if ch.S else "absent"
    return f"L {L}, S {S}, dominant {ch.dominant.set}"


def _L(c):
    return c.L is not None


def _S(c):
    return c.S is not None


def _zero(c, which):
    chief = c.L if which == "L" else c.S
    return chief is not None and abs(chief.re) < CLOSE


def _equal(c):
    return _L(c) and _S(c) and abs(c.L.re - c.S.re) < CLOSE


# ---- figure 10: Omega_r(K_x) at fixed M_t as Q_t rises ----------------------------------------
# Each statement of paper.FIG10_SAYS as a test on our chiefs at the paper's Q_t, and the event
# it names, located along Q_t: ("zero", set), ("equal", None) for L-C = S-C,
# ("appears"/"vanishes", set), or None; a third entry "by" marks a statement that only bounds
# the event (the chief is gone by this Q_t).
FIG10_RULES = {
    (2.75, 11.66): (lambda c: c.dominant.re < 0, None),
    (2.75, 15.74): (lambda c: _zero(c, "L"), ("zero", "L")),
    (2.75, 29.15): (lambda c: c.dominant.set == "L" and c.L.re > 0, None),
    (2.75, 34.99): (lambda c: c.dominant.set == "L" and c.L.re > 0, None),
    (2.75, 46.65): (lambda c: not _S(c), ("vanishes", "S", "by")),
    (3.35, 26.24): (lambda c: _zero(c, "L"), ("zero", "L")),
    (3.35, 30.32): (_equal, ("equal", None)),
    (3.35, 40.82): (lambda c: c.dominant.set == "S", None),
    (3.35, 49.56): (_equal, ("equal", None)),
    (3.35, 52.48): (lambda c: c.dominant.set == "L", None),
    (3.35, 58.31): (lambda c: not _S(c), ("vanishes", "S", "by")),
    (4.75, 51.31): (lambda c: c.dominant.set == "S" and _zero(c, "S"), ("zero", "S")),
    (4.75, 68.80): (lambda c: _zero(c, "L") and c.dominant.set == "S", ("zero", "L")),
    (4.75, 79.30): (lambda c: c.dominant.set == "S", ("vanishes", "L")),
    (4.75, 99.13): (lambda c: not _L(c) and _S(c), None),
    (4.75, 114.29): (lambda c: _L(c) and _S(c), ("appears", "L")),
    (4.75, 126.45): (lambda c: c.dominant.set == "L" and (not _S(c) or _equal(c)),
                     ("equal", None)),
    (4.75, 134.11): (lambda c: _L(c) and not _S(c), None),
}


def fig10_compute(cases=paper.FIG10_CURVES, Ks=K_GRID, resolution=SWEEP_RESOLUTION,
                  material=Material()) -> dict:
    """Per M_t the curves (chiefs, Omega(K_x) with error estimates) and the events along Q_t."""
    t0 = time.perf_counter()
    search = make_search(resolution, material)
    panels = {}
    for Mt, Qts in cases.items():
        panels[Mt] = [{"Qt": Qt, "chiefs": search.at(Mt, Qt, material),
                       **search.curve(Mt, Qt, Ks, material)} for Qt in Qts]
    events = {Mt: fig10_events(search, Mt, curves, material) for Mt, curves in panels.items()}
    return {"panels": panels, "events": events, "resolution": resolution,
            "runtime_s": time.perf_counter() - t0, "solves": search.solves}


def fig10_events(search, Mt, curves, material):
    """Our own Q_t of each kind of event along M_t, bracketed by the curves' Q_t: zeros of
    each chief, L-C = S-C (mode changes), chiefs appearing or vanishing."""
    line = QtLine(search, Mt, material)
    for c in curves:
        line.points[float(c["Qt"])] = c["chiefs"]
    Qts = [float(c["Qt"]) for c in curves]
    ev = []
    for w in ("L", "S"):
        ev += [(("zero", w), c.Qt) for c in line.crossings(Qts, w, xtol=XTOL)]
        ev += [((e["event"], w), e["Qt"]) for e in line.existence_changes(Qts, w)]
    ev += [(("equal", None), m.Qt) for m in line.mode_changes(Qts, xtol=XTOL)]
    return ev


def nearest_event(events, kind, Qt):
    hits = [q for k, q in events if k == kind]
    return min(hits, key=lambda q: abs(q - Qt)) if hits else None


def vanishing(curves, which):
    """Index of the first curve without the `which` chief after one that has it (None if it
    never vanishes along the curves)."""
    have = [(c["chiefs"].L if which == "L" else c["chiefs"].S) is not None for c in curves]
    return next((n for n in range(1, len(have)) if have[n - 1] and not have[n]), None)


def s_wavenumber_steps(curves):
    """[(curve letter, K_x)] of the S chief along the curves where it exists, and the sign of
    each step between neighbours (+1 rises, -1 falls)."""
    ks = [(letter(n), c["chiefs"].S.K) for n, c in enumerate(curves) if c["chiefs"].S is not None]
    return ks, [int(np.sign(b[1] - a[1])) for a, b in zip(ks[:-1], ks[1:])]


def fig10_curve_verdicts(data) -> tuple[list[Verdict], list[Verdict]]:
    """(the paper's statement of each curve at its Q_t, the events those statements name
    located in ours)."""
    said, events = [], []
    for Mt, curves in data["panels"].items():
        for n, c in enumerate(curves):
            text = paper.FIG10_SAYS[(Mt, c["Qt"])]
            check, kind = FIG10_RULES[(Mt, c["Qt"])]
            name = f"M_t = {Mt:g}, {letter(n)} (Q_t = {c['Qt']:g})"
            said.append(Verdict(name, text, chiefs_text(c["chiefs"]),
                                bool(check(c["chiefs"])), CURVE_RULE, "fig10"))
            if kind is not None:
                events.append(_event_verdict(f"M_t = {Mt:g}, {letter(n)}", kind, c["Qt"],
                                             data["events"][Mt]))
    return said, events


EVENT_NAMES = {"zero": "{}-C reaches zero", "equal": "L-C = S-C", "vanishes": "{}-C vanishes",
               "appears": "{}-C appears"}


def _event_verdict(name, kind, Qt, events) -> Verdict:
    q = nearest_event(events, kind[:2], Qt)
    claim = f"{name}: {EVENT_NAMES[kind[0]].format(kind[1])}, Q_t"
    if q is None:
        return Verdict(claim, Qt, "not found", False, "the event located along Q_t", "fig10")
    if kind[2:] == ("by",):
        return Verdict(claim, f"before {Qt:g}", f"{q:.2f}", bool(q < Qt),
                       "the chief is gone by the paper's Q_t", "fig10")
    return Verdict(claim, Qt, shifted(q, Qt), None,
                   f"located by brentq or bisection between the curves' Q_t to {XTOL:g}; "
                   "no tolerance stated", "fig10")


def fig10_event_summary(data, events: list[Verdict]) -> list[Verdict]:
    """Every event the paper names happens in ours; the largest shift of those it places."""
    missing = [v.claim for v in events if v.holds is False]
    shifts = []
    for Mt, curves in data["panels"].items():
        for c in curves:
            kind = FIG10_RULES[(Mt, c["Qt"])][1]
            q = None if kind is None else nearest_event(data["events"][Mt], kind[:2], c["Qt"])
            if q is not None and kind[2:] != ("by",):
                shifts.append(abs(q - c["Qt"]) / c["Qt"])
    out = [Verdict("every event the paper names also happens in ours", "yes",
                   "yes" if not missing else f"{len(missing)} not found where the paper places "
                   "them: " + "; ".join(missing), not missing, "each event located along Q_t",
                   "fig10")]
    if shifts:
        out.append(Verdict("events the paper places at a Q_t: largest shift of ours", None,
                           f"{100 * max(shifts):.1f} %", None, "no tolerance stated", "fig10"))
    return out


def fig10_panel_verdicts(data) -> list[Verdict]:
    """Per panel: the first curve without a chief, and which way the S-C wavenumber moves."""
    out = []
    for j, (Mt, curves) in enumerate(data["panels"].items()):
        head = f"({chr(ord('a') + j)}) M_t = {Mt:g}"
        if Mt in paper.FIG10_VANISH and paper.FIG10_VANISH[Mt][1] < len(curves):
            which, paper_n = paper.FIG10_VANISH[Mt]
            n = vanishing(curves, which)
            q = nearest_event(data["events"][Mt], ("vanishes", which), curves[paper_n]["Qt"])
            ours = ("does not vanish along the curves" if n is None else
                    f"{letter(n)} (Q_t = {curves[n]['Qt']:g})"
                    + (f", having vanished at Q_t = {q:.2f}" if q is not None else ""))
            out.append(Verdict(f"{head}: the first curve without {which}-C",
                               f"{letter(paper_n)} (Q_t = {curves[paper_n]['Qt']:g})", ours,
                               n == paper_n, "the same curve", "fig10"))
        ks, steps = s_wavenumber_steps(curves)
        if len(ks) >= 2:
            moves = ", ".join(f"{'rises' if d > 0 else 'falls'} {a[0]} to {b[0]}"
                              for d, a, b in zip(steps, ks[:-1], ks[1:]) if d != 0)
            ours = ", ".join(f"{name} {K:.3f}" for name, K in ks) + f": {moves}"
            says = paper.FIG10_S_K.get(Mt)
            out.append(Verdict(f"{head}: S-C K_x along the curves as Q_t rises", says, ours,
                               all(d < 0 for d in steps) if says == "falls" else None,
                               "falls at every step" if says else "the paper says nothing",
                               "fig10"))
    return out


# ---- figure 11: Omega_r(K_x) at fixed Q_t as M_t rises ----------------------------------------
FIG11_MT = tuple(paper.FIG11_SAYS)
FIG11_RULES = {
    2.5: lambda c: c.dominant.set == "L" and c.S is None,
    3.1: lambda c: c.S is not None,
    3.32: _equal,
    4.0: lambda c: c.dominant.set == "S",
    4.56: lambda c: abs(c.dominant.re) < CLOSE,
    5.0: lambda c: c.dominant.re < 0,
}
FIG11_EVENT_NAMES = {"S_born": "S chief born",
                     "S_dominant": "S chief becomes dominant (L-C = S-C)",
                     "neutral": "dominant Omega_r reaches zero"}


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


def fig11_events(line, Mt_scan) -> dict:
    """Birth of the S chief (bisection on its existence), L -> S dominance (brentq on
    Omega_L - Omega_S) and the dominant's zero (brentq), bracketed on Mt_scan."""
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


def fig11_compute(Mt_values=FIG11_MT, Qt=paper.FIG11_QT, Ks=K_GRID,
                  resolution=SWEEP_RESOLUTION, material=Material(),
                  Mt_scan=np.arange(2.5, 5.01, 0.1)) -> dict:
    t0 = time.perf_counter()
    search = make_search(resolution, material)
    curves = [{"Mt": Mt, "chiefs": search.at(Mt, Qt, material),
               **search.curve(Mt, Qt, Ks, material)} for Mt in Mt_values]
    events = fig11_events(MtLine(search, Qt, material), np.round(Mt_scan, 10))
    return {"curves": curves, "events": events, "Qt": Qt, "resolution": resolution,
            "runtime_s": time.perf_counter() - t0, "solves": search.solves}


def fig11_curve_verdicts(data) -> list[Verdict]:
    out = []
    for n, c in enumerate(data["curves"]):
        if c["Mt"] in paper.FIG11_SAYS:
            text = paper.FIG11_SAYS[c["Mt"]]
            out.append(Verdict(f"{letter(n)} (M_t = {c['Mt']:g})", text,
                               chiefs_text(c["chiefs"]), bool(FIG11_RULES[c["Mt"]](c["chiefs"])),
                               CURVE_RULE, "fig11"))
    return out


def fig11_event_verdicts(data) -> list[Verdict]:
    out = []
    for key, text in FIG11_EVENT_NAMES.items():
        ours, want = data["events"].get(key), paper.FIG11_EVENTS[key]
        out.append(Verdict(f"{text}: M_t", want,
                           "not found" if ours is None else shifted(ours, want, ".3f"),
                           False if ours is None else None,
                           f"located along M_t to {XTOL:g}; no tolerance stated", "fig11"))
    return out


# ---- figure 12: the chiefs against Q_t on a diagram grid --------------------------------------
FIG12_QT = np.round(np.arange(5.0, 150.0 + 1e-9, 2.5), 10)
FIG12_QT_QUICK = np.round(np.arange(10.0, 150.0 + 1e-9, 10.0), 10)


def fig12_compute(Mt_values=paper.FIG12_MT, Qt_values=FIG12_QT, resolution=None,
                  material=None, cache_dir=None, ranks=1, workdir=None) -> dict:
    """The diagram rows of figure 12 (diagram.run_sweep: mpirun -n ranks where it runs, else
    serially)."""
    run = run_sweep(Mt_values, Qt_values, material or Material(), resolution or SWEEP_RESOLUTION,
                    cache_dir, ranks, workdir)
    return {"diagram": run.diagram, "parallel": run.parallel, "runtime_s": run.runtime_s}


def _bracket(Qt, values, q):
    """The grid interval [j, j + 1] holding q where the masked row has both values."""
    ok = ~np.ma.getmaskarray(values)
    for j in range(len(Qt) - 1):
        if Qt[j] <= q <= Qt[j + 1]:
            return j if ok[j] and ok[j + 1] else None
    return None


def slope_at_zero(Qt, values, Q0):
    """dOmega_r/dQ_t at Q0 from the grid neighbours bracketing it (secant)."""
    j = _bracket(Qt, values, Q0)
    return None if j is None else float((values[j + 1] - values[j]) / (Qt[j + 1] - Qt[j]))


def interpolate(Qt, values, q):
    """Linear interpolation of a masked grid row at q (None unless both neighbours exist)."""
    j = _bracket(Qt, values, q)
    if j is None:
        return None
    w = (q - Qt[j]) / (Qt[j + 1] - Qt[j])
    return float((1 - w) * values[j] + w * values[j + 1])


def fig12_rows(d) -> list[dict]:
    """Per M_t: the zeros of each chief with the slope there, the L/S exchanges, and
    Omega_L - Omega_S at the neutral Q_t."""
    L, S = d.field("L"), d.field("S")
    rows = []
    for i, Mt in enumerate(d.Mt):
        roots = d.rows[i] or {}
        zL = [c["Qt"] for c in roots.get("set_crossings", {}).get("L", [])]
        zS = [c["Qt"] for c in roots.get("set_crossings", {}).get("S", [])]
        gap = None
        if roots.get("crossings"):
            q = roots["crossings"][0]["Qt"]
            lv, sv = interpolate(d.Qt, L[i], q), interpolate(d.Qt, S[i], q)
            gap = None if lv is None or sv is None else lv - sv
        rows.append({
            "Mt": float(Mt), "L_zero": zL[0] if zL else None, "S_zero": zS[0] if zS else None,
            "L_slope": slope_at_zero(d.Qt, L[i], zL[0]) if zL else None,
            "S_slope": slope_at_zero(d.Qt, S[i], zS[0]) if zS else None,
            "changes": roots.get("mode_changes", []), "crossings": roots.get("crossings", []),
            "max_gap": gap,
        })
    return rows


def fig12_verdicts(rows) -> list[Verdict]:
    """The paper's reading of figure 12: slopes at the zeros, the set on top at the neutral
    point, and where the two chiefs are closest there."""
    out = []
    have = [r for r in rows if r["S_slope"] is not None and r["L_slope"] is not None]
    if len(have) >= 2:
        a, b = have[0], have[-1]
        fS, fL = b["S_slope"] / a["S_slope"], b["L_slope"] / a["L_slope"]
        sl = [r["S_slope"] for r in have]
        falls = all(y < x for x, y in zip(sl[:-1], sl[1:]))
        out.append(Verdict(
            f"slopes at the zeros from M_t = {a['Mt']:g} to {b['Mt']:g}: the S-C slope "
            "decreases significantly, the L-C slope little", "S-C falls, L-C little",
            f"S-C {a['S_slope']:.4f} to {b['S_slope']:.4f} ({100 * (fS - 1):+.0f} %, "
            + ("falling at every step" if falls else "not falling at every step")
            + f"), L-C {a['L_slope']:.4f} to {b['L_slope']:.4f} ({100 * (fL - 1):+.0f} %)",
            bool(fS < 1 and abs(1 - fL) < abs(1 - fS)),
            "S-C ratio below 1 and the L-C ratio closer to 1", "fig12"))
    dom = {r["Mt"]: sorted({c["set"] for c in r["crossings"]}) for r in rows}
    for Mt, want in paper.FIG12_ON_TOP.items():
        if Mt in dom:
            out.append(Verdict(f"M_t = {Mt:g}: the set on top at the neutral point", want,
                               "/".join(dom[Mt]) or "-", dom[Mt] == [want],
                               "the sets of the row's neutral crossings", "fig12"))
    gaps = {r["Mt"]: r["max_gap"] for r in rows if r["max_gap"] is not None}
    even = paper.FIG12_EVEN
    if even in gaps and len(gaps) >= 2:
        closest = min(gaps, key=lambda m: abs(gaps[m]))
        others = min(abs(g) for m, g in gaps.items() if m != even)
        out.append(Verdict(
            "the M_t where the two chiefs are of about the same size at the neutral point",
            f"M_t = {even:g}",
            f"M_t = {closest:g} (|Omega_L - Omega_S| {abs(gaps[even]):.4f} at M_t = {even:g}, "
            f"at least {others:.4f} at the other M_t)", closest == even,
            "the smallest |Omega_L - Omega_S| at the neutral Q_t", "fig12"))
    return out
