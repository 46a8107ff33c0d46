"""The extension loop: a researcher edits the physics, and the consistency tests still pass.

Two edits a researcher makes (issue 27), applied to a copy of the checkout in a temporary
directory, never to this one:

(a) a closure swap: f3 of forms/coefficients.py times (1 + 0.5 v);
(b) a new plate loss term beta v T*^(3/2) in forms.constitutive.plate_energy_flux, with its
    Material field `beta` (one line in fem_granular/core/parameters.py, flag --beta; its
    default is 0.3 in the copy, so every test that builds Material() runs with the term).

The consistency tests (balances close, routes agree, derivatives match differences) must hold
for any physics, so all of them (`-m "consistency and not slow"`) are run in a subprocess
against the edited copy and must pass. The copy comes first on PYTHONPATH, ahead of the editable install's finder (a
meta-path hook that Python consults after sys.path), and `test_the_copy_is_what_runs` checks
that the subprocess really imports it. FFCx's cache is keyed by the form signature, so the
edited forms compile once and the checkout's own compiled forms stay valid.

By hand: `.venv/bin/python tests/forms/test_extension_loop.py DIR [--no-closure] [--no-plate]`
makes such a copy in DIR; then `cd DIR && PYTHONPATH=$PWD .venv-of-the-checkout/bin/python -m
pytest -m consistency ...` runs any selection against it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
COPIED = ("forms", "fem_granular", "tests", "benchmarks", "demos", "pyproject.toml")
BETA = 0.3

# The whole consistency set (base, eigen, chiefs, evolve, diagram, patterns, forms): about
# 4.5 minutes on two cores once the edited forms are compiled (the first run compiles them,
# a few minutes more; FFCx caches them by signature).
SELECTION = ["tests"]
IGNORED = ["tests/forms/test_extension_loop.py"]   # no recursion


def _replace_once(path: Path, old: str, new: str):
    text = path.read_text()
    if text.count(old) != 1:
        raise AssertionError(f"the extension-loop edit expects {old!r} exactly once in {path}")
    path.write_text(text.replace(old, new))


def closure_swap(root: Path):
    """(a): f3 -> f3 (1 + 0.5 v). The paper's f3 is kept under another name and wrapped, which
    is the same function as editing its body (f6 and every derivative follow by themselves)."""
    path = root / "forms" / "coefficients.py"
    _replace_once(path, "\ndef f3(v, p):", "\ndef _f3_paper(v, p):")
    with path.open("a") as fh:
        fh.write('\n\ndef f3(v, p):\n    """Extension-loop test: a closure swap."""\n'
                 "    return (1 + 0.5 * v) * _f3_paper(v, p)\n")


def plate_term(root: Path, beta: float = BETA):
    """(b): plate_energy_flux gains + beta v T*^(3/2) (a loss), and Material a field beta."""
    path = root / "forms" / "constitutive.py"
    _replace_once(path, "\ndef plate_energy_flux(v, T, Qt, p, heating=0):",
                  "\ndef _plate_energy_flux_paper(v, T, Qt, p, heating=0):")
    with path.open("a") as fh:
        fh.write('\n\ndef plate_energy_flux(v, T, Qt, p, heating=0):\n'
                 '    """Extension-loop test: a new plate loss term beta v T*^(3/2)."""\n'
                 "    return _plate_energy_flux_paper(v, T, Qt, p, heating) + p.beta * v * T**1.5\n")
    _replace_once(root / "fem_granular" / "core" / "parameters.py",
                  "\n    def __post_init__(self):\n        for f in dataclasses.fields(self):",
                  f'\n    beta: float = parameter({beta!r}, "--beta", "plate loss coefficient beta",'
                  " (0.0, 1e3, False, False))\n"
                  "\n    def __post_init__(self):\n        for f in dataclasses.fields(self):")


def edited_checkout(dst: Path, closure: bool = True, plate: bool = True) -> Path:
    """A copy of this checkout's sources in `dst` with the edits applied."""
    dst.mkdir(parents=True, exist_ok=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache")
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=ignore)
        else:
            shutil.copy2(src, dst / name)
    if closure:
        closure_swap(dst)
    if plate:
        plate_term(dst)
    return dst


def _env(root: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(root), *filter(None, [env.get("PYTHONPATH")])])
    env.pop("PYTEST_ADDOPTS", None)
    env.pop("PYTEST_XDIST_WORKER", None)
    return env


@pytest.fixture(scope="module")
def edited(tmp_path_factory):
    return edited_checkout(tmp_path_factory.mktemp("extension") / "checkout")


@pytest.mark.consistency
@pytest.mark.slow
def test_the_copy_is_what_runs(edited):
    """The subprocess imports the edited forms and Material, and derives the new field's
    flag, sensitivity and critical-point keys from Material alone."""
    code = ("import forms, fem_granular; from forms import coefficients as cf;"
            "from fem_granular.core import Material;"
            "from fem_granular.eigen import PARAMS; from fem_granular.chiefs import CRITICAL_PARAMS;"
            "print(forms.__file__); print(fem_granular.__file__); print(Material().beta);"
            "print(' '.join(PARAMS)); print(' '.join(CRITICAL_PARAMS));"
            "print(' '.join(f for f, _, _ in Material.cli_fields()))")
    out = subprocess.run([sys.executable, "-c", code], cwd=edited, env=_env(edited),
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    forms_file, pkg_file, beta, params, critical, flags = out.stdout.splitlines()
    assert Path(forms_file).is_relative_to(edited) and Path(pkg_file).is_relative_to(edited)
    assert float(beta) == BETA
    assert params.split() == ["K", "Mt", "Qt", "ep", "ew", "phi", "alpha", "vm", "beta"]
    assert critical.split() == ["Mt", "ep", "ew", "phi", "alpha", "vm", "beta"]
    assert "--beta" in flags.split()


@pytest.mark.consistency
@pytest.mark.slow
def test_consistency_tests_pass_after_a_physics_edit(edited):
    """The consistency selection passes against the closure swap and the new plate term."""
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
           "-m", "consistency and not slow", *SELECTION,
           *(f"--ignore={p}" for p in IGNORED)]
    out = subprocess.run(cmd, cwd=edited, env=_env(edited), capture_output=True, text=True,
                         timeout=3600)
    tail = "\n".join(out.stdout.splitlines()[-60:])
    assert out.returncode == 0, f"consistency tests fail after a physics edit:\n{tail}\n{out.stderr[-2000:]}"
    assert " passed" in out.stdout


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description="make an edited copy of the checkout")
    ap.add_argument("dst", type=Path)
    ap.add_argument("--no-closure", dest="closure", action="store_false")
    ap.add_argument("--no-plate", dest="plate", action="store_false")
    a = ap.parse_args()
    print(edited_checkout(a.dst, a.closure, a.plate))
