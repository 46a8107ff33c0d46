"""Eigenvectors of the layer mode against height (paper section 5): the fields of the
dominant eigenvector at point A, K_x = 0 (figure 15), and its solids fraction at M_t = 3.0
for several energy inputs (figure 18); self-convergence against half the cells, and the
paper's statements on their shapes as verdicts.

Magnitudes depend on the normalisation (fem_granular.eigen.problem.normalise: unit L2 norm
of all fields together, v_e real and positive at its largest modulus); the paper does not
state its own, so only orderings and shapes are compared.
"""

from __future__ import annotations

import time

import numpy as np

from fem_granular.core import Resolution, paper
from fem_granular.studies.session import Session
from fem_granular.studies.verdicts import Verdict

Y_PLOT = np.linspace(0.0, 1.0, 201)
# Below this fraction of the largest modulus a value counts as zero (round-off).
ZERO = 1e-10


# ---- figure 15: the eigenvector at point A, K_x = 0 ---------------------------------------------
def fig15_compute(Mt=paper.POINT_A[0], Qt=paper.POINT_A[1], K=0.0, Y=Y_PLOT, cells=None,
                  session=None) -> dict:
    """The leading eigenvalue (Spectrum.leading's policy) with its fields at heights Y,
    through the Session's memo (shared with other scenes)."""
    session = session or Session()
    Y = np.asarray(Y, dtype=float)
    t0 = time.perf_counter()
    e = session.leading(Mt, Qt, K, vectors=True, cells=cells)
    return {"Mt": Mt, "Qt": Qt, "K": K, "Y": Y, "eigenvalue": e, "fields": e.mode.fields(Y),
            "cells": cells or Resolution().cells, "runtime_s": time.perf_counter() - t0}


def fig15_convergence(fine, coarse) -> dict:
    """Largest difference per field (same normalisation and phase), relative to the field's
    maximum modulus, and the change of the eigenvalue."""
    out = {k: float(np.max(np.abs(fine["fields"][k] - coarse["fields"][k]))
                    / np.max(np.abs(fine["fields"][k]))) for k in ("V", "nu", "T")}
    out["omega"] = abs(fine["eigenvalue"].omega - coarse["eigenvalue"].omega)
    return out


def _monotone_fraction(a, increasing):
    d = np.diff(a)
    return float(np.mean(d >= 0) if increasing else np.mean(d <= 0))


def fig15_checks(f, Y) -> dict:
    """{statement key: (holds, our numbers)} for the paper's statements (paper.FIG15_SAYS)."""
    mod = {k: np.abs(v) for k, v in f.items()}
    mx = {k: float(np.max(m)) for k, m in mod.items()}
    out = {"T_gt_v": (mx["T"] > mx["nu"], f"max|T_e| = {mx['T']:.4g} vs max|v_e| = "
                      f"{mx['nu']:.4g} (ratio {mx['T'] / mx['nu']:.3g})"),
           "V_smallest": (mx["V"] < min(mx["nu"], mx["T"]), f"max|V_e| = {mx['V']:.4g} "
                          f"(max|v_e| / max|V_e| = {mx['nu'] / mx['V']:.3g})")}
    fT = _monotone_fraction(mod["T"], increasing=False)
    out["T_decreases"] = (fT == 1.0, f"|T_e| from {mod['T'][0]:.4g} at Y = 0 to "
                          f"{mod['T'][-1]:.4g} at Y = 1; non-increasing on {100 * fT:.0f} % of "
                          f"the {len(Y) - 1} intervals")
    kv = int(np.argmax(mod["nu"]))
    fv = _monotone_fraction(mod["nu"], increasing=True)
    fv_below = _monotone_fraction(mod["nu"][:kv + 1], increasing=True) if kv > 0 else 0.0
    where = (f"; it rises up to Y = {Y[kv]:.3f}, not above" if fv < 1.0 and fv_below == 1.0
             else "")
    out["v_increases"] = (fv == 1.0, f"|v_e| from {mod['nu'][0]:.4g} at Y = 0 to its maximum "
                          f"{mx['nu']:.4g} at Y = {Y[kv]:.3f} (non-decreasing on "
                          f"{100 * fv_below:.0f} % of the intervals below it), then "
                          f"{mod['nu'][-1]:.4g} at Y = 1 "
                          f"({100 * (mod['nu'][-1] / mx['nu'] - 1):+.1f} % from the maximum)"
                          + where)
    kV = int(np.argmax(mod["V"]))
    out["V_zero_at_plate"] = (mod["V"][0] <= ZERO * mx["V"],
                              f"|V_e(0)| = {mod['V'][0]:.1e} (max {mx['V']:.4g})")
    out["V_max_at_top"] = (kV == len(Y) - 1, f"max|V_e| at Y = {Y[kV]:.3f}")
    re_u = float(np.max(np.abs(f["U"].real)))
    absent = mx["U"] <= ZERO * max(mx.values())
    out["U_real_zero"] = (re_u <= ZERO * max(mx.values()),
                          f"max|Re U_e| = {re_u:.1e} (and max|U_e| = {mx['U']:.1e}"
                          + (": U_e is absent from this mode; at K_x = 0 the horizontal "
                             "velocity decouples)" if absent else ")"))
    return out


FIG15_RULES = {
    "T_gt_v": "largest moduli compared", "V_smallest": "largest moduli compared",
    "T_decreases": "|T_e| non-increasing on every interval of the plot grid",
    "v_increases": "|v_e| non-decreasing on every interval of the plot grid",
    "V_zero_at_plate": f"|V_e(0)| below {ZERO:g} of its maximum",
    "V_max_at_top": "the largest |V_e| at Y = 1",
    "U_real_zero": f"max|Re U_e| below {ZERO:g} of the largest field",
}


def fig15_verdicts(data) -> list[Verdict]:
    checks = fig15_checks(data["fields"], data["Y"])
    return [Verdict(text, "yes", checks[key][1], bool(checks[key][0]), FIG15_RULES[key], "fig15")
            for key, text in paper.FIG15_SAYS.items()]


# ---- figure 18: the layer mode's solids fraction as Q_t rises -----------------------------------
CURVE_NAMES = ("a'", "b'", "c'", "d'")
# Our reading of a curve's shape by how far |v_e| falls from its maximum to the free
# surface: below LEVELS[0] it rises to the top, below LEVELS[1] it levels off, else a peak.
LEVELS = (0.02, 0.15)


def _curve(session, Mt, Qt, Y, cells, name) -> dict:
    e = session.leading(Mt, Qt, 0.0, vectors=True, cells=cells)
    v = e.mode.fields(Y)["nu"]
    mod = np.abs(v)
    k = int(np.argmax(mod))
    return {"name": name, "Mt": Mt, "Qt": Qt, "eigenvalue": e, "v": v, "Y_max": float(Y[k]),
            "v_max": float(mod[k]), "v_top": float(mod[-1]), "v_plate": float(mod[0]),
            "drop_to_top": float(1.0 - mod[-1] / mod[k])}


def fig18_compute(Mt=paper.FIG18_MT, Qt_values=paper.FIG18_QT, Y=Y_PLOT, cells=None,
                  session=None) -> dict:
    session = session or Session()
    Y = np.asarray(Y, dtype=float)
    t0 = time.perf_counter()
    names = CURVE_NAMES if len(Qt_values) == len(CURVE_NAMES) else \
        [f"Q_t = {q:g}" for q in Qt_values]
    curves = [_curve(session, Mt, Qt, Y, cells, name) for Qt, name in zip(Qt_values, names)]
    return {"Mt": Mt, "Y": Y, "curves": curves, "cells": cells or Resolution().cells,
            "runtime_s": time.perf_counter() - t0}


def fig18_convergence(fine, coarse) -> dict:
    pairs = list(zip(fine["curves"], coarse["curves"]))
    return {"v": max(float(np.max(np.abs(f["v"] - c["v"])) / f["v_max"]) for f, c in pairs),
            "Y_max": max(abs(f["Y_max"] - c["Y_max"]) for f, c in pairs),
            "omega": max(abs(f["eigenvalue"].omega - c["eigenvalue"].omega) for f, c in pairs)}


def shape(c) -> str:
    if c["drop_to_top"] < LEVELS[0]:
        return "rises to the top"
    if c["drop_to_top"] < LEVELS[1]:
        return "rises, then levels off"
    return "peak inside the bed"


def fig18_verdicts(data) -> list[Verdict]:
    """The paper's shape of each curve against ours (`shape`)."""
    want = {"rises, then changes little": ("rises to the top", "rises, then levels off"),
            "peak in the middle": ("peak inside the bed",)}
    out = []
    for c, says in zip(data["curves"], paper.FIG18_SAYS):
        out.append(Verdict(
            f"{c['name']} (Q_t = {c['Qt']:g}): v_e {says}", says,
            f"{shape(c)} (max of |v_e| at Y = {c['Y_max']:.2f}, falls by "
            f"{100 * c['drop_to_top']:.0f} % to the free surface)", shape(c) in want[says],
            f"our reading of the fall from the maximum to the top: below "
            f"{100 * LEVELS[0]:g} % rises to the top, below {100 * LEVELS[1]:g} % levels off, "
            "otherwise a peak", "fig18"))
    return out
