# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Beyond the paper: error against run time of the (X, Y) layer's integrator
#
# The nonlinear layer of figure 29 (`fem-granular evolve --dim 2`) is integrated by PETSc TS
# (ARKIMEX L2, second order, adaptive). Here one box of the figure's runs (one critical
# wavelength at $M_t = 3$, $Q_t = 50$, the same mesh) is integrated from its leading mode over
# $t \in [0, 2]$ at several tolerances, against a reference Richardson-extrapolated from fixed
# steps; the table gives each tolerance's error, steps and wall time. Last, the same command
# on 1 and 2 ranks (`mpirun`): dofs, steps, wall time. The study is
# fem_granular.studies.layer_work_precision.
#
# Run: `.venv/bin/python demos/table08_layer_integrator.py [--out results/]` (a few minutes on
# 2 cores; `--quick`: three tolerances, half the reference steps, shorter rank runs). Part of
# `fem-granular reproduce`.

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.studies import layer_work_precision as study
from fem_granular.studies import run_scene
from fem_granular.studies.verdicts import claims, table
# -


def scene(out: Path, session=None, quick: bool = False) -> str:
    data = study.compute(quick=quick)
    rows = [[f"{r['tol']:g}", r["error"], r["steps"], r["runtime_s"]] for r in data["rows"]]
    rows += [[f"fixed dt = {f['dt']:g}", "-", f["steps"], f["runtime_s"]]
             for f in data["fixed"]]
    header = ["tolerance", "error / amplitude", "steps", "wall (s)"]
    files.write_csv(out / "table08_layer_integrator.csv", header, rows)
    ranks = [[r["ranks"], r["dofs"], r["steps"], r["runtime_s"], r["h_1"]]
             for r in data["ranks"]]
    res = data["resolution"]
    return "\n".join([
        "## Beyond the paper: error against run time of the (X, Y) layer's integrator", "",
        f"(M_t, Q_t) = ({data['Mt']:g}, {data['Qt']:g}), one wavelength at K_x = "
        f"{data['K']:.4f} (Omega = {data['omega'][0]:+.6f}), P{res['degree']} on "
        f"{res['cells']} cells in s, {data['nx']} in X ({data['dofs']} dofs), from the mode "
        f"at amplitude {data['amplitude']:g} to t = {data['t_end']:g}. Error: the largest over "
        "the dofs of the final state's difference from the reference, over the amplitude; "
        f"the reference's own error {data['reference_error']:.1e} (data: "
        "`table08_layer_integrator.csv`):", "", table(header, rows), "",
        "The same command under mpirun (tol 1e-5, t = "
        f"{data['ranks'][0]['t_end']:g}):" if ranks else "mpirun is missing: no rank runs.",
        "", table(["ranks", "dofs", "steps", "wall (s)", "h_1 at the end"], ranks) if ranks
        else "", "", *claims("Checked:", study.verdicts(data))])


if __name__ == "__main__":
    run_scene(scene)
