"""How far the onset moves when a material parameter changes (the sensitivities scene).

(a) The map: along the neutral curve of figure 8 (fem_granular.chiefs.neutral_curve, every
zero with its exact derivatives), dQ_tc/dp = -(dOmega_r/dp) / (dOmega_r/dQ_t) at the chief
(implicit function theorem, valid where dOmega_r/dK_x = 0), checked against the slope of the
computed curve (dQ_tc/dM_t) and against the neutral point re-found at p +- h (central
differences with one Richardson step, core.numerics.central_difference).

(b) The table: dOmega/dp of the leading eigenvalue at A and B (fem_granular.eigen.sensitivity,
left and right eigenvectors) beside central differences of the eigenvalue nearest it.
"""

from __future__ import annotations

import numpy as np

from fem_granular.chiefs import Vanished, follow_zero, neutral_curve
from fem_granular.core import SWEEP_RESOLUTION, Material, Resolution, SolverError, paper
from fem_granular.core.numerics import Stopwatch, central_difference
from fem_granular.diagram import make_search
from fem_granular.eigen import MATERIAL_FIELDS, PARAMS, StabilityProblem, sensitivity
from fem_granular.studies.verdicts import Verdict

MT_VALUES = np.round(np.arange(2.5, 5.5 + 1e-9, 0.25), 10)
MT_QUICK = np.round(np.arange(2.5, 5.5 + 1e-9, 0.5), 10)
QT_GUESS = 12.0
XTOL = 1e-6                  # neutral Q_t by brentq to this
MAP_PARAMS = ("ew", "ep")
FD_H = 0.01                  # step in e_w, e_p for re-finding the neutral point
FD_XTOL = 1e-9
TABLE_POINTS = {"A": (paper.POINT_A, 0.5), "B": (paper.POINT_B, paper.K_DOMINANT_B)}
FD_STEP = 1e-3               # relative step of the table's central differences
LABELS = {"K": "K_x", "Mt": "M_t", "Qt": "Q_t", "ep": "e_p", "ew": "e_w", "phi": "phi'",
          "alpha": "alpha", "vm": "v_m"}
STATIONARY = 1e-8            # |dOmega_r/dK_x| at a converged chief (Newton in K)
REFOUND_REL = 1e-5
TABLE_REL = 1e-6             # tests/eigen/test_sensitivity.py's tolerance


def neutral_map(Mt_values=MT_VALUES, resolution=SWEEP_RESOLUTION, material=Material(),
                fd_rows=2) -> dict:
    """The neutral curve over Mt_values with dQ_tc/dp at every neutral point, and the
    re-found checks on `fd_rows` rows (one per set where possible)."""
    search = make_search(resolution, material)
    with Stopwatch() as clock:
        curve = neutral_curve(search, Mt_values, QT_GUESS, material, xtol=XTOL, derivatives=True)
    rows = []
    for r in curve["rows"]:
        if r["Qt"] is None:
            rows.append({"Mt": r["Mt"], "Qt": None, "set": None})
            continue
        chief = r[r["set"]]
        if chief.dQt is None:       # the newton search always gives them, unless dOmega_r/dQt = 0
            raise SolverError(f"no dQ_tc/dp at the neutral point M_t = {r['Mt']:g}, "
                              f"Q_t = {r['Qt']:.6g} (dOmega_r/dQ_t = 0?)")
        rows.append({"Mt": r["Mt"], "Qt": r["Qt"], "set": r["set"], "K": chief.K,
                     "dOmega_r_dK": chief.dOmega_r["K"], "dOmega_r_dQt": chief.dOmega_r["Qt"],
                     "dQt": {p: chief.dQt[p] for p in ("Mt", *MAP_PARAMS)}})
    return {"rows": rows, "dividing": curve["dividing"], "resolution": resolution,
            "checks": refound(search, rows, material, fd_rows), "runtime_curve_s": clock.seconds}


def refound(search, rows, material, n) -> list[dict]:
    """dQ_tc/dp against the neutral point re-found at p +- FD_H and +- FD_H / 2."""
    found = [r for r in rows if r["Qt"] is not None]
    picks = [of[len(of) // 2] for of in ([r for r in found if r["set"] == s] for s in "LS") if of]
    picks = (picks + [r for r in found if r not in picks])[:n]
    out = []
    for r in picks:
        for p in MAP_PARAMS:
            field = MATERIAL_FIELDS[p]

            def Qt_at(x, r=r, field=field):
                z = follow_zero(search, r["set"], r["Mt"], r["Qt"], material.replace(**{field: x}),
                                K_hint=r["K"] if r["set"] == "S" else None, xtol=FD_XTOL)
                if z is None:
                    raise Vanished
                return z.Qt

            try:
                fd = central_difference(Qt_at, getattr(material, field), FD_H)
            except Vanished:        # the chief vanished at a step: no check there
                fd = None
            out.append({"Mt": r["Mt"], "set": r["set"], "param": p, "exact": r["dQt"][p],
                        "fd": fd})
    return out


def table(points=TABLE_POINTS, resolution=Resolution(), material=Material(), params=PARAMS):
    """Exact derivatives from one two-sided solve per point, and central differences (step
    FD_STEP relative) of the eigenvalue nearest the unperturbed one, each parameter alone."""
    P = StabilityProblem(resolution, material)
    out = {}
    with Stopwatch() as clock:
        for name, ((Mt, Qt), K) in points.items():
            P.base(Mt, Qt, material)
            mode = P.solve(K, left=True)[0]
            exact = sensitivity(P, K, params=params, mode=mode)
            fds = {p: _difference(P, (Mt, Qt), K, material, p, mode.omega) for p in params}
            out[name] = {"Mt": Mt, "Qt": Qt, "K": K, "omega": mode.omega, "exact": exact,
                         "fd": fds}
    return {"points": out, "resolution": resolution, "runtime_s": clock.seconds}


def _difference(P, point, K, material, name, ref):
    args0 = {"K": K, "Mt": point[0], "Qt": point[1]}
    x0 = args0[name] if name in args0 else getattr(material, MATERIAL_FIELDS[name])

    def omega(x):
        args, changed = dict(args0), material
        if name in args:
            args[name] = x
        else:
            changed = material.replace(**{MATERIAL_FIELDS[name]: x})
        P.base(args["Mt"], args["Qt"], changed)
        return min((m.omega for m in P.solve(args["K"])), key=lambda w: abs(w - ref))

    d = central_difference(omega, x0, FD_STEP * abs(x0))
    P.base(*point, material)
    return d


def compute(quick=False, resolution=SWEEP_RESOLUTION, table_resolution=Resolution(),
            material=Material(), session=None) -> dict:
    """Both parts; `quick`: every other M_t and one re-found row. The session is not used
    (the map needs the diagram's search, the table a two-sided StabilityProblem)."""
    with Stopwatch() as clock:
        data = {"map": neutral_map(MT_QUICK if quick else MT_VALUES, resolution, material,
                                   fd_rows=1 if quick else 2),
                "table": table(resolution=table_resolution, material=material)}
    return {**data, "runtime_s": clock.seconds}


def curve_slopes(rows):
    """(M_t, exact dQ_tc/dM_t, difference quotient of the computed curve, its order) at the
    rows whose neighbours are on the same set and equally spaced: the five-point stencil
    (O(h^4)) where two neighbours on each side exist, else the central difference (O(h^2))."""
    out = []
    for i, b in enumerate(rows):
        for width, order in ((2, 4), (1, 2)):
            win = rows[i - width:i + width + 1] if i >= width else []
            if len(win) != 2 * width + 1 or any(r["Qt"] is None or r["set"] != b["set"]
                                                for r in win):
                continue
            h = np.diff([r["Mt"] for r in win])
            if np.ptp(h) > 1e-9:
                continue
            q = [r["Qt"] for r in win]
            d = ((q[0] - 8 * q[1] + 8 * q[3] - q[4]) / (12 * h[0]) if width == 2
                 else (q[2] - q[0]) / (2 * h[0]))
            out.append((b["Mt"], b["dQt"]["Mt"], d, order))
            break
    return out


def rel(a, b) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def table_worst(t) -> float:
    return max(rel(v, d["fd"][p]) for d in t["points"].values() for p, v in d["exact"].items())


def verdicts(data) -> list[Verdict]:
    m = data["map"]
    rows = [r for r in m["rows"] if r["Qt"] is not None]
    out = []
    if rows:
        dK = max(abs(r["dOmega_r_dK"]) for r in rows)
        out.append(Verdict(claim="Stationarity in K_x at the neutral chiefs (the implicit "
                           "function theorem needs dOmega_r/dK_x = 0)", ours=dK,
                           holds=bool(dK <= STATIONARY), rule=f"at most {STATIONARY:g}"))
    for p in MAP_PARAMS:
        vals = [r["dQt"][p] for r in rows]
        if not vals:
            continue
        big = max(rows, key=lambda r: abs(r["dQt"][p]))
        said = LABELS[p] in paper.DESTABILISING
        out.append(Verdict(
            claim=f"Raising {LABELS[p]} lowers the onset: dQ_tc/d{LABELS[p]} < 0 at every "
                  "neutral point", paper="destabilising (section 4, figure 13)" if said else None,
            ours=f"range {min(vals):.3g} to {max(vals):.3g}, largest in size at M_t = "
                 f"{big['Mt']:g} (set {big['set']}, Q_tc = {big['Qt']:.3f})",
            holds=all(v < 0 for v in vals), rule="every dQ_tc/dp < 0"))
    ratio = np.abs([r["dQt"]["ew"] / r["dQt"]["ep"] for r in rows if r["dQt"]["ep"] != 0])
    if ratio.size:
        out.append(Verdict(claim="Per unit change e_p moves the onset farther than e_w",
                           ours=f"{1 / ratio.max():.1f}-{1 / ratio.min():.1f} times as far",
                           holds=bool(ratio.max() < 1),
                           rule="|dQ_tc/de_p| / |dQ_tc/de_w| > 1 over the curve"))
    slopes = curve_slopes(m["rows"])
    step = m["rows"][1]["Mt"] - m["rows"][0]["Mt"] if len(m["rows"]) > 1 else 0.0
    for order, kind in ((4, "five-point"), (2, "central")):
        these = [s for s in slopes if s[3] == order]
        if these:
            w = max(these, key=lambda s: rel(s[1], s[2]))
            out.append(Verdict(
                claim=f"dQ_tc/dM_t by the theorem equals the slope of the computed curve "
                      f"({kind} difference, step {step:g} in M_t, O(h^{order}))",
                ours=f"largest relative difference {rel(w[1], w[2]):.1e} over {len(these)} "
                     f"points (M_t = {w[0]:g}: {w[1]:.5g} against {w[2]:.5g})",
                holds=bool(rel(w[1], w[2]) <= step ** order),
                rule=f"at most h^{order} = {step ** order:.1e}"))
    checked = [c for c in m["checks"] if c["fd"] is not None]
    if m["checks"]:
        worst = max((rel(c["exact"], c["fd"]) for c in checked), default=None)
        missing = len(m["checks"]) - len(checked)
        out.append(Verdict(
            claim="dQ_tc/dp by the theorem equals the neutral point re-found at p +- h",
            ours=("-" if worst is None else f"largest relative difference {worst:.1e}")
                 + (f"; {missing} not re-found (the chief vanished)" if missing else ""),
            holds=None if worst is None else bool(worst <= REFOUND_REL),
            rule=f"within {REFOUND_REL:g} relative at every check"))
    worst = table_worst(data["table"])
    out.append(Verdict(claim="(b) dOmega/dp exact equals its central differences",
                       ours=f"largest relative difference {worst:.1e}",
                       holds=bool(worst < TABLE_REL),
                       rule=f"below {TABLE_REL:g} relative (tests/eigen/test_sensitivity.py)"))
    return out
