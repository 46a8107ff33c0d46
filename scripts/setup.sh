#!/usr/bin/env bash
# Idempotent set-up used by `make demo` and `make test`: installs what is missing and is
# quick (well under a second) when everything is already there.
#
#  1. Debian's FEniCSx stack (real + complex dolfinx, petsc4py, slepc4py, dolfinx_mpc): on
#     Debian 12 dolfinx 0.5, on Debian 13 0.9, on unstable 0.11; the same package names.
#  2. .venv/ from Debian's /usr/bin/python3 with --system-site-packages, so it sees (1).
#  3. A start-up hook (.pth) in .venv that selects the complex PETSc/SLEPc build before any
#     module is imported; FEM_GRANULAR_SCALAR=real selects the real build instead (used only
#     by the dolfinx_mpc check, which Debian builds against real PETSc).
#  4. The project installed editable, numpy pinned to Debian's version (petsc4py and dolfinx
#     are compiled against it), then pyvista for the off-screen images: VTK's binary wheels
#     can lag a new Python, and without one the images are skipped (said here and in the
#     report), never a failed install.
#  5. A .venv belongs to one checkout: the editable install and the console scripts' interpreter
#     lines name its path. A checkout copied (`cp -r`) or moved with its .venv would silently run
#     the original's code, so the checkout's real path is recorded in the stamp, and a .venv
#     whose stamp, editable install (direct_url.json) or `fem-granular` script names another
#     place is recreated here. FEM_GRANULAR_SETUP_CHECK=1 only reports that verdict (exit 0:
#     the .venv belongs here, or there is none; 1: it would be recreated) and changes nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
here=$(pwd -P)
stamp=.venv/.fem-granular-installed

# Where the existing .venv was made for, or "" if it belongs here (or does not exist).
venv_elsewhere() {
  [ -e .venv ] || return 0
  if [ ! -x .venv/bin/python ]; then echo "(no interpreter)"; return 0; fi
  /usr/bin/python3 - "$here" <<'PY'
import glob, json, os, sys, urllib.parse
here = sys.argv[1]
found = []
stamp = ".venv/.fem-granular-installed"
if os.path.isfile(stamp):
    recorded = open(stamp).read().strip()
    if recorded:                      # an empty stamp: made before paths were recorded
        found.append(recorded)
for rec in glob.glob(".venv/lib/python3*/site-packages/fem_granular-*.dist-info/direct_url.json"):
    try:
        url = json.load(open(rec))["url"]
    except (OSError, ValueError, KeyError):
        continue
    if url.startswith("file://"):
        found.append(urllib.parse.unquote(url[len("file://"):]))
try:
    import re
    m = re.match(r"#!(.*)/\.venv/bin/python[0-9.]*$", open(".venv/bin/fem-granular").readline().rstrip())
    if m:
        found.append(m.group(1))
except OSError:
    pass
other = [f for f in found if os.path.realpath(f) != here]
print(other[0] if other else "")
PY
}
elsewhere=$(venv_elsewhere)
if [ -n "${FEM_GRANULAR_SETUP_CHECK:-}" ]; then
  if [ -n "$elsewhere" ]; then
    echo "setup: .venv was made for $elsewhere, not $here: it would be recreated"; exit 1
  fi
  echo "setup: .venv belongs to $here (or does not exist yet)"; exit 0
fi
if [ -n "$elsewhere" ]; then
  # A copy or a move: its editable install and scripts run the other checkout's code.
  echo "setup: .venv was made for $elsewhere, not $here (a copied or moved checkout): recreating it"
  rm -rf -- "$here/.venv"
elif [ -f "$stamp" ] && [ ! -s "$stamp" ]; then
  # a stamp from before paths were recorded, of a .venv that belongs here: record the path,
  # keeping the stamp's time (it says when the install was made)
  printf '%s\n' "$here" > "$stamp.new" && touch -r "$stamp" "$stamp.new" && mv -- "$stamp.new" "$stamp"
fi

APT_PACKAGES=(python3-dolfinx python3-dolfinx-real python3-dolfinx-complex python3-petsc4py
              python3-slepc4py python3-dolfinx-mpc python3-scipy python3-matplotlib
              python3-venv python3-pip
              libegl1 libegl-mesa0 libgl1-mesa-dri)  # EGL + llvmpipe: VTK renders off-screen

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv from /usr/bin/python3 (system site packages)"
  /usr/bin/python3 -m venv --system-site-packages .venv
fi

purelib=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
petsc_base=$(ls -d /usr/lib/petscdir/petsc3.*/ 2>/dev/null | sort -V | tail -n 1)
slepc_base=$(ls -d /usr/lib/slepcdir/slepc3.*/ 2>/dev/null | sort -V | tail -n 1)
arch=$(ls "$petsc_base" | grep -- '-complex$' | sed 's/-complex$//')
if [ -z "$petsc_base" ] || [ -z "$slepc_base" ] || [ -z "$arch" ]; then
  echo "error: no complex PETSc/SLEPc build under /usr/lib/petscdir, /usr/lib/slepcdir" >&2
  exit 1
fi
pth="$purelib/00-fem-granular-petsc.pth"
line="import os; _s = 'real' if os.environ.get('FEM_GRANULAR_SCALAR') == 'real' else 'complex'; os.environ['PETSC_DIR'] = '${petsc_base%/}/${arch}-' + _s; os.environ['SLEPC_DIR'] = '${slepc_base%/}/${arch}-' + _s"
if [ ! -f "$pth" ] || [ "$(cat "$pth")" != "$line" ]; then
  echo "$line" > "$pth"
fi

if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ scripts/setup.sh -nt "$stamp" ] \
   || [ "$(cat "$stamp")" != "$here" ]; then
  echo "setup: installing fem-granular (editable) into .venv"
  numpy_version=$(/usr/bin/python3 -c 'import numpy; print(numpy.__version__)')
  constraints=$(mktemp)
  echo "numpy==${numpy_version}" > "$constraints"
  .venv/bin/python -m pip install -q --disable-pip-version-check -c "$constraints" -e ".[test]"
  if ! .venv/bin/python -m pip install -q --disable-pip-version-check --only-binary=vtk \
       -c "$constraints" -e ".[render]" >/dev/null 2>&1; then
    pyver=$(.venv/bin/python -c 'import sys; print("%d.%d" % sys.version_info[:2])')
    echo "setup: pyvista/VTK could not be installed for Python $pyver (no binary VTK wheel yet?):" \
         "the off-screen pattern images will be skipped, everything else works" >&2
  fi
  rm -f "$constraints"
  .venv/bin/python -c 'from petsc4py import PETSc; import numpy; assert PETSc.ScalarType == numpy.complex128' \
    || { echo "error: .venv does not start with the complex PETSc build" >&2; exit 1; }
  printf '%s\n' "$here" > "$stamp"
fi
