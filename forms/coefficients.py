"""Dimensionless coefficient functions of the kinetic theory (table 2 of the paper).

Every function takes the solids fraction ``v`` and a parameter bundle ``p`` with (at least)
the attributes ``e_p``, ``e_w``, ``phi``, ``alpha`` and ``v_m``. Only arithmetic and ``**``
are used, so the same functions evaluate UFL expressions (with ``fem.Constant`` parameters,
for the weak forms) and numpy arrays or floats, real or complex (with float parameters, for
post-processing and the ``scipy.integrate.solve_bvp`` cross-check). Complex input is what
makes the numpy derivatives exact (complex step, see `derivative`): so never ``math.sqrt``
or ``np.abs`` of ``v`` here.

Derivatives with respect to ``v`` are never written by hand: `derivative` takes them by
automatic differentiation, so a researcher who replaces g0 (or any f) changes one
function and every derivative follows.

Units: stress in rho_p g d_p, granular temperature T* in g d_p, lengths in H.
"""

import math

import numpy as np
import ufl
from ufl.algorithms.map_integrands import map_integrand_dags
from ufl.constantvalue import ScalarValue, Zero
from ufl.corealg.multifunction import MultiFunction

SQRT_PI = math.sqrt(math.pi)
# Complex step: f(v + i h) = f(v) + i h f'(v) - h^2 f''(v)/2 + ..., so Im f(v + i h) / h is
# f'(v) with a relative error ~ h^2 and no cancellation. h only has to be far below sqrt
# of the round-off, and far above the smallest double; 1e-30 is both.
COMPLEX_STEP = 1e-30


def derivative(f, v, p):
    """d f(v, p) / dv at v.

    * UFL v: symbolic, ufl.diff with respect to ufl.variable(v) (so v may be any
      expression, e.g. v_m / (1 + exp(-a)) of the solver's unknown a).
    * real numpy array or float v: complex step, Im f(v + i h, p) / h, exact to round-off
      for the analytic functions of this module.
    * complex v (a derivative of a derivative, e.g. the complex step of f4, which itself
      differentiates v^2 g0): forward-mode dual numbers on the complex values, exact too;
      a complex step inside a complex step could not separate the two imaginary parts.
    """
    if isinstance(v, ufl.core.expr.Expr):
        var = ufl.variable(v)
        return ufl.diff(f(var, p), var)
    if isinstance(v, _Dual):
        raise NotImplementedError("numpy derivatives nest two deep (complex step, then dual "
                                  "numbers); use UFL for higher derivatives")
    if np.iscomplexobj(v):
        return _Dual(v, 1.0).apply(f, p)
    return np.imag(f(v + 1j * COMPLEX_STEP, p)) / COMPLEX_STEP


class _Dual:
    """a + b eps with eps^2 = 0 (a, b numpy values, complex allowed): f(a + eps) = f(a) +
    f'(a) eps. Only what the coefficient functions use: + - * / and ** ."""

    __array_priority__ = 1000   # numpy arrays on the left defer to our reflected operators

    def __init__(self, a, b):
        self.a, self.b = a, b

    def apply(self, f, p):
        out = f(self, p)
        return out.b if isinstance(out, _Dual) else 0.0 * self.a

    @staticmethod
    def _parts(x):
        return (x.a, x.b) if isinstance(x, _Dual) else (x, 0.0)

    def __add__(self, o):
        a, b = self._parts(o)
        return _Dual(self.a + a, self.b + b)

    __radd__ = __add__

    def __neg__(self):
        return _Dual(-self.a, -self.b)

    def __sub__(self, o):
        return self + (-o)

    def __rsub__(self, o):
        return (-self) + o

    def __mul__(self, o):
        a, b = self._parts(o)
        return _Dual(self.a * a, self.a * b + self.b * a)

    __rmul__ = __mul__

    def __truediv__(self, o):
        a, b = self._parts(o)
        return _Dual(self.a / a, (self.b * a - self.a * b) / a**2)

    def __rtruediv__(self, o):
        return _Dual(o, 0.0) / self

    def __pow__(self, o):
        if isinstance(o, _Dual):  # x^y = exp(y log x)
            val = self.a**o.a
            return _Dual(val, val * (o.b * np.log(self.a) + o.a * self.b / self.a))
        return _Dual(self.a**o, o * self.a ** (o - 1) * self.b)

    def __rpow__(self, o):
        val = o**self.a
        return _Dual(val, val * np.log(o) * self.b)


def compilable(form):
    """`form` with every power whose exponent is not a literal number, x**e, rewritten as
    exp(e ln x) (the same function for x > 0, the only place the closures take powers).

    Why: in complex mode UFL's comparison check (ufl.algorithms.comparison_checker, run by
    ffcx on every form) calls float() on each exponent. For an exponent containing a
    fem.Constant, such as Lun & Savage's g0 = (1 - v/v_m)^(-2.5 v_m), ufl 2022.2's
    Terminal.evaluate and Expr.__float__ call each other until the recursion limit, and on
    the way back retry float and complex at every level, logging "Couldn't map 'c_6' to a
    float" each time: effectively without end. exp and ln have no exponent to check, and
    their derivatives (Jacobian, ufl.diff) bring no new powers. Literal exponents, the only
    kind in the default closures, are left alone, so those forms compile exactly as written.
    """
    return map_integrand_dags(_ExpLnPowers(), form)


class _ExpLnPowers(MultiFunction):
    expr = MultiFunction.reuse_if_untouched

    def power(self, o, base, exponent):
        if isinstance(exponent, (ScalarValue, Zero)):
            return self.reuse_if_untouched(o, base, exponent)
        return ufl.exp(exponent * ufl.ln(base))


def eta(p):
    """eta = (1 + e_p) / 2."""
    return (1 + p.e_p) / 2


def g0(v, p):
    """Radial distribution at contact, Johnson & Jackson (1987): 1 / (1 - (v/v_m)^(1/3))."""
    return 1 / (1 - (v / p.v_m) ** (1.0 / 3.0))


def _v2g0(v, p):
    return v**2 * g0(v, p)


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
    """Density-gradient contribution to the heat flux (negative for e_p < 1); contains
    d/dv [v^2 g0], taken by `derivative`."""
    n, g = eta(p), g0(v, p)
    return (25 * SQRT_PI / (16 * n * (41 - 33 * n))
            * (1 / (v * g) + 12.0 / 5.0 * n)
            * 12.0 / 5.0 * n * (2 * n - 1) * (n - 1) * derivative(_v2g0, v, p))


def f5(v, p):
    """Collisional dissipation: J = f5(v) T*^(3/2) / C^2."""
    n = eta(p)
    return 48 * n * (1 - n) * v**2 * g0(v, p) / SQRT_PI


def f6(v, p):
    """Wall term of the plate energy condition (f3 f6 = pi sqrt(3) v g0 / (4 v_m))."""
    return math.pi * math.sqrt(3) * v * g0(v, p) / (4 * p.v_m * f3(v, p))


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
