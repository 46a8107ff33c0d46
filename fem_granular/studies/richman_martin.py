"""Figure 7: our top condition (force balance, eq 9) against Richman & Martin's (zero normal
stress), both in our model, at the same M_t and solids fraction at the plate v(0).

`compute(session)` finds, at each of the paper's points, the Q_t at which the zero-stress
model has our v(0) (Brent's method) and measures the differences the paper names;
`convergence(data, fine)` the changes on twice the cells; `verdicts(data)` the paper's three
statements per point: the temperatures agree well, the solids fractions differ mostly near
the surface, and which profile ends in a 'step change'. A "step" is a fall from 90 % to 10 %
of the profile's maximum within less than STEP_WIDTH particle diameters (one particle: the
smallest length the continuum description resolves).

Zero normal stress empties the surface (P = f1(v) T* = 0 forces v = 0): that layer is an
atmosphere without a top, whose H/d_p is the height below which all but 1e-4 of the mass
lies (fem_granular.base.state.MASS_ABOVE_H); its thin top is resolved with grading 5.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import brentq

from fem_granular.core import Resolution, paper
from fem_granular.studies.verdicts import Verdict

ZERO_STRESS_GRADING = 5.0
STEP_WIDTH = 1.0       # particle diameters (see the module docstring)
# "Close" temperatures: a largest relative difference below this (the paper gives no number).
T_CLOSE = 0.2
HEIGHTS = 2001         # sampling of the profiles in y
ZERO = np.array([0.0])


def matched_qt(solver, Mt, v0, Qt_guess, xtol=1e-12) -> float:
    """Q_t at which the zero-stress state at M_t has v(0) = v0 (v(0) falls as Q_t rises)."""
    def gap(Qt):
        return float(solver.solve(Mt, Qt).v_of_s(ZERO)[0]) - v0

    lo, hi = Qt_guess / 2, Qt_guess * 2
    while gap(lo) < 0:
        lo /= 2
    while gap(hi) > 0:
        hi *= 2
    return brentq(gap, lo, hi, xtol=xtol, rtol=1e-14)


def fall_width(y, v) -> dict | None:
    """Heights where v, above its maximum, first falls below 90 % and 10 % of it (linear
    interpolation between samples), and the width between them; None for a profile that
    ends before falling to 10 %."""
    k = int(np.argmax(v))
    vm, ya, va = v[k], y[k:], v[k:]
    if not np.any(va < 0.1 * vm):
        return None

    def crossing(level):
        j = int(np.argmax(va < level))
        return ya[j - 1] + (ya[j] - ya[j - 1]) * (va[j - 1] - level) / (va[j - 1] - va[j])

    y90, y10 = crossing(0.9 * vm), crossing(0.1 * vm)
    return {"y90": float(y90), "y10": float(y10), "width": float(y10 - y90), "v_max": float(vm)}


def measures(ours, zs, heights=HEIGHTS) -> dict:
    """Profiles of both states on our layer's heights (and the zero-stress one up its tail)
    and the measures the verdicts use."""
    H = ours.H_over_dp
    y = np.linspace(0.0, H, heights)                      # the common height: our layer
    v_f, T_f = ours.profiles_y(y)
    v_z, T_z = zs.profiles_y(y)
    scale = zs.height_record()["scale_height_over_dp"]
    y_z = np.linspace(0.0, zs.H_over_dp + 10 * scale, heights)
    v_zz, T_zz = zs.profiles_y(y_z)
    dv = np.abs(v_z - v_f)
    dT = np.abs(T_z - T_f) / T_f
    v_top = float(ours.v_of_s(np.array([1.0]))[0])
    return {
        "y": y, "v_ours": v_f, "T_ours": T_f, "v_zs": v_z, "T_zs": T_z,
        "y_zs": y_z, "v_zs_full": v_zz, "T_zs_full": T_zz,
        "H_ours": H, "H_zs": zs.H_over_dp, "scale_height_zs": scale,
        "T_rel_max": float(np.max(dT)), "T_rel_at": float(y[int(np.argmax(dT))]),
        "v_abs_max": float(np.max(dv)), "v_abs_at": float(y[int(np.argmax(dv))]),
        "v_abs_lower_half": float(np.max(dv[y <= H / 2])),
        "v_top_ours": v_top, "v_max_ours": float(np.max(v_f)), "v_zs_at_H": float(v_z[-1]),
        "v_rel_at_H": float(abs(v_z[-1] - v_top) / v_top),
        "fall_zs": fall_width(y_z, v_zz),
    }


def compute(session, points=paper.FIG07_POINTS, cells=None, degree=None, grading=None,
            zs_grading=ZERO_STRESS_GRADING, quick=False) -> dict:
    """Per point: our state, the matched zero-stress Q_t and state, both profiles and the
    measures. `quick` changes nothing: the comparison is already cheap."""
    r = Resolution()
    cells, degree = cells or r.cells, degree or r.degree
    grading = r.grading if grading is None else grading
    t0 = time.perf_counter()
    zs_solver = session.base_solver(cells, degree, zs_grading, top="zero-stress")
    out = []
    for Mt, Qt in points:
        ours = session.base(Mt, Qt, cells=cells, degree=degree, grading=grading)
        v0 = float(ours.v_of_s(ZERO)[0])
        Qt_zs = matched_qt(zs_solver, Mt, v0, Qt)
        zs = session.base(Mt, Qt_zs, cells=cells, degree=degree, grading=zs_grading,
                          top="zero-stress")
        out.append({"Mt": Mt, "Qt": Qt, "Qt_zs": Qt_zs, "v0": v0,
                    "v0_zs": float(zs.v_of_s(ZERO)[0]), "ours": ours, "zs": zs,
                    **measures(ours, zs)})
    return {"points": out, "cells": cells, "degree": degree, "grading": grading,
            "zs_grading": zs_grading, "runtime_s": time.perf_counter() - t0}


def convergence(data, fine) -> list[dict]:
    """Per point, the changes between `data` and `fine` (twice the cells): the root Q_t, the
    profiles of both models at common heights (largest relative change), the measures."""
    rows = []
    for c, f in zip(data["points"], fine["points"]):
        vz, Tz = f["zs"].profiles_y(c["y"])
        vf, Tf = f["ours"].profiles_y(c["y"])
        both = c["fall_zs"] and f["fall_zs"]
        rows.append({
            "Qt_zs": abs(f["Qt_zs"] - c["Qt_zs"]) / f["Qt_zs"],
            "v_zs": float(np.max(np.abs(vz - c["v_zs"]) / vz)),
            "T_zs": float(np.max(np.abs(Tz - c["T_zs"]) / Tz)),
            "v_ours": float(np.max(np.abs(vf - c["v_ours"]) / vf)),
            "T_ours": float(np.max(np.abs(Tf - c["T_ours"]) / Tf)),
            "H_zs": abs(f["H_zs"] - c["H_zs"]) / f["H_zs"],
            "T_rel_max": abs(f["T_rel_max"] - c["T_rel_max"]),
            "fall_width": abs(f["fall_zs"]["width"] - c["fall_zs"]["width"]) if both else None,
        })
    return rows


def is_step(c) -> bool:
    """Whether the zero-stress profile falls from 90 % to 10 % within STEP_WIDTH."""
    return c["fall_zs"] is not None and c["fall_zs"]["width"] < STEP_WIDTH


def verdicts(data) -> list[Verdict]:
    """Per point: the temperatures agree well; the solids fractions differ, mostly near the
    surface; our profile ends in a step; Richman's has a step or goes smoothly to zero."""
    out = []
    for c in data["points"]:
        at = f"({c['Mt']:g}, {c['Qt']:g})"
        near = c["v_abs_at"] > 0.75 * c["H_ours"]
        out += [
            Verdict(f"{at}: temperature, both top conditions", "agrees well",
                    f"largest relative difference {100 * c['T_rel_max']:.1f} % (at y = "
                    f"{c['T_rel_at']:.2f} d_p) over the common height (0 to our H/d_p = "
                    f"{c['H_ours']:.3f})", c["T_rel_max"] < T_CLOSE,
                    f"largest relative difference below {100 * T_CLOSE:.0f} %", "7b"),
            Verdict(f"{at}: solids fraction, both top conditions",
                    "differs, especially at the free surface",
                    f"largest difference {c['v_abs_max']:.3f} at y = {c['v_abs_at']:.2f} d_p "
                    f"({c['v_abs_lower_half']:.3f} at most in the lower half); relative "
                    f"difference at our surface {100 * c['v_rel_at_H']:.0f} % ("
                    + ("more" if c["v_rel_at_H"] > c["T_rel_max"] else "not more")
                    + " than the temperatures' largest)", bool(near),
                    "the largest difference in the top quarter of our layer", "7a"),
            Verdict(f"{at}: our solids fraction at the surface", "a step change",
                    f"v = {c['v_top_ours']:.3f} at y = H "
                    f"({100 * c['v_top_ours'] / c['v_max_ours']:.0f} % of its maximum), "
                    f"nothing above", c["v_top_ours"] > 0.0,
                    "v(H) > 0: the layer ends in a jump to zero at y = H", "7a"),
            _richman_step(c, at),
        ]
    return out


def _richman_step(c, at) -> Verdict:
    fall = c["fall_zs"]
    step = paper.FIG07_RICHMAN_STEP.get((c["Mt"], c["Qt"]))
    text = (f"v = {c['v_zs_at_H']:.3f} at our H, decaying above it (tail scale height "
            f"{c['scale_height_zs']:.3g} d_p; all but 1e-4 of the mass below y = "
            f"{c['H_zs']:.3f} d_p); ")
    if fall is None:
        text += "its fall to 10 % of its maximum is not within the sampled heights"
    else:
        text += (f"falls from 90 % to 10 % of its maximum v = {fall['v_max']:.3f} between "
                 f"y = {fall['y90']:.2f} and {fall['y10']:.2f} d_p, over {fall['width']:.2f} "
                 "d_p: " + ("a step" if is_step(c) else "not a step"))
    paper_text = None if step is None else ("a step change" if step else
                                            "varies smoothly to zero")
    return Verdict(f"{at}: zero-stress (Richman's) solids fraction at the surface", paper_text,
                   text, None if step is None or fall is None else is_step(c) == step,
                   f"a step: the 90-10 % fall within {STEP_WIDTH:g} d_p", "7a")
