"""After a physics edit (e.g. a new g0 in forms/coefficients.py): every test carries one marker.
  pytest -m consistency  MUST pass: operators agree, balances close, independent solvers agree,
                         convergence rates and symmetries hold, at several points and materials.
  pytest -m contract     MUST pass: CLI flags, JSON keys, exit statuses, errors, files, caches.
  pytest -m regression   is EXPECTED to move (stored numbers; `-m paper`: the paper's digits):
                         review each failure as a change of results, then re-record the stored
                         values with `.venv/bin/python tests/test_release_reference.py --record`
                         and update the measured numbers quoted in the failing tests.
A consistency or contract failure is a bug in the edit, never an expected change.
Shared fixtures: solvers are expensive to set up, so tests share them."""

import contextlib
import importlib.util
import io
import json
import sys
from pathlib import Path

import pytest

from fem_granular.base import BaseStateSolver
from fem_granular.core import Material

POINT_A = (3.0, 19.83)
POINT_B = (4.75, 51.31)
# Consistency tests run at these operating points and materials (table 1 and a different one).
POINTS = [POINT_A, POINT_B, (2.5, 60.0), (5.0, 27.7)]
OTHER_MATERIAL = Material(e_p=0.8, e_w=0.7, phi=0.3, v_m=0.6)
MATERIALS = [Material(), OTHER_MATERIAL]
MATERIAL_IDS = ["table1", "other"]


@pytest.fixture(scope="session")
def base_solver():
    return BaseStateSolver(material=Material())  # the defaults users get


@pytest.fixture(scope="session")
def state_A(base_solver):
    return base_solver.solve(*POINT_A)


def load_benchmark(name: str):
    """A module of benchmarks/ (not a package), e.g. bvp_reference, registered in sys.modules
    (its dataclasses look their module up there)."""
    if name in sys.modules:
        return sys.modules[name]
    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def cli_json(*argv):
    """Run the CLI in-process, expect exit 0, return its one JSON object."""
    from fem_granular.cli.main import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main([str(a) for a in argv]) == 0
    return json.loads(buf.getvalue())
