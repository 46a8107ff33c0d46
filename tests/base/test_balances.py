"""The energy balance of a base state is the residual's own energy rows tested with w = 1.

BaseState.energy_balance evaluates its columns by a quadrature of its own from the functions
the residual is built of (forms.constitutive.plate_energy_flux, plate_energy_input,
plate_energy_loss; forms.basestate.dissipation_density), never from a list of terms. Here the
residual form itself is split by measure (plate, top, bulk) and assembled with w = 1 (the sum
of the energy rows: Lagrange bases add up to one), so the check needs no knowledge of which
terms forms/ holds: the plate part is the flux into the bed, the bulk part minus the
dissipation, the top part zero, all of them together zero at the solution. Any physics that
keeps this structure passes; a term the balance did not follow would show as a difference.
"""

import numpy as np
import pytest
import ufl
from dolfinx import fem
from petsc4py import PETSc

from fem_granular.base import BaseStateSolver, residual_form
from fem_granular.core import compat
from fem_granular.core.meshes import PLATE, TOP
from forms import constitutive as law

from conftest import MATERIAL_IDS, MATERIALS, POINTS

pytestmark = pytest.mark.consistency


def _energy_rows_by_measure(solver, state):
    """{"plate", "top", "bulk"}: the energy rows of the residual at `state`, summed (w = 1),
    of the integrals over each measure."""
    import dolfinx.fem.petsc as fpetsc

    msh = solver.imesh.mesh

    def constant(x):
        return fem.Constant(msh, PETSc.ScalarType(x))

    fn = fem.Function(solver.space)
    fn.x.array[:] = state.function.x.array
    F = residual_form(fn, constant(state.Mt), constant(state.Qt),
                      state.material.bundle(constant), solver.imesh, state.degree, state.top)
    energy = np.asarray(solver.space.sub(1).collapse()[1], dtype=np.int64).ravel()
    groups = {"plate": lambda i: i.integral_type() == "exterior_facet" and i.subdomain_id() == PLATE,
              "top": lambda i: i.integral_type() == "exterior_facet" and i.subdomain_id() == TOP,
              "bulk": lambda i: i.integral_type() == "cell"}
    assert all(any(g(i) for g in groups.values()) for i in F.integrals()), "an unknown measure"
    out = {}
    for name, keep in groups.items():
        integrals = [i for i in F.integrals() if keep(i)]
        if not integrals:
            out[name] = 0.0
            continue
        form = fem.form(ufl.Form(integrals))
        b = compat.create_vector(form)
        with b.localForm() as loc:
            loc.set(0.0)
        fpetsc.assemble_vector(b, form)
        out[name] = float(np.real(np.sum(b.array[energy])))
        b.destroy()
    return out


@pytest.fixture(scope="module", params=MATERIALS, ids=MATERIAL_IDS)
def solver(request):
    return BaseStateSolver(material=request.param)


@pytest.mark.parametrize("point", POINTS, ids=lambda p: f"{p[0]:g},{p[1]:g}")
def test_balance_columns_are_the_residuals_energy_rows(solver, point):
    state = solver.solve(*point)
    bal = state.energy_balance()
    rows = _energy_rows_by_measure(solver, state)
    scale = bal["input_flux"]
    # the plate's term: the residual has -plate_energy_flux w, the balance into_bed = -flux
    assert abs(rows["plate"] - bal["into_bed"]) < 1e-12 * scale
    # input = wall loss + into_bed exactly: "wall loss" is all that the plate takes back
    assert abs(bal["input_flux"] - bal["wall_loss"] - bal["into_bed"]) < 1e-12 * scale
    # the bulk: -int dissipation_density (w' = 0 removes the flux), by another quadrature
    assert abs(rows["bulk"] + bal["dissipation"]) < 1e-9 * scale
    assert rows["top"] == 0.0 or abs(rows["top"]) < 1e-12 * scale
    # the energy rows vanish at the solution, so the balance closes: nothing left out
    assert abs(sum(rows.values())) < 1e-9 * scale
    assert abs(bal["relative_imbalance"]) < 1e-9


def test_the_columns_follow_the_plate_condition(solver):
    """plate_energy_loss is input + plate_energy_flux, evaluated as the residual evaluates
    the plate condition, at the plate of a solved state; in the paper's model it is the wall
    loss (a new plate term is added to it, whatever the term is)."""
    state = solver.solve(*POINTS[0])
    p = state.material.bundle(float)
    s0 = np.array([0.0])
    v0, T0 = state.v_of_s(s0)[0], state.T_of_s(s0)[0]
    bal = state.energy_balance()
    loss = law.plate_energy_loss(v0, T0, state.Qt, p)
    assert bal["wall_loss"] == loss
    assert loss == pytest.approx(law.plate_energy_input(v0, T0, state.Qt, p)
                                 + law.plate_energy_flux(v0, T0, state.Qt, p), rel=1e-15)
