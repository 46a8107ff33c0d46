"""The curves of fig 8 (fem_granular.diagram.curves): every located point lies on its grid
edge, where the grid shows its event, and solves its equation (zeros: |Omega_r| within what
the Q_t tolerance allows; existence boundaries: the property differs either side); the
"curves" keys of diagram.json and the CLI's --no-curves and --files. A small grid at a coarse
resolution (P4 on 8 cells): these tests check the machinery, not the numbers."""

import json

import numpy as np
import pytest

from fem_granular.diagram import curves as dc
from fem_granular.diagram import paths as curve_paths
from fem_granular.cli.main import main
from fem_granular.diagram import make_search, sweep, write_outputs
from fem_granular.core import Resolution

from conftest import first_change

COARSE = Resolution(cells=8, degree=4, grading=3.0)
# Around B: S-C crosses zero on both rows, L-C on the upper one, L-C vanishes at (4.5, 75).
MT, QT = [4.5, 4.75], [45.0, 55.0, 75.0]
# 16 cells: on fewer the chiefs of this grid miss the diagram's accuracy (exit 1)
GRID_ARGS = ["--Mt", "4.5,4.75", "--Qt", "45,55,75", "--cells", "16"]


@pytest.fixture(scope="module")
def located():
    d = sweep(MT, QT, resolution=COARSE, progress=False)
    search = make_search(COARSE, d.material, d.search)
    curves = dc.locate(d, search=search)
    d.curves = curves.as_dict()
    return d, curves, search


def _ends(d, key):
    kind, i, j = key
    return ((i, j), (i, j + 1)) if kind == "Q" else ((i, j), (i + 1, j))


@pytest.mark.regression
def test_the_grid_around_B_shows_the_events_of_the_paper(located):
    """In the paper's physics S-C crosses zero on both rows, L-C on the upper one, and L-C
    vanishes at (4.5, 75): the grid has these curves."""
    _, curves, _ = located
    assert {"S_zero", "L_zero", "only_S"} <= {c for c in dc.CURVES if curves.points[c]}


@pytest.mark.slow
@pytest.mark.consistency
def test_points_lie_on_their_edge_where_the_grid_shows_the_event(located):
    """Every located point, of whatever curves this physics puts on the grid, lies on its
    edge, which shows its event."""
    d, curves, _ = located
    if not any(curves.points[c] for c in dc.CURVES):
        pytest.skip("this physics has no curve on the grid around B")
    for name in dc.CURVES:
        for key, p in curves.points[name].items():
            (i, j), (i2, j2) = _ends(d, key)
            assert d.Mt[i] <= p.Mt <= d.Mt[i2] and d.Qt[j] <= p.Qt <= d.Qt[j2]
            assert (p.Mt == d.Mt[i]) if key[0] == "Q" else (p.Qt == d.Qt[j])
            assert name in dc.events(d.chiefs(i, j), d.chiefs(i2, j2))


@pytest.mark.consistency
def test_zeros_solve_their_equation_within_the_tolerance(located):
    """|Omega_r| at a located zero, evaluated afresh, is below what an error of XTOL in Q_t
    allows (slope across the bracket times XTOL) plus the eigenvalue's own accuracy."""
    d, curves, search = located
    checked = 0
    for name, which in (("L_zero", "L"), ("S_zero", "S")):
        for key, p in curves.points[name].items():
            (i, j), (i2, j2) = _ends(d, key)
            a, b = d.chiefs(i, j), d.chiefs(i2, j2)
            ra, rb = (getattr(c, which).re for c in (a, b))
            slope = abs(rb - ra) / (d.Qt[j2] - d.Qt[j] if key[0] == "Q" else d.Mt[i2] - d.Mt[i])
            tol = (dc.XTOL if key[0] == "Q" else dc.XTOL_MT) * slope * 2 + 1e-7
            c = search.at(p.Mt, p.Qt, d.material, K_hint=p.K_S)
            chief = getattr(c, which)
            assert chief is not None and abs(chief.re) < tol, (name, p, chief)
            assert p.residual is not None and p.residual < tol
            checked += 1
    assert checked >= 3


@pytest.mark.consistency
def test_existence_boundaries_separate_the_two_states(located):
    """Either side of an only-S point (10 tolerances away) the L chief exists on one side
    and not on the other, as at the grid ends."""
    d, curves, search = located
    pts = curves.points["only_S"]
    if not pts:
        pytest.skip("this physics has no only-S boundary on the grid around B")
    for key, p in pts.items():
        step = 10 * (dc.XTOL if key[0] == "Q" else dc.XTOL_MT)
        (i, j), (i2, j2) = _ends(d, key)
        lo = search.at(*((p.Mt, p.Qt - step) if key[0] == "Q" else (p.Mt - step, p.Qt)),
                       d.material, search_S=False)
        hi = search.at(*((p.Mt, p.Qt + step) if key[0] == "Q" else (p.Mt + step, p.Qt)),
                       d.material, search_S=False)
        assert lo.L_is_chief == d.chiefs(i, j).L_is_chief
        assert hi.L_is_chief == d.chiefs(i2, j2).L_is_chief


@pytest.mark.contract
def test_curves_keys_are_lists_of_pairs(located):
    d, _, _ = located
    out = d.as_dict()
    assert set(out["curves"]) == set(dc.CURVES)
    for name, pts in out["curves"].items():
        assert isinstance(pts, list)
        assert all(isinstance(p, list) and len(p) == 2 and all(np.isfinite(p)) for p in pts)
    json.dumps(out, allow_nan=False)
    curves, d.curves = d.curves, None
    try:
        assert d.as_dict()["curves"] == {name: [] for name in dc.CURVES}
    finally:
        d.curves = curves


@pytest.mark.contract
def test_cells_join_points_into_ordered_paths():
    # A curve crossing the three cells of a 4 x 2 grid: Q edges of rows 0-3 at column 0.
    def point(i):
        return dc.CurvePoint("L_zero", Mt=float(i), Qt=0.5, edge=("Q", i, 0), along="Qt",
                             bracket=(0.0, 1.0), method="brentq", residual=0.0, K_S=None,
                             short_wave=False)

    pts = {("Q", i, 0): point(i) for i in (2, 0, 3, 1)}
    segs = curve_paths.cell_segments(pts, 4, 2)
    assert len(segs) == 3
    paths = curve_paths.chain(pts, segs)
    assert len(paths) == 1 and [k[1] for k in paths[0]] in ([0, 1, 2, 3], [3, 2, 1, 0])


@pytest.mark.slow
@pytest.mark.contract
def test_cli_json_only_with_curves_and_no_curves(tmp_path, capsys):
    out = tmp_path / "d"
    assert main(["diagram", *GRID_ARGS, "--out", str(out), "--no-progress", "--files", "json",
                 "--cache", str(tmp_path / "c")]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["diagram.json"]
    d = json.loads((out / "diagram.json").read_text())
    assert set(d["curves"]) == set(dc.CURVES) and d["curves"]["S_zero"]
    assert all(len(p) == 2 for pts in d["curves"].values() for p in pts)
    # A repeat reads every edge from the cache.
    assert main(["diagram", *GRID_ARGS, "--out", str(out), "--no-progress", "--files", "json",
                 "--cache", str(tmp_path / "c")]) == 0
    again = json.loads((out / "diagram.json").read_text())
    assert again["curves"] == d["curves"] and again["curve_stats"]["located"] == 0
    out2 = tmp_path / "e"
    assert main(["diagram", *GRID_ARGS, "--out", str(out2), "--no-progress", "--no-curves",
                 "--files", "csv,json", "--cache", str(tmp_path / "c")]) == 0
    assert sorted(p.name for p in out2.iterdir()) == ["diagram.csv", "diagram.json"]
    assert json.loads((out2 / "diagram.json").read_text())["curves"] == {
        name: [] for name in dc.CURVES}


@pytest.mark.contract
@pytest.mark.parametrize("files", ["", "pdf", "json,svg"])
def test_cli_bad_files_is_one_error_line(tmp_path, capsys, files):
    code = main(["diagram", *GRID_ARGS, "--out", str(tmp_path / "d"), "--files", files])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error:") and "--files" in err[0]


@pytest.mark.contract
def test_write_outputs_writes_only_what_is_asked(located, tmp_path):
    d, _, _ = located
    paths = write_outputs(d, tmp_path, ("diagram.json",))
    assert [p.name for p in paths] == ["diagram.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["diagram.json"]


@pytest.mark.contract
def test_figure_draws_the_curves_and_paper_points(located, tmp_path):
    """The figure with curves, paper points and labels renders (on every matplotlib the
    supported releases ship: ContourSet paths changed in 3.8)."""
    from fem_granular.diagram import plot_fig08

    d, _, _ = located
    path = plot_fig08(d, tmp_path / "f.png", paper=[(4.75, 51.31, "B"), (4.6, 50.0, "x")])
    assert path.stat().st_size > 10000


# Where the existence boundaries are looked for at run time along Q_t = const: steps in M_t.
MT_STEPS = np.arange(1.5, 6.01, 0.25)


def existence_step(search, Qt, which, prefer):
    """(lo, hi): the first step of MT_STEPS at Q_t across which the chief `which` ("L" or
    "S") appears or vanishes, `prefer` tried first (where the paper's physics has one)."""
    from fem_granular.core import Material

    return first_change(MT_STEPS, lambda Mt: getattr(search.at(float(Mt), Qt, Material()), which)
                        is None, prefer=prefer)


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("Mt_line, Qt", [((4.0, 4.25), 80.0), ((2.0, 2.25), 100.0)])
def test_L_boundary_by_the_margin_equals_bisection(Mt_line, Qt):
    """Where the L chief vanishes along an M_t line (the only-S zone's edge of figure 8,
    P4 on 16 cells; found at run time, Mt_line where the paper's physics has it): brentq on
    the L test's margin (the newton search) finds the point the bisection on L_exists
    finds, within the tolerance, in fewer L-test evaluations."""
    from fem_granular.diagram.bounds import L_boundary, joint_bisect
    from fem_granular.core import SWEEP_RESOLUTION, Material

    step = existence_step(make_search(SWEEP_RESOLUTION, Material()), Qt, "L", Mt_line)
    if step is None:
        pytest.skip(f"this physics has no L existence boundary along Q_t = {Qt:g}, M_t 1.5-6")
    lo, hi = (float(x) for x in step)
    found = {}
    for method in ("brentq", "bisection"):
        search = make_search(SWEEP_RESOLUTION, Material())
        ends = {lo: search.at(lo, Qt, Material()), hi: search.at(hi, Qt, Material())}
        assert (ends[lo].L is None) != (ends[hi].L is None)
        line = dc.Line(search, "Mt", Qt, Material(), ends)
        before = search.solves
        if method == "brentq":
            x, how = L_boundary(line, lo, hi, dc.XTOL_MT)
            assert how == "brentq"
        else:
            x, _ = joint_bisect(line, lo, hi, ["L_exists"], dc.XTOL_MT, "L")["L_exists"]
        found[method] = (x, search.solves - before)
    (x1, n1), (x2, n2) = found["brentq"], found["bisection"]
    assert abs(x1 - x2) <= dc.XTOL_MT and n1 < n2


@pytest.mark.slow
@pytest.mark.consistency
@pytest.mark.parametrize("Mt_line, Qt", [((4.0, 4.25), 85.0), ((5.25, 5.5), 10.0)])
def test_S_boundary_where_full_solves_see_the_maximum_begin(Mt_line, Qt):
    """Where the S chief's maximum is born (found at run time; in the paper's physics M_t =
    4.03 at Q_t = 85, inside one sweep step)
    or ends at an exceptional point's kink (M_t ~ 5.4857 at Q_t = 10, between scan points),
    figure 8's bisection on its existence (P4 on 16 cells) gives a point that full solves on
    a dense K grid (step 0.002, independent of both searches) confirm: a maximum 1e-4 inside
    the set-S side, none 1e-4 beyond it on the other. (Near the kink the maximum lies ever
    closer to it: the search's branch, halved towards the kink, finds it up to about 1e-5
    before its end.)"""
    from fem_granular.diagram.bounds import joint_bisect, side
    from fem_granular.core import SWEEP_RESOLUTION, Material

    search = make_search(SWEEP_RESOLUTION, Material())
    step = existence_step(search, Qt, "S", Mt_line)
    if step is None:
        pytest.skip(f"this physics has no S existence boundary along Q_t = {Qt:g}, M_t 1.5-6")
    lo, hi = (float(x) for x in step)
    search = make_search(SWEEP_RESOLUTION, Material())
    ends = {lo: search.at(lo, Qt, Material()), hi: search.at(hi, Qt, Material())}
    assert (ends[lo].S is None) != (ends[hi].S is None)
    line = dc.Line(search, "Mt", Qt, Material(), ends)
    x, (a, b) = joint_bisect(line, lo, hi, ["S_boundary"], dc.XTOL_MT, "full")["S_boundary"]
    K_S = side(line, a, b).S.K
    cfg, P = search.search, search.spectrum.fine

    def has_maximum(Mt):
        search.spectrum.set_point(Mt, Qt, Material())
        Ks = np.arange(K_S - 0.15, K_S + 0.15, 0.002)
        w = [P.solve(float(K), nev=cfg.nev, target=cfg.target)[0].omega.real for K in Ks]
        return any(w[i - 1] < w[i] >= w[i + 1] for i in range(1, len(w) - 1))

    with_S = lo if ends[lo].S is not None else hi
    inside, outside = (x - 1e-4, x + 1e-4) if with_S == lo else (x + 1e-4, x - 1e-4)
    assert has_maximum(inside) and not has_maximum(outside)
