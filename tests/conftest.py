"""After a physics edit (e.g. a new g0 in forms/coefficients.py): every test carries one marker.
  pytest -m consistency  MUST pass: operators agree, balances close, independent solvers agree,
                         convergence rates and symmetries hold, at several points and materials.
  pytest -m contract     MUST pass: CLI flags, JSON keys, exit statuses, errors, files, caches.
  pytest -m regression   is EXPECTED to move (stored numbers; `-m paper`: the paper's digits):
                         review each failure as a change of results, then re-record the stored
                         values with `.venv/bin/python tests/eigen/test_release_reference.py --record`
                         and update the measured numbers quoted in the failing tests.
A consistency or contract failure is a bug in the edit, never an expected change.
Shared fixtures: solvers are expensive to set up, so tests share them."""

import contextlib
import csv
import io
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from fem_granular.base import BaseStateSolver
from fem_granular.core import Material
from fem_granular.core.paper import POINT_A, POINT_B

# tests/layer runs on the real PETSc build, in its own session (make test); not in this one.
if np.dtype(__import__("petsc4py.PETSc", fromlist=["PETSc"]).ScalarType).kind == "c":
    collect_ignore = ["layer"]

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


# ---- shared checks of the files scenes and commands write -------------------------------------
def check_png(path, min_bytes: int = 10_000, min_size=(200, 150)) -> tuple[int, int]:
    """A PNG that an image viewer can show: the signature, an IHDR of at least `min_size`
    pixels, more than `min_bytes` (a blank canvas compresses to far less). Returns (w, h)."""
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    assert data[12:16] == b"IHDR", f"{path} has no IHDR chunk"
    width, height = struct.unpack(">II", data[16:24])
    assert width >= min_size[0] and height >= min_size[1], f"{path}: {width} x {height} pixels"
    assert len(data) > min_bytes, f"{path}: {len(data)} bytes, looks blank"
    return width, height


def read_csv(path, numeric=True) -> list[dict]:
    """The rows of a CSV the package wrote, as dicts; with `numeric`, every field that parses
    as a number is a float, and no number may be NaN or infinite (the package never writes
    one)."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows, f"{path} has no rows"
    if numeric:
        for row in rows:
            for key, value in row.items():
                try:
                    x = float(value)
                except (TypeError, ValueError):
                    continue
                assert math.isfinite(x), f"{path}: {key} = {value}"
                row[key] = x
    return rows


def cli_json(*argv):
    """Run the CLI in-process, expect exit 0, return its one JSON object."""
    from fem_granular.cli.main import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main([str(a) for a in argv]) == 0
    return json.loads(buf.getvalue())


# ---- events found at run time (consistency tests hold for any physics) -----------------------
def first_change(xs, prop, prefer=None):
    """The first pair of neighbours (a, b) of the sequence `xs` where prop(a) != prop(b),
    or None: how a consistency test finds the event it needs (a crossing, a chief born or
    vanishing) under whatever physics forms/ holds, instead of assuming where it sits.
    `prefer`: a pair (a, b) to try first (where the paper's physics has the event), taken
    if prop differs there. prop is evaluated once per value."""
    seen = {}

    def p(x):
        if x not in seen:
            seen[x] = prop(x)
        return seen[x]

    if prefer is not None and p(prefer[0]) != p(prefer[1]):
        return tuple(prefer)
    xs = list(xs)
    for a, b in zip(xs, xs[1:]):
        if p(a) != p(b):
            return a, b
    return None
