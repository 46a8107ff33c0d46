r"""The Landau coefficient of a stripe that grows: the expansion at a point past the onset,
where the mode grows at sigma = Omega > 0, as the (X, Y) layer measures it.

The layer's history gives d ln h_1/dt = sigma + g_h h_1^2 + ... (fem_granular.studies.layer_onset)
at Q_t above Q_tc, where sigma is not small against the harmonics' own rates. The amplitude
equations at the onset (fem_granular.amplitude.landau) are its limit sigma -> 0; here the same
expansion is carried out with the growth kept: with A(t) the surface's first harmonic
(h = 1 + A exp(i K X) + c.c. + O(A^2) harmonics at 0 and 2K only, so h_1 = 2 |A| exactly to
third order) and dA/dt = (sigma + g |A|^2) A,

* second order, the harmonics growing at 2 sigma: (J + 2 sigma B) psi = -S - sigma M, with M
  the rate terms' dependence on the state (`Expansion.mixed`: B(q) q_t is not linear in q);
* third order: (J + 3 sigma B) q3 + g B phi = -N3, N3 the onset's terms plus the rate terms
  M[phi, 2 sigma psi_0] + M[conj phi, 2 sigma psi_2] + M[psi_0, sigma phi] + M[psi_2, sigma
  conj phi] + M2[phi, conj phi; sigma phi] + M2[phi, phi; sigma conj phi] / 2, solved for
  (q3, g) bordered by the gauge (q3 has no surface harmonic at K).

At sigma = 0 this is the onset's solvability in another form (no adjoint: the bordered
system's multiplier is g), which tests compare. `g_h = g / 4` is the coefficient of h_1^2.
"""

from __future__ import annotations

import numpy as np

from fem_granular.amplitude.landau import Landau, csr


def growing_landau(expansion, Mt: float, Qt: float, K: float, material=None) -> dict:
    """{"sigma", "g", "g_h", "residual"} of the stripe at (M_t, Q_t) and wavenumber K: the
    leading eigenpair there grows (or decays) at sigma = Omega (real)."""
    L = Landau(expansion, Mt, Qt, K, material, onset=False)
    E, B = expansion, L.B
    sigma = L.crit.omega.real
    one = L.wave(0.0)
    bar = L.conj(one)
    phi = one[0]

    def rate(d, factor):
        return factor * d[0], d[1]

    # the harmonics grow at 2 sigma, and the rate terms' state dependence drives them too
    zero, two_k = (0.0, 0.0), (2 * K, 0.0)
    psi0, _ = L.harmonic(one, bar, "mean flow (k = 0)", 2 * sigma,
                         sigma * (E.mixed(one, rate(bar, 1.0)) + E.mixed(bar, rate(one, 1.0))))
    psi2, _ = L.harmonic(one, one, "second harmonic (2 k1)", 2 * sigma,
                         sigma * E.mixed(one, rate(one, 1.0)))
    mean, second = (psi0, zero), (psi2, two_k)
    N = E.second(one, mean) + E.second(bar, second) + E.third(one, one, bar) / 2
    N = N + (E.mixed(one, rate(mean, 2 * sigma)) + E.mixed(bar, rate(second, 2 * sigma))
             + E.mixed(mean, rate(one, sigma)) + E.mixed(second, rate(bar, sigma))
             + E.mixed2(one, bar, rate(one, sigma)) + E.mixed2(one, one, rate(bar, sigma)) / 2)
    J = csr(E.jacobian((K, 0.0))) + 3 * sigma * B
    q3, g = L.bordered(J, B @ phi, L.gauge, -N)
    residual = np.linalg.norm(J @ q3 + g * (B @ phi) + N) / np.linalg.norm(N)
    return {"sigma": sigma, "g": g.real, "g_h": g.real / 4, "imag": g.imag,
            "residual": float(residual), "omega": L.crit.omega}
