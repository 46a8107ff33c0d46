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

from fem_granular import patterns
from fem_granular.chiefs import k_grid
from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import vertical_patterns as vp
from fem_granular.studies.verdicts import markdown
# -


# ## Figures

def title(letter, p) -> str:
    """Which set's chief dominates at this Q_t (by how much over the one drawn), and the
    chief drawn."""
    dom, e = p["dominant"], p["eigenvalue"]
    by = "" if dom.K == p["K"] else f" (by {dom.re - e.re:.1e})"
    return (f"({letter}) $Q_t$ = {p['Qt']:g}: {dom.set} dominates{by}\n"
            f"drawn: {p['set']}-C, $K_x$ = {p['K']:.3f}, $\\Omega_r$ = {e.re:.4f}")


def plot(data, path, path_profiles):
    titles = [title(l, p) for l, p in zip(vp.LETTERS, data["panels"])]
    patterns.render_vertical([p["wide"] for p in data["panels"]], path, titles=titles,
                             x_physical=True,
                             heading=f"Figure 19: dominant $v'$ at $M_t$ = {data['Mt']:g}, "
                                     f"one $X$ range for all panels (two wavelengths of the "
                                     f"longest)")
    fig, axes = figure(width=6.4, height=4.4)
    ax = axes[0, 0]
    for i, (l, p) in enumerate(zip(vp.LETTERS, data["panels"])):
        pat = p["pattern"]
        top = float(np.max(np.abs(pat.profile.real)))
        line, = ax.plot(pat.Y, pat.profile.real / top, color=f"C{i}",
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


# ## Scene

def table(data) -> list[str]:
    lines = ["| panel | Q_t | shown: set | K_x | wavelength | Re Omega | Im Omega | error est. "
             "| dominant | L-C (K_x = 0) | cores along Y (sign of v_e) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for l, p in zip(vp.LETTERS, data["panels"]):
        e, L, dom = p["eigenvalue"], p["chief_L"], p["dominant"]
        lam = f"{2 * np.pi / p['K']:.3f}" if p["K"] > 0 else "none (K = 0)"
        Ltext = f"{L.re:.6f} (est. {L.error_estimate:.0e})" if L else "no chief"
        dtext = ("this one" if dom.K == p["K"] else
                 f"set {dom.set}, larger by {dom.re - e.re:.1e}")
        lines.append(f"| ({l}) | {p['Qt']:g} | {p['set']} | {p['K']:.4f} | {lam} | {e.re:.6f} "
                     f"| {e.im:+.6f} | {e.error_estimate:.1e} | {dtext} | {Ltext} | "
                     f"{patterns.cores_text(p['cores'])} |")
    return lines


def differences(data) -> str:
    P, W = data["panels"], data["width"]
    return (f"Over their common X range (0 to {W:.2f}) the panels hold "
            + ", ".join(f"{p['K'] * W / (2 * np.pi):.1f}" for p in P)
            + " wavelengths; the strongest core lies at Y = "
            + ", ".join("-" if p["main_core"] is None else f"{p['main_core']:.2f}" for p in P)
            + "; v_e at the surface / max |v_e| = "
            + ", ".join(f"{p['surface_ratio']:.2f}" for p in P) + " (second figure). Number "
            "of cores along Y from (a) to (f): " + ", ".join(str(len(p["cores"])) for p in P)
            + ".")


def scene(out: Path, session: Session, quick: bool = False) -> str:
    res = dict(nx=80, ny=60, Ks=k_grid("0:4:0.2")) if quick else {}
    data = vp.fig19_compute(session=session, **res)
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
        differences(data),
        "",
        "Against the paper's description (section 5):",
        "",
        markdown(vp.fig19_verdicts(data)),
    ])


if __name__ == "__main__":
    run_scene(scene)
