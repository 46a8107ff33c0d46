# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figure 14: wavelength of the stationary mode against the energy input
#
# The wavelength $\lambda_x = 2\pi / K_x$ of the dominant S chief at $M_t = 4.75$ between the
# two critical values of the paper, $Q_{tc1}$ (the S chief reaches zero: standing waves
# appear) and $Q_{tc2}$ (the layer mode takes over: they disappear) (paper, section 4,
# figure 14). The paper: $\lambda_x$ rises slowly above $Q_{tc1} = 51.31$ and sharply near
# $Q_{tc2} = 126.45$. Both critical values are ours, located by root finding
# (fem_granular.chiefs.neutral_line.neutral); the S chief's wavelength is continued past $Q_{tc2}$
# (dashed) to where that chief vanishes. Left: $\lambda_x$ in units of the bed height $H$
# (the paper's scaling); right: in millimetres for $d_p = 0.5$ mm, using each base
# state's $H$.
#
# Run: `.venv/bin/python demos/fig14_wavelength.py [--out results/]` (about 15 s).
# Part of `fem-granular reproduce`. Resolution: the diagram's (P4 on 16 cells, grading 3);
# self-convergence: the chiefs' error estimates against half the cells, and $K_x$ of the
# S chief at five points recomputed on 48 cells.

# +
from pathlib import Path

import numpy as np

from fem_granular.core import files, paper
from fem_granular.core.plotting import close, figure
from fem_granular.studies import Session, run_scene
from fem_granular.studies import neutral_lines as nl
from fem_granular.studies.verdicts import Verdict, markdown

PAPER_QTC = {"Qtc1": paper.QTC1_MT475, "Qtc2": paper.QTC2_MT475}
# -


# ## Figure

def plot(data, path):
    fig, axes = figure(ncols=2, width=5.0, height=4.2)
    Q, lam, mm = nl.wavelengths(data["dominant"], data["d_p"])
    for ax, y, label in ((axes[0, 0], lam, r"$\lambda_x / H$"),
                         (axes[0, 1], mm, r"$\lambda_x$ (mm)")):
        ax.plot(Q, y, "k-", marker=".", ms=4, label="dominant S chief")
        if data["beyond"]:
            Qb, lb, mb = nl.wavelengths(data["beyond"], data["d_p"])
            yb = lb if y is lam else mb
            ax.plot(np.r_[Q[-1], Qb], np.r_[y[-1], yb], "k--", lw=1.0,
                    label="S chief past $Q_{tc2}$ (not dominant)")
        for name, q in (("$Q_{tc1}$", data["Qtc1"]), ("$Q_{tc2}$", data["Qtc2"])):
            ax.axvline(q, color="C0", lw=0.8)
            ax.text(q, ax.get_ylim()[1], name, color="C0", ha="center", va="bottom", fontsize=8)
        for q in PAPER_QTC.values():
            ax.axvline(q, color="m", lw=1.0, ls=":", zorder=3)   # on top of ours, visible
        ax.set_xlabel("$Q_t$")
        ax.set_ylabel(label)
    axes[0, 0].plot([], [], color="m", lw=0.8, ls=":", label="paper's $Q_{tc1}$, $Q_{tc2}$")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Figure 14: wavelength of the stationary mode, $M_t$ = {data['Mt']:g}", y=1.03)
    files.save_figure(fig, path)
    close(fig)


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = nl.fig14_compute(n=12 if quick else 40, check=0 if quick else 5)
    head = ["## Figure 14: wavelength against the energy input", ""]
    if data["missing"]:
        return "\n".join(head + ["**No S crossing or S -> L change found at M_t = 4.75.**"])
    plot(data, out / "fig14_wavelength.png")
    Q, lam, mm = nl.wavelengths(data["dominant"], data["d_p"])
    files.write_csv(out / "fig14_wavelength.csv",
                    ["Qt", "K_S", "lambda_over_H", "lambda_mm", "Omega_r", "error_estimate"],
                    [[c.Qt, c.S.K, lh, lm, c.S.re, c.S.error_estimate]
                     for c, lh, lm in zip(data["dominant"], lam, mm)])
    res, dom = data["resolution"], data["dominant"]
    err = max(c.S.error_estimate for c in dom)
    lo, hi = nl.slopes(Q, lam)
    critical = [Verdict("Q_tc1 (S chief reaches zero)", PAPER_QTC["Qtc1"], data["Qtc1"],
                        rule="no tolerance stated", figure="fig14"),
                Verdict("Q_tc2 (layer mode takes over)", PAPER_QTC["Qtc2"], data["Qtc2"],
                        rule="no tolerance stated", figure="fig14")]
    return "\n".join(head + [
        "![fig14](fig14_wavelength.png)",
        "",
        f"Data: `fig14_wavelength.csv` ({len(Q)} points). P{res.degree} on {res.cells} cells; "
        f"{data['runtime_s']:.1f} s. Self-convergence: largest error estimate of Omega_r "
        f"(against {res.cells // 2} cells) {err:.1e}"
        + (f"; K_x of the S chief against {nl.REFERENCE.cells} cells at {len(data['checks'])} "
           f"points: largest difference {max(data['checks']):.1e}." if data["checks"] else "."),
        "",
        markdown(critical, digits=6),
        "",
        f"lambda_x/H goes from {lam[0]:.3f} (K_x = {dom[0].S.K:.4f}) at Q_tc1 to "
        f"{lam[-1]:.3f} (K_x = {dom[-1].S.K:.4f}) at Q_tc2; in millimetres "
        f"({1e3 * data['d_p']:g} mm grains) from {mm[0]:.1f} to {mm[-1]:.1f}. Its slope "
        f"d(lambda/H)/dQ_t is {lo:.4f} near Q_tc1 and {hi:.4f} near Q_tc2.",
        "",
        markdown(nl.fig14_verdicts(data)),
    ])


if __name__ == "__main__":
    run_scene(scene)
