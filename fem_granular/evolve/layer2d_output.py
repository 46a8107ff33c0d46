"""Files of `fem-granular evolve --dim 2`: the history, and the fields as a time series for
ParaView (VTX where dolfinx has ADIOS2, XDMF otherwise and on Debian 12).

The series is written on the reference mesh of (X, s), P1, with the fields v, T*, the
velocity (U, V) and the displacement (0, Y - Y0(s)) = (0, (h - 1) Y0(s)) of every point from
its place in the base state: ParaView's "Warp By Vector" with the displacement shows the
moving layer (the reference mesh's s axis is the base state's mass coordinate, not the height:
warp the base heights with "Y0" too, kept as a field). Images are drawn by
fem_granular.patterns.layer from the sampled fields the run keeps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fem_granular.core import compat, files


def write_history(path, header, rows, comm):
    if comm.rank == 0:
        files.write_csv(path, header, rows)
    comm.barrier()
    return Path(path)


class SeriesFunctions:
    """P1 functions on the layer's reference mesh for the time series."""

    NAMES = ("v", "T", "velocity", "displacement", "Y0")

    def __init__(self, problem):
        from dolfinx import fem

        msh = problem.mesh
        self.problem = problem
        self.scalar = compat.functionspace(msh, compat.element(msh, 1))
        self.vector = compat.functionspace(msh, compat.element(msh, 1, shape=(2,)))
        self.fns = {n: fem.Function(self.vector if n in ("velocity", "displacement")
                                    else self.scalar, name=n) for n in self.NAMES}
        self._tmp = [fem.Function(self.scalar) for _ in range(8)]

    def _p1(self, fn, k) -> np.ndarray:
        self._tmp[k].interpolate(fn)
        return self._tmp[k].x.array.real.copy()

    def load(self, x):
        """The P1 fields of state x (vertex values; v and T* from their departures)."""
        from fem_granular.base import solids_fraction, temperature

        P = self.problem
        P._load(x)
        base = [P.base_fn.sub(i).collapse() for i in range(3)]
        sub = [P.u.sub(i).collapse() for i in range(5)]
        a = self._p1(base[0], 0) + self._p1(sub[2], 1)
        th = self._p1(base[1], 2) + self._p1(sub[3], 3)
        Y0 = self._p1(base[2], 4)
        U, V, dh = self._p1(sub[0], 5), self._p1(sub[1], 6), self._p1(sub[4], 7)
        self.fns["v"].x.array[:] = solids_fraction(a, P.material.v_m)
        self.fns["T"].x.array[:] = temperature(th)
        self.fns["Y0"].x.array[:] = Y0
        self.fns["velocity"].x.array[0::2], self.fns["velocity"].x.array[1::2] = U, V
        self.fns["displacement"].x.array[0::2] = 0.0
        self.fns["displacement"].x.array[1::2] = dh * Y0
        return list(self.fns.values())


def write_series(path: Path, problem, states) -> Path | None:
    """The states [(t, PETSc Vec)] as a VTX directory (path with suffix .bp) where dolfinx
    has ADIOS2, else as XDMF (suffix .xdmf); returns the path written."""
    from dolfinx import io as dio

    comm = problem.mesh.comm
    series = SeriesFunctions(problem)
    if compat.has_adios2():
        path = Path(path).with_suffix(".bp")
        with files.shared_scratch(path, comm) as tmp:
            fns = series.load(states[0][1])
            with dio.VTXWriter(comm, str(tmp), fns, engine="BP4") as w:
                for t, x in states:
                    series.load(x)
                    w.write(float(t))
        return path
    path = Path(path).with_suffix(".xdmf")
    with files.shared_scratch(path, comm) as tmp:
        with dio.XDMFFile(comm, str(tmp), "w") as f:
            f.write_mesh(problem.mesh)
            for t, x in states:
                for fn in series.load(x):
                    f.write_function(fn, float(t))
    return path
