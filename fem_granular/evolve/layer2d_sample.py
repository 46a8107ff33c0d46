"""The (X, Y) layer's fields on a regular sample grid: Fourier amplitudes in X, the physical
heights of the moving layer, what the images and the history read.

The grid is fixed in the reference coordinates (X, s), so the cells holding its points are
located once (core.compat.colliding_cells); under MPI each rank evaluates the points of its
own cells and the values are summed over the ranks (each point belongs to exactly one).
X is sampled uniformly (an FFT gives the Fourier modes exp(i n K X) exactly for the fields'
resolved harmonics), s at the Gauss points of the base state's 1D cells (amplitudes are
root-mean-square over the mass coordinate with those weights) and at the surface.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from fem_granular.base import solids_fraction, temperature
from fem_granular.base.profile import legendre_gauss
from fem_granular.core import compat
from fem_granular.core.meshes import graded_nodes

GAUSS = 4      # Gauss points per 1D cell in s for the amplitudes


class BoxSampler:
    """Fields of a LayerProblem's state on nX uniform X points times the s points."""

    def __init__(self, problem, nX: int | None = None):
        self.problem = problem
        deg = problem.resolution.degree
        self.nX = int(nX or 4 * problem.nx * deg)
        self.X = np.arange(self.nX) * (problem.length / self.nX)
        res = problem.resolution
        nodes = graded_nodes(np.linspace(0.0, 1.0, res.cells + 1), res.grading)
        xi, wt = legendre_gauss(GAUSS)
        a, b = nodes[:-1, None], nodes[1:, None]
        self.s = (0.5 * (a + b) + 0.5 * (b - a) * xi[None, :]).ravel()
        self.ws = (0.5 * (b - a) * wt[None, :]).ravel()
        self.s_all = np.concatenate([[0.0], self.s, [1.0]])
        XX, SS = np.meshgrid(self.X, self.s_all, indexing="ij")
        pts = np.zeros((XX.size, 3))
        pts[:, 0], pts[:, 1] = XX.ravel(), SS.ravel()
        # points on the periodic edge X = L are not sampled; nudge the outer s rows inside
        pts[:, 1] = np.clip(pts[:, 1], 1e-13, 1.0 - 1e-13)
        self.points = pts
        self.cells = compat.colliding_cells(problem.mesh, pts)
        self.mine = self.cells >= 0
        self.comm = problem.mesh.comm
        counts = self.comm.allreduce(self.mine.astype(np.int32), op=MPI.SUM)
        self.weight = np.where(self.mine, 1.0 / np.maximum(counts, 1), 0.0)
        self.shape = XX.shape

    def _eval(self, fn) -> np.ndarray:
        """Values (points, components) of a Function, summed over the ranks."""
        comps = fn.function_space.dofmap.index_map_bs if fn.function_space.num_sub_spaces == 0 \
            else fn.function_space.num_sub_spaces
        out = np.zeros((len(self.points), max(comps, 1)))
        if np.any(self.mine):
            vals = fn.eval(self.points[self.mine], self.cells[self.mine])
            out[self.mine] = np.real(vals).reshape(int(self.mine.sum()), -1)
        out *= self.weight[:, None]
        return self.comm.allreduce(out, op=MPI.SUM)

    def fields(self, x) -> dict:
        """U, V, v, T* and h (arrays of shape (nX, ns + 2)) and the physical height Y of
        every sample point at state x."""
        P = self.problem
        P._load(x)
        base = self._eval(P.base_fn)
        sub = [self._eval(P.u.sub(i).collapse())[:, 0] for i in range(5)]
        vm = P.material.v_m
        v = solids_fraction(base[:, 0] + sub[2], vm)
        T = temperature(base[:, 1] + sub[3])
        h = 1.0 + sub[4]
        shape = self.shape
        return {"X": self.X, "L": P.length,
                "U": sub[0].reshape(shape), "V": sub[1].reshape(shape), "v": v.reshape(shape),
                "T": T.reshape(shape), "h": h.reshape(shape), "Y": (h * base[:, 2]).reshape(shape),
                "v0": solids_fraction(base[:, 0], vm).reshape(shape),
                "T0": temperature(base[:, 1]).reshape(shape)}

    def amplitudes(self, f: dict, modes: dict) -> dict:
        """Amplitudes of the X-Fourier modes n = 1..modes[field] (0 where the samples do not
        resolve n): for h at the surface, |2 h_n|; for U, V and the departures of v, T* from
        the base state, the root mean square over s of |2 f_n(s)| (f_n the n-th Fourier
        coefficient in X)."""
        out = {}
        inner = slice(1, -1)
        for name, count in modes.items():
            data = f[name] - (f[name + "0"] if name in ("v", "T") else 0.0)
            coef = np.fft.rfft(data, axis=0) / self.nX          # (nX // 2 + 1, ns + 2)
            for n in range(1, count + 1):
                if n >= coef.shape[0]:
                    out[f"{name}_{n}"] = 0.0
                    continue
                c = 2.0 * np.abs(coef[n])
                if name == "h":
                    out[f"{name}_{n}"] = float(c[-1])
                else:
                    out[f"{name}_{n}"] = float(np.sqrt(np.sum(self.ws * c[inner] ** 2)))
        return out

    def dominant_mode(self, f: dict) -> int:
        """The X-harmonic n >= 1 with the largest surface amplitude."""
        coef = np.abs(np.fft.rfft(f["h"][:, -1] - np.mean(f["h"][:, -1])))
        return int(np.argmax(coef[1:]) + 1) if coef.size > 1 else 0
