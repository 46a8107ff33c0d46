# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 19: the dominant density pattern along M_t = 4.75
#
# The solids-fraction perturbation of the dominant mode (the chief eigenvalue of largest
# real part, located by a dispersion scan over $K_x \in [0, 4]$) at $M_t = 4.75$ for
# $Q_t$ = 58.31, 68.80, 87.46, 99.13, 110.79 and 122.45 (paper figure 19, section 5). Between
# $Q_{tc1} = 51.31$ and $Q_{tc2} = 126.45$ the paper has the stationary mode (set S)
# dominant, so every panel is a standing wave at its own wavenumber, shown over two of its
# wavelengths; darker is denser. Each panel shows the S-C chief; where our layer-mode (L-C)
# eigenvalue is larger, the report says by how much.
#
# The paper: as $Q_t$ rises the pattern changes gradually from one core in the middle of the
# bed to three cores along Y: two of one sign in the lower part and one of the other sign at
# the surface. The report lists the dominant wavenumber, eigenvalue and cores per panel.
#
# Each panel shown over two of its own wavelengths would look alike (one core, stripes of
# the same shape): what changes with Q_t is the wavelength and the profile along Y. So the
# panels share one X range (two wavelengths of the longest), and a second figure overlays
# the profiles v_e(Y) / max |v_e|. Each panel title names the set whose chief the
# computation finds dominant at that Q_t, and the mode drawn.
#
# Run: `.venv/bin/python demos/fig19_dominant_patterns.py [--out results/]` (about 20 s: six
# dispersion scans of 81 wavenumbers on two meshes, chiefs refined). Part of
# `fem-granular reproduce`; a scan another scene made at the same point is reused.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular import patterns
from fem_granular.chiefs import k_grid
from fem_granular.core import SolverError
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session
from fem_granular.core import Resolution

MT = 4.75
QT_VALUES = (58.31, 68.80, 87.46, 99.13, 110.79, 122.45)
K_GRID = "0:4:0.05"
LETTERS = "abcdef"
# -


# ## Computation
#
# A dispersion scan per Q_t (memoised by the Session), then the eigenvector at the dominant
# wavenumber.

def compute(Mt=MT, Qt_values=QT_VALUES, Ks=None, nx=2 * patterns.DEFAULT_NX,
            ny=patterns.DEFAULT_NY, session=None):
    session = session or Session()
    Ks = k_grid(K_GRID) if Ks is None else np.asarray(Ks, dtype=float)
    t0 = time.perf_counter()
    panels = []
    for Qt in Qt_values:
        d = session.dispersion(Mt, Qt, Ks)
        dom = d.dominant
        if dom is None:
            raise SolverError(f"no chief eigenvalue on the scan at Q_t = {Qt:g}: "
                              + "; ".join(d.notes))
        # The paper's figure shows the stationary mode: its S-C chief is drawn even where
        # the layer mode is (slightly) larger, and the report says by how much.
        shown = d.chief("S") or dom
        e = patterns.leading_with_vector(session, Mt, Qt, shown.K)
        pat = patterns.vertical_pattern(e.mode, shown.K, "v", nx=nx // 2, ny=ny,
                                        error_estimate=e.error_estimate)
        panels.append({"Qt": Qt, "K": shown.K, "set": shown.set, "eigenvalue": e, "mode": e.mode,
                       "pattern": pat, "kind": pat.kind, "asymmetry": pat.asymmetry(),
                       "cores": patterns.profile_cores(pat.Y, pat.profile), "notes": d.notes,
                       "dominant": dom, "chief_L": d.chief("L")})
    # One X range for every panel: two wavelengths of the longest (K = 0 has none).
    finite = [2 * np.pi / p["K"] for p in panels if p["K"] > 0]
    width = 2 * max(finite) if finite else patterns.LAYER_MODE_WIDTH
    for p in panels:
        p["wide"] = patterns.vertical_pattern(p["mode"], p["K"], "v", nx=nx, ny=ny,
                                              error_estimate=p["eigenvalue"].error_estimate,
                                              width=width)
    return {"Mt": Mt, "panels": panels, "Ks": Ks, "cells": Resolution().cells,
            "width": width, "runtime_s": time.perf_counter() - t0}


# ## Figure

def dominates(p) -> str:
    """Which set's chief dominates at this Q_t, and by how much over the one drawn."""
    dom = p["dominant"]
    if dom.K == p["K"]:
        return f"{dom.set} dominates"
    return f"{dom.set} dominates (by {dom.re - p['eigenvalue'].re:.1e})"


def plot(data, path, path_profiles):
    titles = []
    for l, p in zip(LETTERS, data["panels"]):
        e = p["eigenvalue"]
        titles.append(f"({l}) $Q_t$ = {p['Qt']:g}: {dominates(p)}\n"
                      f"drawn: {p['set']}-C, $K_x$ = {p['K']:.3f}, $\\Omega_r$ = {e.re:.4f}")
    patterns.render_vertical([p["wide"] for p in data["panels"]], path, titles=titles,
                             x_physical=True,
                             heading=f"Figure 19: dominant $v'$ at $M_t$ = {data['Mt']:g}, "
                                     f"one $X$ range for all panels (two wavelengths of the "
                                     f"longest)")
    fig, axes = figure(width=6.4, height=4.4)
    ax = axes[0, 0]
    for i, (l, p) in enumerate(zip(LETTERS, data["panels"])):
        pat = p["pattern"]
        v = pat.profile.real
        top = float(np.max(np.abs(v)))
        line, = ax.plot(pat.Y, v / top, color=f"C{i}",
                        label=f"({l}) $Q_t$ = {p['Qt']:g}, $K_x$ = {p['K']:.3f}")
        for y, val in p["cores"]:
            ax.plot([y], [val / top], "o", color=line.get_color(), mfc="none", ms=5 + 2 * i)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("$Y$")
    ax.set_ylabel(r"$v_e / \max|v_e|$")
    ax.set_title("Figure 19: profiles of the drawn modes (rings: cores)", fontsize=10)
    ax.legend(loc="lower center", fontsize=8)
    files.save_figure(fig, path_profiles)
    close(fig)


# ## Comparison with the paper's description

def table(data) -> list[str]:
    lines = ["| panel | Q_t | shown: set | K_x | wavelength | Re Omega | Im Omega | error est. | dominant | L-C (K_x = 0) | cores along Y (sign of v_e) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for l, p in zip(LETTERS, data["panels"]):
        e = p["eigenvalue"]
        lam = f"{2 * np.pi / p['K']:.3f}" if p["K"] > 0 else "none (K = 0)"
        L = p["chief_L"]
        Ltext = (f"{L.re:.6f} (est. {L.error_estimate:.0e})"
                 if L else "no chief")
        dom = p["dominant"]
        dtext = "this one" if dom.K == p["K"] else (
            f"set {dom.set}, larger by {dom.re - e.re:.1e}")
        lines.append(f"| ({l}) | {p['Qt']:g} | {p['set']} | {p['K']:.4f} | {lam} | {e.re:.6f} | "
                     f"{e.im:+.6f} | {e.error_estimate:.1e} | {dtext} | {Ltext} | "
                     f"{patterns.cores_text(p['cores'])} |")
    return lines


def comparison(data) -> list[str]:
    P = data["panels"]
    first, last = P[0], P[-1]
    counts = [len(p["cores"]) for p in P]
    one_middle = counts[0] == 1 and 0.2 < first["cores"][0][0] < 0.8
    three = counts[-1] == 3
    signs = [np.sign(v) for _, v in last["cores"]]
    pattern_ok = three and signs[0] == signs[1] and signs[2] != signs[0] and last["cores"][2][0] > 0.9
    standing = all(p["set"] == "S" and p["kind"] == "standing" for p in P)
    not_dom = [p for p in P if p["dominant"].K != p["K"]]
    dom_text = ("the S-C chief is the dominant eigenvalue at every Q_t" if not not_dom else
                "the S-C chief is dominant except at " + ", ".join(
                    f"Q_t = {p['Qt']:g} (the L-C eigenvalue exceeds it by "
                    f"{p['dominant'].re - p['eigenvalue'].re:.1e}, error estimates "
                    f"{p['dominant'].error_estimate:.0e} and "
                    f"{p['eigenvalue'].error_estimate:.0e}: the layer mode takes over there, "
                    f"before the paper's Q_tc2 = 126.45)" for p in not_dom))
    trend = (f"- The S-C wavenumber falls from {first['K']:.3f} to {last['K']:.3f} (wavelength "
             f"{2 * np.pi / first['K']:.2f} to {2 * np.pi / last['K']:.2f}): the wavelength "
             "grows with Q_t, as in the paper's figure 14."
             if first["K"] > 0 and last["K"] > 0 else "")
    W = data["width"]
    main = [max(p["cores"], key=lambda c: abs(c[1]))[0] if p["cores"] else float("nan")
            for p in P]
    surface = [p["pattern"].profile[-1].real / float(np.max(np.abs(p["pattern"].profile)))
               for p in P]
    differs = (f"- What differs between the panels: over their common X range (0 to {W:.2f}) "
               "they hold " + ", ".join(f"{p['K'] * W / (2 * np.pi):.1f}" for p in P)
               + " wavelengths; the strongest core lies at Y = "
               + ", ".join(f"{y:.2f}" for y in main) + "; v_e at the surface / max |v_e| = "
               + ", ".join(f"{v:.2f}" for v in surface) + " (second figure).")
    return [
        differs,
        f"- Shown: stationary (set S) standing modes throughout: {'yes' if standing else 'NO'} "
        f"(sets {', '.join(p['set'] for p in P)}); {dom_text}.",
        f"- Number of cores along Y from (a) to (f): {', '.join(map(str, counts))}.",
        f"- Paper: one core in the middle at low Q_t. Ours (a): {patterns.cores_text(first['cores'])} "
        f"({'as in the paper' if one_middle else 'NOT as in the paper'}).",
        f"- Paper: three cores at high Q_t, two of one sign in the lower part and one of the other "
        f"sign at the surface. Ours (f): {patterns.cores_text(last['cores'])} "
        f"({'as in the paper' if pattern_ok else 'NOT as in the paper'}).",
        *([trend] if trend else []),
    ]


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    res = dict(nx=80, ny=60, Ks=k_grid("0:4:0.2")) if quick else {}
    data = compute(session=session, **res)
    t0 = time.perf_counter()
    plot(data, out / "fig19_dominant_patterns.png", out / "fig19_profiles.png")
    t_render = time.perf_counter() - t0
    rows = [[p["Qt"]] + r for p in data["panels"] for r in patterns.profiles_rows([p])]
    files.write_csv(out / "fig19_profiles.csv", ["Qt", "K", "Y", "re_v_e", "im_v_e"], rows)
    worst = max(p["eigenvalue"].error_estimate for p in data["panels"])
    notes = sorted({n for p in data["panels"] for n in p["notes"]})
    Ks = data["Ks"]
    return "\n".join([
        "## Figure 19: dominant density patterns along M_t = 4.75",
        "",
        "![fig19](fig19_dominant_patterns.png) ![fig19 profiles](fig19_profiles.png)",
        "",
        f"Dominant mode at each Q_t from a dispersion scan of {len(Ks)} wavenumbers in "
        f"[{Ks[0]:g}, {Ks[-1]:g}] (chiefs refined to 1e-6 in K_x), P3/P2 on {data['cells']} "
        f"cells; error estimates from the drift against {data['cells'] // 2} cells (largest "
        f"{worst:.1e}). Scans and eigenvectors {data['runtime_s']:.2f} s (memoised in the "
        f"session), rendering {t_render:.2f} s. Profiles: `fig19_profiles.csv`.",
        "",
        *table(data),
        "",
        *([f"Scan notes: {'; '.join(notes)}.", ""] if notes else []),
        "Against the paper's description (section 5):",
        "",
        *comparison(data),
    ])


if __name__ == "__main__":
    run_scene(scene)
