"""The base state as a first-order boundary-value problem for scipy.integrate.solve_bvp.

An independent discretisation of the same equations as forms.basestate (collocation instead
of finite elements, strong form instead of weak), used by benchmarks/bench_basestate.py for
speed and by tests/test_bvp_crosscheck.py to verify the weak form. Only the coefficient
functions of forms.coefficients and the relations and boundary conditions of
forms.constitutive are shared.

In the mass coordinate s in [0, 1] (s = 0 plate, s = 1 top), with y = height / d_p, the
unknowns are [v, T*, phi, y]:

    d(f1 T)/ds = -M_t,                       i.e. f1'(v) T v_s + f1 T_s = -M_t
    phi = (v/M_t) (f3 T^(1/2) T_s + f4 T^(3/2) v_s)
    dphi/ds = M_t f5 T^(3/2) / v
    dy/ds = M_t / v

The first two lines form a 2x2 linear system for (v_s, T_s). Boundary conditions:
s = 1: f1(v) T = (pi/6) (v/v_m)^(2/3), phi = 0; s = 0: phi = (1 - e_w^2) f3 f6 T^(3/2) - Q_t
(constitutive.plate_energy_flux), y = 0. Then H/d_p = y(1), and Y(s) = y(s) / y(1). The
upward energy flux is -phi.
"""

from __future__ import annotations

import dataclasses
import time
from types import SimpleNamespace

import numpy as np
from scipy.integrate import solve_bvp

from forms import coefficients as cf
from forms import constitutive as law


def params(material) -> SimpleNamespace:
    """The coefficient-function parameters of a fem_granular Material (or any dataclass):
    every field as a float, as Material.bundle(float) gives them to the numpy
    post-processing, so a field added to Material reaches this reference too."""
    return SimpleNamespace(**{f.name: float(getattr(material, f.name))
                              for f in dataclasses.fields(material)})


def df1_dv(v, p):
    """d f1 / dv, by coefficients.derivative (complex step on numpy input)."""
    return cf.derivative(cf.f1, v, p)


def rhs(s, y, Mt, p):
    v, T, phi = y[0], y[1], y[2]
    f1, f1p, f3, f4 = cf.f1(v, p), df1_dv(v, p), cf.f3(v, p), cf.f4(v, p)
    sqT = np.sqrt(T)
    # P = f1(v) T (constitutive.pressure) is linear in T: dP/ds = f1' T v_s + f1 T_s. The
    # flux group (constitutive.heat_flux) is linear in the gradients, with coefficients
    # f4 T^(3/2) and f3 T^(1/2).
    # [[f1' T, f1], [f4 T^(3/2), f3 T^(1/2)]] (v_s, T_s) = (-M_t, M_t phi / v)
    a11, a12, a21, a22 = f1p * T, f1, f4 * T * sqT, f3 * sqT
    b1, b2 = -Mt, Mt * phi / v
    det = a11 * a22 - a12 * a21
    v_s = (b1 * a22 - a12 * b2) / det
    T_s = (a11 * b2 - a21 * b1) / det
    return np.vstack([v_s, T_s, Mt * law.dissipation(v, T, p) / v, Mt / v])


def boundary(ya, yb, Qt, p):
    v0, T0 = ya[0], ya[1]
    v1, T1 = yb[0], yb[1]
    return np.array([
        law.pressure(v1, T1, p) - law.top_pressure(v1, p),
        yb[2],
        ya[2] - law.plate_energy_flux(v0, T0, Qt, p),
        ya[3],
    ])


def seed_from(state, nodes=41):
    """(s, y) sampled from a base state with the BaseState interface (v_of_s, T_of_s,
    map.Y, upward_flux, H_over_dp): a starting guess for `solve`. solve_bvp does not
    converge from a crude guess (uniform v, hydrostatic T*: its collocation Jacobian is
    singular at the first iterate), so a cold solve starts from a coarse FEM solution."""
    s = np.linspace(0.0, 1.0, nodes)
    Y = state.map.Y(s)
    y = np.vstack([state.v_of_s(s), state.T_of_s(s), -state.upward_flux(Y),
                   Y * state.H_over_dp])
    return s, y


@dataclasses.dataclass
class BVPState:
    """A converged solve_bvp base state, with profiles in Y like fem_granular's BaseState."""

    Mt: float
    Qt: float
    solution: object      # scipy's OdeSolution-carrying result
    runtime_s: float

    @property
    def H_over_dp(self) -> float:
        return float(self.solution.y[3, -1])

    def s_of_Y(self, Y, tol=1e-15, max_it=50):
        """Invert Y(s) = y(s)/y(1) by Newton's method on the collocation interpolant."""
        target = np.clip(np.asarray(Y, dtype=float), 0.0, 1.0) * self.H_over_dp
        sol = self.solution
        s = np.interp(target, sol.y[3], sol.x)
        for _ in range(max_it):
            vals = sol.sol(s)
            step = (vals[3] - target) * vals[0] / self.Mt
            s = np.clip(s - step, 0.0, 1.0)
            if np.max(np.abs(step), initial=0.0) < tol:
                break
        return s

    def profiles(self, Y):
        vals = self.solution.sol(self.s_of_Y(Y))
        return vals[0], vals[1]

    def upward_flux(self, Y):
        return -self.solution.sol(self.s_of_Y(Y))[2]


def solve(Mt, Qt, material, guess, tol=1e-8, max_nodes=200000):
    """Base state at (M_t, Q_t) by solve_bvp with relative residual tolerance `tol`.
    `guess` is a previous BVPState (its mesh and values start the collocation: a warm
    start) or a pair (s, y) such as `seed_from(fem_state)`."""
    p = params(material)
    if isinstance(guess, BVPState):
        s, y = guess.solution.x, guess.solution.y
    else:
        s, y = guess
    t0 = time.perf_counter()
    res = solve_bvp(lambda x, u: rhs(x, u, Mt, p), lambda a, b: boundary(a, b, Qt, p),
                    s, y, tol=tol, bc_tol=tol, max_nodes=max_nodes)
    runtime = time.perf_counter() - t0
    if not res.success:
        raise RuntimeError(f"solve_bvp failed at (M_t, Q_t) = ({Mt:g}, {Qt:g}): {res.message}")
    return BVPState(Mt=float(Mt), Qt=float(Qt), solution=res, runtime_s=runtime)
