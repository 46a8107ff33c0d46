"""The leading eigenvalue at exactly K_x = 0 and at large wavenumbers (the stiff and extreme
cases themselves: tests/studies/test_extreme_cases.py)."""

import math

import pytest

from fem_granular.eigen import Spectrum

from conftest import POINT_A


@pytest.mark.regression
def test_eigenvalue_at_exactly_zero_and_large_wavenumbers():
    s = Spectrum()
    s.set_point(*POINT_A)
    zero = s.leading(0.0)
    assert zero.converged and zero.im == 0.0
    assert zero.re == pytest.approx(0.00129040, abs=2e-8)   # measured 0.0012904019 (was 1e-6)
    # Short waves damp, more strongly the shorter; both solves converge on the default mesh
    # (measured: -2.8125841 at K = 10 and -4.1046341 at K = 20, error estimates <= 1e-5;
    # asserted to 2e-6, was 1e-4 around -2.81258 and -4.10463).
    leads = [s.leading(K) for K in (10.0, 20.0)]
    for lead, want in zip(leads, (-2.812584, -4.104634)):
        assert lead.converged and lead.cells == s.cells and math.isfinite(lead.re)
        assert lead.re == pytest.approx(want, abs=2e-6)
    assert leads[1].re < leads[0].re < 0
