"""Point evaluation on the 1D mesh and the map between mass coordinate s and height Y.

The base state lives on s in [0, 1] (fraction of the holdup below a point). Heights follow
from dy/ds = M_t / v (y = height / d_p):

    y(s) = M_t \\int_0^s ds' / v(s'),   H / d_p = y(1),   Y = y / y(1).

Integrals are evaluated by Gauss quadrature inside each cell, where the finite-element
fields are smooth, so the map is accurate to round-off for the discrete solution; the
inverse Y -> s is a Newton iteration on that map, whose derivative M_t / v is known.
"""

from __future__ import annotations

import numpy as np
from dolfinx import fem

from . import compat

GAUSS_POINTS = 12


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
        xi, wt = np.polynomial.legendre.leggauss(n)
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
        xi, wt = np.polynomial.legendre.leggauss(GAUSS_POINTS)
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
