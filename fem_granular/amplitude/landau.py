r"""The amplitude equations of the critical modes at a stationary onset (fem_granular.amplitude.expansion).

At the onset (Q_tc, K_c) the critical mode phi (wave vector k1 = (K_c, 0), Omega = 0) and its
adjoint a (a^H A = Omega a^H B, the two-sided solve the sensitivities use) fix the amplitude
A of q = A phi + c.c. + ..., phi normalised to a unit surface amplitude (moving surface:
h = 1 + A exp(i K_c X) + c.c., so the surface's first harmonic is h_1 = 2 |A|) or to a unit
largest solids fraction (flat lid). With F the residual at zero rates (R = B q_t + F(q)
near the base state), the expansion to third order gives, for modes A_j at wave vectors
k_j of one length,

    dA_1/dt = sigma1 eps A_1 + mu conj(A_2 A_3) + (g |A_1|^2 + sum_j g(theta_j) |A_j|^2) A_1,

eps = Q_t - Q_tc, sigma1 = dOmega/dQ_t, with, for phi_j the mode rotated to k_j and
D^n F the residual's derivatives in waves (`Expansion.second`, `third`):

* the harmonics: J_k psi = -S, J_k = dF/dq at k, for S = D^2F[phi_a, phi_b] (a != b) or
  D^2F[phi_a, phi_a] / 2, at k = k_a + k_b: the mean flow psi_{1,-1} (k = 0), 2 k1, k1 +- k2;
* g = -a^H N / a^H B phi, N = D^2F[phi, psi_{1,-1}] + D^2F[conj phi, psi_{1,1}]
  + D^3F[phi, phi, conj phi] / 2;
* g(theta) the same with N = D^2F[phi_1, psi_{2,-2}] + D^2F[phi_2, psi_{1,-2}]
  + D^2F[conj phi_2, psi_{1,2}] + D^3F[phi_1, phi_2, conj phi_2];
* mu = -a^H D^2F[conj phi_2, conj phi_3] / a^H B phi at theta = 120, 240 degrees (the
  resonant triad that the layer's lack of up-down symmetry allows).

Singular harmonics are solved bordered, [[J, c], [m^T, 0]], so that the solution carries no
null vector: at k = 0 with the surface moving (a neighbouring base state of another mass is a
steady state: c = the continuity rows' sum, m = the mass; the rows' sum of the right-hand side
vanishes exactly, which `harmonic_residuals` reports), and at |k| = K_c (theta = 60 or 120
degrees: the resonant part is the quadratic coefficient, c = B phi_k, m = a_k^H B).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.sparse
from petsc4py import PETSc

from fem_granular.core import SolverError
from fem_granular.core.options import set_defaults

KSP_PREFIX = "fem_granular_wnl_harmonic_"
# SuperLU pivots (a bordered matrix has a zero diagonal entry); PETSc's own LU does not.
# MUMPS pivots too, where SuperLU is absent.
KSP_OPTIONS = {"ksp_type": "preonly", "pc_type": "lu",
               "pc_factor_mat_solver_type":
                   "superlu" if PETSc.Sys.hasExternalPackage("superlu") else "mumps"}
# |Omega| of the critical pair above this: the point is not an onset of this discretisation
ONSET_TOL = 1e-3
# |k| within this of K_c (relative): a harmonic at the critical circle, solved bordered
RESONANT_TOL = 1e-9


def csr(M) -> scipy.sparse.csr_matrix:
    indptr, indices, values = M.getValuesCSR()
    return scipy.sparse.csr_matrix((values, indices, indptr), shape=M.getSize())


def petsc_matrix(S) -> PETSc.Mat:
    S = S.tocsr()
    S.sort_indices()
    return PETSc.Mat().createAIJ(S.shape, csr=(S.indptr.astype(PETSc.IntType),
                                               S.indices.astype(PETSc.IntType),
                                               S.data.astype(PETSc.ScalarType)),
                                 comm=PETSc.COMM_SELF)


def solve_linear(M: PETSc.Mat, rhs: np.ndarray) -> np.ndarray:
    ksp = PETSc.KSP().create(PETSc.COMM_SELF)
    ksp.setOperators(M)
    set_defaults(ksp, KSP_PREFIX, KSP_OPTIONS)
    b, x = M.createVecLeft(), M.createVecRight()
    b.array[:] = rhs
    ksp.solve(b, x)
    if ksp.getConvergedReason() <= 0:
        raise SolverError(f"the harmonic's linear solve failed (KSP reason "
                          f"{ksp.getConvergedReason()}; options under -{KSP_PREFIX})")
    out = np.array(x.array, dtype=complex)
    ksp.destroy()
    return out


@dataclasses.dataclass
class Critical:
    """The critical pair of the expansion's own pencil at the onset."""
    omega: complex
    phi: np.ndarray          # right vector, normalised (module docstring)
    left: np.ndarray         # left vector a
    Bphi: np.ndarray
    norm: complex            # a^H B phi
    true_residual: float


class Landau:
    """The coefficients at the onset (Mt, Qt_c, K_c) of one Expansion."""

    def __init__(self, expansion, Mt: float, Qt_c: float, K_c: float, material=None,
                 onset: bool = True, state=None):
        self.E = E = expansion
        self.Mt, self.Qt_c, self.K_c = float(Mt), float(Qt_c), float(K_c)
        self.onset = onset          # False: any point (fem_granular.amplitude.growth)
        if state is not None:       # a base state solved already on this mesh
            E.set_base(state)
        else:
            E.base(Mt, Qt_c, material)
        self.B = csr(self._mass_matrix())
        self.crit = self._critical()
        self.residuals: dict[str, float] = {}
        self.rates: dict[str, complex] = {}      # the bordered solves' multipliers

    # ---- the critical pair ---------------------------------------------------------------
    def _mass_matrix(self):
        from fem_granular.core import compat

        M = compat.create_matrix(self.E.B_form)
        compat.assemble_matrix(M, self.E.B_form, self.E.bcs, 0.0)
        return M

    def _critical(self) -> Critical:
        E = self.E
        pairs = E.pairs((self.K_c, 0.0), left=True)
        pair = min(pairs, key=lambda p: abs(p[0])) if self.onset else pairs[0]
        omega, _, vr, vl = pair
        if self.onset and abs(omega) > ONSET_TOL:
            raise SolverError(f"no eigenvalue of the expansion's pencil near zero at (M_t, Q_t, K) "
                              f"= ({self.Mt:g}, {self.Qt_c:g}, {self.K_c:g}): nearest "
                              f"{omega.real:.3e}{omega.imag:+.3e}i; the point is not an onset")
        phi = np.array(vr.array, dtype=complex)
        if E.surface == "moving":
            scale = np.mean(phi[E.index("h")])
        else:
            nu = phi[E.index("nu")]
            scale = nu[np.argmax(np.abs(nu))]
        phi = phi / scale
        # the amplitude's definition (the functional that is one on phi): the resonant
        # harmonics are solved with it zero, so A_j is the surface's (flat lid: the solids
        # fraction's) harmonic at k_j at every order, as the layer's h_1 measures it
        self.gauge = np.zeros(phi.size, complex)
        if E.surface == "moving":
            ih = E.index("h")
            self.gauge[ih] = 1.0 / ih.size
        else:
            self.gauge[E.index("nu")[np.argmax(np.abs(nu))]] = 1.0
        a = np.array(vl.array, dtype=complex)
        Bphi = self.B @ phi
        return Critical(omega=complex(omega), phi=phi, left=a, Bphi=Bphi,
                        norm=complex(np.vdot(a, Bphi)), true_residual=pair.true_residual)

    def rotated(self, q: np.ndarray, theta: float) -> np.ndarray:
        """A field of wave vector k1 turned by theta: (U, W) <- (cos, sin) theta U (W = 0)."""
        E = self.E
        iU, iW = E.index("U"), E.index("W")
        out = q.copy()
        out[iU], out[iW] = math.cos(theta) * q[iU], math.sin(theta) * q[iU]
        return out

    def wave(self, theta: float):
        """(phi_theta, k_theta): the critical mode at angle theta."""
        return (self.rotated(self.crit.phi, theta),
                (self.K_c * math.cos(theta), self.K_c * math.sin(theta)))

    @staticmethod
    def conj(d):
        q, k = d
        return np.conj(q), (-k[0], -k[1])

    # ---- the harmonics ---------------------------------------------------------------------
    def harmonic(self, d1, d2, name: str, shift: float = 0.0, extra=None):
        """(psi, k): J_k psi = -S for the product of d1, d2 (halved when they are one); with
        `shift` (J_k + shift B) psi = -S - extra, the harmonic of a mode that grows
        (fem_granular.amplitude.growth)."""
        E = self.E
        k = (d1[1][0] + d2[1][0], d1[1][1] + d2[1][1])
        S = E.second(d1, d2)
        half = d1[1] == d2[1] and np.array_equal(d1[0], d2[0])
        if half:
            S = S / 2
        if extra is not None:
            S = S + extra
        J = csr(E.jacobian(k))
        if shift:
            J = J + shift * self.B
        rhs = -S
        length = math.hypot(*k)
        border = np.zeros(E.size, complex)
        lam = 0.0
        if length <= RESONANT_TOL * self.K_c and E.surface == "moving":
            # The mean flow is steady up to a neighbouring base state of another mass (the
            # null vector); the layer's mass fixes it: the mean flow gives back the mass the
            # product of the first-order fields holds, m^T psi = -D^2(mass)[d1, d2] (halved
            # with the expansion's factor when d1 = d2).
            border[E.index("nu")] = 1.0                 # the continuity rows' sum
            held = E.mass_second(d1, d2) * (0.5 if half else 1.0)
            psi, lam = self.bordered(J, border, E.mass_vector(), rhs, -held)
            self.residuals[f"{name}: rows' sum of the right-hand side"] = abs(lam)
        elif abs(length - self.K_c) <= RESONANT_TOL * self.K_c:
            theta = math.atan2(k[1], k[0])
            border = self.B @ self.rotated(self.crit.phi, theta)
            psi, lam = self.bordered(J, border, self.gauge, rhs)
        else:
            psi = solve_linear(petsc_matrix(J), rhs)
        res = np.linalg.norm(J @ psi + lam * border - rhs) / max(np.linalg.norm(rhs), 1e-300)
        self.residuals[name] = float(res)
        self.rates[name] = lam
        return psi, k

    def resonant_rate(self, name: str, k):
        """(values, k) of the rate the resonant harmonic `name` drives (lam phi_k per unit
        product of amplitudes), or None off the critical circle."""
        if abs(math.hypot(*k) - self.K_c) > RESONANT_TOL * self.K_c:
            return None
        theta = math.atan2(k[1], k[0])
        return self.rates[name] * self.rotated(self.crit.phi, theta), k

    def bordered(self, J, c, m, rhs, value: complex = 0.0):
        """(psi, lam) of J psi + lam c = rhs, m^T psi = value."""
        n = J.shape[0]
        M = scipy.sparse.bmat([[J, scipy.sparse.csr_matrix(c.reshape(-1, 1))],
                               [scipy.sparse.csr_matrix(m.reshape(1, -1)), None]], format="csr")
        x = solve_linear(petsc_matrix(M), np.concatenate([rhs, [value]]))
        return x[:n], complex(x[n])

    # ---- the coefficients ------------------------------------------------------------------
    def project(self, N: np.ndarray) -> complex:
        """-a^H N / a^H B phi: a term's coefficient in dA_1/dt."""
        return -complex(np.vdot(self.crit.left, N)) / self.crit.norm

    def stripes(self) -> complex:
        E, one = self.E, self.wave(0.0)
        bar = self.conj(one)
        mean = self.harmonic(one, bar, "mean flow (k = 0)")
        second = self.harmonic(one, one, "second harmonic (2 k1)")
        N = E.second(one, mean) + E.second(bar, second) + E.third(one, one, bar) / 2
        return self.project(N)

    def cross(self, theta: float) -> complex:
        """g(theta): the coupling of A_1 to |A_2|^2, A_2 at angle theta."""
        E, one, two = self.E, self.wave(0.0), self.wave(theta)
        bar = self.conj(two)
        mean = self.harmonic(two, bar, "mean flow of mode 2")
        names = (f"k1 - k2 at {math.degrees(theta):g} deg", f"k1 + k2 at {math.degrees(theta):g} deg")
        minus = self.harmonic(one, bar, names[0])
        plus = self.harmonic(one, two, names[1])
        N = (E.second(one, mean) + E.second(two, minus) + E.second(bar, plus)
             + E.third(one, two, bar))
        # At 60 and 120 degrees k1 -+ k2 is critical: that harmonic's resonant part is the
        # rate of the mode there (dA_3/dt = mu conj(A_1 A_2)), second order like the
        # harmonics, so the rate terms' dependence on the state enters at third order.
        for other, name, (_, k) in ((two, names[0], minus), (bar, names[1], plus)):
            rate = self.resonant_rate(name, k)
            if rate is not None:
                N = N + E.mixed(other, rate)
        return self.project(N)

    def hexagons(self) -> complex:
        """mu: the coefficient of conj(A_2 A_3) in dA_1/dt, k2, k3 at 120 and 240 degrees."""
        two, three = self.wave(2 * math.pi / 3), self.wave(4 * math.pi / 3)
        return self.project(self.E.second(self.conj(two), self.conj(three)))
