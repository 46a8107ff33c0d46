"""Neutral points and mode changes by Newton in Q_t with the exact dOmega_r/dQ_t
(fem_granular.eigen.sensitivities at the chief, where dOmega_r/dK = 0) against the brentq reference
(--method scan); dQ_tc/dp of every crossing (implicit function theorem) against central
finite differences of the neutral Q_t itself; the CLI contract (--method, "dQt", "stats")."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from conftest import cli_json, first_change

from fem_granular.cli.main import main
from fem_granular.diagram import make_search
from fem_granular.chiefs import CRITICAL_PARAMS, KSearch, QtLine, neutral
from fem_granular.core import SWEEP_RESOLUTION, Material
from fem_granular.eigen import MATERIAL_FIELDS

XTOL = 1e-10      # both methods' root tolerance in Q_t for the comparison
# (M_t, Q_t bracket, set): where the paper's physics has them, the S crossing near B and the
# L crossing of fig 10a; the consistency tests look further (find_crossing) if it has none
CROSSINGS = [(4.75, [50.0, 55.0], "S"), (2.75, [15.0, 20.0], "L")]
# Where consistency tests look for events at run time: M_t lines, a Q_t grid.
MODE_CHANGE_LINES = (4.75, 3.75, 2.75, 2.0, 2.5, 5.5)
MODE_CHANGE_QT = np.arange(10.0, 150.1, 5.0)


def _search(method, material=Material()):
    return make_search(SWEEP_RESOLUTION, material, KSearch(method=method))


@pytest.fixture(scope="module")
def newton_search():
    return _search("newton")


def find_crossing(which, prefer):
    """(M_t, [a, b]): a bracket in which `neutral` finds one crossing, of the set `which`'s
    chief; `prefer` (M_t, bracket) tried first, then steps of MODE_CHANGE_QT across which that
    chief's Omega_r changes sign, on the lines MODE_CHANGE_LINES. None if there is none."""
    def single(Mt, bracket):
        c = neutral(_search("newton"), Mt, list(bracket), xtol=1e-8).crossings
        return len(c) == 1 and c[0].set == which

    if single(*prefer):
        return prefer
    for Mt in MODE_CHANGE_LINES:
        line = QtLine(_search("newton"), Mt)

        def sign(Qt):
            chief = getattr(line.at(float(Qt)), which)
            return None if chief is None else chief.re > 0

        Qts = list(MODE_CHANGE_QT)
        while (step := first_change(Qts, sign)) is not None:
            a, b = step
            if None not in (sign(a), sign(b)) and single(Mt, [a, b]):
                return Mt, [float(a), float(b)]
            Qts = Qts[Qts.index(b):]
    return None


def _found_crossing(Mt, bracket, which):
    found = find_crossing(which, (Mt, bracket))
    if found is None:
        pytest.skip(f"this physics has no single {which} crossing on the searched lines")
    return found


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("Mt, bracket, which", CROSSINGS, ids=["S-4.75", "L-2.75"])
def test_newton_crossing_equals_brentq_crossing(Mt, bracket, which):
    """A crossing of the set's chief (found at run time: where the paper's physics has it,
    else along other lines), newton against brentq."""
    Mt, bracket = _found_crossing(Mt, bracket, which)
    n = neutral(_search("newton"), Mt, bracket, xtol=XTOL)
    s = neutral(_search("scan"), Mt, bracket, xtol=XTOL)
    (a,), (b,) = n.crossings, s.crossings
    assert a.set == b.set == which
    assert abs(a.Qt - b.Qt) < 1e-8
    # |Omega_r| at the root: round-off (the eigen solver's tolerance is 1e-12, relative to
    # a condition number above 1); a root at a jump of Omega_r would leave the jump
    assert a.residual < 1e-11 and n.solves < s.solves / 5


def find_mode_change(kind, prefer):
    """(M_t, [a, b]): a step of MODE_CHANGE_QT along one of MODE_CHANGE_LINES across which the
    dominant set changes once, by a change the newton search calls `kind` ("crossing" or
    "merge"); `prefer` = (M_t, [a, b]) is tried first (where the paper's physics has one).
    None if this physics has none there."""
    def one_of_kind(Mt, bracket):
        changes = QtLine(_search("newton"), Mt).mode_changes(list(bracket), 1e-8)
        return len(changes) == 1 and changes[0].kind == kind

    if one_of_kind(*prefer):
        return prefer
    for Mt in MODE_CHANGE_LINES:
        line = QtLine(_search("newton"), Mt)

        def dominant(Qt):
            d = line.at(float(Qt)).dominant
            return None if d is None else d.set

        Qts = list(MODE_CHANGE_QT)
        while (step := first_change(Qts, dominant)) is not None:
            a, b = step
            if None not in (dominant(a), dominant(b)) and one_of_kind(Mt, [a, b]):
                return Mt, [float(a), float(b)]
            Qts = Qts[Qts.index(b):]
    return None


@pytest.mark.slow
@pytest.mark.consistency
def test_newton_mode_change_equals_brentq_mode_change():
    """A switch of the dominant set where Omega_L = Omega_S (found at run time; in the paper's
    physics the L -> S switch along M_t = 4.75 in Q_t 40-45), both methods: the same sets,
    kind and Q_t."""
    found = find_mode_change("crossing", (4.75, [40.0, 45.0]))
    if found is None:
        pytest.skip("this physics has no crossing mode change on the searched lines")
    Mt, bracket = found
    n = QtLine(_search("newton"), Mt).mode_changes(bracket, XTOL)
    s = QtLine(_search("scan"), Mt).mode_changes(bracket, XTOL)
    (a,), (b,) = n, s
    assert (a.from_set, a.to_set, a.kind) == (b.from_set, b.to_set, b.kind)
    assert a.kind == "crossing" and {a.from_set, a.to_set} == {"L", "S"}
    assert abs(a.Qt - b.Qt) < 1e-8


@pytest.mark.regression
def test_mode_change_along_4_75():
    """Where the paper's physics has it: the L -> S switch along M_t = 4.75 in (40, 45)."""
    (a,) = QtLine(_search("newton"), 4.75).mode_changes([40.0, 45.0], XTOL)
    assert (a.from_set, a.to_set, a.kind) == ("L", "S", "crossing")


@pytest.mark.regression
def test_mode_change_with_both_chiefs_at_one_end_only():
    """(Regression: a hard case where the paper's physics puts it.) The L -> S switch along M_t = 2.25 in (135, 140): the S chief does not exist at 135,
    so the gap Omega_L - Omega_S is defined at one end only. Newton on the gap from that end
    (steps inside the bracket) gives the scan's crossing, with fewer chief searches than
    bisection on the dominant set until both ends had both chiefs (9 new points at this
    tolerance)."""
    line = QtLine(_search("newton"), 2.25)
    n = line.mode_changes([135.0, 140.0], 1e-8)
    s = QtLine(_search("scan"), 2.25).mode_changes([135.0, 140.0], 1e-8)
    (a,), (b,) = n, s
    assert (a.from_set, a.to_set, a.kind) == (b.from_set, b.to_set, b.kind) == ("L", "S", "crossing")
    assert abs(a.Qt - b.Qt) < 1e-7
    assert line.at(135.0).S is None and len(line.points) - 2 < 7


@pytest.mark.regression
def test_mode_change_past_an_exceptional_point_is_a_crossing():
    """(Regression: a hard case where the paper's physics puts it.) Along M_t = 3.75 near Q_t = 26.8 the two leading real eigenvalues at K = 0 meet into
    a pair before K = delta, so the L test's Omega(delta) cannot be followed from K = 0;
    the L chief's pair at K = 0 still is, with its dOmega/dQ_t. The L -> S switch there is
    Omega_L = Omega_S (both chiefs exist on both sides): a crossing, as the scan finds it,
    at the same Q_t; and the L chief's dOmega_r/dQ_t is central differences' to 1e-6."""
    search = _search("newton")
    n = QtLine(search, 3.75).mode_changes([25.0, 30.0], XTOL)
    s = QtLine(_search("scan"), 3.75).mode_changes([25.0, 30.0], 1e-8)
    (a,), (b,) = n, s
    assert (a.from_set, a.to_set, a.kind) == (b.from_set, b.to_set, b.kind) == ("L", "S", "crossing")
    assert abs(a.Qt - b.Qt) < 1e-7
    line, h = QtLine(search, 3.75), 1e-3
    d = search.sensitivity(line.at(26.5), "L", ("Qt",))
    assert d is not None
    fd = (line.at(26.5 + h).L.re - line.at(26.5 - h).L.re) / (2 * h)
    assert abs(d["Qt"].real - fd) < 1e-6 * max(1.0, abs(fd))


@pytest.mark.slow
@pytest.mark.consistency
def test_newton_merge_is_the_zero_of_the_L_test_margin():
    """A merge (the S chief born from K = 0 or merging into it; found at run time, in the
    paper's physics the L -> S merge along M_t = 2 in Q_t 75-85): newton's root of the L
    test's margin Omega_r(delta) - Omega_r(0) against the scan's bisection on the dominant
    set, within the scan's own scatter there (its L test differences two SLEPc solves;
    benchmarks/bench_diagram.py measures that scatter); the margin changes sign across it."""
    found = find_mode_change("merge", (2.0, [75.0, 85.0]))
    if found is None:
        pytest.skip("this physics has no merge mode change on the searched lines")
    Mt, bracket = found
    search = _search("newton")
    line = QtLine(search, Mt)
    (a,) = line.mode_changes(bracket, 1e-9)
    (b,) = QtLine(_search("scan"), Mt).mode_changes(bracket, 1e-9)
    assert (a.from_set, a.to_set, a.kind) == (b.from_set, b.to_set, b.kind)
    assert a.kind == "merge"
    assert abs(a.Qt - b.Qt) < 1e-4
    nw = search.newton
    h = 1e-5
    lo, hi = nw.L_margin_at(Mt, a.Qt - h, Material()), nw.L_margin_at(Mt, a.Qt + h, Material())
    assert lo * hi < 0


def _critical(Mt, bracket, material):
    (c,) = neutral(_search("newton", material), Mt, bracket, material, xtol=XTOL).crossings
    return c


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("Mt, bracket, which", CROSSINGS, ids=["S-4.75", "L-2.75"])
def test_critical_Qt_sensitivities_match_finite_differences(Mt, bracket, which):
    """dQ_tc/dp = -(dOmega_r/dp) / (dOmega_r/dQ_t) against (Q_tc(p + h) - Q_tc(p - h)) / 2h
    of the neutral Q_t solved again (h = 1e-4 relative: truncation ~1e-8, root noise
    ~1e-10 / h). The crossing is found at run time (find_crossing)."""
    Mt, bracket = _found_crossing(Mt, bracket, which)
    base = Material()
    c = _critical(Mt, bracket, base)
    assert set(c.dQt) == set(CRITICAL_PARAMS)
    for p in CRITICAL_PARAMS:
        if p == "Mt":
            x, h = Mt, 1e-4 * Mt
            lo = _critical(Mt - h, bracket, base).Qt
            hi = _critical(Mt + h, bracket, base).Qt
        else:
            field = MATERIAL_FIELDS[p]
            x = getattr(base, field)
            h = 1e-4 * (abs(x) or 1.0)    # a field whose default is 0 (a new term off)
            lo = _critical(Mt, bracket, dataclasses.replace(base, **{field: x - h})).Qt
            hi = _critical(Mt, bracket, dataclasses.replace(base, **{field: x + h})).Qt
        fd = (hi - lo) / (2 * h)
        assert c.dQt[p] == pytest.approx(fd, rel=1e-5, abs=1e-5), p


# ---- contract -----------------------------------------------------------------------------------
# regression, not contract: it needs a crossing / a resolved top layer where this physics has
# them (a physics edit may move them; the keys alone are checked elsewhere)
@pytest.mark.regression
def test_cli_neutral_method_and_dQt_keys():
    rec = cli_json("neutral", "--Mt", "4.75", "--Qt-range", "50:55", "--json")
    assert rec["search"]["method"] == "newton"
    (c,) = rec["crossings"]
    assert list(c["dQt"]) == list(CRITICAL_PARAMS)    # from Material (form_fields)
    assert {"Mt", "ep", "ew", "phi", "alpha", "vm"} <= set(c["dQt"])
    assert all(isinstance(v, float) for v in c["dQt"].values())
    ref = cli_json("neutral", "--Mt", "4.75", "--Qt-range", "50:55", "--method", "scan", "--json")
    assert ref["search"]["method"] == "scan"
    assert "dQt" not in ref["crossings"][0]      # the reference has no derivatives
    assert rec["eigen_solves"] < ref["eigen_solves"]


@pytest.mark.contract
@pytest.mark.parametrize("command", ["neutral", "diagram"])
def test_cli_bad_method(capsys, command, tmp_path):
    argv = [command, "--Mt", "4.75", "--method", "brent"]
    if command == "diagram":
        argv += ["--out", str(tmp_path / "d")]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and err.startswith("error:")


@pytest.mark.slow
@pytest.mark.contract
@pytest.mark.parametrize("method", ["newton", "scan"])
def test_diagram_json_stats(tmp_path, method):
    out = tmp_path / method
    summary = cli_json("diagram", "--Mt", "4.75", "--Qt", "45,50", "--cells", "8", "--out",
                       str(out), "--no-cache", "--no-progress", "--method", method, "--json")
    stats = json.loads((Path(out) / "diagram.json").read_text())["stats"]
    assert {"points", "eigen_solves", "runtime_s"} <= set(stats)
    assert stats["points"] == 2 and stats["eigen_solves"] > 0 and stats["runtime_s"] > 0
    assert summary["stats"]["points"] == 2


@pytest.mark.consistency
def test_sensitivity_after_a_margin_evaluation_elsewhere(newton_search):
    """L_margin_at moves the base state to another Q_t: a chief's sensitivity asked for
    afterwards is still that of its own point (the kept Points are dropped, the point
    solved again), not of the moved base state."""
    c = newton_search.at(4.75, 51.3)
    before = newton_search.sensitivity(c, "S", ("Qt",))["Qt"]
    newton_search.newton.L_margin_at(4.75, 60.0, Material())
    after = newton_search.sensitivity(c, "S", ("Qt",))["Qt"]
    assert abs(after - before) < 1e-9 * abs(before)
