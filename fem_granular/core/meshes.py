"""The 1D interval mesh of the mass coordinate s in [0, 1] and its boundary markers."""

from __future__ import annotations

import dataclasses

import numpy as np
import ufl
from dolfinx import mesh as dmesh
from mpi4py import MPI

from fem_granular.core.errors import InputError

PLATE, TOP = 1, 2


@dataclasses.dataclass
class IntervalMesh:
    """A mesh of [0, 1] with the plate (s = 0) and the free surface (s = 1) tagged."""

    mesh: dmesh.Mesh
    cells: int
    grading: float
    facet_tags: dmesh.MeshTags

    def measures(self, quadrature_degree: int):
        """dx with a fixed quadrature degree (one compiled kernel for every parameter value,
        and identical quadrature for forms that must agree to round-off) and ds by marker."""
        metadata = {"quadrature_degree": quadrature_degree}
        dx = ufl.Measure("dx", domain=self.mesh, metadata=metadata)
        ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=self.facet_tags, metadata=metadata)
        return dx, ds(PLATE), ds(TOP)


def graded_nodes(xi: np.ndarray, grading: float) -> np.ndarray:
    """Map uniform xi in [0, 1] to s in [0, 1], clustering nodes at both ends for grading > 0:

        s = (1 - tanh(grading (1 - 2 xi)) / tanh(grading)) / 2.

    The map is smooth, so the elements keep their convergence rate; the end cells are about
    cosh(grading)^-2 times the middle ones. Both ends carry boundary layers in the mass
    coordinate: at the plate the dilute, hot bottom of the bed holds little mass (its steep
    temperature profile is crowded into a few cells of s), and at the free surface the bed
    thins from its densest layer to the top (a dilute bed ends in a thin atmosphere holding
    little mass but much of the height).
    """
    if grading == 0.0:
        return xi
    return 0.5 * (1.0 - np.tanh(grading * (1.0 - 2.0 * xi)) / np.tanh(grading))


def interval_mesh(cells: int, grading: float = 0.0, comm=MPI.COMM_SELF) -> IntervalMesh:
    if not isinstance(cells, (int, np.integer)) or cells < 1:
        raise InputError(f"cells must be a positive integer, got {cells!r}")
    if not np.isfinite(grading) or not 0.0 <= grading <= 20.0:
        raise InputError(f"grading must lie in [0, 20], got {grading!r}")
    msh = dmesh.create_interval(comm, int(cells), [0.0, 1.0])
    x = msh.geometry.x
    x[:, 0] = graded_nodes(x[:, 0], grading)
    plate = dmesh.locate_entities_boundary(msh, 0, lambda p: np.isclose(p[0], 0.0))
    top = dmesh.locate_entities_boundary(msh, 0, lambda p: np.isclose(p[0], 1.0))
    entities = np.concatenate([plate, top]).astype(np.int32)
    values = np.concatenate([np.full(len(plate), PLATE), np.full(len(top), TOP)]).astype(np.int32)
    order = np.argsort(entities)
    tags = dmesh.meshtags(msh, 0, entities[order], values[order])
    return IntervalMesh(mesh=msh, cells=int(cells), grading=float(grading), facet_tags=tags)
