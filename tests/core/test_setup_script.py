"""scripts/setup.sh notices a copied or moved checkout (issue 27): `cp -r` of a checkout with
its .venv must not silently run the original's code.

A real copy and set-up would reinstall from the package index; here the decision is checked
on a minimal tree with a .venv as pip leaves it (an interpreter, the stamp, the editable
install's direct_url.json, a console script's interpreter line), all naming the original
checkout, then copied: FEM_GRANULAR_SETUP_CHECK=1 makes the script report whether the .venv
belongs to the checkout it runs in, and change nothing.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "setup.sh"

pytestmark = pytest.mark.contract


def fake_checkout(where: Path, stamp_text: str | None = None) -> Path:
    """A checkout at `where` with a .venv made for it, the way setup.sh and pip leave it."""
    (where / "scripts").mkdir(parents=True)
    shutil.copy2(SCRIPT, where / "scripts" / "setup.sh")
    shutil.copy2(ROOT / "pyproject.toml", where / "pyproject.toml")
    venv = where / ".venv"
    (venv / "bin").mkdir(parents=True)
    (venv / "bin" / "python").symlink_to("/usr/bin/python3")
    # a venv's configuration, so that this interpreter's site-packages are the tree's own
    # (whatever a script run on the tree writes stays in it)
    (venv / "pyvenv.cfg").write_text("home = /usr/bin\ninclude-system-site-packages = true\n")
    real = where.resolve()
    (venv / "bin" / "fem-granular").write_text(
        f"#!{real}/.venv/bin/python\nimport sys\nfrom fem_granular.cli.main import main\n"
        "sys.exit(main())\n")
    info = venv / "lib" / "python3.11" / "site-packages" / "fem_granular-0.1.0.dist-info"
    info.mkdir(parents=True)
    (info / "direct_url.json").write_text(json.dumps(
        {"dir_info": {"editable": True}, "url": f"file://{real}"}))
    (venv / ".fem-granular-installed").write_text(
        f"{real}\n" if stamp_text is None else stamp_text)
    return where


def check(checkout: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, FEM_GRANULAR_SETUP_CHECK="1")
    return subprocess.run(["bash", str(checkout / "scripts" / "setup.sh")], env=env,
                          capture_output=True, text=True, timeout=120)


needs_python3 = pytest.mark.skipif(not Path("/usr/bin/python3").exists(),
                                   reason="setup.sh makes .venv from /usr/bin/python3")


@needs_python3
def test_a_checkout_owns_its_venv(tmp_path):
    original = fake_checkout(tmp_path / "original")
    out = check(original)
    assert out.returncode == 0, out.stdout + out.stderr
    assert f".venv belongs to {original.resolve()}" in out.stdout


@needs_python3
@pytest.mark.parametrize("how", ["copy", "move"])
def test_a_copied_or_moved_checkout_gets_a_venv_of_its_own(tmp_path, how):
    original = fake_checkout(tmp_path / "original")
    other = tmp_path / "with space" / "elsewhere"
    other.parent.mkdir()
    if how == "copy":
        shutil.copytree(original, other, symlinks=True)
    else:
        shutil.move(original, other)
    out = check(other)
    assert out.returncode == 1, out.stdout + out.stderr
    assert f".venv was made for {original.resolve()}" in out.stdout
    assert "would be recreated" in out.stdout
    assert (other / ".venv" / "bin" / "fem-granular").exists()   # the check changed nothing


@needs_python3
def test_a_stamp_from_before_paths_were_recorded_is_judged_by_the_install(tmp_path):
    """An empty stamp (older setup.sh): the editable install's record decides."""
    original = fake_checkout(tmp_path / "original", stamp_text="")
    assert check(original).returncode == 0
    copy = tmp_path / "copy"
    shutil.copytree(original, copy, symlinks=True)
    assert check(copy).returncode == 1
