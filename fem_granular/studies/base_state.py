"""The base state against the paper's section 3 (figures 2-6): what each figure computes and
what the report claims about it.

Each figure has `NAME(session, ..., quick=False) -> dict` (the data the scene plots and
writes), `NAME_convergence(fine, coarse)` (the change on half the cells) and
`NAME_verdicts(data, ...) -> list[Verdict]` (the paper's statements, each decided by a stated
rule). NAME: bed_height (figure 2), profiles (3, 4), energy_flux (5), source_sink (6).
Continuation paths come from the Session, so the base states are shared with other scenes.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import brentq

from fem_granular.core import Material, Resolution, paper
from fem_granular.studies.verdicts import Verdict

FIG02_MT = (2.75, 3.5, 4.25, 4.75, 5.5)
FIG02_QT = tuple(np.round(np.linspace(5.0, 150.0, 30), 4))
Y_PROFILES = np.linspace(0.0, 1.0, 201)
Y_FLUX = np.linspace(0.0, 1.0, 101)
# The paper's "almost the same" heights (figure 2), read as a relative spread below this.
ALMOST_SAME = 0.1
# "Almost the same" / "varies little" / "mainly" (figure 5) made testable: the operating
# conditions move a quantity by less than this fraction of what the change of e_w does.
LITTLE = 0.25
# The flux "vanishes at the top" (figure 5): below this fraction of Q_t.
TOP_ZERO = 1e-8
# Figure 6's matched Q_t: H is smooth in Q_t and converged to ~1e-10, a tighter root is noise.
QT_XTOL = 1e-9
# Two profiles are "the same" when they differ by less than this many discretisation errors.
SAME = 10


def _res(cells, degree) -> dict:
    r = Resolution()
    return {"cells": r.cells if cells is None else cells,
            "degree": r.degree if degree is None else degree}


def _yes(ok: bool, text: str, otherwise: str) -> str:
    return text if ok else otherwise


def trend(values) -> str:
    """'rises monotonically', 'falls monotonically' or 'is not monotonic'."""
    d = np.diff(values)
    return ("rises monotonically" if np.all(d > 0) else
            "falls monotonically" if np.all(d < 0) else "is not monotonic")


# ---- figure 2: bed height against energy input ---------------------------------------------
def bed_height(session, Mt_values=FIG02_MT, Qt_values=FIG02_QT, cells=None, degree=None,
               quick=False) -> dict:
    """H/d_p on one continuation path in Q_t per M_t (quick: every third Q_t)."""
    Qt_values = tuple(Qt_values)[::3] if quick else tuple(Qt_values)
    res = _res(cells, degree)
    t0 = time.perf_counter()
    H = np.array([[b.H_over_dp for b in session.base_path([(Mt, Qt) for Qt in Qt_values], **res)]
                  for Mt in Mt_values])
    return {"Mt": list(Mt_values), "Qt": list(Qt_values), "H_over_dp": H, **res,
            "runtime_s": time.perf_counter() - t0}


def bed_height_convergence(fine, coarse) -> float:
    """Largest relative change of H on the coarse mesh."""
    return float(np.max(np.abs(coarse["H_over_dp"] - fine["H_over_dp"]) / fine["H_over_dp"]))


def bed_height_verdicts(data) -> list[Verdict]:
    """Section 3 on figure 2, measured: H rises with Q_t, a higher M_t is taller at small Q_t,
    the heights are almost the same at large Q_t (ours: the spread at both ends, where the
    curves come closest, the order at the largest Q_t)."""
    H = np.asarray(data["H_over_dp"], float)
    Mt, Qt = np.asarray(data["Mt"], float), np.asarray(data["Qt"], float)
    spread = (H.max(axis=0) - H.min(axis=0)) / H.min(axis=0)
    order = np.argsort(Mt)
    ordered = [bool(np.all(np.diff(H[order, j]) > 0)) for j in (0, -1)]
    rising = bool(np.all(np.diff(H, axis=1) > 0))
    k = int(np.argmin(spread))
    lo, hi = (f"{Qt[0]:g}", f"{Qt[-1]:g}")
    tallest = Mt[int(np.argmax(H[:, -1]))]
    return [
        Verdict("H against Q_t, every M_t", "rises", _yes(rising, "rises", "not on every curve"),
                rising, "H increases between neighbouring Q_t on every curve", "2"),
        Verdict("H against M_t at small Q_t", "taller for a higher M_t",
                _yes(ordered[0], "taller", "not ordered by M_t")
                + f" at Q_t = {lo} (H/d_p {H[:, 0].min():.3f}-{H[:, 0].max():.3f}); at Q_t = "
                + hi + _yes(ordered[1], " still taller for a higher M_t",
                            f" the tallest bed is the one of M_t = {tallest:g}"),
                ordered[0], f"H increases with M_t at Q_t = {lo}", "2"),
        Verdict("H for different M_t at large Q_t", "almost the same",
                f"spread {100 * spread[0]:.0f} % at Q_t = {lo}, {100 * spread[-1]:.0f} % at "
                f"Q_t = {hi} (H/d_p {H[:, -1].min():.2f}-{H[:, -1].max():.2f}): the curves "
                + _yes(spread[-1] < spread[0], "converge", "diverge (fan out)")
                + f"; closest at Q_t = {Qt[k]:g} (spread {100 * spread[k]:.1f} %)",
                bool(spread[-1] < ALMOST_SAME),
                f"relative spread (max - min) / min over M_t below {ALMOST_SAME:g} at Q_t = {hi}",
                "2"),
    ]


# ---- figures 3 and 4: solids fraction and temperature profiles -------------------------------
def _family(session, points, Y, res) -> list[dict]:
    curves = []
    for state in session.base_path(points, **res):
        v, T = state.profiles(Y)
        Yc, vmax = state.v_max()
        curves.append({"Mt": state.Mt, "Qt": state.Qt, "v": v, "T": T, "Yc": Yc,
                       "v_max": vmax, "H_over_dp": state.H_over_dp, "grading": state.grading})
    return curves


def profiles(session, Mt_fixed=paper.FIG03_MT, Qt_values=paper.FIG03_QT_VALUES,
             Qt_fixed=paper.FIG03_QT, Mt_values=paper.FIG03_MT_VALUES, Y=None, cells=None,
             degree=None, quick=False) -> dict:
    """Family (a): Q_t varies at M_t fixed; (b): M_t varies at Q_t fixed. Each curve: its
    profiles v, T at Y and its solids-fraction maximum (Y_c, v_max). quick: fewer heights."""
    Y = np.asarray(Y_PROFILES[::4] if quick else Y_PROFILES) if Y is None else np.asarray(Y)
    res = _res(cells, degree)
    t0 = time.perf_counter()
    a = _family(session, [(Mt_fixed, Qt) for Qt in Qt_values], Y, res)
    b = _family(session, [(Mt, Qt_fixed) for Mt in Mt_values], Y, res)
    return {"Y": Y, "a": a, "b": b, "Mt_fixed": Mt_fixed, "Qt_fixed": Qt_fixed, **res,
            "grading": a[0]["grading"], "runtime_s": time.perf_counter() - t0}


def profiles_convergence(fine, coarse) -> dict:
    """Largest relative change of v, T* (all heights and curves) and change of Y_c."""
    pairs = [(f, c) for key in ("a", "b") for f, c in zip(fine[key], coarse[key])]
    return {"v": max(float(np.max(np.abs(c["v"] / f["v"] - 1))) for f, c in pairs),
            "T": max(float(np.max(np.abs(c["T"] / f["T"] - 1))) for f, c in pairs),
            "Yc": max(abs(c["Yc"] - f["Yc"]) for f, c in pairs)}


def _ordered(curves, field, sign) -> float:
    """Fraction of the heights at which `field` moves with the family's parameter in the
    direction `sign` (+1 rising, -1 falling) between every pair of neighbouring curves."""
    d = np.diff(np.array([c[field] for c in curves]), axis=0) * sign
    return float(np.mean(np.all(d > 0, axis=0)))


def profiles_verdicts(data) -> list[Verdict]:
    """The paper's statements on figures 3 and 4 (section 3), each decided from the data."""
    a, b = data["a"], data["b"]
    Yc = [c["Yc"] for c in a + b]
    lo, hi = paper.FIG03_YC_RANGE
    peaked = all(c["v"][0] < c["v_max"] and c["v"][-1] < c["v_max"] for c in a + b)
    T_falls = all(np.all(np.diff(c["T"]) < 0) for c in a + b)
    rise_a, rise_b = a[-1]["Yc"] - a[0]["Yc"], b[-1]["Yc"] - b[0]["Yc"]
    ta, tb = trend([c["Yc"] for c in a]), trend([c["Yc"] for c in b])
    slight = tb == "rises monotonically" and abs(rise_b) < abs(rise_a)
    heights = "at every height between neighbouring curves"

    def moves(curves, field, sign, what, vmax=True):
        f = _ordered(curves, field, sign)
        text = f"{what} at {100 * f:.0f} % of the heights"
        if vmax:
            text += (f" (v_max {trend([c['v_max'] for c in curves])}, "
                     f"{curves[0]['v_max']:.4f} to {curves[-1]['v_max']:.4f})")
        return text, f == 1.0

    va, vb = moves(a, "v", -1, "falls"), moves(b, "v", +1, "rises")
    Ta, Tb = moves(a, "T", +1, "rises", False), moves(b, "T", -1, "falls", False)
    qa = f"Q_t = {a[0]['Qt']:g} to {a[-1]['Qt']:g}"
    mb = f"M_t = {b[0]['Mt']:g} to {b[-1]['Mt']:g}"
    return [
        Verdict("v up the bed", "rises to a peak, falls towards the surface",
                _yes(peaked, "every curve", "not on every curve"), peaked,
                "v at the plate and at the surface below v_max", "3"),
        Verdict("height Y_c of the peak", f"{lo:g}-{hi:g}",
                f"{min(Yc):.3f}-{max(Yc):.3f}", lo <= min(Yc) and max(Yc) <= hi,
                f"every Y_c in [{lo:g}, {hi:g}]", "3"),
        Verdict("(a) v against Q_t", "falls", va[0], va[1], "falls " + heights, "3a"),
        Verdict("(a) Y_c against Q_t", "shifts higher", f"{ta} ({rise_a:+.3f} from {qa})",
                ta == "rises monotonically", "rises between neighbouring curves", "3a"),
        Verdict("(b) v against M_t", "rises", vb[0], vb[1], "rises " + heights, "3b"),
        Verdict("(b) Y_c against M_t", "increases slightly",
                f"{tb} ({rise_b:+.3f} from {mb}; "
                + _yes(abs(rise_b) < abs(rise_a), "smaller", "not smaller") + " than along Q_t)",
                slight, "rises between neighbouring curves, by less than along Q_t", "3b"),
        Verdict("T* up the bed", "decreases",
                _yes(T_falls, "every curve, at every height", "not on every curve"), T_falls,
                "falls between neighbouring heights", "4"),
        Verdict("(a) T* against Q_t", "rises", Ta[0], Ta[1], "rises " + heights, "4a"),
        Verdict("(b) T* against M_t", "falls", Tb[0], Tb[1], "falls " + heights, "4b"),
    ]


# ---- figure 5: pseudo-thermal energy flux up the bed -------------------------------------------
def _flux_curve(state, Y) -> dict:
    bal = state.energy_balance()
    return {"Mt": state.Mt, "Qt": state.Qt, "e_w": state.material.e_w,
            "flux": state.upward_flux(Y), "wall_loss": bal["wall_loss"],
            "transferred": bal["into_bed"] / bal["input_flux"],
            "imbalance": bal["relative_imbalance"]}


def flux_curves(data) -> list[tuple[str, dict]]:
    """(panel, curve) for the curves of panels a, b, c in order."""
    return [(panel, c) for panel in ("a", "b", "c") for c in data[panel]]


def energy_flux(session, point=paper.FIG05_POINT, ew_values=paper.FIG05_EW_VALUES,
                Mt_b=paper.FIG05_MT_B, Qt_b_values=paper.FIG05_QT_B_VALUES,
                Qt_c=paper.FIG05_QT_C, Mt_c_values=paper.FIG05_MT_C_VALUES, Y=None,
                material=Material(), cells=None, degree=None, quick=False) -> dict:
    """Panel (a): e_w varies at `point`; (b): Q_t varies at Mt_b; (c): M_t varies at Qt_c.
    Each curve: the upward flux at Y and the energy budget. quick: fewer heights."""
    Y = np.asarray(Y_FLUX[::2] if quick else Y_FLUX) if Y is None else np.asarray(Y)
    res = _res(cells, degree)
    t0 = time.perf_counter()
    # e_w is continued like M_t and Q_t, so panel (a) is one short path in e_w.
    a = [session.base(*point, material.replace(e_w=e_w), **res) for e_w in ew_values]
    b = session.base_path([(Mt_b, Qt) for Qt in Qt_b_values], material, **res)
    c = session.base_path([(Mt, Qt_c) for Mt in Mt_c_values], material, **res)
    data = {"Y": Y, "a": [_flux_curve(s, Y) for s in a], "b": [_flux_curve(s, Y) for s in b],
            "c": [_flux_curve(s, Y) for s in c], "point": point, "Mt_b": Mt_b, "Qt_c": Qt_c,
            "e_w": material.e_w, **res, "grading": a[0].grading,
            "runtime_s": time.perf_counter() - t0}
    data["top"] = max(abs(c["flux"][-1]) / c["Qt"] for _, c in flux_curves(data))
    data["worst_imbalance"] = max(abs(c["imbalance"]) for _, c in flux_curves(data))
    return data


def spread(curves) -> float:
    """Largest difference between the curves in flux / Q_t over all heights: how far
    "almost the same" (paper) is from the same."""
    q = np.array([c["flux"] / c["Qt"] for c in curves])
    return float(np.max(q.max(axis=0) - q.min(axis=0)))


def half_height(c, Y) -> float:
    """Height at which the flux has fallen to half its value above the plate (it decreases
    monotonically, so interpolation of the reversed arrays is valid)."""
    q = c["flux"] / c["flux"][0]
    return float(np.interp(0.5, q[::-1], Y[::-1]))


def energy_flux_convergence(fine, coarse) -> float:
    """Largest change of the flux (over heights and curves) in units of each curve's Q_t."""
    return max(float(np.max(np.abs(c["flux"] - f["flux"]))) / f["Qt"]
               for (_, f), (_, c) in zip(flux_curves(fine), flux_curves(coarse)))


def energy_flux_verdicts(data) -> list[Verdict]:
    """The paper's statements on figure 5 (section 3), each decided from the data."""
    curves = [c for _, c in flux_curves(data)]
    frac = [c["transferred"] for c in curves if c["e_w"] == data["e_w"]]
    by = {c["e_w"]: c for c in data["a"]}
    lo, hi = by[min(by)], by[max(by)]
    by_ew = abs(hi["transferred"] - lo["transferred"])
    prof_ew = spread(data["a"])
    fb = [c["transferred"] for c in data["b"]]
    fc = [c["transferred"] for c in data["c"]]
    falls = all(np.all(np.diff(c["flux"]) <= 1e-12 * c["Qt"]) for c in curves)
    halves = [half_height(c, data["Y"]) for c in data["c"]]
    little = f"less than {LITTLE:g} times the change e_w makes in panel (a)"
    return [
        Verdict("(a) the input lost at the plate (a drop at Y = 0)", "less for a larger e_w",
                f"wall loss {lo['wall_loss'] / lo['Qt']:.3f} Q_t at e_w = {lo['e_w']:g}, "
                f"{hi['wall_loss'] / hi['Qt']:.3f} Q_t at e_w = {hi['e_w']:g}",
                bool(lo["wall_loss"] > hi["wall_loss"] > 0), "wall loss positive, smaller at "
                "the larger e_w", "5a"),
        Verdict("the upward flux up the bed", "decreases, vanishes at the top",
                _yes(falls, "non-increasing on every curve", "not non-increasing on every "
                     "curve") + f"; largest flux left at the top {data['top']:.1e} Q_t",
                bool(falls and data["top"] < TOP_ZERO),
                f"non-increasing, below {TOP_ZERO:g} Q_t at the top", "5"),
        Verdict("(b) fraction transferred upward at different Q_t", "almost the same",
                f"{min(fb):.3f}-{max(fb):.3f} (e_w in (a) moves it by {by_ew:.3f}); the "
                f"normalised profiles differ by at most {spread(data['b']):.3f} (by "
                f"{prof_ew:.3f} between the e_w of (a))", bool(max(fb) - min(fb) < LITTLE * by_ew),
                "range of the fraction " + little, "5b"),
        Verdict("(c) energy distribution against M_t", "varies little",
                f"fraction at the plate {min(fc):.3f}-{max(fc):.3f}; the normalised profiles "
                f"differ by at most {spread(data['c']):.3f}; the flux has halved at "
                + ", ".join(f"Y = {h:.3f} (M_t = {c['Mt']:g})" for h, c in zip(halves, data["c"])),
                bool(spread(data["c"]) < LITTLE * prof_ew), "largest difference of the "
                "normalised profiles " + little, "5c"),
        Verdict("split between wall loss and transfer", "mainly set by e_p, e_w, not M_t, Q_t",
                f"at e_w = {data['e_w']:g} the fraction stays within {min(frac):.3f}-"
                f"{max(frac):.3f} over all {len(frac)} operating points (spread "
                f"{max(frac) - min(frac):.3f}), e_w from {lo['e_w']:g} to {hi['e_w']:g} moves "
                f"it from {lo['transferred']:.3f} to {hi['transferred']:.3f}",
                bool(max(frac) - min(frac) < LITTLE * by_ew), "spread over the operating "
                "points " + little, "5"),
    ]


# ---- figure 6: a nearly elastic plate against a dissipative one --------------------------------
def _case(state, Y) -> dict:
    v, T = state.profiles(Y)
    return {"e_w": state.material.e_w, "Qt": state.Qt, "v": v, "T": T,
            "H_over_dp": state.H_over_dp, "into_bed": state.energy_balance()["into_bed"]}


def difference(a, b) -> dict:
    return {"dv": float(np.max(np.abs(a["v"] - b["v"]))),
            "dT_rel": float(np.max(np.abs(a["T"] - b["T"]) / b["T"])),
            "dH_rel": abs(a["H_over_dp"] - b["H_over_dp"]) / b["H_over_dp"]}


def match_height(solver, Mt, material, H_target, Qt_guess) -> float:
    """Q_t at which the bed on `material`'s plate is H_target high. H grows with Q_t, so the
    bracket is widened geometrically from Qt_guess until it changes sign."""
    def gap(Qt):
        return solver.solve(Mt, Qt, material).H_over_dp - H_target

    lo = hi = Qt_guess
    while gap(lo) > 0:
        lo /= 1.5
    while gap(hi) < 0:
        hi *= 1.5
    return lo if lo == hi else brentq(gap, lo, hi, xtol=QT_XTOL)


def source_sink(session, Mt=paper.FIG06_MT, elastic=paper.FIG06_ELASTIC,
                dissipative=paper.FIG06_DISSIPATIVE, Y=None, material=Material(), cells=None,
                degree=None, quick=False) -> dict:
    """The paper's pair (sink: dissipative, source: nearly elastic) and, beyond the paper,
    the nearly elastic plate at the Q_t that gives the dissipative plate's bed height."""
    Y = np.asarray(Y_PROFILES[::4] if quick else Y_PROFILES) if Y is None else np.asarray(Y)
    res = _res(cells, degree)
    t0 = time.perf_counter()
    sink_state = session.base(Mt, dissipative[1], material.replace(e_w=dissipative[0]), **res)
    sink = _case(sink_state, Y)
    source = _case(session.base(Mt, elastic[1], material.replace(e_w=elastic[0]), **res), Y)
    t_pair = time.perf_counter() - t0
    mat = material.replace(e_w=elastic[0])
    Qt_match = match_height(session.base_solver(**res), Mt, mat, sink["H_over_dp"], elastic[1])
    matched = _case(session.base(Mt, Qt_match, mat, **res), Y)
    return {"Y": Y, "Mt": Mt, "source": source, "sink": sink, "matched": matched,
            "paper_pair": difference(source, sink), "matched_pair": difference(matched, sink),
            **res, "grading": sink_state.grading, "pair_runtime_s": t_pair,
            "runtime_s": time.perf_counter() - t0}


def source_sink_convergence(fine, coarse) -> float:
    """Largest relative change of any profile of the three cases on the coarser mesh: the
    discretisation error against which the differences between cases are judged."""
    return max(float(np.max(np.abs(coarse[k][f] / fine[k][f] - 1)))
               for k in ("sink", "source", "matched") for f in ("v", "T"))


def _sameness(diff, resolution, digits) -> tuple[str, bool]:
    size = max(diff["dv"], diff["dT_rel"])
    text = (f"max |dv| = {diff['dv']:.{digits}e}, max |dT*|/T* = {diff['dT_rel']:.{digits}e}: "
            + (f"within the discretisation error ({resolution:.0e})" if size < SAME * resolution
               else f"{size / resolution:.0e} times the discretisation error ({resolution:.0e})"))
    return text, bool(size < SAME * resolution)


def source_sink_verdicts(data, resolution) -> list[Verdict]:
    """The paper's "the same profiles" at its pair; beyond the paper, the pair of equal bed
    height: the same profiles and the same flux into the bed. `resolution`: the
    discretisation error (source_sink_convergence)."""
    p, m = data["paper_pair"], data["matched_pair"]
    rule = f"max(|dv|, |dT*|/T*) below {SAME} discretisation errors"
    paper_text, paper_same = _sameness(p, resolution, 2)
    matched_text, matched_same = _sameness(m, resolution, 1)
    a, b = data["matched"]["into_bed"], data["sink"]["into_bed"]
    rel = abs(a - b) / abs(b)
    Qm, Qs = data["matched"]["Qt"], data["source"]["Qt"]
    return [
        Verdict(f"profiles at (e_w, Q_t) = ({data['source']['e_w']:g}, {Qs:g}) and "
                f"({data['sink']['e_w']:g}, {data['sink']['Qt']:g})", "the same",
                paper_text + f"; heights differ by {100 * p['dH_rel']:.2f} %", paper_same,
                rule, "6"),
        Verdict("Q_t at which the nearly elastic plate carries the dissipative plate's H",
                Qs, Qm, None, f"brentq to {QT_XTOL:g} in Q_t; the paper's Q_t lies "
                f"{100 * (Qs / Qm - 1):+.1f} % from it (no tolerance stated)", "6"),
        Verdict(f"profiles at equal H (Q_t = {Qm:.6g})", None, matched_text, matched_same,
                rule, "6"),
        Verdict("flux into the bed at equal H (e_w enters only the plate condition)", None,
                f"{a:.6g} and {b:.6g} (relative difference {rel:.0e})",
                bool(rel < SAME * resolution), f"relative difference below {SAME} "
                "discretisation errors", "6"),
    ]
