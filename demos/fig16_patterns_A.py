# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 16: density patterns in the (X, Y) plane at point A
#
# The solids-fraction perturbation $v' = \mathrm{Re}\{v_e(Y)\, e^{i K_x X}\}$ of the leading
# mode at point A, $(M_t, Q_t) = (3.0, 19.83)$, for $K_x$ = 0.1, 0.4, 0.55, 0.8, 2.0 and 4.0
# (paper figure 16, section 5), over two wavelengths $x / 2\lambda_x \in [0, 1]$ and the
# height of the bed. Darker is denser, as in the paper. Each panel is a dolfinx Function on
# a 2D (X, Y) mesh interpolated from the 1D eigenvector (fem_granular.patterns.fields), rendered
# off-screen by pyvista.
#
# The paper: (a) is a standing wave of regime I with its strongest density fluctuations at
# the surface; (b)-(d) are travelling waves (regime II), not symmetric about
# $x / 2\lambda_x = 0.5$; (e) and (f) are standing waves of regime III whose dense and dilute
# parts are islands with the extreme concentration in their centre, the centres moving
# towards the free surface as $K_x$ grows. The report checks each statement on the computed
# fields.
#
# Run: `.venv/bin/python demos/fig16_patterns_A.py [--out results/]` (about 5 s: six
# eigenproblems with eigenvectors, six renderings). Part of `fem-granular reproduce`.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular import patterns
from fem_granular.studies import run_scene
from fem_granular.studies import Session
from fem_granular.core import Resolution

POINT_A = (3.0, 19.83)
K_VALUES = (0.1, 0.4, 0.55, 0.8, 2.0, 4.0)
LETTERS = "abcdef"
# A standing wave's mirror image differs from it by round-off only.
SYMMETRIC_TOL = 1e-8
# "At the surface": in the top tenth of the bed.
SURFACE_ZONE = 0.9
# -


# ## Computation
#
# One leading eigenvalue with eigenvector per panel, through the Session (an eigenvector
# another scene already computed at the same point and K_x is reused).

def compute(Mt=POINT_A[0], Qt=POINT_A[1], Ks=K_VALUES, nx=patterns.DEFAULT_NX,
            ny=patterns.DEFAULT_NY, cells=None, degree=None, session=None):
    session = session or Session()
    t0 = time.perf_counter()
    panels = patterns.vertical_panels(session, Mt, Qt, Ks, "v", nx=nx, ny=ny, cells=cells,
                                      degree=degree)
    return {"Mt": Mt, "Qt": Qt, "panels": panels, "cells": cells or Resolution().cells,
            "runtime_s": time.perf_counter() - t0}


# ## Figure

def plot(data, path):
    titles = [patterns.panel_title(l, p) for l, p in zip(LETTERS, data["panels"])]
    patterns.render_vertical([p["pattern"] for p in data["panels"]], path, titles=titles,
                             heading=f"Figure 16: $v'$ at A, $(M_t, Q_t)$ = "
                                     f"({data['Mt']:g}, {data['Qt']:g})")


# ## Comparison with the paper's description

def _by_K(data):
    return {p["K"]: p for p in data["panels"]}


def _strongest(p) -> float:
    """Height of the strongest density fluctuation of the panel."""
    prof = np.abs(p["pattern"].profile)
    return float(p["pattern"].Y[int(np.argmax(prof))])


def _interior_cores(p):
    return [(y, v) for y, v in p["cores"] if 0.0 < y < 1.0]


def comparison(data) -> list[str]:
    out = []
    panels = dict(zip(LETTERS, data["panels"]))
    a = panels["a"]
    out.append(f"- (a) K_x = {a['K']:g}: paper: standing wave (regime I), strongest density "
               f"fluctuations at the surface. Ours: {a['kind']} (asymmetry {a['asymmetry']:.1e}), "
               f"largest |v_e| at Y = {_strongest(a):.2f} "
               f"({'in the top tenth of the bed' if _strongest(a) >= SURFACE_ZONE else 'NOT near the surface'}"
               f"; cores {patterns.cores_text(a['cores'])}).")
    for l in "bcd":
        p = panels[l]
        verdict = ("as in the paper" if p["kind"] == "travelling"
                   and p["asymmetry"] > 1e-3 else "NOT as in the paper")
        out.append(f"- ({l}) K_x = {p['K']:g}: paper: travelling, not symmetric about "
                   f"x/2lambda_x = 0.5. Ours: {p['kind']}, |Omega_i|/K_x = "
                   f"{abs(p['eigenvalue'].im) / p['K']:.4f}, asymmetry {p['asymmetry']:.2f} "
                   f"({verdict}).")
    e, f = panels["e"], panels["f"]
    ce, cf = _interior_cores(e), _interior_cores(f)
    standing = all(p["kind"] == "standing" and p["asymmetry"] < SYMMETRIC_TOL for p in (e, f))
    ye = max(ce, key=lambda c: abs(c[1]))[0] if ce else None
    yf = max(cf, key=lambda c: abs(c[1]))[0] if cf else None
    moved = ye is not None and yf is not None and yf > ye
    out.append(f"- (e), (f) K_x = {e['K']:g}, {f['K']:g}: paper: standing (regime III), islands "
               f"with the extreme concentration in their centre, centres closer to the surface at "
               f"larger K_x. Ours: {'both standing and symmetric' if standing else 'NOT both standing'}"
               f"; interior cores (e) {patterns.cores_text(ce)}, (f) {patterns.cores_text(cf)}"
               + (f"; the strongest interior core moves from Y = {ye:.2f} to {yf:.2f} "
                  f"({'towards' if moved else 'NOT towards'} the surface)."
                  if ye is not None and yf is not None else "."))
    return out


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    res = dict(nx=80, ny=60) if quick else {}
    data = compute(session=session, **res)
    t0 = time.perf_counter()
    plot(data, out / "fig16_patterns_A.png")
    t_render = time.perf_counter() - t0
    files.write_csv(out / "fig16_profiles.csv", ["K", "Y", "re_v_e", "im_v_e"],
                 patterns.profiles_rows(data["panels"]))
    worst = max(p["eigenvalue"].error_estimate for p in data["panels"])
    return "\n".join([
        "## Figure 16: density patterns at point A",
        "",
        "![fig16](fig16_patterns_A.png)",
        "",
        f"v' = Re{{v_e(Y) exp(i K_x X)}} of the leading mode at (M_t, Q_t) = ({data['Mt']:g}, "
        f"{data['Qt']:g}), over two wavelengths, darker = denser, each panel scaled by its "
        f"largest |v'| (the amplitude of a linear mode is arbitrary). P3/P2 on "
        f"{data['cells']} cells; error estimates from the drift against {data['cells'] // 2} "
        f"cells (largest {worst:.1e}). Eigenproblems {data['runtime_s']:.2f} s (shared with "
        f"other scenes through the session), rendering {t_render:.2f} s. Profiles "
        "v_e(Y): `fig16_profiles.csv`. Asymmetry = max|v'(x) - v'(2 lambda_x - x)| / max|v'|.",
        "",
        *patterns.panel_table(data["panels"]),
        "",
        "Against the paper's description (section 5):",
        "",
        *comparison(data),
    ])


if __name__ == "__main__":
    run_scene(scene)
