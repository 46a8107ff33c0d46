"""The one module that knows which dolfinx it runs on.

Everything else in fem_granular is written against the current dolfinx API (0.10/0.11:
basix.ufl elements, `fem.functionspace`, the SNES-based `fem.petsc.NonlinearProblem` with a
mandatory options prefix, `Function.x.petsc_vec`, `plot.vtk_mesh`). The functions here give
the same interface on the older releases Debian still ships:

* dolfinx 0.9 (Debian 13): has the current elements and spaces, but its
  `NonlinearProblem` is the NewtonSolver-era class; `NonlinearProblem` below builds the
  same SNES set-up from the 0.9 assembly functions.
* dolfinx 0.5 (Debian 12): UFL's own element classes, `fem.FunctionSpace`, `Function.vector`,
  `plot.create_vtk_mesh`, an adjacency-list geometry dofmap, and the NewtonSolver era too.

Dropping a release is deleting its branch here (search for `_BEFORE_`), nothing else.
"""

from __future__ import annotations

import re

import dolfinx
import numpy as np
import ufl
from dolfinx import fem

DOLFINX_VERSION = tuple(int(x) for x in re.findall(r"\d+", dolfinx.__version__)[:3])
_BEFORE_0_7 = DOLFINX_VERSION < (0, 7)    # UFL's element classes, fem.FunctionSpace
_BEFORE_0_10 = DOLFINX_VERSION < (0, 10)  # NonlinearProblem for NewtonSolver


def version_string() -> str:
    """dolfinx, basix, ufl, PETSc and SLEPc versions, for reports and error messages."""
    import basix
    from petsc4py import PETSc
    from slepc4py import SLEPc

    petsc = ".".join(str(v) for v in PETSc.Sys.getVersion())
    slepc = ".".join(str(v) for v in SLEPc.Sys.getVersion())
    return (f"dolfinx {dolfinx.__version__}, basix {basix.__version__}, ufl {ufl.__version__}, "
            f"PETSc {petsc}, SLEPc {slepc}, numpy {np.__version__}")


# ---- elements and spaces ----------------------------------------------------------------------


def element(mesh, degree: int, shape: tuple | None = None, family: str = "Lagrange"):
    """A Lagrange element on the mesh's cell, scalar or of the given value shape."""
    if _BEFORE_0_7:
        if shape is None:
            return ufl.FiniteElement(family, mesh.ufl_cell(), degree)
        return ufl.VectorElement(family, mesh.ufl_cell(), degree, dim=shape[0])
    import basix.ufl

    return basix.ufl.element(family, mesh.topology.cell_name(), degree,
                             shape=shape if shape is not None else ())


def mixed_element(elements):
    if _BEFORE_0_7:
        return ufl.MixedElement(list(elements))
    import basix.ufl

    return basix.ufl.mixed_element(list(elements))


def functionspace(mesh, elem):
    if _BEFORE_0_7:
        return fem.FunctionSpace(mesh, elem)
    return fem.functionspace(mesh, elem)


def petsc_vec(fn):
    """The PETSc Vec that shares memory with `fn.x`."""
    if hasattr(fn.x, "petsc_vec"):
        return fn.x.petsc_vec
    return fn.vector


# ---- meshes and output ---------------------------------------------------------------------------


def cell_node_coordinates(mesh) -> np.ndarray:
    """Coordinates (first axis) of the geometry nodes of each local cell: (cells, nodes)."""
    gx = mesh.geometry.x[:, 0]
    geometry = mesh.geometry
    dofmap = geometry.dofmaps[0] if hasattr(geometry, "dofmaps") else geometry.dofmap
    ncells = mesh.topology.index_map(mesh.topology.dim).size_local
    if isinstance(dofmap, np.ndarray):
        return gx[dofmap[:ncells]]
    return np.array([gx[dofmap.links(c)] for c in range(ncells)])


def colliding_cells(mesh, points: np.ndarray) -> np.ndarray:
    """For each point (rows of an (n, 3) array), a local cell of `mesh` that contains it, or
    -1 where no local cell does (another rank's, under MPI). The bounding-box tree's names
    changed in dolfinx 0.6."""
    from dolfinx import geometry

    tdim = mesh.topology.dim
    points = np.ascontiguousarray(points, dtype=np.float64)
    if hasattr(geometry, "bb_tree"):
        tree = geometry.bb_tree(mesh, tdim)
        candidates = geometry.compute_collisions_points(tree, points)
    else:
        tree = geometry.BoundingBoxTree(mesh, tdim)
        candidates = geometry.compute_collisions(tree, points)
    cells = geometry.compute_colliding_cells(mesh, candidates, points)
    owned = mesh.topology.index_map(tdim).size_local
    out = np.full(len(points), -1, dtype=np.int32)
    for i in range(len(points)):
        links = [c for c in cells.links(i) if c < owned]
        if links:
            out[i] = links[0]
    return out


def vtk_mesh(space):
    """(cells, cell types, points) of a function space for pyvista."""
    from dolfinx import plot

    if hasattr(plot, "vtk_mesh"):
        return plot.vtk_mesh(space)
    return plot.create_vtk_mesh(space)


def has_adios2() -> bool:
    """VTX output (ADIOS2) is available: dolfinx >= 0.9 built with ADIOS2."""
    return bool(getattr(dolfinx, "has_adios2", False)) and hasattr(dolfinx.io, "VTXWriter")


# ---- linear algebra ---------------------------------------------------------------------------------


def assemble_matrix(A, form, bcs, diagonal: float):
    """Assemble `form` into the existing matrix A (zeroed first), Dirichlet rows set to
    `diagonal`; the keyword for that changed name over the releases, so it goes positionally."""
    import dolfinx.fem.petsc

    A.zeroEntries()
    dolfinx.fem.petsc.assemble_matrix(A, form, bcs, diagonal)
    A.assemble()
    return A


def create_vector(form):
    """A PETSc vector for the linear form `form` (0.10 and later take its function space)."""
    import dolfinx.fem.petsc

    if _BEFORE_0_10:
        return dolfinx.fem.petsc.create_vector(form)
    return dolfinx.fem.petsc.create_vector(form.function_spaces[0])


def create_matrix(form):
    import dolfinx.fem.petsc

    return dolfinx.fem.petsc.create_matrix(form)


def NonlinearProblem(F, u, *, petsc_options_prefix: str, J=None, petsc_options=None):
    """F(u; v) = 0 solved by PETSc SNES, configured through `petsc_options_prefix`:
    dolfinx's own class where it is SNES-based (0.10 and later); otherwise the same set-up
    (SNES, residual and Jacobian assembled by dolfinx, options applied with setFromOptions)
    built here. Natural boundary conditions only (the base state has no Dirichlet rows).

    Both set `petsc_options` under the pushed prefix and then delete them by their bare
    names, which PETSc does not prefix: the defaults would stay in the database, as if the
    user had given them, and change every key made of the database's options (caches,
    checkpoints) after the first solver is built. They are removed here by their full names."""
    try:
        if not _BEFORE_0_10:
            import dolfinx.fem.petsc

            return dolfinx.fem.petsc.NonlinearProblem(
                F, u, petsc_options_prefix=petsc_options_prefix, J=J,
                petsc_options=petsc_options)
        return _SNESProblemBefore010(F, u, petsc_options_prefix, J, petsc_options)
    finally:
        from petsc4py import PETSc

        opts = PETSc.Options()
        for k in petsc_options or {}:
            opts.delValue(petsc_options_prefix + k)


class _SNESProblemBefore010:
    """What dolfinx 0.10's NonlinearProblem does, for dolfinx 0.5 and 0.9 (no bcs)."""

    def __init__(self, F, u, prefix, J, petsc_options):
        import dolfinx.fem.petsc as fpetsc
        from petsc4py import PETSc

        if not prefix:
            raise ValueError("PETSc options prefix cannot be empty")
        self.u = u
        self.F = fem.form(F)
        self.J = fem.form(ufl.derivative(F, u) if J is None else J)
        self.A = fpetsc.create_matrix(self.J)
        self.b = fpetsc.create_vector(self.F)
        self.x = self.b.duplicate()
        self.solver = PETSc.SNES().create(u.function_space.mesh.comm)
        self.solver.setFunction(self._residual, self.b)
        self.solver.setJacobian(self._jacobian, self.A)
        self.solver.setOptionsPrefix(prefix)
        self.A.setOptionsPrefix(f"{prefix}A_")
        opts = PETSc.Options()
        opts.prefixPush(prefix)
        for k, v in (petsc_options or {}).items():
            opts[k] = v
        self.solver.setFromOptions()
        for k in (petsc_options or {}):
            del opts[k]
        opts.prefixPop()

    def _to_function(self, x):
        x.copy(petsc_vec(self.u))
        self.u.x.scatter_forward()

    def _residual(self, snes, x, b):
        import dolfinx.fem.petsc as fpetsc

        self._to_function(x)
        with b.localForm() as local:
            local.set(0.0)
        fpetsc.assemble_vector(b, self.F)
        from petsc4py import PETSc

        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)

    def _jacobian(self, snes, x, A, P):
        import dolfinx.fem.petsc as fpetsc

        A.zeroEntries()
        fpetsc.assemble_matrix(A, self.J)
        A.assemble()

    def solve(self):
        petsc_vec(self.u).copy(self.x)
        self.solver.solve(None, self.x)
        self._to_function(self.x)
        return self.u


# ---- numpy ---------------------------------------------------------------------------------------------

trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy 2 renamed trapz


def mpc_set_slaves(mpc, vec) -> None:
    """The slaves of a dolfinx_mpc constraint set from their masters in a ghosted PETSc
    vector. dolfinx_mpc 0.5 takes the PETSc vector and its backsubstitution adds the
    masters' values to the slaves' (so they are zeroed first); from 0.9 homogenize wants a
    Function, and the C++ object is given the local array instead."""
    from petsc4py import PETSc

    with vec.localForm() as local:
        mpc._cpp_object.homogenize(local.array_w)
        mpc._cpp_object.backsubstitution(local.array_w)
    vec.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
