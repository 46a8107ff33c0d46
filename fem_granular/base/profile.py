"""Point evaluation on the 1D mesh and the map between mass coordinate s and height Y.

The base state lives on s in [0, 1] (fraction of the holdup below a point). Heights follow
from dy/ds = M_t / v (y = height / d_p):

    y(s) = M_t \\int_0^s ds' / v(s'),   H / d_p = y(1),   Y = y / y(1).

Integrals are evaluated by Gauss quadrature inside each cell, where the finite-element
fields are smooth, so the map is accurate to round-off for the discrete solution; the
inverse Y -> s is a Newton iteration on that map, whose derivative M_t / v is known.
An empty surface (zero normal stress: v(1) = 0) makes y(1) infinite: AtmosphereMap.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from dolfinx import fem

from fem_granular.core import compat

GAUSS_POINTS = 12
# sigma = -ln(1 - s) of an empty surface's atmosphere: 1 - s = exp(-sigma) stays a normal
# double up to SIGMA_MAX; above TAIL_SIGMA units into the last cell psi is constant to
# round-off (it approaches its surface value like exp(-sigma)).
SIGMA_MAX = 700.0
TAIL_SIGMA = 40.0


@functools.lru_cache(maxsize=None)
def legendre_gauss(n: int):
    """Gauss-Legendre nodes and weights on [-1, 1] (read-only arrays), computed once per n:
    numpy's leggauss solves an eigenproblem every call, and every base state needs them."""
    xi, wt = np.polynomial.legendre.leggauss(n)
    xi.flags.writeable = wt.flags.writeable = False
    return xi, wt


class IntervalEvaluator:
    """Vectorised evaluation of dolfinx Functions at points of a 1D mesh."""

    def __init__(self, mesh):
        ends = compat.cell_node_coordinates(mesh)[:, :2]
        left, right = ends.min(axis=1), ends.max(axis=1)
        self.order = np.argsort(left)
        self.left = left[self.order]
        self.right = right[self.order]
        self.nodes = np.append(self.left, self.right[-1])

    def locate(self, s: np.ndarray) -> np.ndarray:
        """Index (in left-to-right order) of the cell holding each point."""
        k = np.searchsorted(self.left, s, side="right") - 1
        return np.clip(k, 0, len(self.left) - 1)

    def eval(self, u: fem.Function, s: np.ndarray) -> np.ndarray:
        """Values of u at the points s, real part, shape (len(s), value_size)."""
        s = np.asarray(s, dtype=np.float64).ravel()
        points = np.zeros((s.size, 3))
        points[:, 0] = s
        cells = self.order[self.locate(s)].astype(np.int32)
        values = u.eval(points, cells)
        return np.real(values).reshape(s.size, -1)

    def gauss(self, n: int = GAUSS_POINTS):
        """Gauss points and weights of every cell, left to right: arrays (ncells, n)."""
        xi, wt = legendre_gauss(n)
        half = 0.5 * (self.right - self.left)[:, None]
        mid = 0.5 * (self.right + self.left)[:, None]
        return mid + half * xi[None, :], half * wt[None, :]


class MassCoordinateMap:
    """y(s) = M_t int_0^s ds'/v and its inverse, for a solids fraction v(s) given as a
    vectorised callable on the mesh of `evaluator`."""

    def __init__(self, evaluator: IntervalEvaluator, v_of_s, Mt: float):
        self.ev = evaluator
        self.v_of_s = v_of_s
        self.Mt = Mt
        pts, wts = evaluator.gauss()
        per_cell = Mt * np.sum(wts / v_of_s(pts.ravel()).reshape(pts.shape), axis=1)
        self.y_nodes = np.concatenate([[0.0], np.cumsum(per_cell)])
        self.h = self.y_nodes[-1]  # H / d_p

    def y(self, s: np.ndarray) -> np.ndarray:
        """Height in particle diameters at the mass coordinates s."""
        s = np.asarray(s, dtype=np.float64).ravel()
        k = self.ev.locate(s)
        a = self.ev.left[k]
        xi, wt = legendre_gauss(GAUSS_POINTS)
        half = 0.5 * (s - a)[:, None]
        pts = (a[:, None] + half) + half * xi[None, :]
        inc = self.Mt * np.sum(half * wt[None, :] / self.v_of_s(pts.ravel()).reshape(pts.shape), axis=1)
        return self.y_nodes[k] + inc

    def Y(self, s):
        return self.y(s) / self.h

    def s_of_Y(self, Y: np.ndarray, tol: float = 1e-14, max_it: int = 30) -> np.ndarray:
        """Invert Y(s) by Newton's method, started from linear interpolation of the nodes."""
        Y = np.asarray(Y, dtype=np.float64).ravel()
        target = np.clip(Y, 0.0, 1.0) * self.h
        s = np.interp(target, self.y_nodes, self.ev.nodes)
        for _ in range(max_it):
            step = (self.y(s) - target) * self.v_of_s(s) / self.Mt
            s = np.clip(s - step, 0.0, 1.0)
            if np.max(np.abs(step), initial=0.0) < tol:
                break
        return s


class AtmosphereMap:
    """y(s) for a layer whose surface is empty (zero normal stress, v ~ (1 - s) at s = 1):
    the height integral diverges like -ln(1 - s), y(1) = infinity.

    Heights are computed in sigma = -ln(1 - s), where the integrand is smooth: ds / v =
    dsigma / psi with psi = v / (1 - s), positive and finite up to the surface, so
    y = M_t int dsigma / psi by Gauss quadrature in sigma in every cell; in the last cell
    (sigma up to infinity) on pieces of one unit of sigma up to TAIL_SIGMA units above the
    cell's lower end, beyond which psi equals its surface value to round-off (it approaches
    it like exp(-sigma)) and the height grows linearly in sigma (the isothermal atmosphere).
    Points are handled in sigma, never through s, because 1 - s = exp(-sigma) is far below
    the spacing of doubles near 1 in the tail. `psi(s, q)` takes s and q = 1 - s.

    `h`, the height called H/d_p, is the height below which all but the fraction
    `mass_above` of the holdup lies, h = y(1 - mass_above) (fem_granular.base.state states this
    in every record), and Y = y / h.
    """

    def __init__(self, evaluator: IntervalEvaluator, psi, Mt: float, mass_above: float):
        self.ev = evaluator
        self.psi = psi
        self.Mt = Mt
        self.mass_above = mass_above
        self.sigma_left = -np.log1p(-self.ev.left)
        xi, wt = legendre_gauss(GAUSS_POINTS)
        a, b = self.sigma_left[:-1, None], -np.log1p(-self.ev.right[:-1, None])
        pts = 0.5 * (a + b) + 0.5 * (b - a) * xi[None, :]
        per_cell = Mt * np.sum(0.5 * (b - a) * wt[None, :] / self._psi_sigma(pts), axis=1)
        self.y_nodes = np.concatenate([[0.0], np.cumsum(per_cell)])  # the last cell's left end
        self.psi_top = float(self.psi(np.array([1.0]), np.array([0.0]))[0])
        self.sigma_h = -math.log(mass_above)
        self.h = float(self.y_of_sigma(np.array([self.sigma_h]))[0])
        # nodes below the height h, and h itself: the breakpoints of profiles in Y
        inside = self.ev.nodes[self.ev.nodes < 1.0 - mass_above]
        self.sigma_nodes = np.append(-np.log1p(-inside), self.sigma_h)

    def _psi_sigma(self, sigma):
        shape = np.shape(sigma)
        sig = np.ravel(sigma)
        return self.psi(-np.expm1(-sig), np.exp(-sig)).reshape(shape)

    def y_of_sigma(self, sigma: np.ndarray) -> np.ndarray:
        """Height in particle diameters at sigma = -ln(1 - s) >= 0."""
        sig = np.minimum(np.asarray(sigma, dtype=np.float64).ravel(), SIGMA_MAX)
        k = self.ev.locate(-np.expm1(-sig))
        a = self.sigma_left[k]
        top = np.minimum(sig, a + TAIL_SIGMA)
        n = int(max(1, np.ceil(np.max(top - a, initial=0.0))))
        xi, wt = legendre_gauss(GAUSS_POINTS)
        edges = a[:, None] + (top - a)[:, None] * np.linspace(0.0, 1.0, n + 1)[None, :]
        lo, hi = edges[:, :-1, None], edges[:, 1:, None]
        pts = 0.5 * (lo + hi) + 0.5 * (hi - lo) * xi[None, None, :]
        inc = self.Mt * np.sum(0.5 * (hi - lo) * wt[None, None, :] / self._psi_sigma(pts),
                               axis=(1, 2))
        return self.y_nodes[k] + inc + self.Mt * (sig - top) / self.psi_top

    def y(self, s: np.ndarray) -> np.ndarray:
        """Height at the mass coordinates s (infinite at s = 1)."""
        s = np.asarray(s, dtype=np.float64).ravel()
        out = np.full(s.size, np.inf)
        finite = s < 1.0
        out[finite] = self.y_of_sigma(-np.log1p(-s[finite]))
        return out

    def Y(self, s):
        return self.y(s) / self.h

    def sigma_of_y(self, y: np.ndarray, tol: float = 1e-14, max_it: int = 50) -> np.ndarray:
        """Invert y(sigma) for heights y >= 0 by Newton's method in sigma, where
        dy/dsigma = M_t / psi and y is nearly linear."""
        y = np.maximum(np.asarray(y, dtype=np.float64).ravel(), 0.0)
        y_nodes = self.y_of_sigma(self.sigma_nodes)
        sig = np.interp(y, y_nodes, self.sigma_nodes)
        beyond = y > y_nodes[-1]  # above h: nearly linear in sigma
        sig[beyond] = self.sigma_nodes[-1] + (y[beyond] - y_nodes[-1]) * self.psi_top / self.Mt
        for _ in range(max_it):
            step = (self.y_of_sigma(sig) - y) * self._psi_sigma(sig) / self.Mt
            sig = np.clip(sig - step, 0.0, SIGMA_MAX)
            if np.max(np.abs(step), initial=0.0) < tol * max(1.0, float(np.max(sig, initial=0.0))):
                break
        return sig

    def s_of_y(self, y: np.ndarray) -> np.ndarray:
        return -np.expm1(-self.sigma_of_y(y))

    def s_of_Y(self, Y: np.ndarray) -> np.ndarray:
        """s at the heights Y = y / h in [0, 1]."""
        return self.s_of_y(np.clip(np.asarray(Y, dtype=np.float64).ravel(), 0.0, 1.0) * self.h)
