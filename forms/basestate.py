r"""Weak form of the base state (paper section 2, eqs 13-18) in the mass coordinate.

The base state is steady and depends on the height only. We write it in the *mass
coordinate* s, the fraction of the holdup lying below a point,

    ds/dy = v / M_t,    y = height / d_p,    s = 0 at the plate, s = 1 at the surface,

so that the unknown bed height H (C = d_p/H) disappears from the problem: the mass
constraint (eq 18) is satisfied by construction, the domain is the fixed interval [0, 1],
and H/d_p = M_t \int_0^1 ds / v is a quadrature afterwards (fem_granular.base.profile). This is
why we need neither an outer iteration on C nor a global (Real) unknown, which dolfinx 0.5
does not have. In these variables

* vertical momentum dP/dY = -v/C becomes dP/ds = -M_t, with P = f1(v) T* and the free
  surface force balance P(1) = (pi/6) (v(1)/v_m)^(2/3);
* the energy balance d Phi/dY = f5 T*^(3/2) / C^2 becomes d phi/ds = M_t f5 T*^(3/2) / v with
  phi = (v/M_t) [f3 T*^(1/2) dT*/ds + f4 T*^(3/2) dv/ds] (= C Phi); the plate condition (15)
  reads phi(0) = (1 - e_w^2) f3 f6 T*^(3/2) - Q_t (constitutive.plate_energy_flux) and the
  surface condition (16) phi(1) = 0.

Weak statement, for test functions z (momentum) and w (energy) in the same Lagrange space:

    \int (dP/ds + M_t) dz/ds ds + [P - (pi/6)(v/v_m)^(2/3)] z |_{s=1} = 0,
    -\int phi dw/ds ds - \int M_t f5 T*^(3/2)/v w ds - [wall loss - Q_t] w |_{s=0} = 0.

The momentum equation is imposed in the "H1" sense: its interior part makes dP/ds + M_t
orthogonal to all derivatives of the test space (a discontinuous space of one degree less),
and the constant test function leaves only the free-surface force balance, which enters as
a natural boundary term. Unlike the plain Galerkin form of a first-order equation, this is
free of odd-even modes. The plate energy condition and the zero surface flux are natural
boundary terms of the energy equation; the constant test function w = 1 gives the global
balance Q_t = wall loss + collisional dissipation exactly, to solver tolerance.

Zero normal stress at the top (Richman & Martin 1992, ``top="zero-stress"``; any top
condition of constitutive.EMPTYING_TOPS). Then P(1) = 0, and since P = f1(v) T* with T*
finite the solids fraction vanishes at the surface, v ~ (1 - s). In height the layer is an
isothermal atmosphere with an exponential tail, v ~ exp(-y / T*(1)), and H/d_p = M_t \int
ds/v diverges logarithmically. In the mass coordinate nothing diverges: the solver
represents v with v(1) = 0 built in (fem_granular.base.solver), and the momentum balance is
the hydrostatic balance integrated down from the stress-free surface,

    \int [P / (M_t (1 - s)) - 1] z ds = 0,

an interior statement (P(s) = M_t (1 - s), the weight of the mass above), so no closure is
ever evaluated at the empty surface, where g0's (v/v_m)^(1/3) has an infinite derivative.
The H1 form above cannot serve here: with v(1) = 0 built in, its surface term vanishes
identically and the constant test function leaves no equation. The energy equation is the
same; its flux phi carries the factor v and vanishes at the empty surface by itself.
"""

import ufl

from . import coefficients as cf
from . import constitutive as law


def residual(v, T, z, w, Mt, Qt, p, dx, ds_plate, ds_top, top=law.DEFAULT_TOP):
    """Base-state residual in the mass coordinate s (mesh coordinate x[0]).

    v, T: UFL expressions of the solids fraction and T* (any parametrisation of the
    unknowns; for an emptying top one with v(1) = 0); z, w: test functions; Mt, Qt: holdup
    and energy input; p: parameters (e_p, e_w, phi, alpha, v_m); dx, ds_plate, ds_top:
    measures; top: the top condition (constitutive.TOP_CONDITIONS).
    """
    P = law.pressure(v, T, p)
    if top in law.EMPTYING_TOPS:
        # P(s) = P_top + M_t (1 - s) with the required top stress, zero for these.
        s = ufl.SpatialCoordinate(dx.ufl_domain())[0]
        P_top = law.top_pressure(0 * v, p, top)
        momentum = ufl.inner((P - P_top) / (Mt * (1 - s)) - 1, z) * dx
    else:
        momentum = (ufl.inner(P.dx(0) + Mt, z.dx(0)) * dx
                    + ufl.inner(P - law.top_pressure(v, p, top), z) * ds_top)
    phi = energy_flux(v, T, v.dx(0), T.dx(0), Mt, p)
    # No mean motion: no slip heating at the plate.
    energy = (-ufl.inner(phi, w.dx(0)) * dx
              - ufl.inner(dissipation_density(v, T, Mt, p), w) * dx
              - ufl.inner(law.plate_energy_flux(v, T, Qt, p), w) * ds_plate)
    return cf.compilable(momentum + energy)


def dissipation_density(v, T, Mt, p):
    """Collisional dissipation per unit mass coordinate, M_t f5 T*^(3/2) / v (units of Q_t):
    the bulk sink of the energy rows. The balances (fem_granular.base.state, forms.lagrangian)
    integrate this same function, and the plate's terms are those of
    constitutive.plate_energy_flux (its parts plate_energy_input, plate_energy_loss), so
    tested with w = 1 the energy rows are the balance input = loss + dissipation term by term."""
    return Mt * law.dissipation(v, T, p) / v


def energy_flux(v, T, dv_ds, dT_ds, Mt, p):
    """phi = C Phi: the flux group of eq (14) per unit height in particle diameters,
    written with derivatives in the mass coordinate (dy = M_t ds / v). The upward flux of
    pseudo-thermal energy, in the units of Q_t, is -phi."""
    return law.heat_flux(v, T, v / Mt * dv_ds, v / Mt * dT_ds, p)
