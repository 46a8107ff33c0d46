# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Figures 22-24: stripes, squares and hexagons at the free surface
#
# Eq (21) of the paper: the surface pattern of the solids fraction when the dominant mode
# acts in one, two or three horizontal directions,
# $p(v') = \mathrm{Re}\{v_e(1) \sum_j e^{i K (X\cos\theta_j + Z\sin\theta_j)}\}$, with
# $\theta_j$ = 0 (stripes, figure 22), 0 and 90 degrees (squares, figure 23), 0, 60 and 120
# degrees (hexagons, figure 24), at point B, $(M_t, Q_t) = (4.75, 51.31)$, $K = 2.2$, seen
# from above in a round container (nothing is drawn outside it). Dark is dense, bright dilute,
# as in the paper. By isotropy (figures 20-21) the mode is the same in every direction, so one
# eigenvector serves all three patterns: $v_e$ at the free surface $Y = 1$.
#
# Each figure has the paper's two panels: (a) the directions of the superposed perturbations,
# drawn as their wave vectors $\pm K_j$ in the $(K_x, K_z)$ plane (a standing wave is the sum of
# both), and (b) the pattern. The colour bar spans the values $p(v') / |v_e(1)|$ takes in the
# container: $\pm 1$ for stripes, $\pm 2$ for squares, but $-1.5$ to $3$ for hexagons (three
# cosines cannot all be $-1$ at once), so it is fitted to the data, not symmetric.
#
# The report checks the symmetries the superpositions must have (stripes: uniform along Z;
# squares: four-fold; hexagons: six-fold, and not twelve-fold) on the computed fields.
#
# Run: `.venv/bin/python demos/fig22_24_surface.py [--out results/]` (about 5 s; the
# eigenvector is shared with figures 17 and 25-26 in `fem-granular reproduce`).

# +
import math
import time
from pathlib import Path

from fem_granular import patterns
from fem_granular.studies import Session, run_scene
from fem_granular.studies import surface_patterns as sp
from fem_granular.studies.verdicts import markdown

FILES = {"stripes": "fig22_stripes.png", "squares": "fig23_squares.png",
         "hexagons": "fig24_hexagons.png"}
# -


# ## Figures

def plot(data, out: Path):
    e = data["eigenvalue"]
    for name, surf in data["surfaces"].items():
        angles = ", ".join(f"{a:g}" for a in surf.directions)
        a = surf.amplitude
        amp = (f"{a.real:.4f}" if abs(a.imag) <= 1e-10 * abs(a) else
               f"{a.real:.4f} {a.imag:+.4f}i")
        title = (f"Figure {sp.FIGURE[name]}: {name} ({angles} deg) at B, "
                 f"$(M_t, Q_t)$ = ({data['Mt']:g}, {data['Qt']:g}), $K$ = {data['K']:g}\n"
                 f"$\\Omega$ = {e.re:.5f} {e.im:+.5f}i, $v_e(Y{{=}}1)$ = {amp}")
        patterns.render_surface(surf, out / FILES[name], title=title)


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    data = sp.compute(session=session)
    t0 = time.perf_counter()
    plot(data, out)
    t_render = time.perf_counter() - t0
    e = data["eigenvalue"]
    amp = data["surfaces"]["stripes"].amplitude
    lam = 2 * math.pi / data["K"]
    ranges = "; ".join(f"{name} {lo:.3f} to {hi:.3f}" for name, (lo, hi) in
                       ((n, patterns.surface_range(s)) for n, s in data["surfaces"].items()))
    directions = "; ".join(f"{n}: {', '.join(f'{a:g}' for a in s.directions)} deg"
                           for n, s in data["surfaces"].items())
    return "\n".join([
        "## Figures 22-24: surface patterns at point B",
        "",
        "![fig22](fig22_stripes.png) ![fig23](fig23_squares.png) ![fig24](fig24_hexagons.png)",
        "",
        f"Eq (21) with the leading mode at (M_t, Q_t) = ({data['Mt']:g}, {data['Qt']:g}), "
        f"K = {data['K']:g}: Omega = {e.re:.6f} {e.im:+.6f}i (error estimate "
        f"{e.error_estimate:.1e}, drift against {data['cells'] // 2} cells), "
        f"{'standing' if e.im == 0.0 else 'travelling'}; v_e at the free surface "
        + (f"{amp.real:.6f} (imaginary part {abs(amp.imag):.0e}: the standing mode's "
           "eigenvector has one phase, so every superposition is symmetric)"
           if abs(amp.imag) <= 1e-10 * abs(amp) else f"{amp.real:.6f} {amp.imag:+.6f}i")
        + ". Container radius "
        f"{data['radius']:.3f} = {patterns.DEFAULT_RADIUS_WAVELENGTHS:g} wavelengths "
        f"(lambda = {lam:.3f}; hexagon lattice spacing 2 lambda / sqrt 3 = "
        f"{2 * lam / math.sqrt(3):.3f}); values outside it are not drawn. Eigenvector "
        f"{data['runtime_s']:.2f} s (shared with figures 17 and 25-26 in one session), "
        f"rendering {t_render:.2f} s.",
        "",
        "Panels (a) draw the superposed directions as wave vectors +-K_j in the (K_x, K_z) "
        f"plane, theta_j = {directions}. (The paper's caption of figure 22(a) calls the "
        "stripes' perturbation one 'in the Z-direction'; here its wave vector is along X and "
        "its crests run along Z.) Colour bars span the computed range of p(v') / |v_e(1)| over "
        f"the container: {ranges}.",
        "",
        "Symmetries of the computed patterns (relative change of the field under the "
        "operation, over the inner half of the container), and the paper's description:",
        "",
        markdown(sp.verdicts(data)),
        "",
        "The sign of a linear mode is arbitrary: its opposite is the same pattern shifted by "
        "half a wavelength for stripes and squares, while for hexagons it swaps spots and "
        "network. As the paper notes, linear theory does not select among the patterns: any "
        "set of directions superposes with the same growth rate.",
    ])


if __name__ == "__main__":
    run_scene(scene)
