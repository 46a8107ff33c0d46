#!/usr/bin/env bash
# Run the test suite (or another make target) on another Debian release, from a Debian host:
#
#   make test-debian DIST=trixie        # Debian 13, dolfinx 0.9
#   make test-debian DIST=sid           # Debian unstable, dolfinx 0.11
#   bash scripts/test-debian.sh trixie demo
#   bash scripts/test-debian.sh sid run .venv/bin/fem-granular base --Mt 3 --Qt 19.83
#
# The first run builds a minimal tree with debootstrap under $FEM_GRANULAR_CHROOTS
# (default /var/lib/fem-granular/chroots/DIST) and installs make, git and python3 in it; later
# runs reuse it (the project's own scripts/setup.sh then installs the FEniCSx stack inside,
# once). Each run copies this checkout (tracked and untracked, not ignored files) into the
# tree, keeping the tree's own .venv, and runs `make TARGET` there.
#
# It runs as root, so it is careful (docs/reliability.md, "Running as root"):
# - The chroots' root directory is dedicated to them: created by this script with the marker
#   ROOT_MARKER, or an empty directory it then marks; an existing directory with other content
#   and no marker (an sbuild root, /srv, ...) is refused, as are / and the system's top-level
#   directories. Paths are canonical (realpath: relative, symlinked, trailing slashes).
# - A tree is deleted only if this script created it: TREE_MARKER is written into the
#   directory before debootstrap fills it. A tree without it is refused, never deleted.
# - One lock per chroot (flock on ROOT/.DIST.lock): two runs on one tree never overlap.
# - /proc, /sys and /dev are bound into the tree for the run only; binds left by a killed run
#   (kill -9) are unmounted first, never stacked. Every mount check reads
#   /proc/self/mountinfo decoded (octal escapes such as \040 for a space) against canonical
#   paths; nothing is deleted while anything is mounted below it.
# - The traps unmount and then exit (INT 130, TERM 143): the run never goes on after a
#   signal; the command in the tree runs in its own process group, which the trap ends first.
# - Every argument is passed quoted (the make target is checked to be a target name).
#
# FEM_GRANULAR_DEBIAN_CHECK_ONLY=1: do the checks and the clean-up above (lock, refusals,
# stale binds, removal of this script's own unfinished trees), then stop before debootstrap or
# any mount (tests/core/test_debian_script.py). FEM_GRANULAR_CHROOT_LOCK_WAIT: seconds to
# wait for another run's lock (default 3600).
set -euo pipefail

usage="usage: test-debian.sh DIST [make-target | run COMMAND...]"
die() { echo "error: $1" >&2; exit "${2:-1}"; }

dist=${1:?$usage}
target=${2:-test}
run=()
if [ "$target" = run ]; then
  shift 2; run=("$@")
  [ ${#run[@]} -gt 0 ] || die "run needs a command" 2
elif ! [[ "$target" =~ ^[A-Za-z0-9][A-Za-z0-9_.-]*$ ]]; then
  die "the make target must be a plain target name (test, demo, bench, ...), got '$target'" 2
fi
case "$dist" in
  bookworm|trixie|forky|sid|unstable|testing) ;;
  *) die "DIST must be a Debian suite (bookworm, trixie, sid, ...), got '$dist'" 2 ;;
esac
[ "$(id -u)" -eq 0 ] || die "test-debian needs root (debootstrap, mount, chroot)" 2
[ -f /etc/debian_version ] || die "test-debian needs a Debian host" 2

ROOT_MARKER=.fem-granular-chroots   # in the root: the directory is this script's
TREE_MARKER=.fem-granular-chroot    # in a tree: this script created it
src=$(cd "$(dirname "$0")/.." && pwd -P)
mirror=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
root_given=${FEM_GRANULAR_CHROOTS:-/var/lib/fem-granular/chroots}
[ -n "$root_given" ] || die "FEM_GRANULAR_CHROOTS is empty" 2
root=$(realpath -m -- "$root_given") || die "cannot resolve FEM_GRANULAR_CHROOTS='$root_given'" 2

# ---- mounts, read from the kernel's table --------------------------------------------------
# Mount points of /proc/self/mountinfo (field 5) decoded: the kernel writes space, tab,
# newline and backslash as \040, \011, \012, \134.
mount_points() {
  awk '{ s = $5; out = "";
         while (match(s, /\\[0-7][0-7][0-7]/)) {
           c = substr(s, RSTART + 1, 3);
           n = (substr(c, 1, 1) * 64) + (substr(c, 2, 1) * 8) + substr(c, 3, 1);
           out = out substr(s, 1, RSTART - 1) sprintf("%c", n); s = substr(s, RSTART + 4) }
         print out s }' /proc/self/mountinfo
}

# Mount points at or below the canonical path $1, deepest first.
mounts_below() {
  local p m
  p=$(realpath -m -- "$1")
  [ "$p" != / ] || die "internal: a mount check on /" 1
  mount_points | while IFS= read -r m; do
    if [ "$m" = "$p" ] || [[ "$m" == "$p"/* ]]; then printf '%s\n' "$m"; fi
  done | awk '{ print length($0) "\t" $0 }' | sort -rn | cut -f2-
}

# Unmount everything at or below $1, deepest first, stacked binds one by one (a killed run's
# included; each made a slave first, so that no unmount propagates to the host's mounts).
# Returns 1 (with a message) if anything stays mounted.
unmount_below() {
  local m left i
  for i in 1 2 3 4 5 6 7 8; do
    left=$(mounts_below "$1")
    [ -n "$left" ] || return 0
    mount --make-rslave -- "$1" 2>/dev/null || true
    while IFS= read -r m; do
      umount -- "$m" 2>/dev/null || umount -l -- "$m" 2>/dev/null || true
    done <<< "$left"
  done
  echo "error: could not unmount below $1: $(mounts_below "$1" | tr '\n' ' ')" >&2
  return 1
}

# Delete a tree this script created (its marker), with nothing mounted below it.
remove_tree() {
  local t=$1
  [ -f "$t/$TREE_MARKER" ] || [ -f "$t/.fem-granular-base" ] \
    || die "refusing to delete $t: it has no $TREE_MARKER (not created by test-debian.sh)" 2
  [ -z "$(mounts_below "$t")" ] \
    || die "refusing to delete $t: something is still mounted below it: $(mounts_below "$t" | tr '\n' ' ')" 1
  rm -rf --one-file-system -- "$t"
}

# ---- the dedicated root ------------------------------------------------------------------------
# / and the top-level directories (/srv, /tmp, /home, ...), and the system's own trees.
if [ "$root" = / ] || [[ "$root" != /*/* ]]; then
  die "FEM_GRANULAR_CHROOTS=$root_given is $root: / or a top-level directory, not a dedicated root for the chroots" 2
fi
case "$root" in
  /usr|/usr/*|/etc/*|/boot/*|/dev/*|/proc/*|/sys/*|/run/*|/var/lib|/var/cache|/var/tmp|/var/log|/var/log/*)
    die "FEM_GRANULAR_CHROOTS=$root_given is $root: a system directory, not a dedicated root for the chroots" 2 ;;
esac
# A root made by an earlier version of this script (no root marker yet) holds only its trees
# (marked), their debootstrap logs and locks: such a root is adopted, anything else refused.
only_ours() {
  local e
  for e in "$1"/* "$1"/.[!.]* "$1"/..?*; do
    [ -e "$e" ] || [ -L "$e" ] || continue
    case "${e##*/}" in
      *.debootstrap.log|.*.lock) [ -f "$e" ] && [ ! -L "$e" ] || return 1 ;;
      *) [ -d "$e" ] && [ ! -L "$e" ] && { [ -f "$e/$TREE_MARKER" ] || [ -f "$e/.fem-granular-base" ]; } \
           || return 1 ;;
    esac
  done
}
if [ -e "$root" ] || [ -L "$root" ]; then
  [ -d "$root" ] || die "FEM_GRANULAR_CHROOTS=$root_given ($root) is not a directory" 2
  if [ ! -f "$root/$ROOT_MARKER" ]; then
    only_ours "$root" \
      || die "FEM_GRANULAR_CHROOTS=$root_given ($root) exists, is not empty and has no $ROOT_MARKER: it is not a root this script made; choose an empty or new directory" 2
    echo "fem-granular chroots (scripts/test-debian.sh)" > "$root/$ROOT_MARKER"
  fi
else
  mkdir -p -- "$root"
  echo "fem-granular chroots (scripts/test-debian.sh)" > "$root/$ROOT_MARKER"
fi
tree="$root/$dist"
for t in "$tree" "$tree.tmp"; do
  if [ -L "$t" ]; then die "$t is a symbolic link: refused (a tree is a directory of its own)" 2; fi
done

# ---- one run per chroot -------------------------------------------------------------------------
lock="$root/.$dist.lock"
exec 9>"$lock"
if ! flock -n 9; then
  echo "test-debian: waiting for another run on $dist (lock $lock)" >&2
  flock -w "${FEM_GRANULAR_CHROOT_LOCK_WAIT:-3600}" 9 || die "another run holds the lock on $dist ($lock)" 1
fi

# ---- traps: clean up, then exit -----------------------------------------------------------------
child=""
cleanup() {
  local fs
  if [ -n "$child" ]; then
    kill -TERM -- "-$child" 2>/dev/null || kill -TERM "$child" 2>/dev/null || true
    wait "$child" 2>/dev/null || true
    child=""
  fi
  for fs in proc sys dev; do
    if [ -d "$tree/$fs" ] && [ ! -L "$tree/$fs" ]; then unmount_below "$tree/$fs" || true; fi
  done
}
trap 'cleanup' EXIT
trap 'trap - EXIT; cleanup; exit 130' INT
trap 'trap - EXIT; cleanup; exit 143' TERM
trap 'trap - EXIT; cleanup; exit 129' HUP

# Binds a killed run left behind go first (never stacked).
for fs in proc sys dev; do
  if [ -L "$tree/$fs" ]; then die "$tree/$fs is a symbolic link: refused (a bind would follow it)" 2; fi
  if [ -d "$tree/$fs" ] && [ -n "$(mounts_below "$tree/$fs")" ]; then
    echo "test-debian: unmounting stale binds below $tree/$fs (left by a killed run)" >&2
    unmount_below "$tree/$fs" || exit 1
  fi
done

# ---- the tree: reuse, finish or refuse ----------------------------------------------------------
if [ -e "$tree" ] && [ ! -f "$tree/$TREE_MARKER" ]; then
  if [ -f "$tree/.fem-granular-base" ]; then
    # built by an earlier version of this script (which marked a finished tree only)
    echo "fem-granular chroot $dist (scripts/test-debian.sh)" > "$tree/$TREE_MARKER"
  else
    die "$tree exists and was not created by test-debian.sh (no $TREE_MARKER): it is left untouched; remove it yourself or set FEM_GRANULAR_CHROOTS to a dedicated directory" 2
  fi
fi
if [ -e "$tree.tmp" ] && [ ! -f "$tree.tmp/$TREE_MARKER" ]; then
  die "$tree.tmp exists and was not created by test-debian.sh (no $TREE_MARKER): it is left untouched" 2
fi
if [ -e "$tree" ] && [ ! -f "$tree/.fem-granular-base" ]; then
  echo "test-debian: removing the unfinished tree $tree" >&2
  remove_tree "$tree"
fi
if [ -e "$tree.tmp" ]; then
  echo "test-debian: removing the unfinished tree $tree.tmp" >&2
  remove_tree "$tree.tmp"
fi

if [ -n "${FEM_GRANULAR_DEBIAN_CHECK_ONLY:-}" ]; then
  echo "test-debian: checks passed for $tree (FEM_GRANULAR_DEBIAN_CHECK_ONLY: nothing built or mounted)"
  exit 0
fi

if [ ! -f "$tree/.fem-granular-base" ]; then
  command -v debootstrap >/dev/null || {
    echo "test-debian: installing debootstrap"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null; }
  # The marker goes in first: an interrupted debootstrap leaves a tree known to be ours.
  mkdir -- "$tree.tmp"
  echo "fem-granular chroot $dist (scripts/test-debian.sh)" > "$tree.tmp/$TREE_MARKER"
  echo "test-debian: debootstrap --variant=minbase $dist (about half a minute)"
  debootstrap --variant=minbase "$dist" "$tree.tmp" "$mirror" > "$root/$dist.debootstrap.log" 2>&1 \
    || die "debootstrap of $dist failed; see $root/$dist.debootstrap.log" 1
  mv -T -- "$tree.tmp" "$tree"
  touch "$tree/.fem-granular-base"
fi

# The host's package-client configuration, so apt and pip inside reach the same archive and
# index as the host. The chroot's ca-certificates rewrites ca-certificates.crt, so the host's
# bundle goes in under its own name and PIP_CERT & co. point at it.
mkdir -p -- "$tree/etc/ssl" "$tree/etc/xdg" "$tree/etc/apt/apt.conf.d"
cp -L /etc/resolv.conf "$tree/etc/resolv.conf" 2>/dev/null || true
host_ca=""
for f in "${PIP_CERT:-}" /etc/ssl/certs/ca-certificates.crt; do
  if [ -n "$f" ] && [ -f "$f" ]; then host_ca=$f; break; fi
done
[ -n "$host_ca" ] && cp -L -- "$host_ca" "$tree/etc/ssl/host-ca.crt"
[ -f /etc/pip.conf ] && cp -L /etc/pip.conf "$tree/etc/pip.conf"
if [ -d /etc/xdg/pip ]; then rm -rf --one-file-system -- "$tree/etc/xdg/pip"; cp -rL /etc/xdg/pip "$tree/etc/xdg/pip"; fi
# Debian unstable's Release file on the mirror may be past its Valid-Until date.
echo 'Acquire::Check-Valid-Until "false";' > "$tree/etc/apt/apt.conf.d/99fem-granular-no-valid-until"

for fs in proc sys dev; do
  mkdir -p -- "$tree/$fs"
  [ ! -L "$tree/$fs" ] && [ "$(realpath -- "$tree/$fs")" = "$tree/$fs" ] \
    || die "$tree/$fs is not a directory of the tree itself: refused" 2
  [ -z "$(mounts_below "$tree/$fs")" ] || die "$tree/$fs is already mounted: refused" 1
  mount --rbind -- "/$fs" "$tree/$fs"
  mount --make-rslave -- "$tree/$fs"
done

env_in=(HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
        LANG=C.UTF-8 DEBIAN_FRONTEND=noninteractive CI="${CI:-}")
if [ -f "$tree/etc/ssl/host-ca.crt" ]; then
  env_in+=(PIP_CERT=/etc/ssl/host-ca.crt REQUESTS_CA_BUNDLE=/etc/ssl/host-ca.crt
           SSL_CERT_FILE=/etc/ssl/host-ca.crt)
fi
for v in PIP_INDEX_URL PIP_EXTRA_INDEX_URL PIP_TRUSTED_HOST PIP_DEFAULT_TIMEOUT \
         PIP_DISABLE_PIP_VERSION_CHECK http_proxy https_proxy no_proxy; do
  [ -n "${!v:-}" ] && env_in+=("$v=${!v}")
done
# A command in the tree, in its own process group (setsid), waited for so that a signal
# reaches the trap at once; the trap ends the group.
in_tree() {
  local rc=0
  setsid chroot -- "$tree" /usr/bin/env -i "${env_in[@]}" "$@" 9>&- &
  child=$!
  wait "$child" || rc=$?
  child=""
  return "$rc"
}

if [ ! -f "$tree/.fem-granular-tools" ]; then
  echo "test-debian: installing make, git, python3 in the $dist tree"
  in_tree apt-get update -qq
  in_tree apt-get install -y -qq make git python3 ca-certificates >/dev/null
  touch "$tree/.fem-granular-tools"
fi

# Copy the checkout in, keeping the tree's .venv (made from the tree's own python3).
dest="$tree/root/fem-granular"
mkdir -p -- "$dest"
[ "$(realpath -- "$dest")" = "$dest" ] || die "$dest leads out of the tree (a symbolic link): refused" 2
[ -z "$(mounts_below "$dest")" ] || die "something is mounted below $dest: refused" 1
find "$dest" -mindepth 1 -maxdepth 1 ! -name .venv -exec rm -rf --one-file-system -- {} +
(cd "$src" && git ls-files -z --cached --others --exclude-standard \
   | tar --null -T - --ignore-failed-read -cf - 2>/dev/null) | tar -C "$dest" -xf -

if [ ${#run[@]} -gt 0 ]; then
  in_tree bash -c 'cd /root/fem-granular && exec "$@"' bash "${run[@]}"
else
  echo "test-debian: make $target on $dist ($(cat "$tree/etc/debian_version"))"
  in_tree bash -c 'cd /root/fem-granular && exec make "$1"' bash "$target"
fi
