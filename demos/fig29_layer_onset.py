# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Beyond the paper: what the unstable layer becomes
#
# With its free surface moving, the layer's first instability along $M_t = 3$ is the
# stationary short-wave mode (onset $Q_{tc}$, wavenumber $K_c$, from `neutral --surface
# moving`). Here the nonlinear $(X, Y)$ layer (`fem-granular evolve --dim 2`: the equations of
# `forms/` on a box periodic in $X$, the surface moving with the layer) is integrated past the
# onset: one critical wavelength in the box at several $Q_t$ above $Q_{tc}$; below it from a
# small and a large perturbation (also on twice the cells in $s$ and $X$) and from two either
# side of the threshold the Landau fit predicts there; a box of four wavelengths from noise.
# Then the paper's $(5.0, 80.0)$: a box of the wavelength the flat lid's theory says grows
# fastest, from noise. The report shows (a) the surface mode's
# amplitude in time, (b) its growth rate against its amplitude squared (the Landau equation's
# test: a rate that rises with the amplitude is a subcritical bifurcation), (c) the harmonics
# of the four-wavelength box, (d) the surface mode at $(5.0, 80.0)$ against the two linear
# theories, and the last state of one run: $v$, $T^*$, the velocity and the surface.
#
# Run: `.venv/bin/python demos/fig29_layer_onset.py [--out results/]`. The runs take two to
# three hours one after the other the first time (the box of four wavelengths alone over an
# hour; `--quick`: five runs, about twenty minutes); they are kept in `OUT/cache/layer/` and
# resumed, so a repeated run takes seconds. Part of `fem-granular reproduce`.

# +
import math
import shutil
from pathlib import Path

import numpy as np

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import layer_onset as study
from fem_granular.studies import Session, run_scene
from fem_granular.studies.verdicts import claims, table
# -


def plot(data, path):
    K_c = data["K_c"]
    fig, ax = figure(nrows=2, ncols=2, width=5.4, height=4.0)
    (a, b), (c, d) = ax
    for name, r in data["runs"].items():
        h = r["history"]
        if name.startswith(("above", "below", "edge")) and not name.endswith("_fine"):
            # how the run ended, in its own words: "close packing" rather than "failed", and
            # "decays" where the record's criteria leave the outcome undecided
            end = (r["record"].get("cause") or r["record"]["outcome"]).split(" at ")[0]
            if r["record"]["outcome"] != "failed":
                end = "grows" if study.rises(h) else "decays"
            a.semilogy(h["t"], h["h_1"], label=f"{name} ({end})")
        f = r.get("fit")
        if f and name.startswith("above"):
            i = (h["h_1"] > f["window"][0]) & (h["h_1"] < 0.25)
            rate = np.gradient(np.log(h["h_1"][i]), h["t"][i])
            b.plot(h["h_1"][i] ** 2, rate, ".", ms=2, label=name)
            x = np.linspace(0, f["window"][1] ** 2, 20)
            first = not any(line.get_label().startswith("Landau") for line in b.lines)
            b.plot(x, f["sigma"] + f["g"] * x, "k-", lw=0.8,
                   label=None if not first else r"Landau fit $\sigma + g h_1^2$")
    a.set_xlabel("t")
    a.set_ylabel("surface mode $h_1$")
    # room below the curves (they start near 2.5e-4) for a legend that hides none of them
    a.set_ylim(1e-6, 1.0)
    a.legend(fontsize=5.5, ncol=2, loc="lower right")
    b.set_xlabel("$h_1^2$")
    b.set_ylabel(r"$d \ln h_1 / dt$")
    if b.lines:
        b.legend(fontsize=6)
    box = data["runs"].get(study.BOX)
    if box:
        h, w = box["history"], study.BOX_WAVES
        others = [n for n in range(1, 13) if abs(n - w) > 1]
        for n in range(1, 13):
            label = (f"n = {n} (K = {n * K_c / w:.2f})" if abs(n - w) <= 1 else
                     f"n = {others[0]}-{w - 2}, {w + 2}-12" if n == others[0] else None)
            c.semilogy(h["t"], np.maximum(h[f"h_{n}"], 1e-12), lw=2.0 if n == w else 0.7,
                       label=label)
        c.set_xlabel("t")
        c.set_ylabel(f"$h_n$, box of {w} wavelengths")
        c.legend(fontsize=6)
    else:
        c.set_visible(False)
    paper, chief = data["runs"].get("paper_5_80"), data.get("flat_chief")
    if paper and chief:
        h = paper["history"]
        keep = h["t"] > 0
        t, h1 = h["t"][keep], h["h_1"][keep]
        d.semilogy(t, h1, label="the layer (moving surface)")
        # both linear theories from the surface mode's peak (the noise starts it at zero)
        peak = study.decay_of_surface(h)
        moving = paper["record"]["eigenvalue_2d_linear"]["re"]
        tt = np.linspace(peak["t_peak"], t[-1], 100)
        for rate, style, name in ((chief["re"], "r--", "flat lid"), (moving, "k:", "moving")):
            line = peak["peak"] * np.exp(rate * (tt - peak["t_peak"]))
            inside = line < 1.0
            d.semilogy(tt[inside], line[inside], style, lw=0.8,
                       label=f"linear, {name}: {rate:+.3f}")
        floor = 10 * paper["record"]["integrator"]["atol"]
        d.axhline(floor, color="0.5", lw=0.6, label="10 x the absolute tolerance")
        d.set_ylim(max(h1.min(), 1e-12) / 3, 3.0)
        d.set_xlabel("t")
        d.set_ylabel("$h_1$ at (5.0, 80.0)")
        d.legend(fontsize=6)
    else:
        d.set_visible(False)
    fig.suptitle("Figure 29: the (X, Y) layer past the onset, M_t = 3, moving surface")
    fig.tight_layout()
    files.save_figure(fig, path)
    close(fig)


def scene(out: Path, session=None, quick: bool = False) -> str:
    Qt_c, K_c = study.onset()
    session = session if session is not None else Session()
    chief = study.flat_chief(session)
    rates = study.box_linear_rates(session, K_c)
    data = study.compute(out / "cache" / "layer", Qt_c, K_c, quick=quick, flat_chief=chief,
                         box_rates=rates)
    plot(data, out / "fig29_layer_onset.png")
    last = next((r for k, r in data["runs"].items() if k.startswith("above")), None)
    shutil.copyfile(Path(last["record"]["files"]["final_state"]), out / "fig29_last_state.png")
    # the Landau fit only where it is used: one critical wavelength growing from the mode
    rows = [[k, r["record"]["Qt"], r["record"]["L"], str(r["record"]["nx"]),
             str(r["record"]["dofs"]), r["record"]["eigenvalue_2d_linear"]["re"],
             r["record"]["growth_rate_fit"] if r["record"]["growth_rate_fit"] is not None else "-",
             f"{r['fit']['g']:.4g} +- {r['fit']['g_err']:.1g}"
             if r.get("fit") and k.startswith("above") else "-",
             r["record"]["outcome"] + (f": {r['record']['cause']}" if r["record"].get("cause") else ""),
             r["record"]["steps"], r["record"]["runtime_s"]]
            for k, r in data["runs"].items()]
    header = ["run", "Q_t", "L", "nx", "dofs", "Omega (2D linear)", "fitted rate", "Landau g",
              "outcome", "steps", "wall (s)"]
    files.write_csv(out / "fig29_layer_onset.csv", header, rows)
    return "\n".join([
        "## Beyond the paper: what the unstable layer becomes", "",
        "![fig29](fig29_layer_onset.png)", "", "![fig29 last state](fig29_last_state.png)", "",
        f"Onset of the moving-surface stationary mode along M_t = 3: Q_tc = {Qt_c:.4f}, "
        f"K_c = {K_c:.4f} (box L = {2 * math.pi / K_c:.4f}). Runs: P3 on {study.CELLS} cells "
        f"in s, {study.NX_PER_WAVE} cells in X per wavelength (data: `fig29_layer_onset.csv`):",
        "", table(header, rows), "",
        "Outcome `undecided`: the record's criteria call a run decayed only once its norm has "
        "fallen below 1e-3 of its start (docs/reliability.md); figure 29a says which way each "
        "went. `Omega (2D linear)`: the box's eigenvalue nearest the Fourier route's at the "
        "box's fundamental K_x = 2 pi / L (for the box of four wavelengths, K_c / 4).", "",
        *claims("Checked from the histories:", study.verdicts(data))])


if __name__ == "__main__":
    run_scene(scene)
