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

from fem_granular import patterns
from fem_granular.core import files
from fem_granular.studies import Session, run_scene
from fem_granular.studies import vertical_patterns as vp
from fem_granular.studies.verdicts import markdown
# -


# ## Figure
#
# One leading eigenvalue with eigenvector per panel, through the Session (an eigenvector
# another scene already computed at the same point and K_x is reused).

def plot(data, path):
    titles = [patterns.panel_title(l, p) for l, p in zip(vp.LETTERS, data["panels"])]
    patterns.render_vertical([p["pattern"] for p in data["panels"]], path, titles=titles,
                             heading=f"Figure 16: $v'$ at A, $(M_t, Q_t)$ = "
                                     f"({data['Mt']:g}, {data['Qt']:g})")


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    res = dict(nx=80, ny=60) if quick else {}
    data = vp.fig16_compute(session=session, **res)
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
        markdown(vp.fig16_verdicts(data)),
    ])


if __name__ == "__main__":
    run_scene(scene)
