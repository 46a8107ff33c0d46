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
# Safety: /proc, /sys and /dev are bound into the tree only for the run and unmounted in a
# trap, whatever happens; a tree is only ever deleted with --one-file-system and after
# checking that nothing is mounted below it.
set -euo pipefail

dist=${1:?usage: test-debian.sh DIST [make-target | run COMMAND...]}
target=${2:-test}
run=()
if [ "$target" = run ]; then shift 2; run=("$@"); [ ${#run[@]} -gt 0 ] || { echo "error: run needs a command" >&2; exit 2; }; fi
case "$dist" in
  bookworm|trixie|forky|sid|unstable|testing) ;;
  *) echo "error: DIST must be a Debian suite (bookworm, trixie, sid, ...), got '$dist'" >&2; exit 2 ;;
esac
[ "$(id -u)" -eq 0 ] || { echo "error: test-debian needs root (debootstrap, mount, chroot)" >&2; exit 2; }
[ -f /etc/debian_version ] || { echo "error: test-debian needs a Debian host" >&2; exit 2; }

src=$(cd "$(dirname "$0")/.." && pwd)
root=${FEM_GRANULAR_CHROOTS:-/var/lib/fem-granular/chroots}
mirror=${DEBIAN_MIRROR:-http://deb.debian.org/debian}
tree="$root/$dist"
mounted=()

mounts_below() { awk -v t="$1" '$5 == t || index($5, t "/") == 1 {print $5}' /proc/self/mountinfo; }

unmount_all() {
  local m
  for m in "${mounted[@]}"; do umount -R "$m" 2>/dev/null || umount -R -l "$m" 2>/dev/null || true; done
  mounted=()
}
trap unmount_all EXIT INT TERM

remove_tree() {  # never walk into a bound /dev, /sys or /proc
  local t=$1
  if [ -n "$(mounts_below "$t")" ]; then
    echo "error: refusing to delete $t: something is still mounted below it" >&2; exit 1
  fi
  rm -rf --one-file-system "$t"
}

if [ ! -f "$tree/.fem-granular-base" ]; then
  command -v debootstrap >/dev/null || {
    echo "test-debian: installing debootstrap"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null; }
  mkdir -p "$root"
  [ -e "$tree.tmp" ] && remove_tree "$tree.tmp"
  [ -e "$tree" ] && remove_tree "$tree"
  echo "test-debian: debootstrap --variant=minbase $dist (about half a minute)"
  debootstrap --variant=minbase "$dist" "$tree.tmp" "$mirror" > "$root/$dist.debootstrap.log" 2>&1 || {
    echo "error: debootstrap of $dist failed; see $root/$dist.debootstrap.log" >&2; exit 1; }
  mv "$tree.tmp" "$tree"
  touch "$tree/.fem-granular-base"
fi

# The host's package-client configuration, so apt and pip inside reach the same archive and
# index as the host. The chroot's ca-certificates rewrites ca-certificates.crt, so the host's
# bundle goes in under its own name and PIP_CERT & co. point at it.
mkdir -p "$tree/etc/ssl" "$tree/etc/xdg" "$tree/etc/apt/apt.conf.d"
cp -L /etc/resolv.conf "$tree/etc/resolv.conf" 2>/dev/null || true
host_ca=""
for f in "${PIP_CERT:-}" /etc/ssl/certs/ca-certificates.crt; do
  if [ -n "$f" ] && [ -f "$f" ]; then host_ca=$f; break; fi
done
[ -n "$host_ca" ] && cp -L "$host_ca" "$tree/etc/ssl/host-ca.crt"
[ -f /etc/pip.conf ] && cp -L /etc/pip.conf "$tree/etc/pip.conf"
if [ -d /etc/xdg/pip ]; then rm -rf "$tree/etc/xdg/pip"; cp -rL /etc/xdg/pip "$tree/etc/xdg/pip"; fi
# Debian unstable's Release file on the mirror may be past its Valid-Until date.
echo 'Acquire::Check-Valid-Until "false";' > "$tree/etc/apt/apt.conf.d/99fem-granular-no-valid-until"

for fs in proc sys dev; do
  mkdir -p "$tree/$fs"
  mount --rbind "/$fs" "$tree/$fs"
  mount --make-rslave "$tree/$fs"
  mounted+=("$tree/$fs")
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
in_tree() { chroot "$tree" /usr/bin/env -i "${env_in[@]}" "$@"; }

if [ ! -f "$tree/.fem-granular-tools" ]; then
  echo "test-debian: installing make, git, python3 in the $dist tree"
  in_tree apt-get update -qq
  in_tree apt-get install -y -qq make git python3 ca-certificates >/dev/null
  touch "$tree/.fem-granular-tools"
fi

# Copy the checkout in, keeping the tree's .venv (made from the tree's own python3).
dest="$tree/root/fem-granular"
mkdir -p "$dest"
find "$dest" -mindepth 1 -maxdepth 1 ! -name .venv -exec rm -rf --one-file-system {} +
(cd "$src" && git ls-files -z --cached --others --exclude-standard \
   | tar --null -T - --ignore-failed-read -cf - 2>/dev/null) | tar -C "$dest" -xf -

if [ ${#run[@]} -gt 0 ]; then
  in_tree bash -c 'cd /root/fem-granular && exec "$@"' bash "${run[@]}"
else
  echo "test-debian: make $target on $dist ($(cat "$tree/etc/debian_version"))"
  in_tree bash -c "cd /root/fem-granular && make $target"
fi
