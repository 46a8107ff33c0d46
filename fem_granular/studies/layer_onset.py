"""What the unstable layer becomes: the nonlinear (X, Y) layer with its surface moving, past the
onset of the moving-surface stationary mode along M_t = 3 (issue 24's science).

Runs (`fem-granular evolve --dim 2`, on the real PETSc build, each resumed from its own
directory when it exists): one critical wavelength 2 pi / K_c in the box at several Q_t above
the onset Q_tc (from the mode, small amplitude); below the onset from a small and from a large
amplitude, on the mesh of the other runs and on twice its cells in s and X; a box of four
critical wavelengths from smooth random noise.

What is measured from each history (never from the linear theory):
- the growth rate of the surface's leading harmonic h_1 as its amplitude grows: a fit of
  d ln h_1/dt = sigma + g h_1^2 over the weakly nonlinear window (sigma the linear rate, g the
  Landau coefficient in these units). g > 0 (growth that speeds up with amplitude) is a
  subcritical bifurcation: no small saturated state exists above onset, and below it a large
  enough perturbation grows while a small one decays, the threshold near sqrt(-sigma / g);
  g < 0 a supercritical one, the state saturating at h_1 ~ sqrt(-sigma / g);
- how the run ends: a steady or periodic state (its amplitude), or a named limit of the model
  (close packing or emptying somewhere in the layer: fem_granular.evolve.layer2d.DensityCheck);
- in the box of BOX_WAVES wavelengths, the harmonic n that dominates the surface: the selected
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

from fem_granular.chiefs import KSearch, neutral
from fem_granular.core import SWEEP_RESOLUTION, Material, SolverError
from fem_granular.core.files import write_json
from fem_granular.diagram import make_search
from fem_granular.studies.verdicts import Verdict

MT = 3.0
# The onset of the moving-surface stationary mode along M_t = 3 (`neutral --Mt 3 --surface
# moving` locates it; its run is part of the scene) is looked up at run time; K_c below is
# only the box's wavenumber when the caller does not give the located one.
NX_PER_WAVE = 8
CELLS = 12
WINDOW = (3e-3, 0.1)          # h_1 range of the Landau fit (past the start, weakly nonlinear)
BOX_WAVES = 4                 # the issue asks for 4 to 8; the cost grows with the box
BOX = f"box{BOX_WAVES}_50"


def onset() -> tuple[float, float]:
    """Q_tc and K_c of the moving-surface stationary mode along M_t = 3 (the neutral search
    of `fem-granular neutral --surface moving`)."""
    search = make_search(SWEEP_RESOLUTION, Material(), KSearch(K_max=9.0, K_limit=9.0),
                         surface="moving")
    c = neutral(search, MT, np.arange(40.0, 50.01, 1.0)).crossings[0]
    return c.Qt, c.K


def common_argv(K_c: float) -> list[str]:
    """The command line every run here shares (M_t, the box's K, cells in s, tolerance)."""
    return ["--Mt", repr(MT), "--K", repr(K_c), "--cells", str(CELLS), "--tol", "1e-5"]


def cases(Qt_c: float, K_c: float, quick: bool = False) -> dict:
    """name -> the command line of each run (after `evolve --dim 2`)."""
    common = common_argv(K_c)
    one = common + ["--nx", str(NX_PER_WAVE)]
    out = {f"above_{Qt:g}": one + ["--Qt", repr(Qt), "--amplitude", "1e-3", "--t-end", "400"]
           for Qt in ((47.5, 50.0) if quick else (46.0, 47.5, 50.0, 55.0))}
    below = round(Qt_c - 0.64, 2)
    out[f"below_{below:g}_small"] = one + ["--Qt", repr(below), "--amplitude", "0.126",
                                            "--t-end", "200"]
    out[f"below_{below:g}_large"] = one + ["--Qt", repr(below), "--amplitude", "0.42",
                                            "--t-end", "200"]
    if not quick:
        # two starts either side of the threshold sqrt(-sigma / g) the Landau fit predicts
        # there (the small start's h_1 is about 0.26 of its amplitude): the subcritical test
        for side, amplitude in (("lo", "0.174"), ("hi", "0.271")):
            out[f"edge_{below:g}_{side}"] = one + ["--Qt", repr(below), "--amplitude",
                                                   amplitude, "--t-end", "200"]
        # the resolution check on the two runs below onset: there the outcome (decay or growth)
        # hangs on the rates, and the runs are short enough for four times the cells
        fine = common[:-4] + ["--cells", str(2 * CELLS), "--tol", "1e-5",
                              "--nx", str(2 * NX_PER_WAVE)]
        for size in ("small", "large"):
            name = f"below_{below:g}_{size}"
            out[f"{name}_fine"] = fine + out[name][len(one):]
        out[BOX] = common + ["--waves", str(BOX_WAVES), "--nx", str(BOX_WAVES * NX_PER_WAVE),
                             "--Qt", "50.0", "--amplitude", "1e-3", "--perturb", "random",
                             "--seed", "1", "--t-end", "300"]
    return out


PAPER_POINT = (5.0, 80.0)     # the paper's conjecture point (section 3)


def flat_chief(session) -> dict:
    """The flat lid's S chief at PAPER_POINT (the default resolution): K and Omega_r."""
    from fem_granular.chiefs import dispersion

    spectrum = session.spectrum()
    spectrum.set_point(*PAPER_POINT)
    d = dispersion(spectrum, np.arange(0.0, 4.0001, 0.1))
    S = next((c for c in d.chiefs if c.set == "S"), None)
    if S is None:
        raise SolverError(f"no S chief at {PAPER_POINT} on K_x in [0, 4] (flat lid)")
    return {"K": float(S.K), "re": float(S.re), "im": float(S.im)}


def box_linear_rates(session, K_c: float, Qt: float = 50.0) -> dict:
    """The moving surface's leading Omega_r at each harmonic n K_c / BOX_WAVES the box holds
    (n = 1 .. 2 BOX_WAVES): what linear theory says the box of noise selects."""
    return {n: float(session.leading(MT, Qt, n * K_c / BOX_WAVES, surface="moving").re)
            for n in range(1, 2 * BOX_WAVES + 1)}


def paper_case(K_flat: float) -> list[str]:
    """At the paper's (5.0, 80.0): a box of the wavelength the flat lid's theory says grows
    fastest (its S chief), from smooth random noise of a finite amplitude."""
    return ["--Mt", repr(PAPER_POINT[0]), "--Qt", repr(PAPER_POINT[1]), "--K", repr(K_flat),
            "--cells", str(CELLS), "--tol", "1e-5", "--nx", str(NX_PER_WAVE), "--amplitude",
            "0.05", "--perturb", "random", "--seed", "1", "--t-end", "60"]


def decay_of_surface(history: dict, floor: float = 0.0) -> dict:
    """The surface harmonic h_1 at its largest and at the end, and its decay rate from the
    peak until it falls below `floor` (ten times the run's absolute tolerance: below that the
    step control does not resolve it): a line through ln h_1 at its local maxima (a damped
    oscillation's envelope), or through every sample where there are fewer than three."""
    t, h = history["t"], history["h_1"]
    i0 = int(np.argmax(h))
    after = np.flatnonzero((np.arange(h.size) >= i0) & (h > floor))
    last = int(after[-1]) if after.size else i0
    if last - i0 < 2:
        raise SolverError("the surface mode never decays above the resolved floor: no rate")
    peaks = [i for i in range(max(i0, 1), last) if h[i] > h[i - 1] and h[i] >= h[i + 1]]
    use = np.array(peaks if len(peaks) >= 3 else range(i0, last + 1))
    rate = float(np.polyfit(t[use], np.log(h[use]), 1)[0])
    return {"peak": float(h[i0]), "t_peak": float(t[i0]), "end": float(h[-1]),
            "t_end": float(t[-1]), "rate": rate, "t_floor": float(t[last]),
            "envelope": len(peaks) >= 3}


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
        grow_small, grow_large = rises(small["history"]), rises(large["history"])
        out.append(Verdict("below onset a small perturbation decays and a large one grows "
                           "(the finite-amplitude instability of a subcritical bifurcation)",
                           None, f"small: {'grows' if grow_small else 'decays'}, large: "
                           f"{'grows' if grow_large else 'decays'}",
                           (not grow_small) and grow_large,
                           "h_1 at the end against at the start, each run", "29c"))
    box = data["runs"].get(BOX)
    if box:
        sel = dominant_harmonic(box["history"])
        L = box["record"]["L"]
        lam, lam_c = L / sel["n"], 2 * math.pi / data["K_c"]
        out.append(Verdict(f"from noise, the box of {BOX_WAVES} critical wavelengths selects the "
                           "critical wavelength", lam_c, lam, sel["n"] == BOX_WAVES,
                           f"the dominant surface harmonic is n = {BOX_WAVES}", "29c"))
        rates = data.get("box_rates")
        if rates:
            fastest = max(rates, key=rates.get)
            out.append(Verdict(
                "the box selects the harmonic that grows fastest by the moving-surface linear "
                "theory (" + ", ".join(f"n = {n}: {r:+.4f}" for n, r in sorted(rates.items())
                                       if abs(n - fastest) <= 1) + ")",
                fastest, sel["n"], sel["n"] == fastest, "the same n", "29c"))
    out += threshold_verdicts(data)
    paper = data["runs"].get("paper_5_80")
    chief = data.get("flat_chief")
    if paper and chief:
        floor = 10 * paper["record"]["integrator"]["atol"]
        d = decay_of_surface(paper["history"], floor)
        moving = paper["record"]["eigenvalue_2d_linear"]
        out.append(Verdict(
            f"at the paper's (5.0, 80.0), in a box of the flat lid's fastest wavelength (its S "
            f"chief grows at {chief['re']:+.4f} at K_x = {chief['K']:.4f}), the layer with its "
            "surface moving lets the surface mode die out", None,
            f"h_1 {d['peak']:.2e} at t = {d['t_peak']:.3g} -> {d['end']:.2e} at t = "
            f"{d['t_end']:.3g}", d["end"] < 1e-3 * d["peak"],
            "h_1 at the end below 1e-3 of its largest", "29d"))
        out.append(Verdict(
            "there it decays at the moving-surface theory's rate (leading Omega "
            f"{moving['re']:+.4f} {moving['im']:+.4f}i), not grows at the flat lid's",
            moving["re"], d["rate"], abs(d["rate"] - moving["re"]) <= 0.02 * abs(moving["re"]),
            f"{'envelope' if d['envelope'] else 'line'} of ln h_1 from its peak to t = "
            f"{d['t_floor']:.3g} (h_1 above ten times the absolute tolerance, {floor:.1e}), "
            "within 2 %", "29d"))
    for name in data.get("below", ()):
        coarse, fine = data["runs"].get(name), data["runs"].get(f"{name}_fine")
        if not (coarse and fine):
            continue
        a, b = coarse["record"]["growth_rate_fit"], fine["record"]["growth_rate_fit"]
        if a is None or b is None:
            continue
        same = rises(coarse["history"]) == rises(fine["history"])
        out.append(Verdict(f"{name}: the fitted rate on twice the cells in s and in X, and the "
                           "same outcome", a, b, same and abs(b - a) <= 0.2 * abs(b),
                           "within 20 %, both grow or both decay", "29a"))
    return out


def landau_threshold(data: dict) -> dict | None:
    """h_1* = sqrt(-sigma / g) below onset: sigma the small start's fitted rate there, g the
    Landau fit at the lowest Q_t above onset (the nearest one measured)."""
    small = data["runs"].get((data.get("below") or (None,))[0])
    above = sorted(((r["record"]["Qt"], r["fit"]) for k, r in data["runs"].items()
                    if k.startswith("above") and r.get("fit")), key=lambda x: x[0])
    if not (small and above) or small["record"]["growth_rate_fit"] is None:
        return None
    sigma, (Qt_g, fit) = small["record"]["growth_rate_fit"], above[0]
    if sigma >= 0 or fit["g"] <= 0:
        return None
    return {"h": math.sqrt(-sigma / fit["g"]), "sigma": sigma, "g": fit["g"], "Qt_g": Qt_g}


def threshold_verdicts(data: dict) -> list[Verdict]:
    """Every coarse run below onset: starts under the Landau threshold decay, above it grow."""
    th = landau_threshold(data)
    runs = {k: r for k, r in data["runs"].items()
            if k.startswith(("below", "edge")) and not k.endswith("_fine")}
    if th is None or len(runs) < 3:
        return []
    starts = sorted((r["history"]["h_1"][0], rises(r["history"]), k) for k, r in runs.items())
    holds = all(grows == (h0 > th["h"]) for h0, grows, _ in starts)
    ours = "; ".join(f"h_1(0) = {h0:.3g} {'grows' if grows else 'decays'}"
                     for h0, grows, _ in starts)
    return [Verdict(f"below onset the Landau threshold h_1* = sqrt(-sigma / g) = {th['h']:.3g} "
                    f"(sigma = {th['sigma']:.4g} from the small start, g = {th['g']:.3g} fitted "
                    f"at Q_t = {th['Qt_g']:g}) separates the starts that decay from those that "
                    "grow", None, ours, holds, "every start below h_1* decays, above it grows",
                    "29a")]


def rises(history: dict) -> bool:
    """The surface mode ends larger than it started."""
    h = history["h_1"]
    return bool(h[-1] > h[0])


def compute(root: Path, Qt_c: float, K_c: float, quick: bool = False,
            flat_chief: dict | None = None, box_rates: dict | None = None) -> dict:
    """Every run of `cases` under root/<name>, their Landau fits and the selection; with
    `flat_chief` (the flat lid's S chief at PAPER_POINT: K, re) also the run of `paper_case`."""
    runs = {}
    todo = dict(cases(Qt_c, K_c, quick))
    if flat_chief is not None:
        todo["paper_5_80"] = paper_case(flat_chief["K"])
    for name, argv in todo.items():
        r = run_case(argv, Path(root) / name)
        r["fit"] = landau_fit(r["history"])
        r["argv"] = argv
        runs[name] = r
    below = tuple(k for k in runs if k.startswith("below") and not k.endswith("_fine"))
    return {"runs": runs, "Qt_c": Qt_c, "K_c": K_c, "below": below, "flat_chief": flat_chief,
            "box_rates": box_rates}
