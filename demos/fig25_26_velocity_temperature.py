# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figures 25 and 26: vertical velocity and temperature of the standing wave at point B
#
# $V' = \mathrm{Re}\{V_e(Y) e^{i K_x X}\}$ (paper figure 25) and
# $T' = \mathrm{Re}\{T_e(Y) e^{i K_x X}\}$ (figure 26) of the dominant standing mode at point B,
# $(M_t, Q_t) = (4.75, 51.31)$, $K_x = 2.2$, over two wavelengths, on the 2D (X, Y) mesh;
# red is positive (up, hotter), blue negative. Both are also written as XDMF for ParaView,
# with $v'$ for comparison.
#
# The paper (section 6): $V_e$ rises from zero at the plate to its peak at the free surface,
# so particles move up in some columns and down in others and the surface will not stay
# flat; $T_e$ is periodic in X and changes monotonically in Y; $U_e$ is purely imaginary for
# the standing wave, so it gives no visible horizontal velocity in phase with $v'$. And: "in
# some regions the solid fraction becomes denser, particles move downwards and the particle
# temperature increases". The report checks each statement on the eigenvector.
#
# Run: `.venv/bin/python demos/fig25_26_velocity_temperature.py [--out results/]` (about 4 s;
# in `fem-granular reproduce` the eigenvector is the one of figures 17(e) and 22-24).

# +
import time
from pathlib import Path

import numpy as np

from fem_granular import patterns
from fem_granular.studies import run_scene
from fem_granular.studies import Session
from fem_granular.core import Resolution

POINT_B = (4.75, 51.31)
K_B = 2.2
# Below this fraction of a field's largest modulus a value counts as zero (round-off).
ZERO = 1e-8
# -


# ## Computation

def compute(Mt=POINT_B[0], Qt=POINT_B[1], K=K_B, nx=patterns.DEFAULT_NX, ny=patterns.DEFAULT_NY,
            cells=None, degree=None, session=None):
    session = session or Session()
    t0 = time.perf_counter()
    e = patterns.leading_with_vector(session, Mt, Qt, K, cells=cells, degree=degree)
    fields = {f: patterns.vertical_pattern(e.mode, K, f, nx=nx, ny=ny,
                                           error_estimate=e.error_estimate)
              for f in ("V", "T")}
    Y = np.linspace(0.0, 1.0, 401)
    profiles = e.mode.fields(Y)
    return {"Mt": Mt, "Qt": Qt, "K": K, "eigenvalue": e, "fields": fields, "Y": Y,
            "profiles": profiles, "cells": cells or Resolution().cells, "mode": e.mode,
            "nx": nx, "ny": ny, "runtime_s": time.perf_counter() - t0}


# ## Figures and ParaView files

def plot(data, out: Path):
    e = data["eigenvalue"]
    for f, name, fig in (("V", "fig25_velocity.png", 25), ("T", "fig26_temperature.png", 26)):
        pat = data["fields"][f]
        title = (f"Figure {fig}: ${pat.label}$ at B, $K_x$ = {data['K']:g}\n"
                 f"$\\Omega$ = {e.re:.5f} {e.im:+.5f}i ({pat.kind})")
        patterns.render_vertical([pat], out / name, titles=[title], ncols=1)


def write_xdmf(data, out: Path) -> list[str]:
    names = []
    dens = patterns.vertical_pattern(data["mode"], data["K"], "v", nx=data["nx"], ny=data["ny"])
    # Names that differ in more than case (v' and V'), for case-insensitive file systems.
    for f, pat in (("density", dens), ("velocity", data["fields"]["V"]),
                   ("temperature", data["fields"]["T"])):
        name = f"fig25_26_{f}.xdmf"
        pat.write_xdmf(out / name)
        names.append(name)
    return names


# ## The paper's statements

def checks(data) -> list[str]:
    p = data["profiles"]
    Y = data["Y"]
    V, T, U, v = p["V"], p["T"], p["U"], p["nu"]
    mod = {k: np.abs(x) for k, x in p.items()}
    kV = int(np.argmax(mod["V"]))
    dT = np.diff(T.real)
    mono = bool(np.all(dT >= 0) or np.all(dT <= 0))
    re_u = float(np.max(np.abs(U.real)) / np.max(mod["U"]))
    # Where v' > 0 (dense), the sign of V' and T' in the same column: the mode is
    # Re{phi(Y)} cos(K X) for real phi, so the sign relation is that of v_e, V_e, T_e.
    weight = np.abs(v)
    down = float(np.sum(weight * (np.sign(v.real) != np.sign(V.real))) / np.sum(weight))
    hot = float(np.sum(weight * (np.sign(v.real) == np.sign(T.real))) / np.sum(weight))
    out = [
        f"- V_e is zero at the plate ({mod['V'][0]:.1e}) and largest at Y = {Y[kV]:.3f} "
        f"(paper: from zero at the plate to a peak at the top surface: "
        f"{'yes' if mod['V'][0] <= ZERO * mod['V'].max() and kV == len(Y) - 1 else 'NO'}).",
        f"- T_e changes {'monotonically' if mono else 'NON-monotonically'} in Y, from "
        f"{T.real[0]:.4f} at the plate to {T.real[-1]:.4f} at the surface (paper: monotonic).",
        f"- U_e: max |Re U_e| / max |U_e| = {re_u:.1e} (paper: purely imaginary for the standing "
        f"wave: {'yes' if re_u <= ZERO else 'NO'})"
        + ("; U' is then in quadrature with v', V', T'." if re_u <= ZERO else "."),
        f"- Dense columns move {'down' if down > 0.5 else 'up'}: V_e has the opposite sign of v_e "
        f"over {100 * down:.0f} % of the bed (weighted by |v_e|) (paper: particles move "
        f"downwards where the solid fraction becomes denser: {'yes' if down > 0.5 else 'NO'}).",
        f"- Dense columns are {'hotter' if hot > 0.5 else 'cooler'}: T_e has the sign of v_e over "
        f"{100 * hot:.0f} % of the bed (weighted by |v_e|) (paper: the temperature increases "
        f"where the solid fraction becomes denser: {'yes' if hot > 0.5 else 'NO'}"
        + ("" if hot > 0.5 else "; ours cools where it is denser") + ").",
    ]
    standing = data["eigenvalue"].im == 0.0
    for f, pat in data["fields"].items():
        a = pat.asymmetry()
        out.append(f"- {pat.label} on the 2D mesh: asymmetry about x / 2 lambda_x = 0.5 is "
                   f"{a:.1e} ({'standing' if standing else 'travelling'} wave; "
                   f"{'symmetric' if a <= ZERO else 'NOT symmetric'}).")
    return out


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    res = dict(nx=80, ny=60) if quick else {}
    data = compute(session=session, **res)
    t0 = time.perf_counter()
    plot(data, out)
    files = write_xdmf(data, out)
    t_out = time.perf_counter() - t0
    e = data["eigenvalue"]
    return "\n".join([
        "## Figures 25 and 26: vertical velocity and temperature at point B",
        "",
        "![fig25](fig25_velocity.png) ![fig26](fig26_temperature.png)",
        "",
        f"Leading mode at (M_t, Q_t) = ({data['Mt']:g}, {data['Qt']:g}), K_x = {data['K']:g}: "
        f"Omega = {e.re:.6f} {e.im:+.6f}i (error estimate {e.error_estimate:.1e}, drift "
        f"against {data['cells'] // 2} cells). Each panel is scaled by its largest modulus "
        f"(red positive). ParaView files: {', '.join(f'`{n}`' for n in files)} (+ .h5), "
        f"a {data['nx']} x {data['ny']} quadrilateral mesh of [0, 2 lambda_x] x [0, 1]. "
        f"Eigenvector {data['runtime_s']:.2f} s (shared), rendering and files {t_out:.2f} s.",
        "",
        *checks(data),
    ])


if __name__ == "__main__":
    run_scene(scene)
