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
# (fem_granular.chiefs.crossings.neutral); the S chief's wavelength is continued past $Q_{tc2}$
# (dashed) to where that chief vanishes. Left: $\lambda_x$ in units of the bed height $H$
# (the paper's scaling); right: in millimetres for $d_p = 0.5$ mm, using each base
# state's $H$.
#
# Run: `.venv/bin/python demos/fig14_wavelength.py [--out results/]` (about 15 s).
# Part of `fem-granular reproduce`. Resolution: the diagram's (P4 on 16 cells, grading 3);
# self-convergence: the chiefs' error estimates against half the cells, and $K_x$ of the
# S chief at five points recomputed on 48 cells.

# +
import time
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.diagram import make_search
from fem_granular.chiefs import QtLine, neutral
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import Session

MT = 4.75
PAPER = {"Qtc1": 51.31, "Qtc2": 126.45}
# The paper's "slow, then sharp" rise of the wavelength, read as: the slope of lambda_x/H
# over the last tenth of [Q_tc1, Q_tc2] exceeds that over the first tenth this many times.
SHARP = 10.0
BRACKETS = np.round(np.arange(40.0, 140.0 + 1e-9, 5.0), 10)
REFERENCE = Resolution(cells=48, degree=4, grading=3.0)
# -


# ## Computation

def compute(Mt=MT, n=40, resolution=None, material=None, check=5):
    resolution = resolution or SWEEP_RESOLUTION
    material = material or Material()
    t0 = time.perf_counter()
    search = make_search(resolution, material)
    crit = neutral(search, Mt, BRACKETS, material, xtol=1e-4)
    up = [c for c in crit.crossings if c.set == "S"]
    down = [m for m in crit.mode_changes if (m.from_set, m.to_set) == ("S", "L")]
    if not up or not down:
        return {"Mt": Mt, "missing": True, "runtime_s": time.perf_counter() - t0}
    q1, q2 = up[0].Qt, down[-1].Qt
    # Denser towards Q_tc2, where the paper sees the wavelength shoot up.
    s = np.linspace(0.0, 1.0, n)
    Qts = q1 + (q2 - q1) * (1.0 - (1.0 - s) ** 2)
    line = QtLine(search, Mt, material)
    for m in crit.scan:
        line.points[m.Qt] = m
    dominant = [line.at(q) for q in Qts]
    vanish = [e for e in line.existence_changes(list(BRACKETS), "S") if e["event"] == "vanishes"
              and e["Qt"] > q2]
    beyond = []
    if vanish:
        for q in np.linspace(q2, vanish[0]["Qt"] - 1e-3, 8)[1:]:
            c = line.at(q)
            if c.S is not None:
                beyond.append(c)
    checks = []
    if check:
        ref = make_search(REFERENCE, material)
        for q in Qts[np.linspace(0, n - 1, check).astype(int)]:
            ours, theirs = line.at(q).S, ref.at(Mt, q, material).S
            checks.append(abs(ours.K - theirs.K))
    return {"Mt": Mt, "missing": False, "Qtc1": q1, "Qtc2": q2, "K_at_Qtc1": up[0].K,
            "Qtc2_kind": down[-1].kind,
            "dominant": dominant, "beyond": beyond,
            "S_vanishes": vanish[0]["Qt"] if vanish else None, "checks": checks,
            "resolution": resolution, "d_p": material.d_p,
            "runtime_s": time.perf_counter() - t0}


def _arrays(chiefs, d_p):
    Q = np.array([c.Qt for c in chiefs])
    lam = np.array([2 * np.pi / c.S.K for c in chiefs])
    mm = lam * np.array([c.H_over_dp for c in chiefs]) * d_p * 1e3
    return Q, lam, mm


def plot(data, path):
    fig, axes = figure(ncols=2, width=5.0, height=4.2)
    Q, lam, mm = _arrays(data["dominant"], data["d_p"])
    for ax, y, label in ((axes[0, 0], lam, r"$\lambda_x / H$"), (axes[0, 1], mm, r"$\lambda_x$ (mm)")):
        ax.plot(Q, y, "k-", marker=".", ms=4, label="dominant S chief")
        if data["beyond"]:
            Qb, lb, mb = _arrays(data["beyond"], data["d_p"])
            yb = lb if y is lam else mb
            ax.plot(np.r_[Q[-1], Qb], np.r_[y[-1], yb], "k--", lw=1.0,
                    label="S chief past $Q_{tc2}$ (not dominant)")
        for name, q in (("$Q_{tc1}$", data["Qtc1"]), ("$Q_{tc2}$", data["Qtc2"])):
            ax.axvline(q, color="C0", lw=0.8)
            ax.text(q, ax.get_ylim()[1], name, color="C0", ha="center", va="bottom", fontsize=8)
        for q in PAPER.values():
            ax.axvline(q, color="m", lw=1.0, ls=":", zorder=3)   # on top of ours, visible
        ax.set_xlabel("$Q_t$")
        ax.set_ylabel(label)
    axes[0, 0].plot([], [], color="m", lw=0.8, ls=":", label="paper's $Q_{tc1}$, $Q_{tc2}$")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Figure 14: wavelength of the stationary mode, $M_t$ = {data['Mt']:g}", y=1.03)
    files.save_figure(fig, path)
    close(fig)


def wavelength_text(data, lam, mm, slope_lo, slope_hi) -> str:
    """How lambda_x/H moves from Q_tc1 to Q_tc2, against the paper's slow-then-sharp rise."""
    d = np.diff(lam)
    way = ("rises monotonically" if np.all(d > 0) else "falls monotonically" if np.all(d < 0)
           else "is not monotonic")
    sharp = slope_lo > 0 and slope_hi > SHARP * slope_lo
    ratio = f"{slope_hi / slope_lo:.0f} times" if slope_lo > 0 else "not comparable:"
    return (f"lambda_x/H {way} from {lam[0]:.3f} (K_x = {data['dominant'][0].S.K:.4f}) at Q_tc1 "
            f"to {lam[-1]:.3f} (K_x = {data['dominant'][-1].S.K:.4f}) at Q_tc2; in millimetres "
            f"({1e3 * data['d_p']:g} mm grains) from {mm[0]:.1f} to {mm[-1]:.1f}. Its slope "
            f"d(lambda/H)/dQ_t is {slope_lo:.4f} near Q_tc1 and {slope_hi:.4f} near Q_tc2 "
            f"({ratio} steeper). Paper: a slow increase, then a sharp one near Q_tc2: "
            + ("yes" if sharp and way == "rises monotonically" else "not")
            + f" (sharp read as a slope ratio above {SHARP:g}).")


def tail_text(data) -> list[str]:
    """What happens at Q_tc2 in ours, against the paper's wavelength growing without bound."""
    if data["S_vanishes"] is None:
        return ["In ours the S maximum does not vanish between Q_tc2 and "
                f"{BRACKETS[-1]:g}; the wavelength stays finite there (K_x = "
                f"{data['dominant'][-1].S.K:.3f} at Q_tc2), not growing without bound as the "
                "paper describes."]
    how = ("their Omega_r cross" if data["Qtc2_kind"] == "crossing" else
           "the switch coincides with a chief merging into K_x = 0")
    finite = data["dominant"][-1].S.K > 0.1
    return [f"At Q_tc2 the L chief takes over from the S chief ({how}) while the S maximum is "
            f"at K_x = {data['dominant'][-1].S.K:.3f}; that maximum vanishes at Q_t = "
            f"{data['S_vanishes']:.2f} (dashed). The paper describes lambda_x growing 'so large "
            "that no waves can be observed' at the transition: "
            + ("not so in ours: the dominant wavelength stays finite up to the switch." if finite
               else "so in ours too: K_x of the S chief is near 0 at the switch.")]


def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = compute(n=12 if quick else 40, check=0 if quick else 5)
    head = ["## Figure 14: wavelength against the energy input", ""]
    if data["missing"]:
        return "\n".join(head + ["**No S crossing or S -> L change found at M_t = 4.75.**"])
    plot(data, out / "fig14_wavelength.png")
    Q, lam, mm = _arrays(data["dominant"], data["d_p"])
    files.write_csv(out / "fig14_wavelength.csv", ["Qt", "K_S", "lambda_over_H", "lambda_mm",
                                                "Omega_r", "error_estimate"],
                 [[c.Qt, c.S.K, lh, lm, c.S.re, c.S.error_estimate]
                  for c, lh, lm in zip(data["dominant"], lam, mm)])
    res = data["resolution"]
    err = max(c.S.error_estimate for c in data["dominant"])
    # Slopes of lambda/H per unit Q_t over the first and the last tenth of the interval.
    k = max(2, len(Q) // 10)
    slope_lo = (lam[k] - lam[0]) / (Q[k] - Q[0])
    slope_hi = (lam[-1] - lam[-1 - k]) / (Q[-1] - Q[-1 - k])
    lines = head + [
        "![fig14](fig14_wavelength.png)",
        "",
        f"Data: `fig14_wavelength.csv` ({len(Q)} points). P{res.degree} on {res.cells} cells; "
        f"{data['runtime_s']:.1f} s. Self-convergence: largest error estimate of Omega_r "
        f"(against {res.cells // 2} cells) {err:.1e}"
        + (f"; K_x of the S chief against {REFERENCE.cells} cells at {len(data['checks'])} "
           f"points: largest difference {max(data['checks']):.1e}." if data["checks"] else "."),
        "",
        "| | paper | ours |",
        "|---|---|---|",
        f"| Q_tc1 (S chief reaches zero) | {PAPER['Qtc1']:g} | {data['Qtc1']:.3f} |",
        f"| Q_tc2 (layer mode takes over) | {PAPER['Qtc2']:g} | {data['Qtc2']:.3f} |",
        "",
        wavelength_text(data, lam, mm, slope_lo, slope_hi),
    ]
    lines += tail_text(data)
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
