"""Following one chief's zero across M_t: neutral contours (paper fig 13), re-exported by
fem_granular.chiefs.crossings.

The zero of one chief is followed from the previous M_t's (doubling steps from the guess,
then brentq), the S chief traced locally from the previous K_S (`ChiefSearch.at(local=True)`:
Brent only with the scan search, Newton from the hint with the newton search, each falling
back to the scan); the dividing point of the neutral contour, where the L and S zeros
coincide, is a root along M_t.
"""

from __future__ import annotations

from scipy.optimize import brentq

from fem_granular.core import InputError
from fem_granular.chiefs.crossings import Crossing, Vanished, crossing_at
from fem_granular.chiefs.search import ChiefSearch
from fem_granular.core import Material


# ---- following one chief's zero across M_t (neutral contours, fig 13) ---------------------------
def follow_zero(search: ChiefSearch, which: str, Mt: float, Qt_guess: float,
                material: Material | None = None, K_hint: float | None = None,
                step: float = 5.0, xtol: float = 1e-3, Qt_min: float = 0.5,
                Qt_max: float = 1000.0, derivatives: bool = False) -> Crossing | None:
    """The zero of the `which` ("L" or "S") chief's Omega_r along Q_t at fixed M_t nearest
    Qt_guess: steps of doubling length from the guess (upward while Omega_r < 0: growth
    rates rise with Q_t, paper section 4) until the sign changes, then brentq. The S chief
    is followed locally from K_hint. None if the chief vanishes or the range is left. With
    `derivatives` the Crossing carries dQ_tc/dp and the chief's dOmega_r/dp as
    QtLine.crossings' do (newton search; None with the scan search)."""
    if which not in ("L", "S"):
        raise InputError(f"which must be 'L' or 'S', got {which!r}")
    hint = {"K": K_hint}

    def value(q):
        c = search.at(Mt, q, material, K_hint=hint["K"], local=True, search_S=which == "S")
        if c.S is not None:
            hint["K"] = c.S.K
        chief = c.L if which == "L" else c.S
        if chief is None:
            raise Vanished
        return chief.re

    try:
        q0 = min(max(float(Qt_guess), Qt_min), Qt_max)
        f0 = None
        # Absent at the guess: look for the chief below and above it, farther each time.
        for h in (0.0, step, 2 * step, 4 * step):
            for q in ((q0,) if h == 0.0 else (q0 - h, q0 + h)):
                if f0 is None and Qt_min <= q <= Qt_max:
                    try:
                        f0, q_found = value(q), q
                    except Vanished:
                        pass
        if f0 is None:
            return None
        q0 = q_found
        direction = 1.0 if f0 < 0 else -1.0
        h = step
        while True:
            q1 = min(max(q0 + direction * h, Qt_min), Qt_max)
            if q1 == q0:
                return None                     # the range ends before the sign changes
            try:
                f1 = value(q1)
            except Vanished:
                # The chief does not exist that far: approach the edge of its range.
                if h < xtol:
                    return None
                h *= 0.5
                continue
            if (f1 > 0) != (f0 > 0):
                break
            q0, f0, h = q1, f1, 2 * h
        root = _root(value, q0, f0, q1, f1, xtol)
        c = search.at(Mt, root, material, K_hint=hint["K"], local=True, search_S=which == "S")
    except Vanished:
        return None
    chief = c.L if which == "L" else c.S
    if chief is None:
        return None
    return crossing_at(search, c, chief, root, derivatives)


def _root(value, q0, f0, q1, f1, xtol):
    """The root of `value` between q0 and q1, whose values f0, f1 differ in sign. brentq
    evaluates both ends again, and a chief followed by continuation may give an end a value
    of the other sign there (it depends on the path); bisection on the signs already known
    then finds the root."""
    try:
        return brentq(value, min(q0, q1), max(q0, q1), xtol=xtol)
    except ValueError:
        pass
    while abs(q1 - q0) > xtol:
        mid = 0.5 * (q0 + q1)
        fm = value(mid)
        if (fm > 0) == (f0 > 0):
            q0, f0 = mid, fm
        else:
            q1 = mid
    return 0.5 * (q0 + q1)


def neutral_curve(search: ChiefSearch, Mt_values, Qt_guess: float,
                  material: Material | None = None, xtol: float = 1e-3,
                  derivatives: bool = False) -> dict:
    """Neutral contour over Mt_values: per M_t the zeros of the L and of the S chief
    (followed from the previous M_t's), the neutral Q_t (the lower of the two: both grow
    with Q_t) with its set, and the dividing points where the two zeros coincide (L and S
    equal at Omega_r = 0), located by brentq along M_t. With `derivatives` every row's zeros
    carry dQ_tc/dp and the chief's dOmega_r/dp (follow_zero's; the dividing points' search
    does without)."""
    rows = []
    guess = {"L": float(Qt_guess), "S": float(Qt_guess)}
    K_hint = None

    def zeros(Mt, derivatives=False):
        nonlocal K_hint
        out = {}
        for which in ("L", "S"):
            z = follow_zero(search, which, Mt, guess[which], material,
                            K_hint=K_hint if which == "S" else None, xtol=xtol,
                            derivatives=derivatives)
            out[which] = z
            if z is not None:
                guess[which] = z.Qt
                if which == "S":
                    K_hint = z.K
        return out

    for Mt in Mt_values:
        z = zeros(float(Mt), derivatives)
        found = [c for c in z.values() if c is not None]
        low = min(found, key=lambda c: c.Qt) if found else None
        rows.append({"Mt": float(Mt), "L": z["L"], "S": z["S"],
                     "Qt": low.Qt if low else None, "set": low.set if low else None})
    dividing = []
    for a, b in zip(rows[:-1], rows[1:]):
        if not all(r[w] is not None for r in (a, b) for w in ("L", "S")):
            continue
        da, db = a["L"].Qt - a["S"].Qt, b["L"].Qt - b["S"].Qt
        if (da > 0) == (db > 0):
            continue
        last = {}

        def gap(Mt, a=a, b=b, last=last):
            # Guesses interpolated between the bracketing rows' zeros.
            nonlocal K_hint
            w = (Mt - a["Mt"]) / (b["Mt"] - a["Mt"])
            guess.update({k: (1 - w) * a[k].Qt + w * b[k].Qt for k in ("L", "S")})
            K_hint = (1 - w) * a["S"].K + w * b["S"].K
            z = zeros(Mt)
            last.update(Mt=Mt, z=z)
            if z["L"] is None or z["S"] is None:
                raise Vanished
            return z["L"].Qt - z["S"].Qt

        try:
            Mt_c = brentq(gap, a["Mt"], b["Mt"], xtol=1e-3)
            if last["Mt"] != Mt_c:
                gap(Mt_c)
        except Vanished:
            continue
        z = last["z"]
        dividing.append({"Mt": float(Mt_c), "Qt": 0.5 * (z["L"].Qt + z["S"].Qt),
                         "K_S": z["S"].K, "gap": abs(z["L"].Qt - z["S"].Qt)})
    return {"rows": rows, "dividing": dividing}
