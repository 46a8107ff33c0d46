"""Neutral lines (paper section 4): the neutral contour in the (M_t, Q_t) plane for several
restitution coefficients (figure 13), and the stationary mode's wavelength between the two
critical energy inputs along M_t = 4.75 (figure 14); the paper's statements as verdicts.

Both use the chiefs library: fem_granular.chiefs.neutral_curve (the L and S zeros followed
across M_t, the dividing point where they meet) and fem_granular.chiefs.neutral (crossings
and mode changes along Q_t).
"""

from __future__ import annotations

import time

import numpy as np

from fem_granular.chiefs import KSearch, QtLine, neutral, neutral_curve
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution, paper
from fem_granular.diagram import Cache, cache_inputs, make_search
from fem_granular.studies.verdicts import Verdict

# ---- figure 13: neutral contours for several restitution coefficients ---------------------------
FIG13_MT = np.round(np.arange(2.5, 5.5 + 1e-9, 0.5), 10)
FIG13_MT_QUICK = np.round(np.arange(2.5, 5.5 + 1e-9, 1.0), 10)
QT_GUESS = 12.0
PANELS = (("a", paper.FIG13_E_W, "e_w"), ("b", paper.FIG13_E_P, "e_p"))


def materials() -> dict:
    """{(panel, value): Material}: e_w varied at the default e_p (a), e_p at the default e_w
    (b)."""
    base = Material()
    out = {("a", e): base.replace(e_w=e) for e in paper.FIG13_E_W}
    out.update({("b", e): base.replace(e_p=e) for e in paper.FIG13_E_P})
    return out


def _as_dict(curve):
    rows = [{"Mt": r["Mt"], "Qt": r["Qt"], "set": r["set"],
             **{w: (None if r[w] is None else r[w].as_dict()) for w in ("L", "S")}}
            for r in curve["rows"]]
    return {"rows": rows, "dividing": curve["dividing"]}


def one_material(material, Mt_values, resolution, cache):
    """(neutral curve as plain data, whether it came from the cache)."""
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


def fig13_compute(Mt_values=FIG13_MT, resolution=None, cache_dir=None) -> dict:
    resolution = resolution or SWEEP_RESOLUTION
    cache = Cache(cache_dir) if cache_dir is not None else None
    t0 = time.perf_counter()
    curves, cached, memo = {}, 0, {}
    for key, material in materials().items():
        if material not in memo:      # the default material is in both panels
            memo[material] = one_material(material, Mt_values, resolution, cache)
            cached += memo[material][1]
        curves[key] = memo[material][0]
    return {"curves": curves, "Mt": list(Mt_values), "resolution": resolution,
            "cached": cached, "runtime_s": time.perf_counter() - t0}


def neutral_at(curve, Mt):
    for r in curve["rows"]:
        if abs(r["Mt"] - Mt) < 1e-9:
            return r["Qt"]
    return None


def _monotone(values, increasing):
    return all((b > a) if increasing else (b < a) for a, b in zip(values[:-1], values[1:]))


def fig13_verdicts(data) -> list[Verdict]:
    """Per panel: raising the coefficient lowers the neutral Q_t at every M_t, and moves the
    dividing point to larger M_t (the paper: a lower coefficient needs more energy and
    enlarges the range of the stationary mode)."""
    out = []
    Mts = data["Mt"]
    for panel, values, name in PANELS:
        curves = [data["curves"][(panel, e)] for e in values]
        both = [m for m in Mts if all(neutral_at(c, m) is not None for c in curves)]
        lower = bool(both) and all(
            _monotone([neutral_at(c, m) for c in curves], increasing=False) for m in both)
        div = [c["dividing"][0]["Mt"] if c["dividing"] else None for c in curves]
        out.append(Verdict(
            f"({panel}) a lower {name} needs more energy to reach the least-stable state",
            "yes", f"{'yes' if lower else 'no'} ({len(both)} of {len(Mts)} M_t have a neutral "
            f"point for every {name})", lower,
            f"raising {name} lowers the neutral Q_t at every M_t", "fig13"))
        out.append(Verdict(
            f"({panel}) a lower {name} enlarges the range of the stationary mode", "yes",
            "dividing point at M_t = " + ", ".join("-" if d is None else f"{d:.3f}" for d in div),
            None not in div and _monotone(div, increasing=True),
            f"the dividing point moves to larger M_t as {name} rises", "fig13"))
    return out


# ---- figure 14: the stationary mode's wavelength between Q_tc1 and Q_tc2 -----------------------
# The paper's "slow, then sharp" rise of the wavelength, read as: the slope of lambda_x/H over
# the last tenth of [Q_tc1, Q_tc2] exceeds that over the first tenth this many times.
SHARP = 10.0
# The paper's wavelength "so large that no waves can be observed": K_x of the S chief below
# this at the switch.
K_NONE = 0.1
BRACKETS = np.round(np.arange(40.0, 140.0 + 1e-9, 5.0), 10)
REFERENCE = Resolution(cells=48, degree=4, grading=3.0)


def fig14_compute(Mt=paper.FIG14_MT, n=40, resolution=None, material=None, check=5) -> dict:
    """Q_tc1 (the S chief's zero) and Q_tc2 (S -> L) located by fem_granular.chiefs.neutral,
    the dominant S chief at n energy inputs between them (denser towards Q_tc2), its
    continuation past Q_tc2 to where it vanishes, and K_x at `check` points on REFERENCE."""
    resolution = resolution or SWEEP_RESOLUTION
    material = material or Material()
    t0 = time.perf_counter()
    search = make_search(resolution, material)
    crit = neutral(search, Mt, BRACKETS, material, xtol=1e-4)
    up = [c for c in crit.crossings if c.set == "S"]
    down = [m for m in crit.mode_changes if (m.from_set, m.to_set) == ("S", "L")]
    if not up or not down:
        return {"Mt": Mt, "missing": True, "runtime_s": time.perf_counter() - t0}
    q1, q2 = up[0].Qt, down[-1].Qt
    s = np.linspace(0.0, 1.0, n)
    Qts = q1 + (q2 - q1) * (1.0 - (1.0 - s) ** 2)
    line = QtLine(search, Mt, material)
    for m in crit.scan:
        line.points[m.Qt] = m
    dominant = [line.at(q) for q in Qts]
    vanish = [e for e in line.existence_changes(list(BRACKETS), "S") if e["event"] == "vanishes"
              and e["Qt"] > q2]
    beyond = []
    if vanish:
        for q in np.linspace(q2, vanish[0]["Qt"] - 1e-3, 8)[1:]:
            c = line.at(q)
            if c.S is not None:
                beyond.append(c)
    checks = []
    if check:
        ref = make_search(REFERENCE, material)
        for q in Qts[np.linspace(0, n - 1, check).astype(int)]:
            checks.append(abs(line.at(q).S.K - ref.at(Mt, q, material).S.K))
    return {"Mt": Mt, "missing": False, "Qtc1": q1, "Qtc2": q2, "K_at_Qtc1": up[0].K,
            "Qtc2_kind": down[-1].kind, "dominant": dominant, "beyond": beyond,
            "S_vanishes": vanish[0]["Qt"] if vanish else None, "checks": checks,
            "resolution": resolution, "d_p": material.d_p,
            "runtime_s": time.perf_counter() - t0}


def wavelengths(chiefs, d_p):
    """(Q_t, lambda_x / H, lambda_x in mm) of the S chiefs."""
    Q = np.array([c.Qt for c in chiefs])
    lam = np.array([2 * np.pi / c.S.K for c in chiefs])
    mm = lam * np.array([c.H_over_dp for c in chiefs]) * d_p * 1e3
    return Q, lam, mm


def slopes(Q, lam) -> tuple[float, float]:
    """Slopes of lambda/H per unit Q_t over the first and the last tenth of the points."""
    k = max(2, len(Q) // 10)
    return ((lam[k] - lam[0]) / (Q[k] - Q[0]), (lam[-1] - lam[-1 - k]) / (Q[-1] - Q[-1 - k]))


def fig14_verdicts(data) -> list[Verdict]:
    """The slow-then-sharp rise of lambda_x, and what happens to it at Q_tc2."""
    Q, lam, _ = wavelengths(data["dominant"], data["d_p"])
    lo, hi = slopes(Q, lam)
    d = np.diff(lam)
    way = ("rises monotonically" if np.all(d > 0) else "falls monotonically" if np.all(d < 0)
           else "is not monotonic")
    ratio = f"{hi / lo:.0f} times steeper near Q_tc2" if lo > 0 else "slopes not comparable"
    out = [Verdict("lambda_x increases slowly above Q_tc1, then sharply near Q_tc2",
                   "slow, then sharp", f"lambda_x/H {way}; {ratio}",
                   bool(lo > 0 and hi > SHARP * lo and way == "rises monotonically"),
                   f"a monotone rise and a slope ratio (last tenth / first tenth) above {SHARP:g}",
                   "fig14")]
    K_end = data["dominant"][-1].S.K
    if data["S_vanishes"] is None:
        ours = (f"the S maximum does not vanish between Q_tc2 and {BRACKETS[-1]:g} (K_x = "
                f"{K_end:.3f} at Q_tc2)")
    else:
        how = ("their Omega_r cross" if data["Qtc2_kind"] == "crossing" else
               "the switch coincides with a chief merging into K_x = 0")
        ours = (f"the L chief takes over ({how}) with the S maximum at K_x = {K_end:.3f}; that "
                f"maximum vanishes at Q_t = {data['S_vanishes']:.2f} (dashed)")
    out.append(Verdict("at Q_tc2 the wavelength grows so large that no waves can be observed",
                       "lambda_x without bound", ours, bool(K_end < K_NONE),
                       f"K_x of the S chief below {K_NONE:g} at the switch", "fig14"))
    return out
