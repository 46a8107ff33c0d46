"""Issue 14, first parts: K-independent assembly, left eigenvectors, exact dOmega/dp.

* A(K, Kz) combined from its K terms equals the full reassembly to round-off (matrices and
  eigenvalues), at A and B for K = 0, 0.5, 2.2 and for the 3D problem at (1.3, 0.9).
* SLEPc's left eigenvectors satisfy a^H A = Omega a^H B.
* dOmega/dp from them matches central finite differences (step 1e-3 relative, one
  Richardson extrapolation: truncation O(h^4), round-off ~1e-12 / h) to 1e-6 relative.
* `fem-granular eig --sensitivity --json` adds exactly the documented keys.
"""


import numpy as np
import pytest
from conftest import cli_json

from fem_granular.eigen.solver import to_dense
from fem_granular.core import Material, Resolution
from fem_granular.eigen import MATERIAL_FIELDS, PARAMS, sensitivity
from fem_granular.eigen import Spectrum
from fem_granular.eigen import StabilityProblem


POINTS = {"A": (3.0, 19.83), "B": (4.75, 51.31)}
FD_CASES = {"A": 0.5, "B": 2.2}
FD_PARAMS = PARAMS      # every parameter of the sensitivity, each Material field included
FD_STEP = 1e-3


def folded(w):
    return np.array(sorted((complex(x.real, abs(x.imag)) for x in w), key=lambda z: -z.real))


@pytest.fixture(scope="module")
def problems():
    return {name: StabilityProblem(Resolution()) for name in POINTS}


@pytest.mark.consistency
@pytest.mark.parametrize("point", sorted(POINTS))
@pytest.mark.parametrize("K", [0.0, 0.5, 2.2])
def test_k_terms_equal_full_reassembly(problems, point, K):
    P = problems[point]
    P.base(*POINTS[point])
    assert P.polynomial is not None
    new = P.solve(K, nev=6)
    old = P.solve(K, nev=6, full=True)
    A_full, B_full = to_dense(P.eig.A), to_dense(P.eig.B)
    P.eig.assemble()
    assert np.abs(to_dense(P.eig.A) - A_full).max() <= 1e-14 * np.abs(A_full).max()
    assert np.array_equal(to_dense(P.eig.B), B_full)
    # The leading eigenvalues (folded: a conjugate pair's order is arbitrary). The matrices
    # agree to round-off, so the eigenvalues differ by what SLEPc's relative tolerance (1e-12)
    # and each eigenvalue's conditioning leave: up to 1e-11 in the paper's physics, 2.3e-11
    # for the third after the closure swap of tests/forms/test_extension_loop.py; bounded
    # relative to |Omega| with a margin, not at this physics' digits.
    lead = folded([m.omega for m in old])[:3]
    diff = np.abs(folded([m.omega for m in new])[:3] - lead)
    assert np.all(diff < 1e-10 * np.maximum(1.0, np.abs(lead))), diff


@pytest.mark.consistency
def test_k_terms_equal_full_reassembly_3d():
    P = StabilityProblem(Resolution(), three_d=True)
    P.base(*POINTS["A"])
    new = P.solve(1.3, 0.9, nev=6)
    old = P.solve(1.3, 0.9, nev=6, full=True)
    diff = np.abs(folded([m.omega for m in new])[:3] - folded([m.omega for m in old])[:3])
    assert diff.max() < 1e-11, diff
    exps = {e for _, e in P.polynomial.terms}
    assert {(0, 0), (1, 0), (2, 0), (0, 2)} <= exps


@pytest.mark.consistency
def test_k_terms_follow_a_new_base_state(problems):
    """The coefficient matrices are reassembled when the base state changes."""
    P = problems["A"]
    P.base(*POINTS["A"])
    P.solve(0.5)
    P.base(*POINTS["B"])
    new = P.solve(2.2)[0].omega
    old = P.solve(2.2, full=True)[0].omega
    assert abs(new - old) < 1e-11


@pytest.mark.consistency
@pytest.mark.parametrize("point", sorted(POINTS))
def test_left_eigenvector_satisfies_the_adjoint_problem(problems, point):
    P = problems[point]
    P.base(*POINTS[point])
    mode = P.solve(FD_CASES[point], left=True)[0]
    A, B = P.eig.A, P.eig.B
    a = A.createVecRight()
    a.array[:] = mode.left.x.array
    AHa, BHa = A.createVecRight(), A.createVecRight()
    A.multHermitian(a, AHa)
    B.multHermitian(a, BHa)
    residual = np.linalg.norm(AHa.array - np.conj(mode.omega) * BHa.array)
    # relative to the operator's scale (at B, Omega ~ 1e-3: A^H a itself is small)
    assert residual <= 1e-12 * A.norm() * np.linalg.norm(a.array), residual
    q = A.createVecRight()
    q.array[:] = mode.vector.x.array
    Bq = A.createVecRight()
    B.mult(q, Bq)
    assert abs(Bq.dot(a) - 1.0) < 1e-12          # scaled: a^H B q = 1


def _omega(P, point, material, K, ref, **change):
    Mt, Qt = POINTS[point]
    Mt, Qt = change.pop("Mt", Mt), change.pop("Qt", Qt)
    P.base(Mt, Qt, material.replace(**change))
    return min((m.omega for m in P.solve(K, nev=6)), key=lambda w: abs(w - ref))


def finite_difference(P, point, name, ref):
    material, K = Material(), FD_CASES[point]
    Mt, Qt = POINTS[point]
    x0 = {"K": K, "Mt": Mt, "Qt": Qt}.get(name)
    if x0 is None:
        x0 = getattr(material, MATERIAL_FIELDS[name])

    def at(x):
        if name == "K":
            return _omega(P, point, material, x, ref)
        key = name if name in ("Mt", "Qt") else MATERIAL_FIELDS[name]
        return _omega(P, point, material, K, ref, **{key: x})

    h = FD_STEP * (abs(x0) or 1.0)     # a field whose default is 0 (a new term off)
    d1 = (at(x0 + h) - at(x0 - h)) / (2 * h)
    d2 = (at(x0 + h / 2) - at(x0 - h / 2)) / h
    return (4 * d2 - d1) / 3


@pytest.fixture(scope="module")
def exact(problems):
    out = {}
    for point, K in FD_CASES.items():
        P = problems[point]
        P.base(*POINTS[point])
        mode = P.solve(K, left=True)[0]
        out[point] = (mode.omega, sensitivity(P, K, mode=mode))
    return out


@pytest.mark.consistency
@pytest.mark.parametrize("point", sorted(FD_CASES))
@pytest.mark.parametrize("name", FD_PARAMS)
def test_sensitivity_matches_finite_differences(problems, exact, point, name):
    omega, derivs = exact[point]
    assert set(derivs) == set(PARAMS)
    fd = finite_difference(problems[point], point, name, omega)
    assert abs(derivs[name] - fd) <= 1e-6 * abs(fd), (name, derivs[name], fd)


@pytest.mark.consistency
def test_sensitivity_of_a_spectrum_uses_its_leading_eigenvalue(exact):
    spectrum = Spectrum(Resolution())
    spectrum.set_point(*POINTS["B"])
    got = sensitivity(spectrum, FD_CASES["B"], params=("K", "Qt"))
    _, want = exact["B"]
    assert set(got) == {"K", "Qt"}
    for k in got:
        assert abs(got[k] - want[k]) <= 1e-9 * abs(want[k])




@pytest.mark.slow
@pytest.mark.contract
def test_cli_eig_sensitivity(exact):
    args = ["eig", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--json"]
    plain = cli_json(*args)
    record = cli_json(*args, "--sensitivity")
    assert "sensitivity" not in plain
    assert set(record) - set(plain) == {"sensitivity"}
    # the keys of table 1's fields are a contract; a field added to Material follows them
    assert list(record["sensitivity"]) == list(PARAMS)
    assert list(PARAMS)[:8] == ["K", "Mt", "Qt", "ep", "ew", "phi", "alpha", "vm"]
    _, want = exact["B"]
    for k, d in record["sensitivity"].items():
        assert set(d) == {"re", "im"}
        assert abs(complex(d["re"], d["im"]) - want[k]) <= 1e-9 * abs(want[k])
    assert record["leading"]["re"] == plain["leading"]["re"]
