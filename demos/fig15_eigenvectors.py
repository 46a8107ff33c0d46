# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 15: eigenvectors of the layer mode at point A
#
# The eigenvector $(V_e, v_e, T_e)(Y)$ of the dominant eigenvalue at point A
# $(M_t, Q_t) = (3.0, 19.83)$, $K_x = 0$ (paper, section 5, figure 15): the vertical
# velocity, solids fraction and granular temperature of the perturbation against height.
# Solid lines are real parts, dashed lines moduli (at $K_x = 0$ the eigenvalue is real and
# the phase convention makes the vector real, so they coincide up to sign).
#
# The paper's statements, each checked on our vector with numbers in the report: $T_e$ is
# larger than $v_e$ and $V_e$ is the smallest; $|T_e|$ decreases from bottom to top and
# $|v_e|$ increases with height; $V_e$ is zero at the plate and largest at the free
# surface; the real part of $U_e$ is zero.
#
# Magnitudes depend on the normalisation. Ours (fem_granular.eigen.problem.normalise): unit L2
# norm over the layer of all fields together, $\int_0^1 (|U_e|^2 + |V_e|^2 + |v_e|^2 +
# |T_e|^2)\,dY = 1$, phase chosen so that $v_e$ is real and positive where its modulus is
# largest. The paper does not state its normalisation, so only ratios and shapes compare.
#
# Run: `.venv/bin/python demos/fig15_eigenvectors.py [--out results/]` (about 3 s). Part
# of `fem-granular reproduce`. Self-convergence: the same vector on half the cells (same
# normalisation), largest difference per field relative to that field's maximum.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session
from fem_granular.core import Resolution

POINT_A = (3.0, 19.83)
Y_PLOT = np.linspace(0.0, 1.0, 201)
FIELDS = ("V", "nu", "T")
LABELS = {"U": "$U_e$", "V": "$V_e$", "nu": "$v_e$", "T": "$T_e$"}
NAMES = {"U": "horizontal velocity", "V": "vertical velocity", "nu": "solids fraction",
         "T": "granular temperature"}
# -


# ## Computation

def dominant_vector(session, Mt, Qt, K, Y, cells):
    """(eigenvalue, fields at Y) of the leading eigenvalue (Spectrum.leading's policy) with
    its vector, through the Session's memo (shared with other scenes)."""
    e = session.leading(Mt, Qt, K, vectors=True, cells=cells)
    return e, e.mode.fields(Y)


def _monotone_fraction(a, increasing):
    d = np.diff(a)
    return float(np.mean(d >= 0) if increasing else np.mean(d <= 0))


def checks(f, Y) -> dict:
    """The paper's statements about figure 15, each as (holds, numbers); `holds` is a bool
    or, where a statement holds on part of the layer only, a string saying where."""
    mod = {k: np.abs(v) for k, v in f.items()}
    mx = {k: float(np.max(m)) for k, m in mod.items()}
    kv = int(np.argmax(mod["nu"]))
    out = {}
    out["T_gt_v"] = (mx["T"] > mx["nu"], (f"max|T_e| = {mx['T']:.4g} vs max|v_e| = {mx['nu']:.4g} "
                     f"(ratio {mx['T'] / mx['nu']:.3g})"))
    out["V_smallest"] = (mx["V"] < min(mx["nu"], mx["T"]),
                         (f"max|V_e| = {mx['V']:.4g} (max|v_e| / max|V_e| = "
                         f"{mx['nu'] / mx['V']:.3g})"))
    fT = _monotone_fraction(mod["T"], increasing=False)
    out["T_decreases"] = (fT == 1.0, (f"|T_e| from {mod['T'][0]:.4g} at Y = 0 to "
                          f"{mod['T'][-1]:.4g} at Y = 1; non-increasing on {100 * fT:.0f} % of "
                          f"the {len(Y) - 1} intervals"))
    fv = _monotone_fraction(mod["nu"], increasing=True)
    fv_below = _monotone_fraction(mod["nu"][:kv + 1], increasing=True) if kv > 0 else 0.0
    if fv == 1.0:
        verdict = True
    elif fv_below == 1.0 and kv > 0:
        verdict = f"yes up to Y = {Y[kv]:.3f}, not above"
    else:
        verdict = False
    out["v_increases"] = (verdict,
                          (f"|v_e| from {mod['nu'][0]:.4g} at Y = 0 to its maximum "
                          f"{mx['nu']:.4g} at Y = {Y[kv]:.3f} (non-decreasing on "
                          f"{100 * fv_below:.0f} % of the intervals below it), then "
                          f"{mod['nu'][-1]:.4g} at Y = 1 "
                          f"({100 * (mod['nu'][-1] / mx['nu'] - 1):+.1f} % from the maximum)"))
    kV = int(np.argmax(mod["V"]))
    out["V_zero_at_plate"] = (mod["V"][0] <= 1e-10 * mx["V"],
                              f"|V_e(0)| = {mod['V'][0]:.1e} (max {mx['V']:.4g})")
    out["V_max_at_top"] = (kV == len(Y) - 1, f"max|V_e| at Y = {Y[kV]:.3f}")
    re_u = float(np.max(np.abs(f["U"].real)))
    absent = mx["U"] <= 1e-10 * max(mx.values())
    out["U_real_zero"] = (re_u <= 1e-10 * max(mx.values()),
                          f"max|Re U_e| = {re_u:.1e} (and max|U_e| = {mx['U']:.1e}"
                          + (": U_e is absent from this mode; at K_x = 0 the horizontal "
                             "velocity decouples)" if absent else ")"))
    return out


def compute(Mt=POINT_A[0], Qt=POINT_A[1], K=0.0, Y=Y_PLOT, cells=None, session=None):
    session = session or Session()
    Y = np.asarray(Y, dtype=float)
    t0 = time.perf_counter()
    e, f = dominant_vector(session, Mt, Qt, K, Y, cells)
    return {"Mt": Mt, "Qt": Qt, "K": K, "Y": Y, "eigenvalue": e, "fields": f,
            "checks": checks(f, Y), "cells": cells or Resolution().cells,
            "runtime_s": time.perf_counter() - t0}


def self_convergence(fine, coarse) -> dict:
    """Largest difference per field (same normalisation and phase), relative to the
    field's maximum modulus."""
    out = {}
    for k in ("V", "nu", "T"):
        a, b = fine["fields"][k], coarse["fields"][k]
        out[k] = float(np.max(np.abs(a - b)) / np.max(np.abs(a)))
    out["omega"] = abs(fine["eigenvalue"].omega - coarse["eigenvalue"].omega)
    return out


# ## Figure
#
# One panel per field: the three differ by orders of magnitude, a common axis would show
# only $T_e$.

def plot(data, path):
    Y, f = data["Y"], data["fields"]
    fig, axes = figure(ncols=3, width=4.2, height=4.2)
    for ax, k in zip(axes[0], FIELDS):
        ax.plot(Y, f[k].real, color="C0", label=f"Re {LABELS[k]}")
        ax.plot(Y, np.abs(f[k]), color="C3", ls="--", label=f"|{LABELS[k]}|")
        ax.set_xlabel("$Y$")
        ax.set_ylabel(f"{LABELS[k]} (normalised eigenvector)")
        ax.set_title(f"{LABELS[k]}: {NAMES[k]}")
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 3))
        ax.legend()
    e = data["eigenvalue"]
    fig.suptitle(f"Figure 15: eigenvector of the dominant eigenvalue at point A, "
                 f"$(M_t, Q_t)$ = ({data['Mt']:g}, {data['Qt']:g}), $K_x$ = {data['K']:g}, "
                 f"$\\Omega$ = {e.re:.5f}\n(unit L2 norm over all fields, $v_e$ real "
                 "positive at its maximum)", fontsize=10)
    fig.tight_layout()
    files.save_figure(fig, path)
    close(fig)


# ## Scene

STATEMENTS = (
    ("T_gt_v", "T_e is larger than v_e"),
    ("V_smallest", "V_e is the smallest"),
    ("T_decreases", "|T_e| decreases from bottom to top"),
    ("v_increases", "|v_e| increases with height"),
    ("V_zero_at_plate", "V_e is zero at the plate"),
    ("V_max_at_top", "V_e is maximal at the free surface"),
    ("U_real_zero", "the real part of U_e is zero"),
)


def write_csv(data, out):
    f = data["fields"]
    rows = [[Y] + [x for k in ("U", "V", "nu", "T") for x in (f[k][i].real, f[k][i].imag)]
            for i, Y in enumerate(data["Y"])]
    files.write_csv(out / "fig15_eigenvectors.csv",
                 ["Y", "Re_U", "Im_U", "Re_V", "Im_V", "Re_nu", "Im_nu", "Re_T", "Im_T"], rows)


def scene(out: Path, session: Session, quick: bool = False) -> str:
    Y = Y_PLOT[::4] if quick else Y_PLOT
    data = compute(Y=Y, session=session)
    coarse = compute(Y=Y, cells=data["cells"] // 2, session=session)
    conv = self_convergence(data, coarse)
    plot(data, out / "fig15_eigenvectors.png")
    write_csv(data, out)
    e = data["eigenvalue"]
    lines = [
        "## Figure 15: eigenvectors at point A, K_x = 0",
        "",
        "![fig15](fig15_eigenvectors.png)",
        "",
        (f"Data: `fig15_eigenvectors.csv` (real and imaginary parts of U_e, V_e, v_e, T_e at "
        f"{len(Y)} heights). Dominant eigenvalue Omega = {e.re:.6f} "
        f"(error estimate {e.error_estimate:.1e}), P3/P2 on {data['cells']} cells, "
        f"{data['runtime_s']:.2f} s. Normalisation: unit L2 norm over the layer of all four "
        "fields together, v_e real and positive at its largest modulus; the paper does not "
        "give its normalisation, so only orderings and shapes are compared."),
        (f"Self-convergence against {data['cells'] // 2} cells: Omega changes by "
        f"{conv['omega']:.1e}; largest change relative to the field's maximum "
        f"{conv['V']:.1e} (V_e), {conv['nu']:.1e} (v_e), {conv['T']:.1e} (T_e)."),
        "",
        "| paper says | ours | numbers |",
        "|---|---|---|",
    ]
    for key, text in STATEMENTS:
        ok, numbers = data["checks"][key]
        verdict = ok if isinstance(ok, str) else ("yes" if ok else "no")
        cells = [c.replace("|", "\\|") for c in (text, verdict, numbers)]  # Markdown cells
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
