"""The hand-over of `evolve --dim 2` to the real PETSc build is decided from the raw command
line, before anything starts MPI (a rank of mpirun that has started MPI cannot exec itself:
cli.launch)."""

import subprocess
import sys

import pytest

from fem_granular.cli import launch


@pytest.mark.contract
@pytest.mark.parametrize("argv,real", [
    (["evolve", "--dim", "2", "--Mt", "3"], True),
    (["evolve", "--Mt", "3", "--dim=2"], True),
    (["evolve", "--dim", "1"], False),
    (["evolve", "--Mt", "3"], False),
    (["eig", "--dim", "2"], False),
    ([], False),
    (["evolve", "--dim"], False),
])
def test_the_layer_is_recognised_from_the_raw_tokens(argv, real):
    assert launch.needs_real_build(argv) is real


@pytest.mark.contract
def test_the_command_line_starts_no_mpi_before_the_hand_over():
    """Importing the entry point loads neither mpi4py nor petsc4py nor dolfinx."""
    code = ("import sys, fem_granular.cli.main; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('mpi4py', 'petsc4py', 'dolfinx')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
