"""Property-based input fuzzing (hypothesis): any input to the CLI or the Python API gives a
result or a clear error, never a traceback, a NaN or a hang."""

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from fem_granular.base import BaseStateSolver
from fem_granular.cli.main import main
from fem_granular.core import InputError, SolverError
from fem_granular.core import Material, Resolution

pytestmark = pytest.mark.contract

# Derandomised: CI explores the same examples every run (a failure reproduces); explore
# more with `pytest tests/test_fuzz.py --hypothesis-seed=N` and a larger max_examples.
SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.floats(min_value=-1e3, max_value=1e3),
    st.floats(min_value=0.0, max_value=1.0),
    st.integers(min_value=-10, max_value=10**6),
).map(lambda x: repr(x) if isinstance(x, float) else str(x))
junk = st.one_of(numbers, st.sampled_from(["", "abc", "1e", "--", "0x10", "1,2", "nan", "-inf"]),
                 st.text(max_size=6))
FLAGS = ["--Mt", "--Qt", "--ep", "--ew", "--phi", "--alpha", "--dp", "--rhop", "--vm", "--g",
         "--cells", "--degree", "--grading", "--at", "--K", "--Kz", "--nev", "--bogus"]


@st.composite
def argv(draw):
    command = draw(st.sampled_from(["base", "eig", "dispersion", "frobnicate"]))
    args = [command]
    # Mostly-valid operating points so that some examples reach the solvers.
    if draw(st.booleans()):
        args += ["--Mt", draw(st.sampled_from(["3", "4.75", "0.5", "8"])),
                 "--Qt", draw(st.sampled_from(["19.83", "51.31", "5", "150"]))]
    for _ in range(draw(st.sampled_from([0, 0, 0, 1, 2, 4]))):
        flag = draw(st.sampled_from(FLAGS))
        args += [flag, draw(junk)]
    if command != "base" and draw(st.booleans()):
        args += ["--K", draw(st.sampled_from(["0", "0.5", "2.2", "-1", "x"]))]
    # Small meshes keep every example fast; they are appended last so they win.
    args += ["--cells", draw(st.sampled_from(["8", "12"])), "--json"]
    if command == "dispersion":
        args += ["--K", draw(st.sampled_from(["0:1:0.5", "0,1", "1:0:1", "0:2:0"]))]
    return args


@pytest.mark.slow
@SETTINGS
@given(argv())
def test_cli_any_input_result_or_one_error_line(capsys, args):
    code = main(args)
    out, err = capsys.readouterr()
    event(f"exit status {code}")
    assert code in (0, 1, 2)
    assert "Traceback" not in err
    if code == 0:
        rec = json.loads(out)  # valid JSON; json.loads would accept NaN, so check:
        assert "NaN" not in out and "Infinity" not in out
        assert isinstance(rec, dict)
    else:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), err
        assert "internal error" not in lines[0], lines[0]


_SOLVER = {}


def _solver():
    if "s" not in _SOLVER:
        _SOLVER["s"] = BaseStateSolver(Resolution(16, 2))
    return _SOLVER["s"]


def _mostly(valid, wild):
    """Nine parts valid to one part wild, so that most examples reach the solver."""
    return st.integers(0, 9).flatmap(lambda i: wild if i == 0 else valid)


WILD = st.floats(allow_nan=True, allow_infinity=True)


@SETTINGS
# "valid": the physically sensible range, where most examples should solve; "wild": any
# float, where the contract is a clear error.
@given(Mt=_mostly(st.floats(min_value=0.5, max_value=8.0), WILD),
       Qt=_mostly(st.floats(min_value=5.0, max_value=300.0), WILD),
       e_p=_mostly(st.floats(min_value=0.5, max_value=1.0), st.floats(-0.5, 1.5)),
       e_w=_mostly(st.floats(min_value=0.0, max_value=1.0), st.floats(-0.5, 1.5)),
       v_m=_mostly(st.floats(min_value=0.55, max_value=0.7), st.floats(0.0, 1.0)))
@pytest.mark.slow
def test_api_any_input_result_or_clear_error(Mt, Qt, e_p, e_w, v_m):
    try:
        material = Material(e_p=e_p, e_w=e_w, v_m=v_m)
        state = _solver().solve(Mt, Qt, material)
        rec = state.as_dict()  # the record checks itself too (mass constraint in Y)
    except (InputError, SolverError) as exc:
        event(type(exc).__name__)
        assert str(exc)
        return
    event("solved")
    v, T = np.array(rec["v"]), np.array(rec["T"])
    assert np.all((v > 0) & (v < material.v_m)) and np.all(T > 0)
    assert math.isfinite(rec["H_over_dp"]) and rec["H_over_dp"] > 0


# ---- bounded flags (issue 11): out-of-range values are refused at once, with one line -------
HUGE = st.one_of(st.floats(min_value=1e3 + 1, max_value=1e308), st.sampled_from(["1e150", "1e308"]))
BOUNDED = [  # (command line without the bad flag, flag, strategy of values beyond its bound)
    (["eig", "--Mt", "3", "--Qt", "19.83", "--K", "0.5"], "--target", HUGE.map(lambda x: f"{float(x) * 1e3:g}")),
    (["eig", "--Mt", "3", "--Qt", "19.83"], "--K", HUGE.map(str)),
    (["eig", "--Mt", "3", "--Qt", "19.83", "--K", "0.5"], "--Kz", HUGE.map(str)),
    (["eig", "--Mt", "3", "--Qt", "19.83", "--K", "0.5"], "--atol",
     st.floats(min_value=1e-300, max_value=1e-15).map(repr)),
    (["dispersion", "--Mt", "3", "--Qt", "19.83"], "--K",
     st.integers(10_001, 10**9).map(lambda n: f"0:{n}:1")),
    (["pattern", "--Mt", "4.75", "--Qt", "51.31", "--K", "2.2", "--out", "p.png", "--ny", "4000"],
     "--nx", st.integers(1001, 10**6).map(str)),
    (["surface", "--Mt", "4.75", "--Qt", "51.31", "--pattern", "hexagons", "--out", "s.png"],
     "--radius", st.one_of(st.floats(1e-300, 0.0999), st.floats(100.1, 1e300)).map(repr)),
    (["neutral", "--Mt", "3", "--Qt-range", "20:30"], "--K-max", HUGE.map(str)),
    (["neutral", "--Mt", "3"], "--Qt-step", st.floats(1e-9, 0.1).map(repr)),
    (["diagram", "--out", "d", "--Qt", "10:140:5"], "--Mt",
     st.integers(200, 10**6).map(lambda n: f"1:{n}:1")),
    (["base", "--Mt", "3", "--Qt", "19.83"], "--g", st.floats(1e4 + 1, 1e308).map(repr)),
]


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case=st.sampled_from(range(len(BOUNDED))), data=st.data())
def test_out_of_range_flags_are_refused_quickly(capsys, tmp_path, monkeypatch, case, data):
    import time

    monkeypatch.chdir(tmp_path)
    base, flag, values = BOUNDED[case]
    value = data.draw(values)
    t0 = time.perf_counter()
    code = main(base + [flag, value])
    out, err = capsys.readouterr()
    event(f"{base[0]} {flag}")
    assert code == 2 and out == "", (base, flag, value, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert time.perf_counter() - t0 < 5.0
    assert not list(tmp_path.iterdir())


# ---- cache files (issue 11): no damaged entry can change or block a diagram -----------------
DIAGRAM = ["diagram", "--Mt", "3", "--Qt", "20,35", "--cells", "12", "--no-roots",
           "--no-progress", "--json"]
_CACHE = {}


def _reference_cache(tmp_path_factory):
    """One complete run (outputs and cache), shared by every example."""
    if "out" not in _CACHE:
        out = tmp_path_factory.mktemp("fuzzcache") / "d"
        assert main([*DIAGRAM, "--out", str(out)]) == 0
        _CACHE["out"] = out
        _CACHE["csv"] = (out / "diagram.csv").read_text()
    return _CACHE["out"]


entry_bytes = st.one_of(
    st.binary(max_size=64),
    st.sampled_from([b"[]", b"null", b"42", b"{}", b'{"status": "failed"}', b"\xff\xfe"]),
    st.text(max_size=40).map(str.encode),
)


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(damage=st.one_of(entry_bytes, st.tuples(st.sampled_from(["K0", "S", "H_over_dp", "Mt",
                                                                "Qt", "dominant", "inputs"]),
                                                 st.one_of(st.none(), st.floats(allow_nan=True),
                                                           st.text(max_size=4), st.integers()))))
@pytest.mark.slow
def test_damaged_cache_entry_never_changes_the_result(capsys, tmp_path_factory, damage):
    import shutil

    ref = _reference_cache(tmp_path_factory)
    out = tmp_path_factory.mktemp("fuzzrun") / "d"
    shutil.copytree(ref, out)
    victim = sorted((out / "cache" / "point").glob("*.json"))[0]
    if isinstance(damage, bytes):
        victim.write_bytes(damage)
    else:
        key, value = damage
        rec = json.loads(victim.read_text())
        rec[key] = value
        victim.write_text(json.dumps(rec))
    capsys.readouterr()
    code = main([*DIAGRAM, "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == 0, err
    assert "Traceback" not in err and "internal error" not in err
    _same_csv((out / "diagram.csv").read_text(), _CACHE["csv"])


def _same_csv(text: str, ref: str, rtol: float = 1e-8, atol: float = 1e-12):
    """The same table: identical text fields, numbers equal to `rtol` (a recomputed point
    starts its continuation elsewhere and may differ at round-off: never compare to the
    last digit)."""
    rows, ref_rows = [r.split(",") for r in text.splitlines()], [r.split(",") for r in ref.splitlines()]
    assert len(rows) == len(ref_rows) and rows[0] == ref_rows[0]
    for row, ref_row in zip(rows[1:], ref_rows[1:]):
        assert len(row) == len(ref_row)
        for a, b in zip(row, ref_row):
            try:
                x, y = float(a), float(b)
            except ValueError:
                assert a == b
                continue
            assert abs(x - y) <= atol + rtol * abs(y), (a, b)
