"""Known identities of the coefficient functions (table 2) and the purity of `forms`."""

import math
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from fem_granular.core import Material
from forms import coefficients as cf

# every Material field, as the forms see them in numpy post-processing (table 1's values)
P = Material().bundle(float)
V = np.linspace(0.01, 0.64, 50)


@pytest.mark.consistency
def test_f3_f6_identity():
    lhs = cf.f3(V, P) * cf.f6(V, P)
    rhs = math.pi * math.sqrt(3) * V * cf.g0(V, P) / (4 * P.v_m)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-13)


@pytest.mark.consistency
@pytest.mark.parametrize("e_p", [0.1, 0.5, 0.9, 0.999])
def test_f4_negative_below_elastic(e_p):
    p = SimpleNamespace(**{**vars(P), "e_p": e_p})
    assert np.all(cf.f4(V, p) < 0)


@pytest.mark.consistency
def test_elastic_limit_has_no_dissipation_and_no_f4():
    p = SimpleNamespace(**{**vars(P), "e_p": 1.0})
    assert np.all(cf.f5(V, p) == 0)
    assert np.all(cf.f4(V, p) == 0)


@pytest.mark.consistency
def test_derivatives_against_finite_differences():
    # coefficients.derivative (complex step) against central differences.
    h = 1e-6
    fd = (cf.g0(V + h, P) - cf.g0(V - h, P)) / (2 * h)
    np.testing.assert_allclose(cf.derivative(cf.g0, V, P), fd, rtol=1e-7)


@pytest.mark.regression
@pytest.mark.paper
def test_table2_closed_forms():
    # The closed forms of table 1's g0' and of f4 with d/dv [v^2 g0] = 2 v g0 + v^2 g0'
    # (table 2): a new g0 changes them on purpose.
    dg0 = cf.derivative(cf.g0, V, P)
    closed = (V / P.v_m) ** (-2.0 / 3.0) / (3 * P.v_m) * cf.g0(V, P) ** 2
    np.testing.assert_allclose(dg0, closed, rtol=1e-13)
    eta = cf.eta(P)
    f4 = (25 * math.sqrt(math.pi) / (16 * eta * (41 - 33 * eta))
          * (1 / (V * cf.g0(V, P)) + 12.0 / 5.0 * eta)
          * 12.0 / 5.0 * eta * (2 * eta - 1) * (eta - 1) * (2 * V * cf.g0(V, P) + V**2 * closed))
    np.testing.assert_allclose(cf.f4(V, P), f4, rtol=1e-13)


@pytest.mark.consistency
def test_derivative_of_scalars_and_nested():
    # Floats in, floats out; the derivative of f4 (which differentiates v^2 g0 itself)
    # nests the complex step over dual numbers.
    assert isinstance(cf.derivative(cf.f1, 0.3, P), float)
    h = 1e-5
    fd = (cf.f4(0.3 + h, P) - cf.f4(0.3 - h, P)) / (2 * h)
    assert cf.derivative(cf.f4, 0.3, P) == pytest.approx(fd, rel=1e-8)


@pytest.mark.consistency
def test_dilute_limits():
    # v -> 0: pressure -> ideal gas v T, conductivity and viscosity to their Chapman-Enskog
    # dilute values (table 2 with g0 -> 1 and v -> 0).
    v = np.array([1e-18])  # g0 - 1 ~ (v/v_m)^(1/3): slow
    eta = (1 + P.e_p) / 2
    assert cf.f1(v, P)[0] == pytest.approx(1e-18, rel=1e-8)
    assert cf.f3(v, P)[0] == pytest.approx(25 * math.sqrt(math.pi) / (16 * eta * (41 - 33 * eta)), rel=1e-4)
    assert cf.f2(v, P)[0] == pytest.approx((2 + P.alpha) * 5 * math.sqrt(math.pi) / (288 * eta * (2 - eta)), rel=1e-4)


@pytest.mark.contract
def test_forms_never_imports_dolfinx():
    code = ("import sys, forms.coefficients, forms.constitutive, forms.basestate; "
            "print('dolfinx' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
