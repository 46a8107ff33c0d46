"""What an evolution did: the fitted early growth rate and the long-time outcome.

Both are measured from the history alone (never from the eigenvalue), so comparing them
with the linear theory is a test of the time-dependent code.

Growth rate. In the linear window (perturbation norm between 1e-3 and 10 times its start: above
the absolute tolerance, below nonlinear saturation)
ln N(t) is fitted by a line. A mode of a complex pair gives N(t) = e^(sigma t) g(t) with g
periodic; the maxima of ln N - slope t then recur at one phase of g, every half period, so
a line through those maxima (each refined by a parabola through its three samples) has the
slope sigma exactly: that is the fit when three or more maxima exist.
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


def outcome(t, norm, height, failure: str | None) -> dict:
    """decayed | steady | periodic (with period) | growing | failed (with cause)."""
    t, norm, height = (np.asarray(a, float) for a in (t, norm, height))
    if failure:
        return {"outcome": "failed", "cause": failure}
    n0, n1 = norm[0], norm[-1]
    tail = t >= t[0] + 0.8 * (t[-1] - t[0])
    if n0 > 0 and n1 < 1e-3 * n0:
        return {"outcome": "decayed", "norm_ratio": float(n1 / n0)}
    if n0 == 0 and n1 < 1e-9:
        return {"outcome": "steady", "at": "base state", "norm": float(n1)}
    period = _period(t[tail], height[tail])
    if period is not None:
        return {"outcome": "periodic", "period": period}
    change = float(np.ptp(norm[tail])) / max(n1, 1e-300)
    if change < 1e-3:
        return {"outcome": "steady", "at": "a state away from the base state" if n1 > 1e-6
                else "base state", "norm": float(n1)}
    if n1 > max(n0, 1e-300) and norm[tail][-1] >= norm[tail][0]:
        return {"outcome": "growing", "norm_ratio": float(n1 / max(n0, 1e-300))}
    return {"outcome": "decayed", "norm_ratio": float(n1 / max(n0, 1e-300))}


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
