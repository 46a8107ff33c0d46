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

from fem_granular import patterns
from fem_granular.studies import Session, run_scene
from fem_granular.studies import vertical_patterns as vp
from fem_granular.studies.verdicts import markdown
# -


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


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    res = dict(nx=80, ny=60) if quick else {}
    data = vp.fig25_compute(session=session, **res)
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
        "The paper's statements (section 6), checked on the eigenvector (in a column the signs "
        "of v', V', T' are those of v_e, V_e, T_e; fractions weighted by |v_e|):",
        "",
        markdown(vp.fig25_verdicts(data)),
    ])


if __name__ == "__main__":
    run_scene(scene)
