# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Beyond the paper: the nonlinear evolution of the layer (K_x = 0)
#
# The paper stops at linear theory and conjectures that the unstable base state at
# $(M_t, Q_t) = (5.0, 80.0)$ evolves toward a profile whose solids fraction goes smoothly to
# zero at the surface. Here the full nonlinear, time-dependent 1D equations in the
# Lagrangian mass coordinate (`forms/lagrangian.py`: the surface is $s = 1$ for all time,
# so it moves and mass is conserved) are integrated by PETSc TS (ARKIMEX L2, adaptive)
# from the base state plus its leading $K_x = 0$ mode, at $(5.0, 80.0)$ and at point A
# $(3.0, 19.83)$, to the long-time state. The report puts beside each run the leading
# $K_x = 0$ eigenvalue with the moving surface (`ufl.derivative` of the same residual) and
# with the paper's flat lid, the fitted early rate, the outcome and the final surface
# solids fraction, measured against the conjecture. A second run at $(5.0, 80.0)$ starts
# from a large random perturbation. Last: error against run time of the integrator for a
# few tolerances, against a Richardson-extrapolated fixed-step reference. The study is
# fem_granular.studies.evolution.
#
# Run: `.venv/bin/python demos/fig28_evolution.py [--out results/]` (about 2 minutes on 2
# cores; `--quick` shortens the runs). Part of `fem-granular reproduce`.

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.core.plotting import close, figure
from fem_granular.studies import run_scene
from fem_granular.studies import evolution as study
from fem_granular.studies.verdicts import markdown, table

RUNS = study.RUNS
# Each run directory holds what `fem-granular evolve` writes (checkpoint, XDMF, GIF, the
# history); the report links the images and histories, the rest is there for ParaView.
HELPER_OUTPUTS = ("fig28_evolution/*/*",)
# -


def plot_work_precision(wp, path):
    fig, axes = figure(width=5.0, height=3.8)
    ax = axes[0, 0]
    secs = [r["runtime_s"] for r in wp["rows"]]
    ax.loglog(secs, [r["error"] for r in wp["rows"]], "o-", label="ARKIMEX L2, adaptive")
    for r in wp["rows"]:
        ax.annotate(f"tol {r['tol']:.0e}", (r["runtime_s"], r["error"]), fontsize=7,
                    textcoords="offset points", xytext=(5, 3))
    # room on the right for the last point's label
    ax.set_xlim(min(secs) / 1.5, max(secs) * 2.5)
    ax.axhline(wp["reference_error"], color="0.5", ls=":", label="reference's own error")
    ax.set_xlabel("run time (s)")
    ax.set_ylabel("max error of the final state / amplitude")
    ax.set_title(f"work-precision at A, t in [0, {wp['t_end']:g}]")
    ax.legend(loc="lower left")
    files.save_figure(fig, path)
    close(fig)


def run_row(name, rec, cfg):
    m, f = rec["eigenvalue_moving_surface"], rec["eigenvalue_flat_surface"]
    rel = study.rate_difference(rec, cfg)
    outcome = rec["outcome"] + (f" ({rec.get('cause', '')})" if rec["outcome"] == "failed" else "")
    return [name, f"({cfg.Mt:g}, {cfg.Qt:g})", f"{cfg.perturb} {cfg.amplitude:g}",
            f"{m['re']:.6f} {m['im']:+.6f}i", f"{f['re']:.6f} {f['im']:+.6f}i",
            "-" if rel is None else f"{rec['growth_rate_fit']:.6f}",
            "-" if rel is None else f"{rel:.1e}", outcome,
            f"{rec['final_state']['v_top']:.4f}, {rec['base_state']['v_top']:.4f}",
            str(rec["steps"]), f"{rec['energy_residual_max']:.1e}", f"{rec['mass_drift']:.1e}"]


def scene(out: Path, session=None, quick: bool = False) -> str:
    data = study.compute(out, quick=quick)
    recs, wp = data["records"], data["work_precision"]
    plot_work_precision(wp, out / "fig28_work_precision.png")
    lines = ["## Beyond the paper: nonlinear evolution of the layer at K_x = 0", "",
             table(["run", "(M_t, Q_t)", "start", "Omega moving surface", "Omega flat lid",
                    "fitted rate", "rel. diff.", "outcome", "v(1) at end, base state", "steps",
                    "energy residual", "mass drift"],
                   [run_row(n, r, data["cases"][n]) for n, r in recs.items()]), ""]
    for name in recs:
        lines += [f"![{name} space-time]({RUNS}/{name}/space_time.png)",
                  f"![{name} growth]({RUNS}/{name}/growth.png)", ""]
    lines += ["Histories: " + ", ".join(f"`{RUNS}/{n}/history.csv`" for n in recs) + ".", "",
              "The paper's conjecture (section 3) against the runs, and what they find:", "",
              markdown(study.verdicts(data)), "",
              "The random start's absolute tolerance is "
              f"{recs['B80_random']['integrator']['atol']:.0e}: the tail of its growth curve "
              "below that is not resolved, and its fitted rate is not shown (many modes). The "
              "1D runs answer only for K_x = 0; the conjecture for K_x > 0 modes is not tested "
              "here.", "",
              "![work-precision](fig28_work_precision.png)", "",
              table(["tol", "steps", "run time (s)", "error / amplitude"],
                    [[f"{r['tol']:.0e}", str(r["steps"]), f"{r['runtime_s']:.2f}",
                      f"{r['error']:.2e}"] for r in wp["rows"]]), "",
              f"Reference: fixed steps {wp['n_ref']}, {2 * wp['n_ref']} and {4 * wp['n_ref']} over "
              f"t in [0, {wp['t_end']:g}], Richardson-extrapolated from the two finer (its error, "
              "against the extrapolation from the two coarser: "
              f"{wp['reference_error']:.1e}). P3 on {wp['cells']} cells. Study run time "
              f"{data['runtime_s']:.0f} s."]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
