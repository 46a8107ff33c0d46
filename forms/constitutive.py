"""Constitutive relations of Lun et al. (1984) and the wall/free-surface terms, dimensionless.

Units: stress in rho_p g d_p, T* in g d_p, lengths in H, velocities in sqrt(gH) and
C = d_p / H. Gradients are 3-vectors (d/dX, d/dY, d/dZ) built by a frame (forms.frames), so
the same relations serve the 1D Fourier-reduced forms and the 2D mesh. Scalars work too:
``heat_flux`` accepts the scalar derivatives of the base state.

These functions are where a researcher changes the physics: every weak form of the package
(base state, linearised operator, nonlinear residual), the post-processed balances of
fem_granular.base.solver and the solve_bvp cross-check (benchmarks/bvp_reference.py) are
assembled from them. Each boundary condition is one function here (plate energy input, wall
loss, slip friction, slip heating, their combination `plate_energy_flux`, and the free
surface's `top_pressure`), so changing a boundary condition is a one-place edit. The energy
balances split the plate's term only as the residual uses it: `plate_energy_flux` as a whole,
its part `plate_energy_input`, and `plate_energy_loss` = everything else the plate takes
(the wall loss, plus any term added to `plate_energy_flux`); none lists `wall_loss` by hand.

The top condition is a model choice (`TOP_CONDITIONS`, CLI `--top`): the paper's force
balance (eq 9) or Richman & Martin's (1992) zero normal stress. A new one is a function
(v_top, p) -> required normal stress added to the registry; one whose required stress
vanishes *empties* the surface (P = f1(v) T* = 0 there forces v = 0), which the base-state
solver must represent (fem_granular.base.solver): list it in `EMPTYING_TOPS`.
"""

import ufl

from . import coefficients as cf


def pressure(v, T, p):
    """Kinetic + collisional pressure P = f1(v) T*."""
    return cf.f1(v, p) * T


def heat_flux(v, T, grad_v, grad_T, p):
    """The flux group Phi = f3 T*^(1/2) grad T* + f4 T*^(3/2) grad v, i.e. minus the
    pseudo-thermal heat flux q (eq 5) in units of rho_p (g d_p)^(3/2) C."""
    return cf.f3(v, p) * T**0.5 * grad_T + cf.f4(v, p) * T**1.5 * grad_v


def dissipation(v, T, p):
    """Collisional dissipation J (eq 6) times C^2: f5(v) T*^(3/2)."""
    return cf.f5(v, p) * T**1.5


def stress(v, T, grad_u, C, p):
    """Stress tensor (eq 4), compressive positive:
    sigma = [f1 T - C^(1/2) f9 T^(1/2) div u] I - 2 C^(1/2) f2 T^(1/2) S(u)."""
    identity = ufl.Identity(3)
    div_u = ufl.tr(grad_u)
    deviator = ufl.sym(grad_u) - div_u / 3 * identity
    sqrtT = T**0.5
    return ((pressure(v, T, p) - C**0.5 * cf.f9(v, p) * sqrtT * div_u) * identity
            - 2 * C**0.5 * cf.f2(v, p) * sqrtT * deviator)


def wall_loss(v, T, p):
    """Energy lost in particle-plate collisions (eq 8): (1 - e_w^2) f3 f6 T*^(3/2), in the
    units of Q_t (that is, rho_p (g d_p)^(3/2))."""
    return cf.wall_loss_group(v, p) * T**1.5


def plate_energy_input(v, T, Qt, p):
    """Pseudo-thermal energy fed in by the vibrated plate, in the units of Q_t: the
    period-averaged source Q_t itself (the paper's model; v, T and p are there for models
    whose input depends on the state at the plate)."""
    return Qt


def plate_energy_flux(v, T, Qt, p, heating=0):
    """C Phi_Y at the plate (eq 8): wall loss - input - slip heating, in the units of Q_t;
    the upward flux just above the plate is minus this. `heating` is `slip_heating` of the
    plate's slip velocity (zero in the base state, which has no mean motion)."""
    return wall_loss(v, T, p) - plate_energy_input(v, T, Qt, p) - heating


def plate_energy_loss(v, T, Qt, p):
    """All the energy the plate takes back from the bed, in the units of Q_t: the input less
    the net flux into the bed, plate_energy_input + plate_energy_flux (no slip heating).
    In the paper's model this is the wall loss (eq 8); whatever term a researcher adds to
    plate_energy_flux is in it, so every balance's "wall loss" column (fem_granular.base.state,
    forms.lagrangian.fluxes) follows the plate condition the residual uses."""
    return plate_energy_input(v, T, Qt, p) + plate_energy_flux(v, T, Qt, p)


def slip_friction(v, T, C, p):
    """Coefficient k of the plate's partial-slip condition (eq 7), t.sigma.n = -k u_sl:
    k = pi sqrt(3) phi' v g0 T*^(1/2) / (6 v_m C^(1/2)) in units of rho_p g d_p / sqrt(gH)."""
    return cf.slip_friction_group(v, p) * T**0.5 / C**0.5


def slip_heating(v, T, u_slip_sq, C, p):
    """Energy produced by slip at the plate (eq 8, first term), in the units of Q_t:
    pi sqrt(3) phi' v g0 T*^(1/2) |u_sl|^2 / (6 v_m C). Quadratic: absent from the linear
    operator, present in the nonlinear residual."""
    return cf.slip_friction_group(v, p) * T**0.5 * u_slip_sq / C


def force_balance(v_top, p):
    """Normal stress required at the flat free surface by the force balance of the paper
    (eq 9): the top particle's weight over its area, (pi/6) (v(1)/v_m)^(2/3)."""
    return cf.top_pressure(v_top, p)


def zero_normal_stress(v_top, p):
    """Richman & Martin (1992): no normal stress at the surface. Since P = f1(v) T* with T*
    finite, the solids fraction vanishes there and the layer ends in an atmosphere whose
    height integral diverges (forms.basestate, fem_granular.base.solver)."""
    return 0 * v_top


# The model's top conditions, by their CLI name (--top): required normal stress at the
# surface as a function of the solids fraction there.
TOP_CONDITIONS = {"force-balance": force_balance, "zero-stress": zero_normal_stress}
DEFAULT_TOP = "force-balance"
# Top conditions whose required stress vanishes, so that v(1) = 0: the surface is empty.
EMPTYING_TOPS = frozenset({"zero-stress"})


def top_condition(top=DEFAULT_TOP):
    """The top-condition function of TOP_CONDITIONS named `top`."""
    try:
        return TOP_CONDITIONS[top]
    except (KeyError, TypeError):
        raise ValueError(f"unknown top condition {top!r}; one of {sorted(TOP_CONDITIONS)}") from None


def top_pressure(v_top, p, top=DEFAULT_TOP):
    """Normal stress required at the free surface by the top condition `top` (default the
    paper's force balance, eq 9)."""
    return top_condition(top)(v_top, p)
