# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figures 20 and 21: three-dimensional perturbations at point A
#
# With the perturbation of eq (20), proportional to $e^{i K_x X + i K_z Z}$ and carrying the
# third velocity component $W_e$, the leading growth rate $\Omega_r$ at point A,
# $(M_t, Q_t) = (3.0, 19.83)$, is plotted against $K_x$ for several $K_z$ (paper figure 20)
# and as contours in the $(K_x, K_z)$ plane (figure 21). The paper: $K_z$ changes the shape of
# the $\Omega_r$-$K_x$ curves, but the contours are circles about the origin: $\Omega$ depends
# on $|K|$ only, as it must for a layer that is unbounded and isotropic in $(X, Z)$. The
# report measures that isotropy directly, eigenvalues along rays at several angles against
# the in-plane eigenvalue at the same $|K|$, and the dotted lines of figure 20 are the
# $K_z = 0$ eigenvalue computed at $|K| = \sqrt{K_x^2 + K_z^2}$ for every point of the
# curves, so the largest difference between a curve and its dotted line is measured. The
# paper's conclusion that $K_z$ "does not change the nature of the stability diagram" is
# checked at A: the largest $\Omega_r$ over every computed $K_z > 0$ against the largest
# over $K_z = 0$, and the sign of each.
#
# Run: `.venv/bin/python demos/fig20_21_three_d.py [--out results/]` (about 35 s: some 1600
# eigenproblems with five fields on two meshes). Part of `fem-granular reproduce`; the
# $K_z = 0$ curve is the dispersion scan of figure 9 at A, reused from the session.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.chiefs import k_grid
from fem_granular.core import SolverError
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session
from fem_granular.core import Resolution

POINT_A = (3.0, 19.83)
KX_GRID = "0:4:0.05"
KZ_VALUES = (0.0, 0.25, 0.5, 0.75, 1.0)
PLANE_GRID = "0:3:0.1"
RAY_K = (0.3, 0.9, 2.0)
RAY_ANGLES = (15.0, 30.0, 45.0, 60.0, 75.0, 90.0)
# -


# ## Computation
#
# Every point uses the five-field problem, K_z = 0 included: there the W equation
# decouples from the others and adds pure transverse shear modes (W only, no density
# perturbation) that the in-plane problem of figure 9 does not have. Where such a mode lies
# above the in-plane leading eigenvalue, the leading eigenvalue of three-dimensional
# perturbations at (K, 0) is that shear mode, so isotropy must be (and is) checked against
# the five-field problem at (|K|, 0). The in-plane curve (figure 9's scan at A, reused from
# the session) is drawn for reference. Wavenumbers are rounded to 10 decimals, so that a
# point shared by figure 20's curves and figure 21's grid is one memo entry of the session.

def _k(x) -> float:
    return float(np.round(x, 10))


class ThreeD:
    """Leading eigenvalues (Spectrum.leading's policy, or None where nothing converges) of
    the five-field problem at one point, K_z = 0 included, through the session's memo."""

    def __init__(self, session, Mt, Qt):
        self.session, self.Mt, self.Qt = session, Mt, Qt

    def __call__(self, Kx, Kz):
        try:
            return self.session.leading(self.Mt, self.Qt, _k(Kx), _k(Kz), three_d=True)
        except SolverError:
            return None


def compute(Mt=POINT_A[0], Qt=POINT_A[1], Kx=None, Kz_values=KZ_VALUES, plane=None,
            ray_K=RAY_K, ray_angles=RAY_ANGLES, session=None):
    session = session or Session()
    Kx = k_grid(KX_GRID) if Kx is None else np.asarray(Kx, dtype=float)
    plane = k_grid(PLANE_GRID) if plane is None else np.asarray(plane, dtype=float)
    t0 = time.perf_counter()
    at = ThreeD(session, Mt, Qt)
    in_plane = session.dispersion(Mt, Qt, Kx).leading
    curves = {kz: [at(kx, kz) for kx in Kx] for kz in Kz_values}
    # The K_z = 0 eigenvalue at the same |K| as every point of the K_z > 0 curves.
    at_radius = {kz: [at(np.hypot(kx, kz), 0.0) for kx in Kx] for kz in Kz_values if kz > 0}
    t1 = time.perf_counter()
    grid = [[at(kx, kz) for kx in plane] for kz in plane]
    t2 = time.perf_counter()
    rays = []
    for K in ray_K:
        ref = at(K, 0.0)
        try:   # the in-plane problem's leading eigenvalue (the same policy)
            flat = session.leading(Mt, Qt, _k(K), three_d=False)
        except SolverError:
            flat = None
        for th in ray_angles:
            t = np.radians(th)
            rays.append({"K": K, "angle": th, "ref": ref, "in_plane": flat,
                         "eig": at(K * np.cos(t), K * np.sin(t))})
    t3 = time.perf_counter()
    return {"Mt": Mt, "Qt": Qt, "Kx": Kx, "curves": curves, "at_radius": at_radius,
            "in_plane": in_plane,
            "plane": plane, "grid": grid, "rays": rays, "cells": Resolution().cells,
            "times": {"curves": t1 - t0, "plane": t2 - t1, "rays": t3 - t2}}


def shear_leads(data, tol=1e-8):
    """K_x of the K_z = 0 row where the five-field leading eigenvalue lies above the
    in-plane one (a transverse shear mode leads)."""
    if 0.0 not in data["curves"]:
        return []
    return [float(k) for k, e3, e2 in zip(data["Kx"], data["curves"][0.0], data["in_plane"])
            if e3 is not None and e3.re > e2.re + tol]


def isotropy(data) -> dict:
    """Largest |Omega(K cos t, K sin t) - Omega(K, 0)| over the rays (imaginary parts
    compared in modulus: the travelling pair is +- Omega_i), and the largest error estimate."""
    diffs, ests, missing = [], [], 0
    for r in data["rays"]:
        e, ref = r["eig"], r["ref"]
        if e is None or ref is None:
            missing += 1
            continue
        diffs.append(abs(complex(e.re, abs(e.im)) - complex(ref.re, abs(ref.im))))
        ests.append(max(e.error_estimate, ref.error_estimate))
    return {"max_diff": max(diffs) if diffs else None, "max_estimate": max(ests) if ests else None,
            "n": len(diffs), "missing": missing}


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
            d = abs(e.re - ref.re)
            est = max(est, e.error_estimate, ref.error_estimate)
            if where is None or d > worst:
                worst, where = d, (float(kx), float(kz))
    return {"max_diff": worst, "at": where, "max_estimate": est, "n": n}


def stability(data) -> dict:
    """The largest Omega_r over every computed point with K_z > 0 (figure 20's curves and
    figure 21's grid) and over K_z = 0, with where they are."""
    flat, deep = [], []
    for kz, vals in data["curves"].items():
        for kx, e in zip(data["Kx"], vals):
            if e is not None:
                (deep if kz > 0 else flat).append((e.re, float(kx), float(kz), e.error_estimate))
    for kz, row in zip(data["plane"], data["grid"]):
        for kx, e in zip(data["plane"], row):
            if e is not None:
                (deep if kz > 0 else flat).append((e.re, float(kx), float(kz), e.error_estimate))
    return {"flat": max(flat) if flat else None, "three_d": max(deep) if deep else None}


def _growing(re: float) -> str:
    return "growing" if re > 0 else "damped" if re < 0 else "neutral"


def _re(vals):
    return np.array([np.nan if e is None else e.re for e in vals])


# ## Figures

def plot(data, path20, path21):
    Kx = data["Kx"]
    fig, axes = figure(height=4.6)
    ax = axes[0, 0]
    ax.plot(Kx, _re(data["in_plane"]), color="0.6", lw=3.0, alpha=0.5,
            label="in-plane problem (fig. 9), $K_z$ = 0")
    for i, (kz, vals) in enumerate(data["curves"].items()):
        ax.plot(Kx, _re(vals), color=f"C{i}", label=f"$K_z$ = {kz:g}")
        if kz > 0:
            ax.plot(Kx, _re(data["at_radius"][kz]), ":", color="k", lw=0.9,
                    label=r"$K_z = 0$ at $|K| = (K_x^2 + K_z^2)^{1/2}$" if i == 1 else None)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("$K_x$")
    ax.set_ylabel(r"leading $\Omega_r$")
    ax.set_title(f"Figure 20: effect of $K_z$, $(M_t, Q_t)$ = ({data['Mt']:g}, {data['Qt']:g})")
    ax.legend()
    files.save_figure(fig, path20)
    close(fig)

    P = data["plane"]
    Z = np.array([_re(row) for row in data["grid"]])
    fig, axes = figure(width=5.6, height=5.0)
    ax = axes[0, 0]
    cf = ax.contourf(P, P, Z, levels=20, cmap="viridis")
    t = np.linspace(0.0, np.pi / 2, 100)
    # The |K| circles first, dotted near-white, so the contours (circles themselves) stay
    # visible on top; contours all solid (matplotlib would dash the negative ones).
    for r in (1.0, 2.0, 3.0):
        ax.plot(r * np.cos(t), r * np.sin(t), ls=(0, (1, 2)), color="0.92", lw=1.3, zorder=2)
    cs = ax.contour(P, P, Z, levels=10, colors="k", linewidths=0.6, linestyles="solid",
                    zorder=3)
    ax.clabel(cs, fmt="%.2f", fontsize=7)
    ax.set_aspect("equal")
    ax.set_xlim(P[0], P[-1])
    ax.set_ylim(P[0], P[-1])
    ax.set_xlabel("$K_x$")
    ax.set_ylabel("$K_z$")
    ax.grid(False)
    fig.colorbar(cf, ax=ax, label=r"leading $\Omega_r$", shrink=0.85)
    ax.set_title("Figure 21: $\\Omega_r$ in the $(K_x, K_z)$ plane at A\n(black: contours of "
                 "$\\Omega_r$; dotted white: circles $|K|$ = 1, 2, 3)", fontsize=10)
    files.save_figure(fig, path21)
    close(fig)


def _follow_text(dev) -> str:
    if dev["at"] is None:
        return "No K_z > 0 point has a converged K_z = 0 partner at its |K|."
    holds = dev["max_diff"] <= dev["max_estimate"]
    kx, kz = dev["at"]
    return (f"Against the dotted lines, the K_z = 0 eigenvalue computed at |K| = "
            f"sqrt(K_x^2 + K_z^2) for each of the {dev['n']} points of the K_z > 0 curves, the "
            f"largest |difference of Omega_r| is {dev['max_diff']:.1e} (at K_x = {kx:g}, K_z = "
            f"{kz:g}), against error estimates up to {dev['max_estimate']:.1e}: "
            + ("each curve is the K_z = 0 curve read off at a larger |K|, which is all that "
               "changes its shape." if holds else
               "the curves do NOT follow the K_z = 0 curve at |K| within the error estimates."))


def _stability_text(st) -> str:
    """The paper's 'K_z does not change the stability diagram', checked at this point: the
    stability is decided by the largest Omega_r over every wave vector, so K_z changes it
    only if some K_z > 0 grows faster than the best K_z = 0 mode."""
    flat, deep = st["flat"], st["three_d"]
    if flat is None or deep is None:
        return "Stability with K_z > 0: not enough converged points to compare."
    tol = max(flat[3], deep[3])
    overall = max(flat, deep)
    if deep[0] <= flat[0] + tol:
        verdict = (f"no K_z > 0 grows faster than the K_z = 0 maximum, so the dominant growth "
                   f"rate at A, {flat[0]:.5f} ({_growing(flat[0])}), and with it A's place in "
                   "the stability diagram are those of K_z = 0, as the paper "
                   "concludes (checked here at A only)")
    else:
        verdict = (f"a K_z > 0 mode grows faster than every K_z = 0 mode, so the dominant "
                   f"growth rate at A becomes {overall[0]:.5f} ({_growing(overall[0])}), "
                   "NOT as the paper concludes")
    return (f"Stability (paper: K_z 'does not change the nature of the stability diagram'): "
            f"the largest Omega_r over the computed K_z = 0 points is {flat[0]:.5f} at K_x = "
            f"{flat[1]:g} ({_growing(flat[0])}); over the computed K_z > 0 points (figure 20's "
            f"curves and figure 21's grid) it is {deep[0]:.5f} at (K_x, K_z) = ({deep[1]:g}, "
            f"{deep[2]:g}) ({_growing(deep[0])}), {abs(deep[0] - flat[0]):.1e} "
            f"{'below' if deep[0] <= flat[0] else 'above'} the K_z = 0 maximum (error estimates "
            f"up to {tol:.0e}): {verdict}.")


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    kw = dict(Kx=k_grid("0:4:0.2"), plane=k_grid("0:3:0.25")) if quick else {}
    data = compute(session=session, **kw)
    plot(data, out / "fig20_kz_curves.png", out / "fig21_kx_kz_contours.png")
    rows = [[kz, kx, e.re, e.im, e.error_estimate] for kz, vals in data["curves"].items()
            for kx, e in zip(data["Kx"], vals) if e is not None]
    files.write_csv(out / "fig20_kz_curves.csv", ["Kz", "Kx", "re", "im", "error_estimate"], rows)
    rows = [[kx, kz, e.re, e.im, e.error_estimate] for kz, row in zip(data["plane"], data["grid"])
            for kx, e in zip(data["plane"], row) if e is not None]
    files.write_csv(out / "fig21_plane.csv", ["Kx", "Kz", "re", "im", "error_estimate"], rows)
    iso = isotropy(data)
    n_plane = len(data["plane"]) ** 2
    unconverged = sum(e is None for row in data["grid"] for e in row) + sum(
        e is None for vals in data["curves"].values() for e in vals)
    all_vals = [e for row in data["grid"] for e in row if e is not None] + [
        e for vals in data["curves"].values() for e in vals if e is not None]
    worst = max(e.error_estimate for e in all_vals)
    # Isotropy on the grid itself: points with the same |K| (to 1e-9) must agree.
    by_radius = {}
    for kz, row in zip(data["plane"], data["grid"]):
        for kx, e in zip(data["plane"], row):
            if e is not None:
                by_radius.setdefault(round(float(np.hypot(kx, kz)), 9), []).append(e.re)
    spread = max((max(v) - min(v) for v in by_radius.values() if len(v) > 1), default=0.0)
    shared = sum(len(v) > 1 for v in by_radius.values())
    curves = data["curves"]
    maxima = []
    for kz, vals in curves.items():
        re = _re(vals)
        k = int(np.nanargmax(re))
        maxima.append(f"K_z = {kz:g}: max Omega_r = {re[k]:.5f} at K_x = {data['Kx'][k]:g}")
    t = data["times"]
    dev = deviation_from_flat(data)
    st = stability(data)
    shear = shear_leads(data)
    top = max((e.re for k, e in zip(data["Kx"], curves.get(0.0, [])) if float(k) in shear),
              default=None)
    if shear:
        state = _growing(top)
        shear_text = (
            f"On the K_z = 0 row the five-field leading eigenvalue lies above the in-plane one "
            f"at K_x = {', '.join(f'{k:g}' for k in shear)}: there a transverse shear mode (W "
            "only; at K_z = 0 the W equation decouples, so it carries no density, temperature "
            "or in-plane velocity) is the least damped. Its largest Omega_r there is "
            f"{top:.4f}: it is {state}, "
            + (f"below the row's maximum {st['flat'][0]:.5f}, so it does not decide the "
               "stability of A." if st["flat"] and top < st["flat"][0] else
               "and it is the row's maximum: it decides the stability of A."))
    else:
        shear_text = ("On the K_z = 0 row the five-field and the in-plane leading eigenvalues "
                      "coincide at every K_x.")
    iso_text = (f"largest |Omega(K cos theta, K sin theta) - Omega(K, 0)| (five fields both) = "
                f"{iso['max_diff']:.1e} over "
                f"{iso['n']} points (|K| = {', '.join(f'{k:g}' for k in RAY_K)}, theta = "
                f"{', '.join(f'{a:g}' for a in RAY_ANGLES)} deg), against error estimates up to "
                f"{iso['max_estimate']:.1e}" if iso["max_diff"] is not None else
                "no converged pair to compare")
    return "\n".join([
        "## Figures 20 and 21: three-dimensional perturbations at point A",
        "",
        "![fig20](fig20_kz_curves.png)",
        "",
        "![fig21](fig21_kx_kz_contours.png)",
        "",
        f"Leading eigenvalue of the five-field problem (U, V, W, v', T') at (M_t, Q_t) = "
        f"({data['Mt']:g}, {data['Qt']:g}), K_z = 0 included; the grey band is the in-plane "
        f"problem's (figure 9). P3/P2 on "
        f"{data['cells']} cells; error estimates against {data['cells'] // 2} cells (largest "
        f"{worst:.1e}); {unconverged} of the points had no converged eigenvalue (left blank). "
        f"Run time: curves {t['curves']:.1f} s ({len(data['Kx'])} K_x x {len(curves)} K_z), "
        f"plane {t['plane']:.1f} s ({n_plane} points, shared ones reused), rays {t['rays']:.1f} s. "
        "Data: `fig20_kz_curves.csv`, `fig21_plane.csv`.",
        "",
        "- Figure 20 (paper: K_z changes the shape of the Omega_r-K_x curves): "
        + "; ".join(maxima) + ". " + _follow_text(dev),
        f"- Isotropy (paper: contours symmetric about the origin, Omega depends on |K| only): "
        f"{iso_text}. On the plane grid, {shared} radii carry more than one point; the largest "
        f"spread of Omega_r among points of one radius is {spread:.1e}.",
        f"- {shear_text}",
        f"- {_stability_text(st)}",
    ])


if __name__ == "__main__":
    run_scene(scene)
