r"""The linear stability eigenproblem (appendix A, (A1)-(A10)) by Chebyshev collocation.

An independent discretisation of the eigenproblem that fem_granular.eigen.problem solves with
finite elements and SLEPc: strong form instead of weak form, global polynomials in the
physical height Y in [0, 1] instead of Lagrange elements in the mass coordinate s, a dense
generalised eigenproblem (scipy.linalg.eig) instead of shift-and-invert. Shared with the FEM
code: only the coefficient functions (forms.coefficients, with their v-derivatives by
`coefficients.derivative`) and the constitutive relations and boundary terms
(forms.constitutive). The base state is benchmarks/bvp_reference.py (scipy solve_bvp),
interpolated from its collocation solution onto the Chebyshev points.

Perturbations (U, V, v', T')(Y) exp(Omega tau + i K X) of the base state (v0, T0)(Y), C =
d_p/H. With mu = C^(1/2) f2 T0^(1/2), lam = C^(1/2) f9 T0^(1/2), div = i K U + V_Y and
p' = f1'(v0) T0 v' + f1 T' (stress compressive positive, MODEL.md):

    sigma_XX = p' - lam div - 2 mu (i K U - div/3)
    sigma_YY = p' - lam div - 2 mu (V_Y - div/3)
    sigma_XY = -mu (U_Y + i K V)
    Phi'_X   = i K (f3 T0^(1/2) T' + f4 T0^(3/2) v')
    Phi'_Y   = f3 T0^(1/2) T'_Y + f4 T0^(3/2) v'_Y + (f3' T0^(1/2) T0_Y + f4' T0^(3/2) v0_Y) v'
               + (f3 T0_Y / (2 T0^(1/2)) + (3/2) f4 T0^(1/2) v0_Y) T'

and the equations, in divergence form (each flux differentiated by the collocation matrix):

    Omega v'                   = -(v0 div + v0_Y V)                                     (A1)
    Omega (v0/C) U             = -(i K sigma_XX + d/dY sigma_XY)                        (A2)
    Omega (v0/C) V             = -(i K sigma_XY + d/dY sigma_YY) - v'/C                 (A3)
    Omega (3/2)(v0/C^(3/2)) T' = -(3/2)(v0/C^(3/2)) T0_Y V - f1 T0 div / C^(3/2)
                                 - (f5' T0^(3/2) v' + (3/2) f5 T0^(1/2) T') / C^2
                                 + i K Phi'_X + d/dY Phi'_Y                             (A4)

Boundary rows replace the equations' rows at the end points (B row zero there):

    plate, Y = 0:  sigma_XY + k U = 0 (A5, k = constitutive.slip_friction);  V = 0 (A6);
                   Phi'_Y = [d(plate_energy_flux)/dv v' + d(plate_energy_flux)/dT T'] / C (A7)
    top,   Y = 1:  sigma_YY = d(top_pressure)/dv v' (A8);  sigma_XY = 0 (A9);  Phi'_Y = 0 (A10)

The continuity equation keeps all its rows (no boundary condition on v').

Variants (for the paper's table 5): `top="zero_stress"` imposes sigma_YY = 0 at the top (no
force-balance pressure, Richman & Martin's condition linearised), `plate_energy="fixed_flux"`
drops the linearised wall loss in (A7) (Phi'_Y(0) = 0), `plate_energy="fixed_T"` imposes
T'(0) = 0. `surface="free"` adds the surface displacement eta (eta_t = V(1)) and moves the
top conditions to Y = 1 + eta (eta times the base gradients of sigma_YY, of the force-balance
pressure and of Phi_Y): the deformable-surface linearisation of MODEL.md's open question.
`density="PN"` gives equal order for v' (has spurious eigenvalues; for comparison only).

Command line: ``python -m benchmarks.chebyshev_reference`` prints the self-convergence table
at points A and B (see benchmarks/CHEBYSHEV.md).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import scipy.linalg

from benchmarks import bvp_reference
from forms import coefficients as cf
from forms import constitutive as law




bvp = bvp_reference


# ---- Chebyshev collocation on [0, 1] --------------------------------------------------------
def cheb(N):
    """Chebyshev points Y_j = (1 - cos(pi j / N)) / 2, j = 0..N (Y_0 = 0 plate, Y_N = 1 top)
    and the differentiation matrix d/dY on them (Trefethen, Spectral Methods in MATLAB,
    with the negative-sum trick for the diagonal)."""
    j = np.arange(N + 1)
    x = np.cos(np.pi * j / N)
    c = np.where((j == 0) | (j == N), 2.0, 1.0) * (-1.0) ** j
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    # x = 1 - 2 Y: d/dY = -2 d/dx
    return (1.0 - x) / 2.0, -2.0 * D


# ---- base state on the collocation points ---------------------------------------------------
@dataclasses.dataclass
class Base:
    """Base state at heights Y: v0, T0, their Y-derivatives, and C = d_p / H."""

    Y: np.ndarray
    v: np.ndarray
    T: np.ndarray
    v_Y: np.ndarray
    T_Y: np.ndarray
    C: float
    Mt: float
    Qt: float


def base_at(state, Y, p) -> Base:
    """Sample a bvp_reference.BVPState at heights Y. Values come from solve_bvp's
    interpolant (in s, after inverting Y(s)); the derivatives d/ds from the ODE right-hand
    side at those values (bvp_reference.rhs), then d/dY = J d/ds, J = (H/d_p) v0 / M_t."""
    s = state.s_of_Y(Y)
    vals = state.solution.sol(s)
    d = bvp.rhs(s, vals, state.Mt, p)
    h = state.H_over_dp
    J = h * vals[0] / state.Mt
    return Base(Y=np.asarray(Y, float), v=vals[0], T=vals[1], v_Y=J * d[0], T_Y=J * d[1],
                C=1.0 / h, Mt=state.Mt, Qt=state.Qt)


def base_state(Mt, Qt, material=None, guess=None, tol=1e-10):
    """solve_bvp base state. `guess`: a BVPState (warm start), an (s, y) pair, or None: a
    seed from a coarse FEM solution (10 P1 cells), as tests/test_bvp_crosscheck.py does."""
    if material is None:
        from fem_granular.core import Material
        material = Material()
    if guess is None:
        from fem_granular.base import BaseStateSolver
        from fem_granular.core import Resolution
        guess = bvp.seed_from(BaseStateSolver(Resolution(10, 1), material).solve(Mt, Qt))
    return bvp.solve(Mt, Qt, material, guess, tol=tol)


# ---- the operator ---------------------------------------------------------------------------
FIELDS = ("U", "V", "nu", "T")


def _dv(f, v, p):
    return cf.derivative(f, v, p)


def density_interpolation(Y):
    """(N+1) x (N-1) matrix E: values at all N+1 points of the polynomial of degree N-2
    through values at the N-1 interior points (the solids fraction in the P_N - P_(N-2)
    discretisation)."""
    from scipy.interpolate import BarycentricInterpolator
    inner = Y[1:-1]
    return BarycentricInterpolator(inner, np.eye(inner.size))(Y)


def matrices(b: Base, D, K, p, top="force_balance", plate_energy="linearised",
             density="PN-2", surface="fixed"):
    """Dense (A, B) of A q = Omega B q, q = (U, V, v', T') at the N+1 points each
    (density="PN", equal order) or with v' a polynomial of degree N-2 given by its values
    at the N-1 interior points and the continuity equation collocated there
    (density="PN-2", the default: no spurious eigenvalues, see module docstring)."""
    n = b.Y.size
    I = np.eye(n)
    Z = np.zeros((n, n))
    v0, T0, v0Y, T0Y, C = b.v, b.T, b.v_Y, b.T_Y, b.C
    f1, f2, f3, f4, f5, f9 = (f(v0, p) for f in (cf.f1, cf.f2, cf.f3, cf.f4, cf.f5, cf.f9))
    df1, df3, df4, df5 = (_dv(f, v0, p) for f in (cf.f1, cf.f3, cf.f4, cf.f5))
    sqT = np.sqrt(T0)
    mu = np.sqrt(C) * f2 * sqT
    lam = np.sqrt(C) * f9 * sqT
    diag = np.diag
    iK = 1j * K

    # Each quantity is a row block [U, V, nu, T] of n x 4n, acting on the stacked vector.
    def blk(u=Z, v=Z, nu=Z, t=Z):
        return np.hstack([u, v, nu, t]).astype(complex)

    div = blk(u=iK * I, v=D)
    pprime = blk(nu=diag(df1 * T0), t=diag(f1))
    sXX = pprime - diag(lam) @ div - 2 * diag(mu) @ (blk(u=iK * I) - div / 3)
    sYY = pprime - diag(lam) @ div - 2 * diag(mu) @ (blk(v=D) - div / 3)
    sXY = -diag(mu) @ blk(u=D, v=iK * I)
    PhiX = iK * blk(nu=diag(f4 * T0**1.5), t=diag(f3 * sqT))
    PhiY = blk(nu=diag(f4 * T0**1.5) @ D + diag(df3 * sqT * T0Y + df4 * T0**1.5 * v0Y),
               t=diag(f3 * sqT) @ D + diag(0.5 * f3 / sqT * T0Y + 1.5 * f4 * sqT * v0Y))

    cont = -(diag(v0) @ div + blk(v=diag(v0Y)))
    momX = -(iK * sXX + D @ sXY)
    momY = -(iK * sXY + D @ sYY) - blk(nu=I / C)
    energy = (-blk(v=diag(1.5 * v0 / C**1.5 * T0Y)) - diag(f1 * T0 / C**1.5) @ div
              - blk(nu=diag(df5 * T0**1.5), t=diag(1.5 * f5 * sqT)) / C**2
              + iK * PhiX + D @ PhiY)
    A = np.vstack([momX, momY, cont, energy])
    B = np.zeros_like(A)
    B[0:n, 0:n] = diag(v0 / C)
    B[n:2 * n, n:2 * n] = diag(v0 / C)
    B[2 * n:3 * n, 2 * n:3 * n] = I
    B[3 * n:, 3 * n:] = diag(1.5 * v0 / C**1.5)

    # boundary rows
    k0 = law.slip_friction(v0[0], T0[0], C, p)
    e0 = np.zeros(4 * n)
    rows = {}
    rows[0] = sXY[0] + k0 * blk(u=I)[0]                                          # (A5)
    rows[n - 1] = sXY[-1]                                                        # (A9)
    rows[n] = blk(v=I)[0]                                                        # (A6)
    if top == "force_balance":                                                   # (A8)
        rows[2 * n - 1] = sYY[-1] - _dv(law.top_pressure, v0[-1], p) * blk(nu=I)[-1]
    elif top == "zero_stress":
        rows[2 * n - 1] = sYY[-1]
    else:
        raise ValueError(top)
    if plate_energy == "linearised":                                             # (A7)
        dflux_dv = _dv(lambda v, q: law.plate_energy_flux(v, T0[0], b.Qt, q), v0[0], p)
        dflux_dT = _dv(lambda T, q: law.plate_energy_flux(v0[0], T, b.Qt, q), T0[0], p)
        rows[3 * n] = PhiY[0] - blk(nu=dflux_dv * I / C, t=dflux_dT * I / C)[0]
    elif plate_energy == "fixed_flux":
        rows[3 * n] = PhiY[0]
    elif plate_energy == "fixed_T":
        rows[3 * n] = blk(t=I)[0]
    else:
        raise ValueError(plate_energy)
    rows[4 * n - 1] = PhiY[-1]                                                   # (A10)
    for r, row in rows.items():
        A[r] = row
        B[r] = e0
    if surface == "free":
        # Surface displacement eta (last unknown), eta_t = V(1); the top conditions moved
        # to Y = 1 + eta: eta times the base gradients of sigma_YY (-v0/C), of the force
        # balance pressure (through v0_Y) and of Phi_Y (f5 T0^(3/2) / C^2). The base
        # stress is isotropic, so the shear condition and the normal's tilt add nothing.
        col = np.zeros((4 * n, 1), complex)
        A, B = np.hstack([A, col]), np.hstack([B, col])
        dtp = _dv(law.top_pressure, v0[-1], p)
        A[2 * n - 1, -1] = -v0[-1] / C - dtp * v0Y[-1]
        A[4 * n - 1, -1] = law.dissipation(v0[-1], T0[-1], p) / C**2
        kin_A = np.zeros((1, 4 * n + 1), complex)
        kin_A[0, 2 * n - 1] = 1.0
        kin_B = np.zeros((1, 4 * n + 1), complex)
        kin_B[0, -1] = 1.0
        A, B = np.vstack([A, kin_A]), np.vstack([B, kin_B])
    elif surface != "fixed":
        raise ValueError(surface)
    if density == "PN-2":
        E = density_interpolation(b.Y)
        keep_rows = np.r_[0:2 * n, 2 * n + 1:3 * n - 1, 3 * n:A.shape[0]]
        A, B = (np.hstack([M[keep_rows, :2 * n], M[keep_rows, 2 * n:3 * n] @ E,
                           M[keep_rows, 3 * n:]]) for M in (A, B))
    elif density != "PN":
        raise ValueError(density)
    return A, B


def spectrum(b: Base, D, K, p, **variant):
    """Finite eigenvalues, largest real part first, with right eigenvectors."""
    A, B = matrices(b, D, K, p, **variant)
    # Equilibrate rows, then columns, by their largest entry in [A B] (an equivalence
    # transformation: same eigenvalues; eigenvectors rescaled back below). Without it the
    # round-off of QZ grows like N^4 (the second-derivative rows) and reaches 1e-7 in
    # Omega near 0 at N = 96; with it, 1e-12.
    r = 1.0 / np.max(np.abs(np.hstack([A, B])), axis=1)
    A, B = r[:, None] * A, r[:, None] * B
    c = 1.0 / np.max(np.abs(np.vstack([A, B])), axis=0)
    A, B = A * c[None, :], B * c[None, :]
    w, vr = scipy.linalg.eig(A, B)
    vr = c[:, None] * vr
    ok = np.isfinite(w) & (np.abs(w) < 1e8)
    w, vr = w[ok], vr[:, ok]
    order = np.argsort(-w.real)
    return w[order], vr[:, order]


@dataclasses.dataclass
class Leading:
    omega: complex
    change: float          # |Omega(N) - Omega(N + dN)|
    N: int
    runtime_s: float
    candidates: list       # converged eigenvalues, largest real part first


class Solver:
    """Base state once (solve_bvp), eigenproblems at any N and K."""

    def __init__(self, Mt, Qt, material=None, guess=None, tol=1e-10):
        from fem_granular.core import Material
        self.material = material or Material()
        self.p = bvp.params(self.material)
        self.state = base_state(Mt, Qt, self.material, guess, tol)
        self._cache = {}

    def grid(self, N):
        if N not in self._cache:
            Y, D = cheb(N)
            self._cache[N] = (base_at(self.state, Y, self.p), D)
        return self._cache[N]

    def eigenvalues(self, N, K, **variant):
        b, D = self.grid(N)
        return spectrum(b, D, K, self.p, **variant)[0]

    def leading(self, K, N=60, dN=8, rtol=1e-5, **variant):
        """Largest-real-part eigenvalue among those that are converged: present at N and
        N + dN to |difference| <= rtol max(|Omega|, 1e-2)."""
        t0 = time.perf_counter()
        w1 = self.eigenvalues(N, K, **variant)
        w2 = self.eigenvalues(N + dN, K, **variant)
        good = []
        for w in w1:
            d = np.min(np.abs(w2 - w))
            if d <= rtol * max(abs(w), 1e-2):
                good.append((w, d))
        if not good:
            raise RuntimeError("no converged eigenvalue")
        good.sort(key=lambda t: -t[0].real)
        return Leading(omega=complex(good[0][0]), change=float(good[0][1]), N=N,
                       runtime_s=time.perf_counter() - t0, candidates=[g[0] for g in good])


def main():
    """Self-convergence table at A and B, with the FEM leading eigenvalue (default
    resolution, fem_granular.eigen.spectrum) for comparison."""
    from fem_granular.eigen import Spectrum
    cases = [((3.0, 19.83), (0.0, 0.5)), ((4.75, 51.31), (1.0, 2.2))]
    for (Mt, Qt), Ks in cases:
        fem = Spectrum()
        fem.set_point(Mt, Qt)
        t0 = time.perf_counter()
        S = Solver(Mt, Qt, guess=bvp.seed_from(fem.state))
        print(f"(M_t, Q_t) = ({Mt}, {Qt}): solve_bvp base state {time.perf_counter() - t0:.2f} s,"
              f" {S.state.solution.x.size} nodes, H/d_p = {S.state.H_over_dp:.10f}")
        for K in Ks:
            f = fem.leading(K)
            print(f"  K = {K}: FEM (48 cells, degree 3) {f.re:+.12e} {abs(f.im):.12e}i")
            print("     N   Re Omega            |Im Omega|          |change N->N+8|  "
                  "Re - FEM    |Im| - FEM   time (N and N+8)")
            for N in (16, 24, 32, 40, 48, 56, 64, 80, 96):
                try:
                    lead = S.leading(K, N=N)
                except RuntimeError as exc:
                    print(f"   {N:3d}  {exc}")
                    continue
                w = lead.omega
                print(f"   {N:3d}  {w.real:+.12e}  {abs(w.imag):.12e}  {lead.change:.1e}"
                      f"         {w.real - f.re:+.1e}    {abs(w.imag) - abs(f.im):+.1e}"
                      f"     {lead.runtime_s:.2f} s")


if __name__ == "__main__":
    main()
