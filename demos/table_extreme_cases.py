# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
#       format_version: '1.5'
# ---

# # Stiff and extreme cases
#
# Not a figure of the paper: a survey of where the model and its numerics are pushed hardest,
# so that a user knows what the solvers do there. Dense beds close to close packing (large
# $M_t$, small $Q_t$), very dilute beds (large $Q_t$), nearly elastic and strongly inelastic
# particles ($e_p \to 1$, small $e_p$), a nearly elastic plate ($e_w \to 1$), the exact
# $K_x = 0$ and large $K_x$ up to 20, and very coarse and very fine meshes. Every case either
# converges, with its error estimate (a solve on half the cells), or fails with an error that
# names its cause; where the physics admits no steady base state, the solver says so. The
# cases and their checks: fem_granular.studies.extreme_cases.
#
# Run: `.venv/bin/python demos/table_extreme_cases.py [--out results/]` (about 10 s).

# +
from pathlib import Path

from fem_granular.core import files
from fem_granular.studies import run_scene
from fem_granular.studies import extreme_cases as study
from fem_granular.studies.verdicts import markdown, table

HEADER = ["case", "M_t", "Q_t", "changes", "mesh", "outcome", "H/d_p", "base error est.",
          "Newton (its; v range; T* range)", "leading eigenvalues", "time (s)"]
CSV = ["group", "Mt", "Qt", "changes", "mesh", "status", "H_over_dp", "base_error_estimate",
       "eigenvalues", "reason", "runtime_s"]
# -


def table_row(r):
    head = [r["group"], f"{r['Mt']:g}", f"{r['Qt']:g}", r["changes"], r["mesh"]]
    if r["status"] != "converged":
        return head + [f"**failed**: {r['reason']}", "-", "-", "-", "-", f"{r['runtime_s']:.2f}"]
    nr = r["newton_range"]
    newton = (f"{r['newton']}; v {nr['v_min']:.3g}-{nr['v_max']:.6g}; T* {nr['T_min']:.3g}-"
              f"{nr['T_max']:.3g}")
    return head + ["converged", f"{r['H_over_dp']:.6g}", f"{r['base_error']:.1e}", newton,
                   study.eigen_text(r), f"{r['runtime_s']:.2f}"]


def scene(out: Path, session=None, quick: bool = False) -> str:
    rows = study.compute(quick=quick)
    files.write_csv(out / "table_extreme_cases.csv", CSV,
                    [[r["group"], r["Mt"], r["Qt"], r["changes"], r["mesh"], r["status"],
                      r.get("H_over_dp", ""), r.get("base_error", ""), study.eigen_text(r),
                      r.get("reason", ""), r["runtime_s"]] for r in rows])
    total = sum(r["runtime_s"] for r in rows)
    lines = ["## Stiff and extreme cases", "",
             "Each case converges with its error estimate (base state: drift against half the "
             "cells; eigenvalues: drift against half the cells, see "
             "`fem_granular/eigen/spectrum.py`) or fails with the message the CLI prints. "
             "*Newton range*: extremes of v and T* over every Newton iterate of the solve (the "
             "unknowns are logit v and log T*).", "",
             table(HEADER, [table_row(r) for r in rows]), "",
             f"Data: `table_extreme_cases.csv`; {len(rows)} cases in {total:.1f} s.", "",
             markdown(study.verdicts(rows))]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
