"""Independent verification of the eigenproblem: a Chebyshev collocation of appendix A
(benchmarks/chebyshev_reference.py: strong form in Y, dense QZ, base state from solve_bvp;
only forms.coefficients and forms.constitutive are shared) gives the leading eigenvalues of
the FEM/SLEPc solver at the default resolution.

Measured (benchmarks/CHEBYSHEV.md): Chebyshev at N = 40 is self-converged to ~1e-11 and
agrees with the FEM at 96 cells, degree 4, to ~1e-11; the FEM at its default resolution
(48 cells, degree 3) differs from it by 1.3e-9 (A, K = 0), 8e-10 (A, K = 0.5) and 8.4e-9
(B, K = 2.2). The tolerances below are about 10x those differences.
"""


import pytest

from fem_granular.eigen import Spectrum

from conftest import POINT_A, POINT_B

pytestmark = pytest.mark.consistency


from benchmarks import chebyshev_reference as cheb  # noqa: E402


@pytest.fixture(scope="module", params=[POINT_A, POINT_B], ids=["A", "B"])
def pair(request):
    """(FEM spectrum, Chebyshev solver) at one point; solve_bvp seeded by the FEM state."""
    fem = Spectrum()
    fem.set_point(*request.param)
    ref = cheb.Solver(*request.param, guess=cheb.bvp.seed_from(fem.state))
    return request.param, fem, ref


CASES = {POINT_A: [(0.0, 2e-8), (0.5, 1e-8)], POINT_B: [(2.2, 1e-7)]}


@pytest.mark.slow
def test_leading_eigenvalues_agree_with_fem(pair):
    point, fem, ref = pair
    for K, tol in CASES[point]:
        lead = ref.leading(K, N=40, dN=8)
        assert lead.change < 1e-9                 # Chebyshev self-converged
        fem_lead = fem.leading(K)
        assert fem_lead.converged
        assert abs(fem_lead.re - lead.omega.real) < tol, (point, K)
        assert abs(abs(fem_lead.im) - abs(lead.omega.imag)) < tol, (point, K)


def test_no_spurious_eigenvalues(pair):
    """P_N - P_(N-2) for v': every eigenvalue right of -0.5 is converged in N (the equal
    order variant has a discrete zero at K = 0 and a family creeping toward 0)."""
    point, _, ref = pair
    K = 0.0 if point == POINT_A else 2.2
    w40, w48 = ref.eigenvalues(40, K), ref.eigenvalues(48, K)
    for w in w40[w40.real > -0.5]:
        assert abs(w48 - w).min() < 1e-8 * max(abs(w), 1.0)
