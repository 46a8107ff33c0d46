"""The chiefs by Newton with exact K-derivatives (KSearch(method="newton"),
fem_granular.chiefs.newton and fem_granular.eigen.branch) against the scan-and-Brent reference
(method="scan"), at the shared operating points and both materials; the exact derivatives
of a followed eigenvalue against finite differences; the contract of the method setting.
Resolution: the diagram's default (P4, 16 cells)."""

import numpy as np
import pytest

from fem_granular.eigen import Branch
from fem_granular.chiefs.newton import eigenvector_of
from fem_granular.diagram import make_search
from fem_granular.core import InputError
from fem_granular.chiefs.extrema import NewtonFailed, bracketed_max
from fem_granular.chiefs import KSearch
from fem_granular.core import SWEEP_RESOLUTION

from conftest import MATERIAL_IDS, MATERIALS, POINTS, first_change

CASES = [(p, m) for p in POINTS for m in MATERIALS]
IDS = [f"{p[0]:g},{p[1]:g}-{i}" for p in POINTS for i in MATERIAL_IDS]
SCAN_XTOL = 1e-6     # the reference's Brent tolerance in K


def _searches(material):
    return (make_search(SWEEP_RESOLUTION, material, KSearch(method="newton")),
            make_search(SWEEP_RESOLUTION, material, KSearch(method="scan", xtol=SCAN_XTOL)))


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("point, material", CASES, ids=IDS)
def test_newton_chiefs_equal_scan_chiefs(point, material):
    """Continued from a neighbour 2 below in Q_t (the sweep's path): the same chiefs as the
    scan (existence, L test, dominant set), Omega to 1e-8 (S) and 1e-10 (L, the same
    solve), K_S within the reference's own resolution. K itself to 1e-8: next test."""
    newton, scan = _searches(material)
    Mt, Qt = point
    before = newton.at(Mt, Qt - 2.0, material)
    n = newton.at(Mt, Qt, material, neighbour=before)
    s = scan.at(Mt, Qt, material)
    assert n.L_is_chief == s.L_is_chief
    assert (n.S is None) == (s.S is None)
    assert (n.dominant.set if n.dominant else None) == (s.dominant.set if s.dominant else None)
    assert abs(n.K0.re - s.K0.re) < 1e-10 and abs(n.K0.im - s.K0.im) < 1e-10
    if n.S is not None:
        assert abs(n.S.re - s.S.re) < 1e-8
        # Omega_i is not stationary at the maximum of Omega_r: it follows K's difference
        assert abs(abs(n.S.im) - abs(s.S.im)) < 1e-8 + 2 * abs(n.S.K - s.S.K)
        # Brent on function values resolves a maximum to ~sqrt(round-off / Omega_r'')
        assert abs(n.S.K - s.S.K) < 20 * SCAN_XTOL
        assert n.S.kind == s.S.kind


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("point, material", CASES, ids=IDS)
def test_newton_K_is_the_finite_difference_maximum(point, material):
    """At Newton's K*, central differences of the fine leading eigenvalue (SLEPc solves,
    steps h and 2h, one Richardson extrapolation) give dOmega_r/dK = 0: the maximum they
    imply lies within 1e-8 of K*; and the exact derivatives match the differences."""
    newton, _ = _searches(material)
    c = newton.at(*point, material)
    if c.S is None:
        pytest.skip("no S chief at this point")
    sp = newton.spectrum

    def re(K):
        return sp.leading(K, nev=4, target=2.0, variant="fine").re

    K, h = c.S.K, 1e-3
    d1 = {s: (re(K + s) - re(K - s)) / (2 * s) for s in (h, 2 * h)}
    slope = (4 * d1[h] - d1[2 * h]) / 3
    d2 = (re(K + h) - 2 * re(K) + re(K - h)) / h**2
    assert d2 < 0
    assert abs(slope / d2) < 1e-8
    # the exact first and second derivatives at a point off the maximum
    K1 = K + 0.1
    e = sp.leading(K1, nev=4, target=2.0, variant="fine")
    p = Branch(sp.fine).correct(K1, eigenvector_of(sp.fine, e.omega), e.omega)
    fd1 = {s: (re(K1 + s) - re(K1 - s)) / (2 * s) for s in (h, 2 * h)}
    assert p.d1.real == pytest.approx((4 * fd1[h] - fd1[2 * h]) / 3, rel=1e-6)
    fd2 = (re(K1 + h) - 2 * re(K1) + re(K1 - h)) / h**2
    assert p.d2.real == pytest.approx(fd2, rel=1e-4)     # truncation O(h^2)


@pytest.mark.slow
@pytest.mark.consistency
def test_absence_and_appearance_followed_along_a_row():
    """Along M_t = 3.75 (S present up to Q_t ~ 70, absent above; fig 8) the newton search
    continued point to point finds the chiefs the scan finds at every point, with a
    handful of eigen solves per point."""
    material = MATERIALS[0]
    newton, scan = _searches(material)
    prev, n_points = None, 0
    for Qt in (60.0, 65.0, 70.0, 75.0, 80.0, 75.0, 70.0, 65.0):
        c = newton.at(3.75, Qt, material, neighbour=prev)
        prev, n_points = c, n_points + 1
        r = scan.at(3.75, Qt, material)
        assert (c.S is None) == (r.S is None), Qt
        assert c.L_is_chief == r.L_is_chief
        if c.S is not None:
            assert abs(c.S.re - r.S.re) < 1e-8
    assert newton.solves < scan.solves / 5


@pytest.mark.contract
def test_method_setting():
    assert KSearch().method == "newton"
    assert KSearch(method="scan").as_dict()["method"] == "scan"
    with pytest.raises(InputError):
        KSearch(method="bisection")
    # the method is part of the search, hence of every cache key
    assert KSearch(method="scan") != KSearch()


@pytest.mark.consistency
def test_branch_follows_every_base_state_change():
    """A Branch's copies of the K-polynomial's matrices are renewed whenever the base state
    changes, however often (its key is the polynomial's fingerprint array itself: an id()
    can be reused by a new array once the old one is freed): corrections after many
    changes equal those of a fresh Branch."""
    search = make_search(SWEEP_RESOLUTION, MATERIALS[0], KSearch(method="newton"))
    sp = search.spectrum
    kept = Branch(sp.fine)
    for Qt in (50.0, 52.0, 54.0, 50.0, 56.0, 51.31):
        sp.set_point(4.75, Qt)
        e = sp.leading(2.2, nev=4, target=2.0, variant="fine")
        q = eigenvector_of(sp.fine, e.omega)
        a = kept.correct(2.2, q, e.omega)
        b = Branch(sp.fine).correct(2.2, q, e.omega)
        assert abs(a.omega - b.omega) < 1e-12 and abs(a.d1 - b.d1) < 1e-10
        assert abs(a.omega - e.omega) < 1e-10


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("point, material", CASES, ids=IDS)
def test_followed_coarse_estimate_is_the_spectrums(point, material):
    """The error estimates of newton's chiefs, whose coarse counterparts are followed by
    Newton from the previous point (NewtonChiefs.resolved), equal those of the spectrum's
    own fine + coarse solves at the same K (Spectrum.leading, variant "this_mesh")."""
    newton, _ = _searches(material)
    Mt, Qt = point
    before = newton.at(Mt, Qt - 2.0, material)
    c = newton.at(Mt, Qt, material, neighbour=before)
    assert newton.newton.coarse_track, "no coarse eigenpair was followed"
    spectrum, cfg = newton.spectrum, newton.search
    for chief in (c.K0, c.S):
        if chief is None:
            continue
        ref = spectrum.leading(chief.K, nev=cfg.nev, target=cfg.target, variant="this_mesh")
        assert abs(chief.error_estimate - ref.error_estimate) < 1e-12 + 1e-8 * ref.error_estimate
        assert chief.converged == ref.converged


@pytest.mark.slow
@pytest.mark.consistency
def test_S_chief_born_between_two_points_is_found():
    """Where the S chief is born along M_t = 5.5 (found at run time: the first step of 5 in
    Q_t across which the scan reference sees it appear; in the paper's physics between 15
    and 20, where the leading branch has a shallow minimum and maximum, K ~ 1.6 and 1.754,
    between two samples of the K = 0 branch's sweep, 1.5 and 2.0, with Omega_r' negative at
    both), the newton search continued from the point without it finds the scan's S chief."""
    material = MATERIALS[0]
    newton, scan = _searches(material)
    step = first_change(np.arange(10.0, 95.0, 5.0), lambda Qt: scan.at(5.5, Qt, material).S is None,
                        prefer=(15.0, 20.0))
    if step is None:
        pytest.skip("this physics has no S chief born or vanishing along M_t = 5.5, Q_t 10-90")
    without, with_S = step if scan.at(5.5, step[0], material).S is None else step[::-1]
    prev = newton.at(5.5, without, material)
    assert prev.S is None
    n = newton.at(5.5, with_S, material, neighbour=prev)
    s = scan.at(5.5, with_S, material)
    assert n.S is not None and s.S is not None
    assert abs(n.S.K - s.S.K) < 1e-4 and abs(n.S.re - s.S.re) < 1e-8


@pytest.mark.regression
def test_S_chief_inside_one_sweep_step_is_found():
    """At (5.5, 20) of the paper's physics the leading branch has a shallow minimum and
    maximum (K ~ 1.6 and 1.754) between two samples of the K = 0 branch's sweep (1.5 and
    2.0), where Omega_r' is negative at both: the ghost (the slope's interior maximum) is
    positive there, and the S chief followed from (5.5, 15), which has none, is the scan's.
    (Regression: a hard case where this physics puts it; the consistency test above finds
    the birth wherever the physics has it.)"""
    material = MATERIALS[0]
    newton, scan = _searches(material)
    prev = newton.at(5.5, 15.0, material)
    assert prev.S is None
    n = newton.at(5.5, 20.0, material, neighbour=prev)
    s = scan.at(5.5, 20.0, material)
    assert n.S is not None and s.S is not None
    assert abs(n.S.K - s.S.K) < 1e-4 and abs(n.S.re - s.S.re) < 1e-8
    assert 1.7 < n.S.K < 1.8


@pytest.mark.consistency
def test_bracket_with_ends_on_two_branches_is_no_maximum():
    """At B the leading branch rises at K = 1.5 (Omega_r' > 0) to its maximum near 2.2; a
    lower branch falls at 1.9. A bracket from the one to the other has no maximum inside:
    the safeguarded Newton closes it at an end, which must be refused (NewtonFailed), not
    returned as the S chief. On one branch (1.5 to 2.5) it finds the maximum: Omega_r'
    there is round-off and Omega_r'' < 0."""
    from fem_granular.core import Material

    search = make_search(SWEEP_RESOLUTION, Material(), KSearch(method="newton"))
    search.at(4.75, 51.31, Material())
    nw, P = search.newton, search.spectrum.fine

    def on_branch(K, i):
        m = P.solve(K, nev=6)[i]
        return nw.branch.correct(K, eigenvector_of(P, m.omega), m.omega)

    a = on_branch(1.5, 0)
    lower = [on_branch(1.9, i) for i in range(1, 6)]
    b = next(p for p in lower if p.d1.real < 0 and abs(p.omega - a.omega) > 0.5)
    assert a.d1.real > 0
    with pytest.raises(NewtonFailed, match="different branches"):
        bracketed_max(nw.branch, a, b)
    top = bracketed_max(nw.branch, a, nw.branch.move(a, 2.5))
    assert 1.9 < top.K < 2.5 and top.d2.real < 0
    assert abs(top.d1.real) < 1e-8 * abs(top.d2.real)


@pytest.mark.regression
def test_ghost_bracketed_where_its_secant_would_leave_the_step():
    """(Regression: a hard case where the paper's physics puts it.) At (4.03, 85) a maximum of Omega_r is being born near K = 0.96, inside the sweep's
    step (0.5, 1.0), where Omega_r' is negative at both samples and Omega_r'' bends: a
    secant on Omega_r'' from K = 0.5 extrapolates to K ~ 0.13, out of the step, and the sweep
    saw neither ghost nor maximum. Bracketed, the ghost is found: below zero at M_t = 4.025
    (no S chief yet), above at 4.03, where the sweep's bracket holds the maximum that a
    dense grid of full solves (independent of the branch following) also shows."""
    import numpy as np

    from fem_granular.core import Material

    search = make_search(SWEEP_RESOLUTION, Material(), KSearch(method="newton"))
    nw, cfg = None, search.search
    found = {}
    for Mt in (4.025, 4.03):
        search.at(Mt, 85.0, Material())
        nw = search.newton
        e0, q0 = nw.resolved(0.0, "L")
        L_chief, p0 = nw.L_test(e0, q0, cfg.delta)
        found[Mt] = nw.sweep(p0, L_chief)
    kind, ghost = found[4.025]
    assert kind == "ghost" and 0.85 < ghost.K < 0.95 and ghost.d1.real < 0
    kind, brackets = found[4.03]
    assert kind == "S"
    top = bracketed_max(nw.branch, *brackets[0])
    assert 0.9 < top.K < 1.0 and top.d2.real < 0
    Ks = top.K + np.array([-0.05, 0.0, 0.05])
    P = search.spectrum.fine
    w = [P.solve(float(K), nev=cfg.nev, target=cfg.target)[0].omega.real for K in Ks]
    assert w[1] > w[0] and w[1] > w[2]


@pytest.mark.regression
@pytest.mark.parametrize("Mt, K_range, dK", [(5.3125, (1.3, 1.4), 0.01), (5.42, (1.2, 1.25), 0.01),
                                             (5.48565, (1.011, 1.02), 0.001)])
def test_maximum_right_of_a_kink_between_scan_points_is_found(Mt, K_range, dK):
    """(Regression: hard cases where the paper's physics puts them.) At Q_t = 10 two real eigenvalues are born from a complex pair near K = 1.0-1.2 (an
    exceptional point: the leading Omega_r has a kink there) and the larger rises to a
    maximum between the scan's grid points 1.0 and 1.5, whose values fall monotonically:
    the scan method's grid shows no bracket. Where its slopes reveal the turn (M_t = 5.3125)
    its local refinement (chiefs.definitions.resolve_turns) now finds the maximum, the
    newton one; next to the narrower kinks it still sees none. The newton search's scan (no neighbour) follows the
    branch around the grid slope's peak, at M_t = 5.42 up to the branch's end between 1.0
    and 1.25 (the move to 1.0 fails there), and finds Omega_r' turning from + to -: the
    maximum, which full solves either side of it confirm. At M_t = 5.48565 the pair is
    complex only on K ~ 1.0055-1.0105 and the move from 1.25 to 1.0 converges, across that
    window, onto the other real eigenvalue: the move is halved until it is resolved, up to
    the window, and the maximum 0.003 beside it is found."""
    from fem_granular.core import Material

    newton, scan = _searches(Material())
    found = scan.at(Mt, 10.0, Material()).S
    S = newton.at(Mt, 10.0, Material()).S
    assert S is not None and K_range[0] < S.K < K_range[1]
    # a maximum the scan finds is the same one (measured 4e-7 in K, 4e-13 in Omega_r)
    assert found is None or (abs(found.K - S.K) < 20 * SCAN_XTOL and abs(found.re - S.re) < 1e-8)
    P, cfg = newton.spectrum.fine, newton.search
    w = [P.solve(S.K + h, nev=cfg.nev, target=cfg.target)[0].omega.real for h in (-dK, 0, dK)]
    assert w[1] > w[0] and w[1] > w[2]
