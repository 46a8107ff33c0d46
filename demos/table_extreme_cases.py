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
# names its cause; where the physics admits no steady base state, the solver says so.
#
# Run: `.venv/bin/python demos/table_extreme_cases.py [--out results/]` (about 10 s).

# +
import dataclasses
import time
from pathlib import Path

from fem_granular.core import files
from fem_granular.base import BaseStateSolver, error_estimate
from fem_granular.core import InputError, SolverError
from fem_granular.core import Material, Resolution
from fem_granular.studies import run_scene
from fem_granular.eigen import Spectrum


@dataclasses.dataclass(frozen=True)
class Case:
    group: str
    Mt: float
    Qt: float
    changes: tuple = ()          # Material changes as (name, value) pairs
    K: tuple = (0.0, 2.0)        # wavenumbers for the eigenproblem
    cells: int = Resolution().cells
    degree: int = Resolution().degree
    grading: float = Resolution().grading

    def resolution(self, cells: int | None = None) -> Resolution:
        return Resolution(self.cells if cells is None else cells, self.degree, self.grading)


CASES = (
    Case("paper's point A", 3.0, 19.83),
    Case("dense, near close packing", 6.0, 1.0),
    Case("dense, near close packing", 10.0, 5.0),
    Case("dense, beyond the closures", 3.0, 0.003),
    Case("very dilute", 3.0, 300.0),
    Case("very dilute", 2.0, 140.0),
    Case("very dilute, weaker grading", 2.0, 140.0, grading=2.0),
    Case("very dilute", 3.0, 1000.0, K=(0.0,)),
    Case("e_p -> 1", 3.0, 19.83, (("e_p", 0.99),)),
    Case("e_p -> 1", 3.0, 19.83, (("e_p", 0.999),)),
    Case("e_p = 1 (elastic particles)", 3.0, 19.83, (("e_p", 1.0),)),
    Case("small e_p", 3.0, 19.83, (("e_p", 0.3),)),
    Case("small e_p", 3.0, 19.83, (("e_p", 0.05),)),
    Case("e_w -> 1", 3.0, 19.83, (("e_w", 0.97),)),
    Case("e_w = 1 (elastic plate)", 3.0, 19.83, (("e_w", 1.0),)),
    Case("no dissipation at all", 3.0, 19.83, (("e_p", 1.0), ("e_w", 1.0))),
    Case("large K_x", 3.0, 19.83, K=(10.0, 20.0)),
    Case("large K_x", 4.75, 51.31, K=(10.0, 20.0)),
    Case("very coarse mesh", 3.0, 19.83, cells=6),
    Case("very fine mesh", 3.0, 19.83, cells=1536, K=(0.0,)),
)
# -


# ## Computation
#
# One row per case: the base state with its self-convergence estimate and the range of $v$
# and $T^*$ visited by every Newton iterate, then the leading eigenvalue at each $K_x$ with
# its error estimate. Failures are caught and recorded with their message.

def run_case(case: Case) -> dict:
    row = {"group": case.group, "Mt": case.Mt, "Qt": case.Qt,
           "changes": ", ".join(f"{k} = {v:g}" for k, v in case.changes) or "-",
           "mesh": f"P{case.degree}, {case.cells} cells, grading {case.grading:g}"}
    t0 = time.perf_counter()
    try:
        material = Material(**dict(case.changes))
        state = BaseStateSolver(case.resolution(), material).solve(case.Mt, case.Qt)
        coarse = BaseStateSolver(case.resolution(max(case.cells // 2, 1)), material)
        est = error_estimate(state, coarse.solve(case.Mt, case.Qt))
        bal = state.energy_balance()
        row.update(status="converged", H_over_dp=state.H_over_dp,
                   base_error=max(est["H_rel"], est["v_rel"], est["T_rel"]),
                   newton=state.newton_iterations, newton_range=state.newton_range,
                   imbalance=bal["relative_imbalance"], eigen=[])
    except (InputError, SolverError) as exc:
        row.update(status="failed", reason=str(exc), eigen=[])
        row["runtime_s"] = time.perf_counter() - t0
        return row
    if case.cells >= 8:
        spectrum = Spectrum(case.resolution(), material)
        spectrum.set_point(case.Mt, case.Qt)
        for K in case.K:
            try:
                e = spectrum.leading(K)
                row["eigen"].append({"K": K, "re": e.re, "im": e.im, "error_estimate": e.error_estimate})
            except SolverError as exc:
                row["eigen"].append({"K": K, "failed": str(exc)})
    row["runtime_s"] = time.perf_counter() - t0
    return row


def compute(cases=CASES):
    return [run_case(c) for c in cases]


def _eigen_text(row):
    parts = []
    for e in row["eigen"]:
        if "failed" in e:
            parts.append(f"K = {e['K']:g}: failed ({e['failed']})")
        else:
            parts.append(f"K = {e['K']:g}: {e['re']:.6f}{e['im']:+.6f}i (est. {e['error_estimate']:.0e})")
    return "; ".join(parts) or "-"


def scene(out: Path, session=None, quick: bool = False) -> str:
    cases = CASES[:6] if quick else CASES
    t0 = time.perf_counter()
    rows = compute(cases)
    total = time.perf_counter() - t0
    csv_rows = []
    lines = ["## Stiff and extreme cases", "",
             "Each case converges with its error estimate (base state: drift against half the cells; "
             "eigenvalues: drift against half the cells, see `fem_granular/spectrum.py`) or fails with "
             "the message the CLI prints. *Newton range*: extremes of v and T* over every Newton "
             "iterate of the solve (0 < v < v_m and T* > 0 always hold: the unknowns are logit v and "
             "log T*).", "",
             "| case | M_t | Q_t | changes | mesh | outcome | H/d_p | base error est. | Newton (its; v range; T* range) | leading eigenvalues | time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["status"] == "converged":
            nr = r["newton_range"]
            newton = f"{r['newton']}; v {nr['v_min']:.3g}-{nr['v_max']:.6g}; T* {nr['T_min']:.3g}-{nr['T_max']:.3g}"
            lines.append(f"| {r['group']} | {r['Mt']:g} | {r['Qt']:g} | {r['changes']} | {r['mesh']} | "
                         f"converged | {r['H_over_dp']:.6g} | {r['base_error']:.1e} | {newton} | "
                         f"{_eigen_text(r)} | {r['runtime_s']:.2f} |")
        else:
            lines.append(f"| {r['group']} | {r['Mt']:g} | {r['Qt']:g} | {r['changes']} | {r['mesh']} | "
                         f"**failed**: {r['reason']} | - | - | - | - | {r['runtime_s']:.2f} |")
        csv_rows.append([r["group"], r["Mt"], r["Qt"], r["changes"], r["mesh"], r["status"],
                         r.get("H_over_dp", ""), r.get("base_error", ""), _eigen_text(r),
                         r.get("reason", ""), r["runtime_s"]])
    files.write_csv(out / "table_extreme_cases.csv",
                 ["group", "Mt", "Qt", "changes", "mesh", "status", "H_over_dp", "base_error_estimate",
                  "eigenvalues", "reason", "runtime_s"], csv_rows)
    lines += ["", f"Data: `table_extreme_cases.csv`; {len(rows)} cases in {total:.1f} s."]
    return "\n".join(lines)


if __name__ == "__main__":
    run_scene(scene)
