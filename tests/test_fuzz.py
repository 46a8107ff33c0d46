"""Property-based input fuzzing (hypothesis): any input to the CLI or the Python API gives a
result or a clear error, never a traceback, a NaN or a hang."""

import json
import math

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from fem_granular.basestate import BaseStateSolver
from fem_granular.cli import main
from fem_granular.errors import InputError, SolverError
from fem_granular.parameters import Material, Resolution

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
