"""Stiff and extreme cases: where the model and its numerics are pushed hardest.

Dense beds close to close packing, very dilute beds, nearly elastic and strongly inelastic
particles, a nearly elastic plate, the exact K_x = 0 and large K_x, very coarse and very fine
meshes. Every case either converges, with its error estimate (a solve on half the cells), or
fails with an error that names its cause; where the physics admits no steady base state
(the paper: not with e_p = e_w = 1, section 4), the solver says so. `verdicts` checks that.
"""

from __future__ import annotations

import dataclasses
import math

from fem_granular.base import BaseStateSolver, error_estimate
from fem_granular.core import InputError, Material, Resolution, SolverError, paper
from fem_granular.core.numerics import Stopwatch
from fem_granular.eigen import Spectrum
from fem_granular.studies.verdicts import Verdict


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
    Case("paper's point A", *paper.POINT_A),
    Case("dense, near close packing", 6.0, 1.0),
    Case("dense, near close packing", 10.0, 5.0),
    Case("dense, beyond the closures", 3.0, 0.003),
    Case("very dilute", 3.0, 300.0),
    Case("very dilute", 2.0, 140.0),
    Case("very dilute, weaker grading", 2.0, 140.0, grading=2.0),
    Case("very dilute", 3.0, 1000.0, K=(0.0,)),
    Case("e_p -> 1", *paper.POINT_A, (("e_p", 0.99),)),
    Case("e_p -> 1", *paper.POINT_A, (("e_p", 0.999),)),
    Case("e_p = 1 (elastic particles)", *paper.POINT_A, (("e_p", 1.0),)),
    Case("small e_p", *paper.POINT_A, (("e_p", 0.3),)),
    Case("small e_p", *paper.POINT_A, (("e_p", 0.05),)),
    Case("e_w -> 1", *paper.POINT_A, (("e_w", 0.97),)),
    Case("e_w = 1 (elastic plate)", *paper.POINT_A, (("e_w", 1.0),)),
    Case("no dissipation at all", *paper.POINT_A, (("e_p", 1.0), ("e_w", 1.0))),
    Case("large K_x", *paper.POINT_A, K=(10.0, 20.0)),
    Case("large K_x", *paper.POINT_B, K=(10.0, 20.0)),
    Case("very coarse mesh", *paper.POINT_A, cells=6),
    Case("very fine mesh", *paper.POINT_A, cells=1536, K=(0.0,)),
)
QUICK = 6                    # --quick: the first six cases


def run_case(case: Case) -> dict:
    """The base state with its self-convergence estimate and the range of v and T* visited
    by every Newton iterate, then the leading eigenvalue at each K_x with its estimate (on
    meshes the eigenproblem accepts, 8 cells and more); a failure recorded with its message."""
    row = {"group": case.group, "Mt": case.Mt, "Qt": case.Qt,
           "changes": ", ".join(f"{k} = {v:g}" for k, v in case.changes) or "-",
           "mesh": f"P{case.degree}, {case.cells} cells, grading {case.grading:g}", "eigen": []}
    with Stopwatch() as clock:
        try:
            material = Material(**dict(case.changes))
            state = BaseStateSolver(case.resolution(), material).solve(case.Mt, case.Qt)
            coarse = BaseStateSolver(case.resolution(max(case.cells // 2, 1)), material)
            est = error_estimate(state, coarse.solve(case.Mt, case.Qt))
            row.update(status="converged", H_over_dp=state.H_over_dp,
                       base_error=max(est["H_rel"], est["v_rel"], est["T_rel"]),
                       newton=state.newton_iterations, newton_range=state.newton_range,
                       imbalance=state.energy_balance()["relative_imbalance"])
        except (InputError, SolverError) as exc:
            row.update(status="failed", reason=str(exc))
        if row["status"] == "converged" and case.cells >= 8:
            spectrum = Spectrum(case.resolution(), material)
            spectrum.set_point(case.Mt, case.Qt)
            for K in case.K:
                try:
                    e = spectrum.leading(K)
                    row["eigen"].append({"K": K, "re": e.re, "im": e.im,
                                         "error_estimate": e.error_estimate})
                except SolverError as exc:
                    row["eigen"].append({"K": K, "failed": str(exc)})
    row["runtime_s"] = clock.seconds
    return row


def compute(cases=CASES, session=None, quick: bool = False) -> list[dict]:
    """One row per case (fresh solvers: each case has its own material and mesh, so the
    session is not used)."""
    return [run_case(c) for c in (cases[:QUICK] if quick else cases)]


def eigen_text(row) -> str:
    parts = [f"K = {e['K']:g}: failed ({e['failed']})" if "failed" in e else
             f"K = {e['K']:g}: {e['re']:.6f}{e['im']:+.6f}i (est. {e['error_estimate']:.0e})"
             for e in row["eigen"]]
    return "; ".join(parts) or "-"


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def verdicts(rows, cases=CASES) -> list[Verdict]:
    done = [r for r in rows if r["status"] == "converged"]
    failed = [r for r in rows if r["status"] == "failed"]
    eig = [e for r in done for e in r["eigen"]]
    estimates = [e["error_estimate"] for e in eig if "failed" not in e]
    out = [Verdict(claim="Every base state converges with its error estimate or fails naming "
                         "its cause", ours=f"{len(done)} converged, {len(failed)} failed",
                   holds=all(_finite(r["base_error"]) and r["base_error"] > 0 for r in done)
                   and all(r["reason"] for r in failed),
                   rule="a finite positive estimate, or a message"),
           Verdict(claim="Every eigenvalue converges with its error estimate or fails naming "
                         "its cause", ours=f"{len(estimates)} converged (estimates up to "
                   f"{max(estimates, default=0.0):.0e}), {len(eig) - len(estimates)} failed",
                   holds=all(_finite(x) for x in estimates)
                   and all(e["failed"] for e in eig if "failed" in e),
                   rule="a finite estimate, or a message"),
           Verdict(claim="Newton stays in the physical range at every iterate (0 < v < v_m, "
                         "T* > 0: the unknowns are logit v and log T*)",
                   ours=f"{len(done)} converged solves checked",
                   holds=all(_in_range(r, c) for r, c in zip(rows, cases)
                             if r["status"] == "converged"),
                   rule="extremes of v and T* over the iterates inside the range")]
    elastic = [r for r, c in zip(rows, cases)
               if {k for k, v in c.changes if v == 1.0} >= set(paper.NO_BASE_STATE_WHEN_ELASTIC)]
    if elastic:
        out.append(Verdict(claim="With e_p = e_w = 1 no steady base state exists",
                           paper="no stable base state (section 4)",
                           ours="; ".join(r.get("reason", "converged") for r in elastic),
                           holds=all(r["status"] == "failed" for r in elastic),
                           rule="the solver refuses, naming the cause"))
    return out


def _in_range(row, case) -> bool:
    nr = row["newton_range"]
    v_m = Material(**dict(case.changes)).v_m
    return 0 < nr["v_min"] <= nr["v_max"] < v_m and 0 < nr["T_min"] <= nr["T_max"]
