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
