"""A serial child of an mpirun rank runs outside the rank's job, on the build it asks for."""

import pytest

from fem_granular.core.petsc_build import serial_environment


@pytest.mark.contract
def test_launcher_variables_are_dropped_and_the_build_chosen(monkeypatch):
    for k, v in {"OMPI_COMM_WORLD_RANK": "1", "PMIX_RANK": "1", "PMI_RANK": "1",
                 "PRTE_MCA_x": "y", "OMPI_ALLOW_RUN_AS_ROOT": "1", "PETSC_DIR": "/p",
                 "FEM_GRANULAR_SCALAR": "real"}.items():
        monkeypatch.setenv(k, v)
    complex_env = serial_environment("complex")
    assert not any(k.startswith(("OMPI_COMM", "PMIX_", "PMI_", "PRTE_")) for k in complex_env)
    assert complex_env["OMPI_ALLOW_RUN_AS_ROOT"] == "1" and complex_env["PETSC_DIR"] == "/p"
    assert "FEM_GRANULAR_SCALAR" not in complex_env
    assert serial_environment("real")["FEM_GRANULAR_SCALAR"] == "real"
    with pytest.raises(ValueError):
        serial_environment("quad")


@pytest.mark.contract
def test_a_child_gives_its_json_or_its_error_line():
    import sys

    from fem_granular.core import SolverError
    from fem_granular.core.petsc_build import run_child

    ok = [sys.executable, "-c", "import json, os; print(json.dumps("
          "{'scalar': os.environ.get('FEM_GRANULAR_SCALAR')}))"]
    assert run_child(ok, "real", "the probe", 60) == {"scalar": "real"}
    assert run_child(ok, "complex", "the probe", 60) == {"scalar": None}
    bad = [sys.executable, "-c", "import sys; print('noise', file=sys.stderr); "
           "print('error: the cause', file=sys.stderr); sys.exit(1)"]
    with pytest.raises(SolverError, match="the probe failed \\(real PETSc subprocess\\): "
                                          "error: the cause"):
        run_child(bad, "real", "the probe", 60)
    slow = [sys.executable, "-c", "import time; time.sleep(5)"]
    with pytest.raises(SolverError, match="did not finish in 0.5 s"):
        run_child(slow, "real", "the probe", 0.5)
