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

from fem_granular import patterns
from fem_granular.core import Resolution, SolverError, files, paper
from fem_granular.studies import Session, periodic_check, run_scene
from fem_granular.studies import vertical_patterns as vp
from fem_granular.studies.verdicts import markdown
# -


# ## Figure

def plot(data, path):
    titles = [patterns.panel_title(l, p) for l, p in zip(vp.LETTERS, data["panels"])]
    patterns.render_vertical([p["pattern"] for p in data["panels"]], path, titles=titles,
                             heading=f"Figure 17: $v'$ at B, $(M_t, Q_t)$ = "
                                     f"({data['Mt']:g}, {data['Qt']:g})")


# ## The Fourier reduction checked

def _z(w) -> str:
    return f"{w.real:.9f}{w.imag:+.9f}i"


def check_text(chk) -> list[str]:
    rows = ["| X cells | unknowns | 2D eigenvalue nearest the 1D leading | 2D - 1D "
            "| multiplicity |", "|---|---|---|---|---|"]
    for nx, dofs, w, d, m in zip(chk.nx, chk.dofs, chk.nearest_2d, chk.difference,
                                 chk.multiplicity):
        rows.append(f"| {nx} | {dofs} | {w.real:.9f} {w.imag:+.9f}i | {d:.1e} | {m} |")
    harm = ", ".join(f"n = {n}: {v['omega'].real:.6f}{v['omega'].imag:+.6f}i "
                     f"(est. {v['error_estimate']:.0e})" for n, v in chk.one_d.items())
    order = chk.x_order
    return [
        f"Fourier reduction checked at B, K_x = {chk.K:g} (fem_granular.studies."
        f"periodic_check): the eigenproblem on a 2D (X, s) mesh periodic over one wavelength "
        f"(dolfinx_mpc, real PETSc subprocess; same {chk.cells} s-cells, "
        f"P{chk.degree}/P{chk.degree - 1}, Q-elements in X) against the 1D leading eigenvalue "
        f"{_z(chk.omega_1d)} (s-discretisation error estimate {chk.error_1d:.1e}). Base states "
        f"of the two processes: H/d_p {chk.H_2d:.10f} (real) vs {chk.H_1d:.10f} (complex).",
        "",
        *rows,
        "",
        f"X-discretisation error estimate {chk.error_x:.1e} (|2D(nx) - 2D(2 nx)|)"
        + (f", observed X convergence order {order:.1f}" if order is not None else "")
        + f". 1D leading eigenvalues at K = n K_x: {harm}. The 2D leading eigenvalue "
        f"{_z(chk.leading_2d[-1])} is the largest of these (n = {chk.best_n}) to "
        f"{chk.leading_difference[-1]:.1e}. Run time {chk.runtime_s:.1f} s.",
        "",
        markdown([vp.fourier_verdict(chk)]),
    ]


# ## Scene

def scene(out: Path, session: Session, quick: bool = False) -> str:
    res = dict(nx=80, ny=60) if quick else {}
    data = vp.fig17_compute(session=session, **res)
    t0 = time.perf_counter()
    plot(data, out / "fig17_patterns_B.png")
    t_render = time.perf_counter() - t0
    files.write_csv(out / "fig17_profiles.csv", ["K", "Y", "re_v_e", "im_v_e"],
                    patterns.profiles_rows(data["panels"]))
    check_kw = dict(cells=24, nx=6) if quick else dict(cells=Resolution().cells, nx=8)
    try:
        chk = periodic_check.check(data["Mt"], data["Qt"], paper.K_B, session=session,
                                   **check_kw)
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
        "Against the paper's description (section 5); the upper-core phase is that of the "
        "upper core relative to the lower one (0 deg: stacked, 180 deg: above the "
        "neighbouring centre):",
        "",
        markdown(vp.fig17_verdicts(data)),
        "",
        *check_lines,
    ])


if __name__ == "__main__":
    run_scene(scene)
