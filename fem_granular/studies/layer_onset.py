"""What the unstable layer becomes: the nonlinear (X, Y) layer with its surface moving, past the
onset of the moving-surface stationary mode along M_t = 3 (issue 24's science).

Runs (`fem-granular evolve --dim 2`, on the real PETSc build, each resumed from its own
directory when it exists): one critical wavelength 2 pi / K_c in the box at several Q_t above
the onset Q_tc (from the mode, small amplitude); below the onset from a small and from a large
amplitude; one case on a finer mesh; a box of six critical wavelengths from smooth random noise.

What is measured from each history (never from the linear theory):
- the growth rate of the surface's leading harmonic h_1 as its amplitude grows: a fit of
  d ln h_1/dt = sigma + g h_1^2 over the weakly nonlinear window (sigma the linear rate, g the
  Landau coefficient in these units). g > 0 (growth that speeds up with amplitude) is a
  subcritical bifurcation: no small saturated state exists above onset, and below it a large
  enough perturbation grows while a small one decays, the threshold near sqrt(-sigma / g);
  g < 0 a supercritical one, the state saturating at h_1 ~ sqrt(-sigma / g);
- how the run ends: a steady or periodic state (its amplitude), or a named limit of the model
  (close packing or emptying somewhere in the layer: fem_granular.evolve.layer2d.DensityCheck);
- in the box of six wavelengths, the harmonic n that dominates the surface: the selected
  wavelength L / n against 2 pi / K_c.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from fem_granular.core import SolverError
from fem_granular.core.files import write_json
from fem_granular.studies.verdicts import Verdict

MT = 3.0
# The onset of the moving-surface stationary mode along M_t = 3 (`neutral --Mt 3 --surface
# moving` locates it; its run is part of the scene) is looked up at run time; K_c below is
# only the box's wavenumber when the caller does not give the located one.
NX_PER_WAVE = 8
CELLS = 12
WINDOW = (3e-3, 0.1)          # h_1 range of the Landau fit (past the start, weakly nonlinear)


def cases(Qt_c: float, K_c: float, quick: bool = False) -> dict:
    """name -> the command line of each run (after `evolve --dim 2`)."""
    common = ["--Mt", repr(MT), "--K", repr(K_c), "--cells", str(CELLS), "--tol", "1e-5"]
    one = common + ["--nx", str(NX_PER_WAVE)]
    out = {f"above_{Qt:g}": one + ["--Qt", repr(Qt), "--amplitude", "1e-3", "--t-end", "400"]
           for Qt in ((47.5, 50.0) if quick else (46.0, 47.5, 50.0, 55.0))}
    below = round(Qt_c - 0.64, 2)
    out[f"below_{below:g}_small"] = one + ["--Qt", repr(below), "--amplitude", "0.126",
                                            "--t-end", "200"]
    out[f"below_{below:g}_large"] = one + ["--Qt", repr(below), "--amplitude", "0.42",
                                            "--t-end", "200"]
    if not quick:
        out["above_46_fine"] = (common[:-4] + ["--cells", str(2 * CELLS), "--tol", "1e-5",
                                               "--nx", str(2 * NX_PER_WAVE), "--Qt", "46.0",
                                               "--amplitude", "1e-3", "--t-end", "400"])
        out["box6_50"] = common + ["--waves", "6", "--nx", str(6 * NX_PER_WAVE), "--Qt", "50.0",
                                   "--amplitude", "1e-3", "--perturb", "random", "--seed", "1",
                                   "--t-end", "300"]
    return out


def run_case(argv: list[str], out: Path, timeout: float = 6 * 3600) -> dict:
    """One run through the command line: its record and history. The directory keeps the
    command line it was run with (command.json); a record or checkpoint made by another
    command line is never reused (the run starts again), a checkpoint of this one resumes."""
    out = Path(out)
    cmd = [sys.executable, "-m", "fem_granular.cli", "evolve", "--dim", "2", *argv,
           "--out", str(out), "--json"]
    stamp = out / "command.json"
    same = stamp.exists() and json.loads(stamp.read_text()) == list(argv)
    if not same:
        for name in ("result.json", "checkpoint.npz"):
            (out / name).unlink(missing_ok=True)
        write_json(stamp, list(argv))
    if (out / "checkpoint.npz").exists():
        cmd.append("--resume")
    if not (out / "result.json").exists():
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                              env=dict(os.environ))
        if not (out / "result.json").exists():
            # a run that ends in a named limit of the model still writes its record
            last = (done.stderr.strip().splitlines() or ["no message"])[-1]
            raise SolverError(f"the layer run {out.name} wrote no record "
                              f"(exit {done.returncode}): {last}")
    record = json.loads((out / "result.json").read_text())
    with open(out / "history.csv") as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(out / "history.csv", delimiter=",", skiprows=1, ndmin=2)
    return {"record": record, "history": {h: data[:, i] for i, h in enumerate(header)}}


def landau_fit(history: dict, window=WINDOW) -> dict | None:
    """sigma, g of d ln h_1/dt = sigma + g h_1^2 over the window (least squares on the local
    rates of the history: central differences of ln h_1 between samples), with standard errors,
    or None when the window holds too few samples."""
    t, h = history["t"], history["h_1"]
    keep = (h > window[0]) & (h < window[1])
    idx = np.flatnonzero(keep)
    if idx.size < 12:
        return None
    idx = idx[(idx > 0) & (idx < t.size - 1)]
    rate = (np.log(h[idx + 1]) - np.log(h[idx - 1])) / (t[idx + 1] - t[idx - 1])
    X = np.vstack([np.ones(idx.size), h[idx] ** 2]).T
    coef, res, *_ = np.linalg.lstsq(X, rate, rcond=None)
    dof = max(idx.size - 2, 1)
    s2 = float(np.sum((X @ coef - rate) ** 2)) / dof
    cov = s2 * np.linalg.inv(X.T @ X)
    return {"sigma": float(coef[0]), "g": float(coef[1]),
            "sigma_err": float(math.sqrt(cov[0, 0])), "g_err": float(math.sqrt(cov[1, 1])),
            "samples": int(idx.size), "window": list(window)}


def dominant_harmonic(history: dict, at: float = 0.05) -> dict:
    """In a box of several wavelengths: the surface harmonic n with the largest amplitude when
    the largest first reaches `at` (or at the end), with all amplitudes there."""
    names = sorted((k for k in history if k.startswith("h_")), key=lambda k: int(k[2:]))
    amps = np.vstack([history[k] for k in names])
    top = amps.max(axis=0)
    i = int(np.argmax(top >= at)) if np.any(top >= at) else top.size - 1
    n = int(names[int(np.argmax(amps[:, i]))][2:])
    return {"n": n, "t": float(history["t"][i]),
            "amplitudes": {int(k[2:]): float(a) for k, a in zip(names, amps[:, i])}}


def verdicts(data: dict) -> list[Verdict]:
    """The bifurcation's type from the Landau fits above onset and the two runs below it; the
    wavelength selected against the critical one; the finer mesh against the coarse."""
    out = []
    fits = {k: v["fit"] for k, v in data["runs"].items() if v.get("fit")}
    above = [f for k, f in fits.items() if k.startswith("above") and not k.endswith("fine")]
    if above:
        g = [f["g"] for f in above]
        sub = all(f["g"] > 3 * f["g_err"] for f in above)
        out.append(Verdict("the growth of the surface mode speeds up with its amplitude "
                           "(Landau coefficient g > 0 at every Q_t above onset: subcritical)",
                           None, f"g = {min(g):.3g} ... {max(g):.3g}", sub,
                           "g above 3 standard errors of its fit at every run", "29b"))
    small, large = (data["runs"].get(k) for k in data.get("below", (None, None)))
    if small and large:
        grow_small, grow_large = _rises(small["history"]), _rises(large["history"])
        out.append(Verdict("below onset a small perturbation decays and a large one grows "
                           "(the finite-amplitude instability of a subcritical bifurcation)",
                           None, f"small: {'grows' if grow_small else 'decays'}, large: "
                           f"{'grows' if grow_large else 'decays'}",
                           (not grow_small) and grow_large,
                           "h_1 at the end against at the start, each run", "29c"))
    box = data["runs"].get("box6_50")
    if box:
        sel = dominant_harmonic(box["history"])
        L = box["record"]["L"]
        lam, lam_c = L / sel["n"], 2 * math.pi / data["K_c"]
        out.append(Verdict("from noise, the box of six critical wavelengths selects the critical "
                           "wavelength", lam_c, lam, sel["n"] == 6,
                           "the dominant surface harmonic is n = 6", "29d"))
    fine, coarse = data["runs"].get("above_46_fine"), data["runs"].get("above_46")
    if fine and coarse and fine.get("fit") and coarse.get("fit"):
        a, b = coarse["fit"]["g"], fine["fit"]["g"]
        out.append(Verdict("the Landau coefficient on twice the cells in s and in X", a, b,
                           abs(b - a) <= 0.2 * abs(b), "within 20 %", "29b"))
    return out


def _rises(history: dict) -> bool:
    h = history["h_1"]
    return bool(h[-1] > h[0])


def compute(root: Path, Qt_c: float, K_c: float, quick: bool = False) -> dict:
    """Every run of `cases` under root/<name>, their Landau fits and the selection."""
    runs = {}
    for name, argv in cases(Qt_c, K_c, quick).items():
        r = run_case(argv, Path(root) / name)
        r["fit"] = landau_fit(r["history"])
        r["argv"] = argv
        runs[name] = r
    below = tuple(k for k in runs if k.startswith("below"))
    return {"runs": runs, "Qt_c": Qt_c, "K_c": K_c, "below": below}
