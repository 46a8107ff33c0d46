"""scripts/test-debian.sh runs as root: its safety rules, checked in a sandbox.

Nothing here runs debootstrap or a real chroot: `debootstrap`, `apt-get` and `chroot` are
stand-ins on PATH that only record their call (and, for the trap test, take their time). Every
run happens inside its own private mount namespace (`unshare -m --propagation private`), so
the binds the script makes (or a test makes, to play a killed run's leftovers) are invisible
to the rest of the machine and vanish with the namespace; the temporary trees are then plain
directories. FEM_GRANULAR_DEBIAN_CHECK_ONLY=1 makes the script stop after its checks and
clean-up, before it would build or mount anything.
"""

from __future__ import annotations

import fcntl
import os
import shlex
import shutil
import subprocess
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "test-debian.sh"
DIST = "forky"
ROOT_MARKER = ".fem-granular-chroots"
TREE_MARKER = ".fem-granular-chroot"

pytestmark = pytest.mark.contract


def _can_sandbox() -> str | None:
    if os.geteuid() != 0:
        return "the script and its sandbox need root"
    if not Path("/etc/debian_version").exists():
        return "the script needs a Debian host"
    for tool in ("unshare", "mount", "umount", "flock", "setsid", "mountpoint"):
        if shutil.which(tool) is None:
            return f"no {tool}"
    try:
        probe = subprocess.run(["unshare", "-m", "--propagation", "private", "true"],
                               capture_output=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"no private mount namespace ({exc})"
    return None if probe.returncode == 0 else "no private mount namespace (unshare -m)"


_REASON = _can_sandbox()
needs_sandbox = pytest.mark.skipif(_REASON is not None, reason=str(_REASON))


@pytest.fixture
def sandbox(tmp_path):
    """A bin directory of stand-ins, and the log they write."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    log = tmp_path / "calls.log"
    for name in ("debootstrap", "apt-get"):
        (bin_dir / name).write_text(f'#!/bin/sh\necho "{name} $*" >> "{log}"\nexit 1\n')
    # chroot: record, optionally take SHIM_SLEEP seconds, then leave a sign it went on
    (bin_dir / "chroot").write_text(textwrap.dedent(f"""\
        #!/bin/sh
        echo "chroot $*" >> "{log}"
        if [ -n "$SHIM_SLEEP" ]; then sleep "$SHIM_SLEEP"; touch "$SHIM_AFTER"; fi
        exit 1
        """))
    for f in bin_dir.iterdir():
        f.chmod(0o755)
    return bin_dir, log


def run_script(sandbox, root, *args, before="", after="", check_only=True, env=None,
               timeout=120):
    """Run test-debian.sh DIST ARGS in a private mount namespace, with shell code `before`
    (e.g. a stale bind) and `after` (checks, in the same namespace). Returns (rc of the
    script, stdout, stderr)."""
    bin_dir, _ = sandbox
    e = dict(os.environ)
    e["PATH"] = f"{bin_dir}:{e['PATH']}"
    e["FEM_GRANULAR_CHROOTS"] = str(root)
    e.pop("FEM_GRANULAR_DEBIAN_CHECK_ONLY", None)
    if check_only:
        e["FEM_GRANULAR_DEBIAN_CHECK_ONLY"] = "1"
    e.update(env or {})
    cmd = " ".join(shlex.quote(a) for a in ("bash", str(SCRIPT), DIST, *args))
    body = f"set -u\n{before}\n{cmd}\nrc=$?\n{after}\necho \"script-rc=$rc\"\n"
    out = subprocess.run(["unshare", "-m", "--propagation", "private", "bash", "-c", body],
                         env=e, capture_output=True, text=True, timeout=timeout)
    lines = out.stdout.splitlines()
    assert lines and lines[-1].startswith("script-rc="), (out.stdout, out.stderr)
    return int(lines[-1].split("=")[1]), "\n".join(lines[:-1]), out.stderr


def own_tree(root: Path, finished: bool = True) -> Path:
    """A tree as the script leaves it: its root marked, the tree marked; `finished`: past
    debootstrap and the tools."""
    root.mkdir(parents=True, exist_ok=True)
    (root / ROOT_MARKER).write_text("fem-granular chroots\n")
    tree = root / DIST
    for fs in ("proc", "sys", "dev", "etc"):
        (tree / fs).mkdir(parents=True, exist_ok=True)
    (tree / TREE_MARKER).write_text("fem-granular chroot\n")
    (tree / "etc" / "debian_version").write_text("13.0\n")
    if finished:
        (tree / ".fem-granular-base").touch()
        (tree / ".fem-granular-tools").touch()
    return tree


def foreign_tree(path: Path) -> Path:
    """Somebody else's chroot (say sbuild's): files, no marker of ours."""
    (path / "etc").mkdir(parents=True)
    (path / "etc" / "debian_version").write_text("12.0\n")
    (path / "precious").write_text("not yours\n")
    return path


# ---- never delete a tree it did not create -------------------------------------------------------
@needs_sandbox
def test_a_foreign_tree_in_a_dedicated_root_is_refused_and_kept(sandbox, tmp_path):
    root = tmp_path / "chroots"
    root.mkdir()
    (root / ROOT_MARKER).write_text("fem-granular chroots\n")
    tree = foreign_tree(root / DIST)
    rc, out, err = run_script(sandbox, root, "test")
    assert rc == 2, (out, err)
    assert err.startswith("error: ") and "not created by test-debian.sh" in err
    assert (tree / "precious").read_text() == "not yours\n"
    assert not sandbox[1].exists()          # nothing built, nothing run


@needs_sandbox
def test_an_existing_root_that_is_not_dedicated_is_refused(sandbox, tmp_path):
    """FEM_GRANULAR_CHROOTS=/srv/chroot holding sbuild's chroots: not touched."""
    root = tmp_path / "srv-chroot"
    tree = foreign_tree(root / DIST)
    foreign_tree(root / "bookworm-amd64-sbuild")
    rc, out, err = run_script(sandbox, root, "test")
    assert rc == 2, (out, err)
    assert "is not empty and has no" in err and len(err.splitlines()) == 1
    assert (tree / "precious").exists() and not (root / ROOT_MARKER).exists()


@needs_sandbox
def test_a_root_of_the_earlier_script_is_adopted(sandbox, tmp_path):
    """A root the previous version made (no root marker; finished trees marked
    .fem-granular-base, debootstrap logs) is recognised as this script's, not refused."""
    root = tmp_path / "chroots"
    for dist in (DIST, "sid"):
        (root / dist / "etc").mkdir(parents=True)
        (root / dist / ".fem-granular-base").touch()
        (root / f"{dist}.debootstrap.log").write_text("I: Base system installed\n")
    rc, out, err = run_script(sandbox, root, "test")
    assert rc == 0, (out, err)
    assert (root / ROOT_MARKER).exists() and (root / DIST / TREE_MARKER).exists()
    assert (root / "sid" / ".fem-granular-base").exists()


@needs_sandbox
def test_an_unfinished_tree_of_its_own_is_rebuilt(sandbox, tmp_path):
    root = tmp_path / "chroots"
    tree = own_tree(root, finished=False)
    rc, out, err = run_script(sandbox, root, "test")
    assert rc == 0, (out, err)
    assert not tree.exists() and "checks passed" in out


@needs_sandbox
@pytest.mark.parametrize("given", ["/", "/srv", "/tmp/..", "/usr/local/chroots", "//"])
def test_slash_and_system_directories_are_refused(sandbox, given):
    rc, out, err = run_script(sandbox, given, "test")
    assert rc == 2, (out, err)
    assert err.startswith("error: FEM_GRANULAR_CHROOTS=") and len(err.splitlines()) == 1


# ---- canonical paths, decoded mountinfo, stale binds ---------------------------------------------
@needs_sandbox
def test_stale_binds_below_a_path_with_a_space_are_unmounted_first(sandbox, tmp_path):
    """A kill -9 left /proc (twice, stacked) and /dev bound into a tree whose root has a
    space and is named through a symbolic link with a trailing slash: all unmounted before
    anything else, none stacked."""
    real = tmp_path / "with space" / "chroots"
    tree = own_tree(real)
    link = tmp_path / "link"
    link.symlink_to(real)
    src = tmp_path / "stale"
    src.mkdir()
    q = shlex.quote
    before = "\n".join(f"mount --bind {q(str(src))} {q(str(tree / fs))} || exit 9"
                       for fs in ("proc", "proc", "dev"))
    after = "\n".join(f"mountpoint -q {q(str(tree / fs))} && echo STILL-{fs}"
                      for fs in ("proc", "dev"))
    rc, out, err = run_script(sandbox, f"{link}/", "test", before=before, after=after)
    assert rc == 0, (out, err)
    assert "STILL" not in out
    assert "stale binds" in err


# ---- traps, locks, quoting ------------------------------------------------------------------------
@pytest.mark.slow
@needs_sandbox
def test_sigterm_ends_the_run_and_unmounts(sandbox, tmp_path):
    """SIGTERM while the command runs in the tree: the trap ends it, unmounts /proc, /sys
    and /dev, and the script exits 143 at once; the run does not go on."""
    root = tmp_path / "chroots"
    tree = own_tree(root)
    went_on = tmp_path / "went-on"
    q = shlex.quote
    cmd = " ".join(q(a) for a in ("bash", str(SCRIPT), DIST, "run", "true"))
    body = textwrap.dedent(f"""\
        {cmd} &
        pid=$!
        for i in $(seq 100); do grep -q chroot {q(str(sandbox[1]))} 2>/dev/null && break; sleep 0.1; done
        t0=$(date +%s%N)
        kill -TERM $pid
        wait $pid
        rc=$?
        t1=$(date +%s%N)
        for fs in proc sys dev; do mountpoint -q {q(str(tree))}/$fs && echo STILL-$fs; done
        echo "elapsed_ms=$(( (t1 - t0) / 1000000 ))"
        echo "script-rc=$rc"
        """)
    e = dict(os.environ, PATH=f"{sandbox[0]}:{os.environ['PATH']}",
             FEM_GRANULAR_CHROOTS=str(root), SHIM_SLEEP="6", SHIM_AFTER=str(went_on))
    e.pop("FEM_GRANULAR_DEBIAN_CHECK_ONLY", None)
    out = subprocess.run(["unshare", "-m", "--propagation", "private", "bash", "-c", body],
                         env=e, capture_output=True, text=True, timeout=120)
    lines = out.stdout.splitlines()
    assert lines[-1] == "script-rc=143", (out.stdout, out.stderr)
    assert not any(line.startswith("STILL") for line in lines), out.stdout
    assert int(lines[-2].split("=")[1]) < 4000        # did not wait for the command
    time.sleep(7)                                      # the command would have finished
    assert not went_on.exists()                        # ... it was ended with the run


@pytest.mark.slow
@needs_sandbox
def test_one_run_per_chroot(sandbox, tmp_path):
    root = tmp_path / "chroots"
    own_tree(root)
    with open(root / f".{DIST}.lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        rc, out, err = run_script(sandbox, root, "test",
                                  env={"FEM_GRANULAR_CHROOT_LOCK_WAIT": "1"})
    assert rc == 1, (out, err)
    assert err.splitlines()[-1].startswith("error: another run holds the lock")
    assert not sandbox[1].exists()


@needs_sandbox
@pytest.mark.parametrize("target", ["test; touch {x}", "$(touch {x})", "-f /dev/null"])
def test_the_make_target_is_never_pasted_into_a_shell(sandbox, tmp_path, target):
    root = tmp_path / "chroots"
    own_tree(root)
    witness = tmp_path / "pasted"
    rc, out, err = run_script(sandbox, root, target.format(x=witness), check_only=False)
    assert rc == 2, (out, err)
    assert err.startswith("error: the make target") and not witness.exists()


@needs_sandbox
def test_interface_and_usage_errors(sandbox, tmp_path):
    rc, _, err = run_script(sandbox, tmp_path / "r", "run")
    assert rc == 2 and err == "error: run needs a command\n"
    bad = subprocess.run(["bash", str(SCRIPT), "potato"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.startswith("error: DIST must be")


def test_script_parses():
    assert subprocess.run(["bash", "-n", str(SCRIPT)]).returncode == 0
