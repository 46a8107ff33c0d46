"""Which pattern the amplitude equations select near onset: the textbook rules on the
coefficients of fem_granular.amplitude.landau, each stated with its reason.

With dA_1/dt = sigma1 eps A_1 + mu conj(A_2 A_3) + (g |A_1|^2 + g(theta) sum |A_j|^2) A_1
(sigma1 > 0: the mode grows above Q_tc):

* stripes A^2 = -sigma1 eps / g: supercritical (a branch above onset) if g < 0, subcritical
  if g > 0 (the branch lies below onset and is unstable; the cubic order does not saturate);
* squares A^2 = -sigma1 eps / (g + g(90)); with g < 0 stripes are stable against squares when
  g(90)/g > 1, squares against stripes when |g(90)/g| < 1;
* hexagons: a quadratic term mu != 0 (no up-down symmetry) makes them bifurcate
  transcritically, first of all patterns: with g < 0 and g + 2 g(120) < 0, scaled to
  mu~ = mu / sqrt(-g), gamma = g(120)/g, they exist for sigma1 eps > -mu~^2 / (4 (1 + 2 gamma)),
  and are stable up to sigma1 eps = mu~^2 (2 + gamma) / (gamma - 1)^2, above which stripes take
  over from mu~^2 / (gamma - 1)^2 (Ciliberto et al. 1990; Hoyle, Pattern Formation, sec. 5).
  With g > 0 the hexagons appear first but the amplitude they reach is decided beyond cubic
  order.
"""

from __future__ import annotations

import math


def stripes_bifurcation(g: float) -> str:
    return "supercritical" if g < 0 else "subcritical"


def predict(sigma1: float, g: float, g90: float, g120: float, mu: float) -> dict:
    """{"pattern", "bifurcation", "reasons", and where defined the hexagons' range of eps}."""
    reasons = []
    out: dict = {}
    if not sigma1 > 0:
        return {"pattern": "none", "bifurcation": "none",
                "reasons": [f"sigma1 = {sigma1:.4g} is not positive: the mode does not grow "
                            f"through the onset"]}
    stripes = stripes_bifurcation(g)
    reasons.append(f"stripes {stripes}: g = {g:.4g} {'<' if g < 0 else '>'} 0")
    hexagons = abs(mu) > 0.0
    if hexagons:
        reasons.append(f"mu = {mu:.4g} != 0: hexagons bifurcate transcritically, before "
                       f"stripes and squares")
    if g < 0 and hexagons and g + 2 * g120 < 0:
        m2 = mu * mu / -g
        gamma = g120 / g
        eps_a = -m2 / (4 * (1 + 2 * gamma)) / sigma1
        out["hexagons_from"] = eps_a
        if gamma > 1:
            out["hexagons_stable_to"] = m2 * (2 + gamma) / (gamma - 1) ** 2 / sigma1
            out["stripes_stable_from"] = m2 / (gamma - 1) ** 2 / sigma1
        reasons.append(f"with g < 0 and g + 2 g(120) = {g + 2 * g120:.4g} < 0 the hexagons "
                       f"saturate: they exist from eps = {eps_a:.4g}")
        pattern, bifurcation = "hexagons", "transcritical (saturating at cubic order)"
    elif hexagons:
        pattern = "hexagons"
        saturates = g < 0 and g + 2 * g120 < 0
        bifurcation = "transcritical" if saturates else "subcritical (the cubic order does not saturate)"
        if not saturates:
            reasons.append(f"g + 2 g(120) = {g + 2 * g120:.4g}: the hexagons' cubic coefficient "
                           f"{'is not negative' if g + 2 * g120 >= 0 else 'is negative, but g > 0'}")
    elif g < 0:
        ratio = g90 / g
        if ratio > 1:
            pattern = "stripes"
            reasons.append(f"g(90)/g = {ratio:.4g} > 1: stripes stable against squares")
        elif -1 < ratio < 1:
            pattern = "squares"
            reasons.append(f"|g(90)/g| = {abs(ratio):.4g} < 1: squares stable against stripes")
        else:
            pattern = "none stable at cubic order"
            reasons.append(f"g(90)/g = {ratio:.4g} <= -1: squares do not saturate")
        bifurcation = "supercritical"
    else:
        pattern, bifurcation = "stripes", "subcritical (the cubic order does not saturate)"
    out.update({"pattern": pattern, "bifurcation": bifurcation, "reasons": reasons})
    return out


def amplitude_slope(sigma1: float, g: float) -> float | None:
    """dA^2/deps = -sigma1 / g of the stripes' branch (negative: it lies below onset)."""
    if g == 0.0 or not math.isfinite(g):
        return None
    return -sigma1 / g
