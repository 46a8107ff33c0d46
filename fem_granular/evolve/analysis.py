"""What an evolution did: the fitted early growth rate and the long-time outcome.

Both are measured from the history alone (never from the eigenvalue), so comparing them
with the linear theory is a test of the time-dependent code.

Growth rate. In the linear window (perturbation norm between 1e-3 and 10 times its start: above
the absolute tolerance, below nonlinear saturation)
ln N(t) is fitted by a line. A mode of a complex pair gives N(t) = e^(sigma t) g(t) with g
periodic; the maxima of ln N - slope t then recur at one phase of g, every half period, so
a line through those maxima (each refined by a parabola through its three samples) has the
slope sigma exactly: that is the fit when three or more maxima exist.

Outcome. From explicit criteria on the perturbation norm N(t) (departure from the base
state) and its ratio r = N(t_end) / N(0), over a run of duration T (OUTCOME_CRITERIA, stated
in every record):

- `failed`: the integrator or a physical check stopped the run (with its cause).
- `decayed`: r <= DECAYED_BELOW.
- `periodic` (with the period): T >= SETTLING_TIME and the bed height over the last
  TAIL of the run has at least four maxima of equal height (within 2 % of its range).
- `steady`: T >= SETTLING_TIME and N changes by less than STEADY_CHANGE (relative) over the
  last TAIL of the run, with the state away from the base state (r >= GROWN_ABOVE); or,
  for an unperturbed run (N(0) = 0), N stays below BASE_STATE_NORM (`at`: "base state").
- `growing`: r >= GROWN_ABOVE and N still rising over the last TAIL of the run.
- `undecided`: none of these (a run too short to settle, or a perturbation that has neither
  decayed nor grown past the bounds): `reason` says which.
"""

from __future__ import annotations

import math

import numpy as np

LINEAR_WINDOW = (1e-3, 10.0)     # norm / initial norm: the linear regime of the fit


def _refine(t, y, i):
    """Vertex (t, y) of the parabola through samples i - 1, i, i + 1."""
    tt, yy = t[i - 1:i + 2], y[i - 1:i + 2]
    a, b, c = np.polyfit(tt - tt[1], yy, 2)
    if a >= 0:
        return tt[1], yy[1]
    tv = -b / (2 * a)
    return tt[1] + tv, c - b * b / (4 * a)


def fit_growth(t, norm) -> dict:
    """{"rate", "window": [t0, t1], "method": "line" | "maxima", "maxima": n} or rate None."""
    t, norm = np.asarray(t, float), np.asarray(norm, float)
    if norm.size < 5 or not norm[0] > 0:
        return {"rate": None, "window": None, "method": None, "maxima": 0}
    rel = norm / norm[0]
    inside = (rel > LINEAR_WINDOW[0]) & (rel < LINEAR_WINDOW[1])
    end = int(np.argmin(inside)) if not inside.all() else inside.size
    t, y = t[:end], np.log(norm[:end])
    if t.size < 5:
        return {"rate": None, "window": None, "method": None, "maxima": 0}
    slope, icpt = np.polyfit(t, y, 1)
    d = y - slope * t
    peaks = [i for i in range(1, d.size - 1) if d[i - 1] < d[i] >= d[i + 1]]
    if len(peaks) >= 3:
        pts = np.array([_refine(t, d, i) for i in peaks])
        rate = float(np.polyfit(pts[:, 0], pts[:, 1] + slope * pts[:, 0], 1)[0])
        return {"rate": rate, "window": [float(pts[0, 0]), float(pts[-1, 0])],
                "method": "maxima", "maxima": len(peaks)}
    return {"rate": float(slope), "window": [float(t[0]), float(t[-1])], "method": "line",
            "maxima": len(peaks)}


# The outcome's criteria (module docstring); stated in every record as OUTCOME_CRITERIA.
DECAYED_BELOW = 1e-3       # N(t_end) / N(0) at or below: decayed
GROWN_ABOVE = 10.0         # N(t_end) / N(0) at or above: grown (growing, or steady away)
SETTLING_TIME = 10.0       # a steady or periodic state needs a run at least this long
TAIL = 0.2                 # the fraction of the run, at its end, judged for settling
STEADY_CHANGE = 1e-3       # relative change of N over the tail below which N is steady
BASE_STATE_NORM = 1e-9     # an unperturbed run stays at the base state below this norm
OUTCOME_CRITERIA = {
    "decayed_below": DECAYED_BELOW, "grown_above": GROWN_ABOVE,
    "settling_time": SETTLING_TIME, "tail_fraction": TAIL, "steady_change": STEADY_CHANGE,
    "base_state_norm": BASE_STATE_NORM,
    "units": "norm ratio N(t_end)/N(0); times in (H/g)^(1/2)",
}


def outcome(t, norm, height, failure: str | None) -> dict:
    """failed | decayed | periodic | steady | growing | undecided, by the criteria of the
    module docstring; with `norm_ratio` (None for an unperturbed run) and `duration`."""
    t, norm, height = (np.asarray(a, float) for a in (t, norm, height))
    if failure:
        return {"outcome": "failed", "cause": failure}
    duration = float(t[-1] - t[0])
    n0, n1 = float(norm[0]), float(norm[-1])
    ratio = n1 / n0 if n0 > 0 else None
    facts = {"norm_ratio": ratio, "duration": duration}
    settled = duration >= SETTLING_TIME
    tail = t >= t[-1] - TAIL * duration
    short = (f"the run lasted {duration:.6g} < the settling time {SETTLING_TIME:g}, too short "
             "to call the state steady or periodic")
    if ratio is None:
        if not settled:
            return {"outcome": "undecided", "reason": short, **facts}
        if n1 <= BASE_STATE_NORM:
            return {"outcome": "steady", "at": "base state", "norm": n1, **facts}
        return {"outcome": "undecided", "reason": f"an unperturbed run left the base state "
                                                  f"(norm {n1:.3g})", **facts}
    if ratio <= DECAYED_BELOW:
        return {"outcome": "decayed", **facts}
    rising = bool(norm[tail][-1] >= norm[tail][0])
    if settled:
        period = _period(t[tail], height[tail])
        if period is not None:
            return {"outcome": "periodic", "period": period, **facts}
        change = float(np.ptp(norm[tail])) / max(n1, 1e-300)
        if change < STEADY_CHANGE and ratio >= GROWN_ABOVE:
            return {"outcome": "steady", "at": "a state away from the base state", "norm": n1,
                    **facts}
    if ratio >= GROWN_ABOVE and rising:
        return {"outcome": "growing", **facts}
    reason = (f"the norm ratio {ratio:.6g} lies between the bounds {DECAYED_BELOW:g} (decayed) "
              f"and {GROWN_ABOVE:g} (grown)" if DECAYED_BELOW < ratio < GROWN_ABOVE else
              f"the norm grew by {ratio:.6g} but falls over the end of the run")
    return {"outcome": "undecided", "reason": reason + ("" if settled else f"; {short}"),
            **facts}


def _period(t, h) -> float | None:
    """Mean spacing of the maxima of h(t) if there are at least 4 of nearly equal height
    (within 2 % of the oscillation's range) and the oscillation is not round-off."""
    if t.size < 9:
        return None
    rng = float(np.ptp(h))
    if rng < 1e-8 * max(abs(float(np.mean(h))), 1e-300):
        return None
    peaks = [i for i in range(1, h.size - 1) if h[i - 1] < h[i] >= h[i + 1]]
    if len(peaks) < 4:
        return None
    vals = h[peaks]
    if float(np.ptp(vals)) > 0.02 * rng:
        return None
    return float(np.mean(np.diff(t[peaks])))


def relative_error(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300) if math.isfinite(a) and math.isfinite(b) else math.inf
