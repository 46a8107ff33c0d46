# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 17: density patterns in the (X, Y) plane at point B, and the Fourier reduction checked
#
# The solids-fraction perturbation $v' = \mathrm{Re}\{v_e(Y)\, e^{i K_x X}\}$ of the leading
# mode at point B, $(M_t, Q_t) = (4.75, 51.31)$, for $K_x$ = 0.1, 0.5, 0.7, 0.8, 2.2 and 4.0
# (paper figure 17, section 5); darker is denser. B lies on the neutral curve with its
# dominant (stationary) mode at $K_x \approx 2.2$, panel (e).
#
# The paper: (a) has two cores along Y, one in the lower half and one near the surface,
# both dense or both dilute; in the travelling waves (b), (c) the upper core moves away from
# its position towards the place above the neighbouring lower centre; in (d), where the
# standing waves of regime III begin, the move is complete: a dense core under a dilute
# void; (e) has one core left ("islands"); at higher $K_x$ (f) the central cluster breaks
# into two cores again. The report measures the cores of every panel and the phase of the
# upper core relative to the lower one (0 degrees: stacked, 180 degrees: above the
# neighbouring centre).
#
# The scene also validates the Fourier reduction behind every pattern: the eigenproblem
# solved directly on a 2D (X, s) mesh periodic over one wavelength at B, $K_x$ = 2.2
# (dolfinx_mpc, in a real-PETSc subprocess; fem_granular.studies.periodic_check), against the 1D
# eigenvalue.
#
# Run: `.venv/bin/python demos/fig17_patterns_B.py [--out results/]` (about 10 s, of which the
# periodic 2D check takes about 4 s). Part of `fem-granular reproduce`.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular import patterns
from fem_granular.studies import periodic_check
from fem_granular.core import SolverError
from fem_granular.studies import run_scene
from fem_granular.studies import Session
from fem_granular.core import Resolution

POINT_B = (4.75, 51.31)
K_VALUES = (0.1, 0.5, 0.7, 0.8, 2.2, 4.0)
K_CHECK = 2.2
LETTERS = "abcdef"
SYMMETRIC_TOL = 1e-8
# -


# ## Computation

def compute(Mt=POINT_B[0], Qt=POINT_B[1], Ks=K_VALUES, nx=patterns.DEFAULT_NX,
            ny=patterns.DEFAULT_NY, cells=None, degree=None, session=None):
    session = session or Session()
    t0 = time.perf_counter()
    panels = patterns.vertical_panels(session, Mt, Qt, Ks, "v", nx=nx, ny=ny, cells=cells,
                                      degree=degree)
    for p in panels:
        p["upper_phase"] = upper_core_phase(p["pattern"])
    return {"Mt": Mt, "Qt": Qt, "panels": panels, "cells": cells or Resolution().cells,
            "runtime_s": time.perf_counter() - t0}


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


# ## Figure

def plot(data, path):
    titles = [patterns.panel_title(l, p) for l, p in zip(LETTERS, data["panels"])]
    patterns.render_vertical([p["pattern"] for p in data["panels"]], path, titles=titles,
                             heading=f"Figure 17: $v'$ at B, $(M_t, Q_t)$ = "
                                     f"({data['Mt']:g}, {data['Qt']:g})")


# ## Comparison with the paper's description

def _phase_text(p):
    ph = p["upper_phase"]
    return "n/a" if ph is None else f"{ph:.0f} deg"


def comparison(data) -> list[str]:
    P = dict(zip(LETTERS, data["panels"]))
    out = []
    a = P["a"]
    same = len(a["cores"]) == 2 and a["cores"][0][1] * a["cores"][1][1] > 0
    out.append(f"- (a) K_x = {a['K']:g}: paper: two cores, lower half and near the surface, "
               f"both dense or both dilute. Ours: cores {patterns.cores_text(a['cores'])} "
               f"({'as in the paper' if same else 'NOT as in the paper'}); upper-core phase "
               f"{_phase_text(a)}.")
    for l in "bc":
        p = P[l]
        out.append(f"- ({l}) K_x = {p['K']:g}: paper: travelling, the upper core moving towards "
                   f"the place above the neighbouring lower centre. Ours: {p['kind']} "
                   f"(|Omega_i|/K_x = {abs(p['eigenvalue'].im) / p['K']:.4f}, asymmetry "
                   f"{p['asymmetry']:.2f}), upper-core phase {_phase_text(p)}.")
    d = P["d"]
    opposite = (d["kind"] == "standing" and len(d["cores"]) >= 2
                and d["cores"][0][1] * d["cores"][-1][1] < 0)
    out.append(f"- (d) K_x = {d['K']:g}: paper: standing (regime III begins), a dense core and a "
               f"dilute void on top of each other. Ours: {d['kind']}, cores "
               f"{patterns.cores_text(d['cores'])}, upper-core phase {_phase_text(d)} "
               f"({'as in the paper' if opposite else 'NOT as in the paper'}).")
    phases = [P[l]["upper_phase"] for l in "abcd"]
    if all(ph is not None for ph in phases):
        mono = bool(np.all(np.diff(phases) > 0))
        out.append(f"- Upper core from (a) to (d): phase {', '.join(f'{x:.0f}' for x in phases)}"
                   " deg (" + ("a monotone move from stacked towards above the neighbouring "
                               "centre, as the paper describes" if mono else
                               "NOT a monotone move, unlike the paper's description") + ").")
    e, f = P["e"], P["f"]
    ne = [c for c in e["cores"] if 0.0 < c[0] < 1.0]
    out.append(f"- (e) K_x = {e['K']:g}: paper: one core left, islands. Ours: {e['kind']}, cores "
               f"{patterns.cores_text(e['cores'])} ({'one core' if len(e['cores']) == 1 else 'NOT one core'}"
               f"{', interior' if len(ne) == 1 else ''}).")
    out.append(f"- (f) K_x = {f['K']:g}: paper: the central cluster breaks into two cores again. "
               f"Ours: cores {patterns.cores_text(f['cores'])} "
               f"({'two cores' if len(f['cores']) == 2 else 'NOT two cores'}).")
    return out


def check_text(chk) -> list[str]:
    rows = ["| X cells | unknowns | 2D eigenvalue nearest the 1D leading | 2D - 1D | multiplicity |",
            "|---|---|---|---|---|"]
    for nx, dofs, w, d, m in zip(chk.nx, chk.dofs, chk.nearest_2d, chk.difference, chk.multiplicity):
        rows.append(f"| {nx} | {dofs} | {w.real:.9f} {w.imag:+.9f}i | {d:.1e} | {m} |")
    harm = ", ".join(f"n = {n}: {v['omega'].real:.6f}{v['omega'].imag:+.6f}i "
                     f"(est. {v['error_estimate']:.0e})" for n, v in chk.one_d.items())
    order = chk.x_order
    return [
        f"Fourier reduction checked at B, K_x = {chk.K:g} (fem_granular.studies.periodic_check): the "
        f"eigenproblem on a 2D (X, s) mesh periodic over one wavelength (dolfinx_mpc, real "
        f"PETSc subprocess; same {chk.cells} s-cells, P{chk.degree}/P{chk.degree - 1}, Q-elements "
        f"in X) against the 1D leading eigenvalue {chk.omega_1d.real:.9f}"
        f"{chk.omega_1d.imag:+.9f}i (s-discretisation error estimate {chk.error_1d:.1e}). "
        f"Base states of the two processes: H/d_p {chk.H_2d:.10f} (real) vs {chk.H_1d:.10f} "
        "(complex).",
        "",
        *rows,
        "",
        f"X-discretisation error estimate {chk.error_x:.1e} (|2D(nx) - 2D(2 nx)|)"
        + (f", observed X convergence order {order:.1f}" if order is not None else "")
        + f". 1D leading eigenvalues at K = n K_x: {harm}. The 2D leading eigenvalue "
        f"{chk.leading_2d[-1].real:.9f}{chk.leading_2d[-1].imag:+.9f}i is the largest of these "
        f"(n = {chk.best_n}) to {chk.leading_difference[-1]:.1e}. Verdict: "
        + ("**agrees** within the discretisation error (|2D - 1D| <= s-estimate + X-estimate)."
           if chk.agrees else "**does NOT agree** within the discretisation error.")
        + f" Run time {chk.runtime_s:.1f} s.",
    ]


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    res = dict(nx=80, ny=60) if quick else {}
    data = compute(session=session, **res)
    t0 = time.perf_counter()
    plot(data, out / "fig17_patterns_B.png")
    t_render = time.perf_counter() - t0
    files.write_csv(out / "fig17_profiles.csv", ["K", "Y", "re_v_e", "im_v_e"],
                 patterns.profiles_rows(data["panels"]))
    check_kw = dict(cells=24, nx=6) if quick else dict(cells=Resolution().cells, nx=8)
    try:
        chk = periodic_check.check(data["Mt"], data["Qt"], K_CHECK, session=session, **check_kw)
        check_lines = check_text(chk)
    except SolverError as exc:  # reported, not hidden: the patterns above stand on their own
        check_lines = [f"Fourier-reduction check **FAILED**: {exc}"]
    worst = max(p["eigenvalue"].error_estimate for p in data["panels"])
    return "\n".join([
        "## Figure 17: density patterns at point B; the Fourier reduction validated",
        "",
        "![fig17](fig17_patterns_B.png)",
        "",
        f"v' of the leading mode at (M_t, Q_t) = ({data['Mt']:g}, {data['Qt']:g}) over two "
        f"wavelengths, darker = denser, each panel scaled by its largest |v'|. P3/P2 on "
        f"{data['cells']} cells; error estimates from the drift against {data['cells'] // 2} "
        f"cells (largest {worst:.1e}). Eigenproblems {data['runtime_s']:.2f} s, rendering "
        f"{t_render:.2f} s. Profiles v_e(Y): `fig17_profiles.csv`.",
        "",
        *patterns.panel_table(data["panels"]),
        "",
        "Against the paper's description (section 5):",
        "",
        *comparison(data),
        "",
        *check_lines,
    ])


if __name__ == "__main__":
    run_scene(scene)
