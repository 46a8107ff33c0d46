"""Figures 20 and 21: three-dimensional perturbations (eq 20, with W) at point A.

`compute(session)` gives the leading eigenvalue of the five-field problem on figure 20's
curves (Omega_r against K_x for several K_z), the K_z = 0 eigenvalue at the same |K| as every
point of them (the dotted lines), figure 21's (K_x, K_z) grid and rays at several angles.
Every point uses the five-field problem, K_z = 0 included: there the W equation decouples
and adds pure transverse shear modes (W only) that the in-plane problem of figure 9 does not
have, so isotropy is checked against the five-field problem at (|K|, 0). Wavenumbers are
rounded to 10 decimals, so that a point shared by the curves and the grid is one memo entry
of the session. `verdicts(data)`: the curves are the K_z = 0 curve read at a larger |K|;
Omega depends on |K| only; the shear mode does not decide A's stability; K_z does not change
A's place in the stability diagram (the largest Omega_r over K_z > 0 against K_z = 0).
"""

from __future__ import annotations

import time

import numpy as np

from fem_granular.chiefs import k_grid
from fem_granular.core import Resolution, SolverError, paper
from fem_granular.studies.verdicts import Verdict

KX_GRID, KX_QUICK = "0:4:0.05", "0:4:0.2"
KZ_VALUES = (0.0, 0.25, 0.5, 0.75, 1.0)
PLANE_GRID, PLANE_QUICK = "0:3:0.1", "0:3:0.25"
RAY_K = (0.3, 0.9, 2.0)
RAY_ANGLES = (15.0, 30.0, 45.0, 60.0, 75.0, 90.0)


def _k(x) -> float:
    return float(np.round(x, 10))


def _leading(session, Mt, Qt, Kx, Kz, three_d=True):
    """Spectrum.leading's eigenvalue through the session's memo; None where nothing
    converges."""
    try:
        return session.leading(Mt, Qt, _k(Kx), _k(Kz), three_d=three_d)
    except SolverError:
        return None


def compute(session, Mt=paper.POINT_A[0], Qt=paper.POINT_A[1], Kx=None, Kz_values=KZ_VALUES,
            plane=None, ray_K=RAY_K, ray_angles=RAY_ANGLES, quick=False) -> dict:
    """The curves, their K_z = 0 partners at |K|, the plane grid and the rays (see the
    module docstring); quick: coarser K_x and plane grids."""
    Kx = k_grid(KX_QUICK if quick else KX_GRID) if Kx is None else np.asarray(Kx, dtype=float)
    plane = (k_grid(PLANE_QUICK if quick else PLANE_GRID) if plane is None
             else np.asarray(plane, dtype=float))
    t0 = time.perf_counter()

    def at(kx, kz):
        return _leading(session, Mt, Qt, kx, kz)

    in_plane = session.dispersion(Mt, Qt, Kx).leading
    curves = {kz: [at(kx, kz) for kx in Kx] for kz in Kz_values}
    at_radius = {kz: [at(np.hypot(kx, kz), 0.0) for kx in Kx] for kz in Kz_values if kz > 0}
    t1 = time.perf_counter()
    grid = [[at(kx, kz) for kx in plane] for kz in plane]
    t2 = time.perf_counter()
    rays = []
    for K in ray_K:
        ref, flat = at(K, 0.0), _leading(session, Mt, Qt, K, 0.0, three_d=False)
        rays += [{"K": K, "angle": th, "ref": ref, "in_plane": flat,
                  "eig": at(K * np.cos(np.radians(th)), K * np.sin(np.radians(th)))}
                 for th in ray_angles]
    t3 = time.perf_counter()
    return {"Mt": Mt, "Qt": Qt, "Kx": Kx, "curves": curves, "at_radius": at_radius,
            "in_plane": in_plane, "plane": plane, "grid": grid, "rays": rays,
            "ray_K": tuple(ray_K), "ray_angles": tuple(ray_angles), "cells": Resolution().cells,
            "times": {"curves": t1 - t0, "plane": t2 - t1, "rays": t3 - t2}}


def _points(data):
    """(Kx, Kz, eigenvalue) of every computed point of the curves and the plane grid."""
    for kz, vals in data["curves"].items():
        yield from ((float(kx), float(kz), e) for kx, e in zip(data["Kx"], vals))
    for kz, row in zip(data["plane"], data["grid"]):
        yield from ((float(kx), float(kz), e) for kx, e in zip(data["plane"], row))


def summary_numbers(data) -> dict:
    """The largest error estimate, the points without a converged eigenvalue, the maximum
    of each curve, and the plane grid's own isotropy: the largest spread of Omega_r among
    its points of one radius (to 1e-9) and how many radii carry more than one point."""
    pts = list(_points(data))
    by_radius = {}
    for kx, kz, e in pts[sum(len(v) for v in data["curves"].values()):]:
        if e is not None:
            by_radius.setdefault(round(float(np.hypot(kx, kz)), 9), []).append(e.re)
    maxima = {}
    for kz, vals in data["curves"].items():
        re = np.array([np.nan if e is None else e.re for e in vals])
        k = int(np.nanargmax(re))
        maxima[kz] = (float(re[k]), float(data["Kx"][k]))
    return {"worst_estimate": max(e.error_estimate for *_, e in pts if e is not None),
            "unconverged": sum(e is None for *_, e in pts), "maxima": maxima,
            "radius_spread": max((max(v) - min(v) for v in by_radius.values() if len(v) > 1),
                                 default=0.0),
            "shared_radii": sum(len(v) > 1 for v in by_radius.values())}


def isotropy(data) -> dict:
    """Largest |Omega(K cos t, K sin t) - Omega(K, 0)| over the rays (imaginary parts
    compared in modulus: the travelling pair is +- Omega_i), and the largest estimate."""
    pairs = [(r["eig"], r["ref"]) for r in data["rays"] if r["eig"] and r["ref"]]
    diffs = [abs(complex(e.re, abs(e.im)) - complex(f.re, abs(f.im))) for e, f in pairs]
    ests = [max(e.error_estimate, f.error_estimate) for e, f in pairs]
    return {"max_diff": max(diffs, default=None), "max_estimate": max(ests, default=None),
            "n": len(diffs), "missing": len(data["rays"]) - len(diffs)}


def deviation_from_flat(data) -> dict:
    """Largest |Omega_r(K_x, K_z) - Omega_r(sqrt(K_x^2 + K_z^2), 0)| over figure 20's K_z > 0
    curves (both computed), where, and the largest error estimate of the pairs."""
    worst, where, est, n = 0.0, None, 0.0, 0
    for kz, vals in data["curves"].items():
        if kz == 0:
            continue
        for kx, e, ref in zip(data["Kx"], vals, data["at_radius"][kz]):
            if e is None or ref is None:
                continue
            n += 1
            est = max(est, e.error_estimate, ref.error_estimate)
            if where is None or abs(e.re - ref.re) > worst:
                worst, where = abs(e.re - ref.re), (float(kx), float(kz))
    return {"max_diff": worst, "at": where, "max_estimate": est, "n": n}


def stability(data) -> dict:
    """The largest (Omega_r, K_x, K_z, error estimate) over every computed point with
    K_z > 0 (figure 20's curves and figure 21's grid) and over K_z = 0."""
    flat = [(e.re, kx, kz, e.error_estimate) for kx, kz, e in _points(data) if e and kz == 0]
    deep = [(e.re, kx, kz, e.error_estimate) for kx, kz, e in _points(data) if e and kz > 0]
    return {"flat": max(flat, default=None), "three_d": max(deep, default=None)}


def shear_leads(data, tol=1e-8) -> list[float]:
    """K_x of the K_z = 0 row where the five-field leading eigenvalue lies above the
    in-plane one (a transverse shear mode leads)."""
    row = zip(data["Kx"], data["curves"].get(0.0, []), data["in_plane"])
    return [float(k) for k, e3, e2 in row if e3 is not None and e3.re > e2.re + tol]


def _growing(re: float) -> str:
    return "growing" if re > 0 else "damped" if re < 0 else "neutral"


def verdicts(data) -> list[Verdict]:
    out = []
    dev, iso, st = deviation_from_flat(data), isotropy(data), stability(data)
    grid = summary_numbers(data)
    if dev["at"] is not None:
        out.append(Verdict(
            "Omega_r against K_x for K_z > 0 (figure 20)", "K_z changes the shape",
            f"each curve is the K_z = 0 curve at |K| = sqrt(K_x^2 + K_z^2): largest |difference "
            f"of Omega_r| {dev['max_diff']:.1e} (at K_x = {dev['at'][0]:g}, K_z = "
            f"{dev['at'][1]:g}) over {dev['n']} points", dev["max_diff"] <= dev["max_estimate"],
            f"within the error estimates (up to {dev['max_estimate']:.1e})", "20"))
    if iso["max_diff"] is not None:
        out.append(Verdict(
            "contours in the (K_x, K_z) plane (figure 21)", "symmetric about the origin",
            f"largest |Omega(K cos theta, K sin theta) - Omega(K, 0)| (five fields both) "
            f"{iso['max_diff']:.1e} over {iso['n']} points (|K| = "
            f"{', '.join(f'{k:g}' for k in data['ray_K'])}, theta = "
            f"{', '.join(f'{a:g}' for a in data['ray_angles'])} deg); on the plane grid "
            f"{grid['shared_radii']} radii carry more than one point, largest spread of "
            f"Omega_r among one radius' points {grid['radius_spread']:.1e}",
            iso["max_diff"] <= iso["max_estimate"],
            f"within the error estimates (up to {iso['max_estimate']:.1e})", "21"))
    shear = shear_leads(data)
    if st["flat"] is not None:
        top = max((e.re for k, e in zip(data["Kx"], data["curves"].get(0.0, []))
                   if float(k) in shear), default=None)
        ours = ("nowhere: the five-field and the in-plane leading eigenvalues coincide at every "
                "K_x" if top is None else f"leads at K_x = {', '.join(f'{k:g}' for k in shear)}"
                f"; its largest Omega_r there {top:.4f} ({_growing(top)}), the row's maximum "
                f"{st['flat'][0]:.5f}")
        out.append(Verdict(
            "the transverse shear mode (W only: at K_z = 0 the W equation decouples) on the "
            "five-field K_z = 0 row", None, ours, top is None or top < st["flat"][0],
            "where it leads, below the row's maximum: it does not decide A's stability", "20"))
    if st["flat"] is not None and st["three_d"] is not None:
        flat, deep = st["flat"], st["three_d"]
        tol = max(flat[3], deep[3])
        out.append(Verdict(
            "the stability at A with K_z > 0", "K_z does not change the nature of the "
            "stability diagram",
            f"largest Omega_r over K_z = 0 {flat[0]:.5f} at K_x = {flat[1]:g} "
            f"({_growing(flat[0])}); over K_z > 0 {deep[0]:.5f} at (K_x, K_z) = "
            f"({deep[1]:g}, {deep[2]:g}) ({_growing(deep[0])}), {abs(deep[0] - flat[0]):.1e} "
            + ("below" if deep[0] <= flat[0] else "above"), bool(deep[0] <= flat[0] + tol),
            f"no K_z > 0 grows faster than the K_z = 0 maximum (error estimates up to "
            f"{tol:.0e}; checked at A only)", "20, 21"))
    return out
