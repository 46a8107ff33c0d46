"""Tests of the (X, Y) layer, which runs on the real PETSc build (dolfinx_mpc): `make test`
runs this folder in a second pytest session with FEM_GRANULAR_SCALAR=real (the main session,
on the complex build, leaves it out: tests/conftest.py)."""

import numpy as np
from petsc4py import PETSc


if np.dtype(PETSc.ScalarType).kind == "c":
    raise RuntimeError("tests/layer runs on the real PETSc build: FEM_GRANULAR_SCALAR=real "
                       ".venv/bin/python -m pytest tests/layer (make test does)")
