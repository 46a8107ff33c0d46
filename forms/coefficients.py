"""Dimensionless coefficient functions of the kinetic theory (table 2 of the paper).

Every function takes the solids fraction ``v`` and a parameter bundle ``p`` with the
attributes ``e_p``, ``e_w``, ``phi``, ``alpha`` and ``v_m``. Only arithmetic and powers are
used, so the same functions evaluate UFL expressions (with ``fem.Constant`` parameters, for
the weak forms) and numpy arrays (with float parameters, for post-processing and the
``scipy.integrate.solve_bvp`` cross-check). Derivatives with respect to ``v`` are obtained
with ``ufl.diff`` in the forms; the closed forms here are those of the paper.

Units: stress in rho_p g d_p, granular temperature T* in g d_p, lengths in H.
"""

import math

SQRT_PI = math.sqrt(math.pi)


def eta(p):
    """eta = (1 + e_p) / 2."""
    return (1 + p.e_p) / 2


def g0(v, p):
    """Radial distribution at contact, Johnson & Jackson (1987): 1 / (1 - (v/v_m)^(1/3))."""
    return 1 / (1 - (v / p.v_m) ** (1.0 / 3.0))


def dg0_dv(v, p):
    """d g0 / dv = (1/3) (v/v_m)^(-2/3) / v_m * g0^2."""
    return (v / p.v_m) ** (-2.0 / 3.0) / (3 * p.v_m) * g0(v, p) ** 2


def d_v2g0_dv(v, p):
    """d/dv [v^2 g0(v)] = 2 v g0 + v^2 g0'(v)."""
    return 2 * v * g0(v, p) + v**2 * dg0_dv(v, p)


def f1(v, p):
    """Pressure: P = f1(v) T*."""
    n = eta(p)
    return v * (1 + 4 * n * v * g0(v, p))


def f2(v, p):
    """Shear viscosity: 2 C^(1/2) f2 T*^(1/2) multiplies the deviatoric rate of strain."""
    n, g, a = eta(p), g0(v, p), p.alpha
    return ((2 + a) * 5 * SQRT_PI / (288 * n * (2 - n))
            * (1 / g + 8.0 / 5.0 * n * v) * (1 + 8.0 / 5.0 * n * (3 * n - 2) * v * g)
            + (2 + a) * 8 * n * v**2 * g / (15 * SQRT_PI))


def f3(v, p):
    """Conductivity: the heat-flux group is f3 T*^(1/2) dT*/dY + f4 T*^(3/2) dv/dY."""
    n, g = eta(p), g0(v, p)
    return (25 * SQRT_PI / (16 * n * (41 - 33 * n))
            * ((1 / g + 12.0 / 5.0 * n * v) * (1 + 12.0 / 5.0 * n**2 * (4 * n - 3) * v * g)
               + 64.0 / (25 * math.pi) * (41 - 33 * n) * n**2 * v**2 * g))


def f4(v, p):
    """Density-gradient contribution to the heat flux (negative for e_p < 1)."""
    n, g = eta(p), g0(v, p)
    return (25 * SQRT_PI / (16 * n * (41 - 33 * n))
            * (1 / (v * g) + 12.0 / 5.0 * n)
            * 12.0 / 5.0 * n * (2 * n - 1) * (n - 1) * d_v2g0_dv(v, p))


def f5(v, p):
    """Collisional dissipation: J = f5(v) T*^(3/2) / C^2."""
    n = eta(p)
    return 48 * n * (1 - n) * v**2 * g0(v, p) / SQRT_PI


def f6(v, p):
    """Wall term of the plate energy condition (f3 f6 = pi sqrt(3) v g0 / (4 v_m))."""
    return math.pi * math.sqrt(3) * v * g0(v, p) / (4 * p.v_m * f3(v, p))


def f7(v, p):
    """Slip-heating group of the plate energy condition, table 2."""
    return math.pi * v * g0(v, p) / (2 * math.sqrt(3) * p.v_m * f3(v, p))


def f8(v, p):
    """Partial-slip group of the plate momentum condition (A5)."""
    return math.pi * v * g0(v, p) / (2 * math.sqrt(3) * p.v_m * f2(v, p))


def f9(v, p):
    """Bulk viscosity: C^(1/2) f9 T*^(1/2) multiplies div u."""
    n = eta(p)
    return 8 * n * v**2 * g0(v, p) / (3 * SQRT_PI)


def wall_loss_group(v, p):
    """(1 - e_w^2) f3 f6 = (1 - e_w^2) pi sqrt(3) v g0 / (4 v_m): wall loss per T*^(3/2)."""
    return (1 - p.e_w**2) * math.pi * math.sqrt(3) * v * g0(v, p) / (4 * p.v_m)


def slip_friction_group(v, p):
    """pi sqrt(3) phi' v g0 / (6 v_m): wall friction per T*^(1/2) and slip velocity (eq 7)."""
    return math.pi * math.sqrt(3) * p.phi * v * g0(v, p) / (6 * p.v_m)


def top_pressure(v_top, p):
    """Free-surface force balance (eq 9): the top particle's weight over its area a_c,
    sigma_YY(Y=1) = (pi/6) (v(1)/v_m)^(2/3)."""
    return math.pi / 6 * (v_top / p.v_m) ** (2.0 / 3.0)
