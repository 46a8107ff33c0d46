"""Patterns in the vertical (X, Y) plane (paper sections 5 and 6): the solids fraction of the
leading mode at points A (figure 16) and B (figure 17) for several K_x, the dominant mode
along M_t = 4.75 (figure 19), and the vertical velocity and temperature of the standing
wave at B (figures 25-26); the paper's descriptions of each, as verdicts on the computed
fields (kind of wave, symmetry, cores along Y, signs).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from fem_granular import patterns
from fem_granular.chiefs import k_grid
from fem_granular.core import Resolution, SolverError, paper
from fem_granular.studies.session import Session
from fem_granular.studies.verdicts import Verdict

LETTERS = "abcdef"
# A standing wave's mirror image differs from it by round-off only; a travelling one by more
# than TRAVELLING.
SYMMETRIC_TOL = 1e-8
TRAVELLING = 1e-3
# "At the surface": in the top tenth of the bed.
SURFACE_ZONE = 0.9
# Below this fraction of a field's largest modulus a value counts as zero (round-off).
ZERO = 1e-8


def panels_compute(Mt, Qt, Ks, nx=patterns.DEFAULT_NX, ny=patterns.DEFAULT_NY, cells=None,
                   degree=None, session=None) -> dict:
    """One leading eigenvalue with eigenvector per K_x, through the Session, and the pattern
    of v' with its kind, asymmetry, cores and the phase of its upper core."""
    session = session or Session()
    t0 = time.perf_counter()
    panels = patterns.vertical_panels(session, Mt, Qt, Ks, "v", nx=nx, ny=ny, cells=cells,
                                      degree=degree)
    for p in panels:
        p["upper_phase"] = upper_core_phase(p["pattern"])
    return {"Mt": Mt, "Qt": Qt, "panels": panels, "cells": cells or Resolution().cells,
            "runtime_s": time.perf_counter() - t0}


def fig16_compute(**kw) -> dict:
    return panels_compute(*paper.POINT_A, paper.FIG16_K, **kw)


def fig17_compute(**kw) -> dict:
    return panels_compute(*paper.POINT_B, paper.FIG17_K, **kw)


def upper_core_phase(pattern, split=0.75):
    """|Phase| (degrees, in [0, 180]) of v_e at the strongest point above Y = split relative
    to the strongest point below it; None if either part is empty of fluctuation. 0: the
    upper core sits on top of the lower one; 180: above the neighbouring (opposite) one.
    The sign is the direction of travel, and both directions are eigenvalues (a conjugate
    pair), so only the modulus is a property of the mode."""
    Y, phi = pattern.Y, pattern.profile
    low, high = Y < split, Y >= split
    if not low.any() or not high.any():
        return None
    kl = np.flatnonzero(low)[int(np.argmax(np.abs(phi[low])))]
    kh = np.flatnonzero(high)[int(np.argmax(np.abs(phi[high])))]
    if min(abs(phi[kl]), abs(phi[kh])) < 1e-3 * np.max(np.abs(phi)):
        return None
    return float(abs(np.degrees(np.angle(phi[kh] / phi[kl]))))


def _on(figure, verdicts) -> list[Verdict]:
    return [dataclasses.replace(v, figure=figure) for v in verdicts]


def _travelling(p) -> Verdict:
    return Verdict(f"K_x = {p['K']:g}: a travelling wave, not symmetric about "
                   "x/2lambda_x = 0.5", "travelling",
                   f"{p['kind']}, |Omega_i|/K_x = {abs(p['eigenvalue'].im) / p['K']:.4f}, "
                   f"asymmetry {p['asymmetry']:.2f}",
                   p["kind"] == "travelling" and p["asymmetry"] > TRAVELLING,
                   f"travelling, asymmetry above {TRAVELLING:g}")


def _interior(p):
    return [(y, v) for y, v in p["cores"] if 0.0 < y < 1.0]


def _phase(p) -> str:
    return "n/a" if p["upper_phase"] is None else f"{p['upper_phase']:.0f} deg"


def fig16_verdicts(data) -> list[Verdict]:
    """Figure 16 (point A): (a) standing with its strongest fluctuation at the surface;
    (b)-(d) travelling; (e), (f) standing islands whose centres rise with K_x."""
    P = dict(zip(LETTERS, data["panels"]))
    a = P["a"]
    y_a = float(a["pattern"].Y[int(np.argmax(np.abs(a["pattern"].profile)))])
    out = [Verdict(f"(a) K_x = {a['K']:g}: a standing wave (regime I)", "standing",
                   f"{a['kind']} (asymmetry {a['asymmetry']:.1e})", a["kind"] == "standing",
                   "kind of the leading eigenvalue"),
           Verdict(f"(a) K_x = {a['K']:g}: the strongest density fluctuations at the surface",
                   "at the surface", f"largest |v_e| at Y = {y_a:.2f} (cores "
                   f"{patterns.cores_text(a['cores'])})", y_a >= SURFACE_ZONE,
                   f"at Y >= {SURFACE_ZONE:g}")]
    for l in "bcd":
        v = _travelling(P[l])
        out.append(Verdict(f"({l}) {v.claim}", v.paper, v.ours, v.holds, v.rule))
    e, f = P["e"], P["f"]
    standing = all(p["kind"] == "standing" and p["asymmetry"] < SYMMETRIC_TOL for p in (e, f))
    out.append(Verdict(f"(e), (f) K_x = {e['K']:g}, {f['K']:g}: standing waves (regime III)",
                       "standing", "both standing and symmetric" if standing else
                       "not both standing", standing,
                       f"standing, asymmetry below {SYMMETRIC_TOL:g}"))
    ce, cf = _interior(e), _interior(f)
    ye = max(ce, key=lambda c: abs(c[1]))[0] if ce else None
    yf = max(cf, key=lambda c: abs(c[1]))[0] if cf else None
    moved = ye is not None and yf is not None and yf > ye
    out.append(Verdict("(e), (f): islands with the extreme concentration in their centre, "
                       "closer to the surface at larger K_x", "centres rise",
                       f"interior cores (e) {patterns.cores_text(ce)}, (f) "
                       f"{patterns.cores_text(cf)}" + ("" if ye is None or yf is None else
                                                       f"; the strongest from Y = {ye:.2f} "
                                                       f"to {yf:.2f}"),
                       moved, "the strongest interior core higher at the larger K_x"))
    return _on("fig16", out)


def fig17_verdicts(data) -> list[Verdict]:
    """Figure 17 (point B): the upper core's move from stacked (a) to above the neighbouring
    centre (d), one core in (e), two again in (f)."""
    P = dict(zip(LETTERS, data["panels"]))
    a, d, e, f = P["a"], P["d"], P["e"], P["f"]
    out = [Verdict(f"(a) K_x = {a['K']:g}: two cores, lower half and near the surface, both "
                   "dense or both dilute", "two of one sign",
                   f"cores {patterns.cores_text(a['cores'])}; upper-core phase {_phase(a)}",
                   len(a["cores"]) == 2 and a["cores"][0][1] * a["cores"][1][1] > 0,
                   "two cores of one sign")]
    for l in "bc":
        v = _travelling(P[l])
        # The upper core's move itself is judged on the phases, (a) to (d), below.
        out.append(Verdict(f"({l}) {v.claim}", v.paper,
                           f"{v.ours}, upper-core phase {_phase(P[l])}", v.holds, v.rule))
    out.append(Verdict(f"(d) K_x = {d['K']:g}: standing (regime III begins), a dense core and "
                       "a dilute void on top of each other", "standing, opposite signs",
                       f"{d['kind']}, cores {patterns.cores_text(d['cores'])}, upper-core phase "
                       f"{_phase(d)}", d["kind"] == "standing" and len(d["cores"]) >= 2
                       and d["cores"][0][1] * d["cores"][-1][1] < 0,
                       "standing, lowest and highest cores of opposite sign"))
    phases = [P[l]["upper_phase"] for l in "abcd"]
    if all(ph is not None for ph in phases):
        out.append(Verdict("(a) to (d): the upper core moves from stacked to above the "
                           "neighbouring centre", "a monotone move",
                           "phase " + ", ".join(f"{x:.0f}" for x in phases) + " deg",
                           bool(np.all(np.diff(phases) > 0)), "the phase rises at every step"))
    ne = [c for c in e["cores"] if 0.0 < c[0] < 1.0]
    out.append(Verdict(f"(e) K_x = {e['K']:g}: one core left, islands", "one core",
                       f"{e['kind']}, cores {patterns.cores_text(e['cores'])}"
                       + (", interior" if len(ne) == 1 else ""), len(e["cores"]) == 1,
                       "one core along Y"))
    out.append(Verdict(f"(f) K_x = {f['K']:g}: the central cluster breaks into two cores "
                       "again", "two cores", f"cores {patterns.cores_text(f['cores'])}",
                       len(f["cores"]) == 2, "two cores along Y"))
    return _on("fig17", out)


def fourier_verdict(chk) -> Verdict:
    """The Fourier reduction (fem_granular.studies.periodic_check): the 2D periodic
    eigenvalue against the 1D one, within the discretisation errors."""
    return Verdict(f"the 2D periodic eigenproblem at K_x = {chk.K:g} has the 1D leading "
                   "eigenvalue", None, f"|2D - 1D| = {chk.difference[-1]:.1e}", bool(chk.agrees),
                   "|2D - 1D| <= s-estimate + X-estimate", "fig17")


# ---- figure 19: the dominant pattern along M_t = 4.75 -------------------------------------------
FIG19_K = "0:4:0.05"


def fig19_compute(Mt=paper.FIG19_MT, Qt_values=paper.FIG19_QT, Ks=None,
                  nx=2 * patterns.DEFAULT_NX, ny=patterns.DEFAULT_NY, session=None) -> dict:
    """A dispersion scan per Q_t (memoised by the Session), then the S-C chief's eigenvector
    (the paper's stationary mode, drawn even where the layer mode is slightly larger), on
    its own two wavelengths and on one X range for all (two wavelengths of the longest)."""
    session = session or Session()
    Ks = k_grid(FIG19_K) if Ks is None else np.asarray(Ks, dtype=float)
    t0 = time.perf_counter()
    panels = []
    for Qt in Qt_values:
        d = session.dispersion(Mt, Qt, Ks)
        dom = d.dominant
        if dom is None:
            raise SolverError(f"no chief eigenvalue on the scan at Q_t = {Qt:g}: "
                              + "; ".join(d.notes))
        shown = d.chief("S") or dom
        e = patterns.leading_with_vector(session, Mt, Qt, shown.K)
        pat = patterns.vertical_pattern(e.mode, shown.K, "v", nx=nx // 2, ny=ny,
                                        error_estimate=e.error_estimate)
        panels.append({"Qt": Qt, "K": shown.K, "set": shown.set, "eigenvalue": e, "mode": e.mode,
                       "pattern": pat, "kind": pat.kind, "asymmetry": pat.asymmetry(),
                       "cores": patterns.profile_cores(pat.Y, pat.profile), "notes": d.notes,
                       "dominant": dom, "chief_L": d.chief("L")})
    finite = [2 * np.pi / p["K"] for p in panels if p["K"] > 0]
    width = 2 * max(finite) if finite else patterns.LAYER_MODE_WIDTH
    for p in panels:
        p["wide"] = patterns.vertical_pattern(p["mode"], p["K"], "v", nx=nx, ny=ny,
                                              error_estimate=p["eigenvalue"].error_estimate,
                                              width=width)
        prof = p["pattern"].profile
        p["surface_ratio"] = float(prof[-1].real / np.max(np.abs(prof)))
        p["main_core"] = (max(p["cores"], key=lambda c: abs(c[1]))[0] if p["cores"]
                          else None)
    return {"Mt": Mt, "panels": panels, "Ks": Ks, "cells": Resolution().cells,
            "width": width, "runtime_s": time.perf_counter() - t0}


def fig19_verdicts(data) -> list[Verdict]:
    P = data["panels"]
    first, last = P[0], P[-1]
    standing = all(p["set"] == "S" and p["kind"] == "standing" for p in P)
    not_dom = [p for p in P if p["dominant"].K != p["K"]]
    dom_text = ("at every Q_t" if not not_dom else "except at " + ", ".join(
        f"Q_t = {p['Qt']:g} (the L-C eigenvalue exceeds it by "
        f"{p['dominant'].re - p['eigenvalue'].re:.1e}, error estimates "
        f"{p['dominant'].error_estimate:.0e} and {p['eigenvalue'].error_estimate:.0e})"
        for p in not_dom))
    out = [Verdict("(a)-(f) show stationary (set S) standing modes", "set S, standing",
                   "sets " + ", ".join(p["set"] for p in P), standing, "set and kind"),
           Verdict("the S-C chief is the dominant eigenvalue between Q_tc1 and Q_tc2 "
                   f"({paper.QTC1_MT475:g}-{paper.QTC2_MT475:g})", "yes", dom_text,
                   not not_dom, "the dispersion scan's dominant chief")]
    one_middle = len(first["cores"]) == 1 and 0.2 < first["cores"][0][0] < 0.8
    out.append(Verdict("(a) one core in the middle at low Q_t", "one core",
                       patterns.cores_text(first["cores"]), one_middle,
                       "one core at 0.2 < Y < 0.8"))
    sg = [np.sign(v) for _, v in last["cores"]]
    three = (len(last["cores"]) == 3 and sg[0] == sg[1] and sg[2] != sg[0]
             and last["cores"][2][0] > SURFACE_ZONE)
    out.append(Verdict("(f) three cores at high Q_t: two of one sign in the lower part, one "
                       "of the other sign at the surface", "three cores",
                       patterns.cores_text(last["cores"]), three,
                       f"three cores, signs + + - (or - - +), the last at Y > {SURFACE_ZONE:g}"))
    if first["K"] > 0 and last["K"] > 0:
        out.append(Verdict("the wavelength grows with Q_t, as in figure 14", "grows",
                           f"K_x from {first['K']:.3f} to {last['K']:.3f} (wavelength "
                           f"{2 * np.pi / first['K']:.2f} to {2 * np.pi / last['K']:.2f})",
                           last["K"] < first["K"], "K_x of (f) below that of (a)"))
    return _on("fig19", out)


# ---- figures 25-26: vertical velocity and temperature at B --------------------------------------
def fig25_compute(Mt=paper.POINT_B[0], Qt=paper.POINT_B[1], K=paper.K_B, nx=patterns.DEFAULT_NX,
                  ny=patterns.DEFAULT_NY, cells=None, degree=None, session=None) -> dict:
    session = session or Session()
    t0 = time.perf_counter()
    e = patterns.leading_with_vector(session, Mt, Qt, K, cells=cells, degree=degree)
    fields = {f: patterns.vertical_pattern(e.mode, K, f, nx=nx, ny=ny,
                                           error_estimate=e.error_estimate) for f in ("V", "T")}
    Y = np.linspace(0.0, 1.0, 401)
    return {"Mt": Mt, "Qt": Qt, "K": K, "eigenvalue": e, "fields": fields, "Y": Y,
            "profiles": e.mode.fields(Y), "cells": cells or Resolution().cells, "mode": e.mode,
            "nx": nx, "ny": ny, "runtime_s": time.perf_counter() - t0}


def fig25_verdicts(data) -> list[Verdict]:
    """Section 6 on figures 25-26, checked on the eigenvector: the mode is Re{phi(Y)} cos(K X)
    for real phi, so the sign relations of v', V', T' in a column are those of v_e, V_e, T_e
    (weighted by |v_e|)."""
    p, Y = data["profiles"], data["Y"]
    V, T, U, v = p["V"], p["T"], p["U"], p["nu"]
    mod = {k: np.abs(x) for k, x in p.items()}
    kV = int(np.argmax(mod["V"]))
    dT = np.diff(T.real)
    mono = bool(np.all(dT >= 0) or np.all(dT <= 0))
    re_u = float(np.max(np.abs(U.real)) / np.max(mod["U"]))
    w = np.abs(v)
    down = float(np.sum(w * (np.sign(v.real) != np.sign(V.real))) / np.sum(w))
    hot = float(np.sum(w * (np.sign(v.real) == np.sign(T.real))) / np.sum(w))
    out = [
        Verdict("V_e rises from zero at the plate to a peak at the top surface", "yes",
                f"|V_e(0)| = {mod['V'][0]:.1e}, largest at Y = {Y[kV]:.3f}",
                bool(mod["V"][0] <= ZERO * mod["V"].max() and kV == len(Y) - 1),
                f"|V_e(0)| below {ZERO:g} of its maximum, the maximum at Y = 1"),
        Verdict("T_e changes monotonically in Y", "monotonic",
                f"{'monotonic' if mono else 'not monotonic'}, from {T.real[0]:.4f} at the "
                f"plate to {T.real[-1]:.4f} at the surface", mono, "Re T_e on 401 heights"),
        Verdict("U_e is purely imaginary for the standing wave (U' in quadrature with v', V', "
                "T')", "yes", f"max |Re U_e| / max |U_e| = {re_u:.1e}", re_u <= ZERO,
                f"below {ZERO:g}"),
        Verdict("where the solid fraction becomes denser, particles move downwards", "yes",
                f"V_e has the opposite sign of v_e over {100 * down:.0f} % of the bed",
                down > 0.5, "over more than half the bed, weighted by |v_e|"),
        Verdict("where the solid fraction becomes denser, the temperature increases", "yes",
                f"T_e has the sign of v_e over {100 * hot:.0f} % of the bed", hot > 0.5,
                "over more than half the bed, weighted by |v_e|"),
    ]
    standing = data["eigenvalue"].im == 0.0
    for pat in data["fields"].values():
        a = pat.asymmetry()
        out.append(Verdict(f"{pat.label} on the 2D mesh: symmetric about x / 2 lambda_x = 0.5 "
                           f"({'standing' if standing else 'travelling'} wave)", None,
                           f"asymmetry {a:.1e}", (a <= ZERO) == standing,
                           f"asymmetry below {ZERO:g} exactly when the wave stands"))
    return _on("fig25-26", out)
