"""Error against run time of the (X, Y) layer's integrator, and its run time on 1 and 2 ranks
(issue 24: "error against run time of the 2D integrator; dofs, steps and wall time on 1 and 2
ranks").

`measure` integrates one box (the science runs' mesh, by default one critical wavelength at
M_t = 3 above the moving-surface onset) from its leading mode over t in [0, t_end] at several
tolerances of the adaptive ARKIMEX L2 step, and with fixed steps t_end / n, t_end / 2n,
t_end / 4n; the reference is the Richardson extrapolation (second order) of the two finer
fixed-step runs, and the extrapolation from the two coarser bounds the reference's own error.
It runs on the real PETSc build (dolfinx_mpc): `compute` calls it in a serial child process.
`ranks` runs the command line `evolve --dim 2` under `mpirun -n 1` and `-n 2` and keeps what
each record says of dofs, steps and wall time.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fem_granular.core import Resolution, SolverError
from fem_granular.core.numerics import richardson
from fem_granular.core.petsc_build import mpirun_environment, run_child
from fem_granular.studies.verdicts import Verdict

POINT = (3.0, 50.0)
K_BOX = 2.2710667385104637      # about K_c along M_t = 3 (the science runs' box)
RESOLUTION = Resolution(12, 3, 3.0)
NX = 8
TOLERANCES = (1e-3, 1e-4, 1e-5, 1e-6)
T_END, AMPLITUDE, N_REF = 2.0, 1e-2, 100
RANKS_TOL = 1e-5                # the ranks runs' --tol


def measure(Mt=POINT[0], Qt=POINT[1], K=K_BOX, resolution=RESOLUTION, nx=NX,
            tolerances=TOLERANCES, t_end=T_END, amplitude=AMPLITUDE, n_ref=N_REF) -> dict:
    """In this process (real build): each tolerance's final-state error over the amplitude
    (largest over the dofs), its steps and seconds, against the fixed-step reference."""
    from fem_granular.evolve.layer2d import LayerProblem
    from fem_granular.evolve.layer2d_run import LayerConfig, initial_state, integrate

    P = LayerProblem(2 * math.pi / K, nx, resolution)
    P.base(Mt, Qt)
    omega, vec, _ = P.eigenvalues(nev=2, vectors=True)[0]

    def final(**change):
        cfg = LayerConfig(Mt, Qt, P.length, nx, resolution=resolution, amplitude=amplitude,
                          t_end=t_end, **change)
        t0 = time.perf_counter()
        r = integrate(P, cfg, initial_state(P, cfg, vec), None)
        if r["failure"]:
            raise SolverError(f"the work-precision run {change} failed: {r['failure']}")
        return np.asarray(r["run"].x), time.perf_counter() - t0, r["run"].step

    fixed = [final(fixed_dt=t_end / (k * n_ref)) for k in (1, 2, 4)]
    xs = [f[0] for f in fixed]
    ref = richardson(xs[1], xs[2], ratio=2.0, order=2)
    ref_err = float(np.abs(ref - richardson(xs[0], xs[1], ratio=2.0, order=2)).max() / amplitude)
    rows = []
    for tol in tolerances:
        x, secs, steps = final(tol=tol)
        rows.append({"tol": tol, "error": float(np.abs(x - ref).max() / amplitude),
                     "runtime_s": secs, "steps": steps})
    return {"Mt": Mt, "Qt": Qt, "K": K, "nx": nx, "dofs": P.dofs,
            "resolution": resolution.as_dict(), "omega": [omega.real, omega.imag],
            "t_end": t_end, "amplitude": amplitude, "n_ref": n_ref, "rows": rows,
            "reference_error": ref_err,
            "fixed": [{"dt": t_end / (k * n_ref), "runtime_s": f[1], "steps": f[2]}
                      for k, f in zip((1, 2, 4), fixed)]}


def compute(quick: bool = False, timeout: float = 3600) -> dict:
    """`measure` in a serial child on the real build (quick: the first three tolerances and
    half the reference steps), then `ranks`."""
    argv = [sys.executable, "-m", "fem_granular.studies.layer_work_precision"]
    if quick:
        argv.append("--quick")
    data = run_child(argv, "real", "the layer's work-precision study", timeout)
    data["ranks"] = ranks(t_end=1.0 if quick else 4.0)
    return data


def ranks(t_end: float = 4.0, rank_counts=(1, 2)) -> list[dict]:
    """`evolve --dim 2` on the science runs' box from its mode, under mpirun -n each count:
    dofs, steps, wall time and the last h_1 (the same run, so the same history). Empty when
    mpirun is missing."""
    if shutil.which("mpirun") is None:
        return []
    env = mpirun_environment()
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in rank_counts:
            d = Path(tmp) / f"ranks_{n}"
            argv = ["mpirun", "-n", str(n), sys.executable, "-m", "fem_granular.cli", "evolve",
                    "--dim", "2", "--Mt", repr(POINT[0]), "--Qt", repr(POINT[1]),
                    "--K", repr(K_BOX), "--nx", str(NX), "--cells", str(RESOLUTION.cells),
                    "--amplitude", "1e-3", "--t-end", repr(t_end), "--tol", "1e-5",
                    "--no-images", "--out", str(d), "--json"]
            proc = subprocess.run(argv, env=env, capture_output=True, text=True)
            if proc.returncode != 0:
                tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
                raise SolverError(f"evolve --dim 2 on {n} ranks failed: {tail}")
            rec = json.loads(proc.stdout)
            with open(d / "history.csv") as fh:
                header = fh.readline().strip().split(",")
                last = fh.readlines()[-1].split(",")
            out.append({"ranks": n, "dofs": rec["dofs"], "steps": rec["steps"],
                        "runtime_s": rec["runtime_s"], "t_end": t_end,
                        "h_1": float(last[header.index("h_1")])})
    return out


def verdicts(data) -> list[Verdict]:
    rows = data["rows"]
    errs = [r["error"] for r in rows]
    out = [Verdict("(X, Y) layer, work-precision: the reference's own error lies below every "
                   "run's", None, f"{data['reference_error']:.1e} against at least "
                   f"{min(errs):.2e}", data["reference_error"] < min(errs),
                   "reference error below the smallest run error", "layer integrator"),
           Verdict("(X, Y) layer, work-precision: the error falls as the tolerance does",
                   None, ", ".join(f"{e:.1e}" for e in errs),
                   all(b < a for a, b in zip(errs, errs[1:])),
                   "each tolerance's error below the looser one's", "layer integrator")]
    r = data.get("ranks") or []
    if len(r) == 2:
        a, b = r
        # the adaptive controller's choices follow the round-off of the parallel solves, so
        # the two runs agree to the integration tolerance, not to round-off
        same = abs(a["h_1"] - b["h_1"]) <= RANKS_TOL * abs(a["h_1"])
        out.append(Verdict(f"(X, Y) layer on {b['ranks']} ranks: the same run as on one",
                           a["h_1"], b["h_1"], same,
                           f"h_1 at the end within {RANKS_TOL:g} relative (the tolerance)",
                           "layer integrator"))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m fem_granular.studies.layer_work_precision")
    p.add_argument("--quick", action="store_true")
    a = p.parse_args(argv)
    kw = dict(tolerances=TOLERANCES[:3], n_ref=N_REF // 2) if a.quick else {}
    print(json.dumps(measure(**kw)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
