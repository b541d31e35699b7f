#!/usr/bin/env bash
# The fresh-root test: the README's two commands (`bash .ci/demo`, `bash .ci/run`) as a new user
# runs them, on a minimal Debian 12 root (debootstrap --variant=minbase bookworm) holding nothing
# but what .ci/apt-packages.txt installs; then a negative check that the same root fails to
# configure once a needed package is dropped from the list (libyaml-cpp-dev, then the GL trio
# libgl-dev/libglx-dev/libopengl-dev that issue 8 found missing).
#
# usage: fresh_root_test.sh SOURCE_DIR
#   SOURCE_DIR is a git checkout; its *committed* HEAD is cloned into the root (as CI has it: a
#   fresh clone), so uncommitted changes are not part of the check.
#
# Cache (never inside the repository): ${EXC_FRESH_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/excavatord-fresh}
#   base-<key>.tar.gz   the debootstrapped base root, <key> = hash of the debootstrap arguments
#   apt-archives/       downloaded .debs, bind-mounted at the root's /var/cache/apt/archives
#   apt-lists/          apt's package lists, bind-mounted at /var/lib/apt/lists
#   ccache/             the compiler cache (ccache is in the list), bind-mounted at /var/cache/ccache
#   roots/              the temporary roots (deleted on every exit; a leftover of a killed run is
#                       deleted by the next run)
#   last-run.log        the output of the last run
# Env: EXC_SKIP_FRESH=1 skips; EXC_FRESH_DEMO_SECONDS (default 8) demo length;
#      EXC_FRESH_FUZZ_SECONDS (default 1) per fuzz target; EXC_FRESH_BUDGET (default 3600 s) a
#      wall-time limit below CTest's TIMEOUT so that cleanup always runs; EXC_FRESH_MIRROR.
# Exit: 0 passed, 1 failed, 77 skipped (not root, no debootstrap/chroot/unshare, not a git
#       checkout, no mount namespace, or EXC_SKIP_FRESH=1). Network: apt to the Debian mirror only.
set -euo pipefail
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin:$PATH
export LC_ALL=C

say() { echo "fresh: $*"; }
skip() {
  echo "fresh: SKIPPED: $*" >&2
  exit 77
}
fail() {
  echo "fresh: FAILED: $*" >&2
  exit 1
}

# ---- inside: runs in a private mount and PID namespace (see below), so every mount and every
# process of the root ends with it, whatever way the test ends -------------------------------------
if [ "${1:-}" = --inside ]; then
  root=$2 cache=$3
  mount -t proc proc "$root/proc"
  mount --rbind /dev "$root/dev"
  mount --make-rslave "$root/dev"
  mount -t sysfs sys "$root/sys"
  mount --bind "$cache/apt-archives" "$root/var/cache/apt/archives"
  mount --bind "$cache/apt-lists" "$root/var/lib/apt/lists"
  # The compiler cache survives the root: the first run on a machine compiles everything, later
  # runs (CI on the same machine) only what changed. The root itself stays fresh.
  mkdir -p "$cache/ccache" "$root/var/cache/ccache"
  mount --bind "$cache/ccache" "$root/var/cache/ccache"
  in_root() {
    chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
      TERM=dumb DEBIAN_FRONTEND=noninteractive CCACHE_DIR=/var/cache/ccache "$@"
  }
  times=()
  phase() { # phase NAME LOG COMMAND...: runs COMMAND in the root's clone, timed, output also to LOG
    local name=$1 log=$2 start=$SECONDS rc=0
    shift 2
    say "=== $name: $*"
    in_root bash -c 'cd /src/excavatord && "$@"' bash "$@" 2>&1 | tee "$log" || rc=$?
    times+=("$name $((SECONDS - start)) s")
    say "=== $name: exit $rc after $((SECONDS - start)) s"
    return $rc
  }

  # 1. The README's first command, the demo (set-up included: packages and build).
  phase demo "$root/demo.log" env EXC_DEMO_SECONDS="${EXC_FRESH_DEMO_SECONDS:-8}" bash .ci/demo ||
    fail "bash .ci/demo failed in the fresh root (see above)"
  grep -q '^summary: ' "$root/demo.log" || fail "bash .ci/demo exited 0 but the daemon printed no summary"

  # 2. The README's second command as written: every test of every label but this test's own
  # ("fresh": no recursion), the packaging build included (it needs tools of the list too);
  # only the fuzzing is shorter, 1 s per target.
  phase tests "$root/run.log" env EXC_CTEST_EXCLUDE_LABELS="^fresh\$" \
    EXC_FUZZ_SECONDS="${EXC_FRESH_FUZZ_SECONDS:-1}" bash .ci/run || fail "bash .ci/run failed in the fresh root (see above)"
  last=$(tail -n 1 "$root/run.log")
  if ! [[ $last =~ ^tests:\ ([0-9]+)\ passed,\ 0\ failed$ ]] || ((BASH_REMATCH[1] == 0)); then
    fail "bash .ci/run did not close with 'tests: N passed, 0 failed' (N > 0): '$last'"
  fi
  # Every registered test but the fresh one ran: none left out by a label or not registered.
  want=$(in_root ctest --test-dir /src/excavatord/build -N -LE '^fresh$' | sed -n 's/^Total Tests: //p')
  ran=$(sed -n 's/.* tests failed out of \([0-9]*\)$/\1/p' "$root/run.log" | tail -1)
  [ -n "$want" ] && [ "$want" = "$ran" ] || fail "the nested .ci/run ran ${ran:-?} tests of the ${want:-?} registered outside label fresh"
  grep -q 'packaging\.cab_pc_deb .*Passed' "$root/run.log" || fail "the nested .ci/run did not pass packaging.cab_pc_deb"
  ! grep -q 'fresh\.readme_commands' "$root/run.log" || fail "the nested .ci/run ran the fresh-root test itself"
  grep -q '^setup: built in /src/excavatord/build ' "$root/run.log" ||
    fail "the nested .ci/run did not build the root's own clone (/src/excavatord/build)"

  # 3. Negative check: a package dropped from the list must break set-up (configure is enough).
  negative() { # negative PATTERN PACKAGE...: drop PACKAGEs from list and root; setup must fail naming PATTERN
    local pattern=$1 p
    shift
    for p in "$@"; do
      grep -qx "$p" <(in_root bash /src/excavatord/.ci/packages) ||
        fail "negative check: $p is no longer in .ci/apt-packages.txt; choose a package configure needs"
    done
    cp "$root/apt-packages.txt.orig" "$root/src/excavatord/.ci/apt-packages.txt"
    for p in "$@"; do sed -i "/^$p\$/d" "$root/src/excavatord/.ci/apt-packages.txt"; done
    say "negative check: apt-get remove $* removes: $(in_root apt-get -s remove "$@" | awk '/^Remv/ { printf "%s ", $2 }')"
    in_root apt-get remove -y -qq "$@" >/dev/null || fail "negative check: apt-get remove $* failed"
    say "negative check: $* removed from the root and dropped from the list; bash .ci/setup must fail"
    local out="$root/negative.log" rc=0
    in_root bash -c 'cd /src/excavatord && EXC_BUILD_DIR=/src/excavatord/build-negative EXC_SETUP_CONFIGURE_ONLY=1 bash .ci/setup' \
      >"$out" 2>&1 || rc=$?
    rm -rf "$root/src/excavatord/build-negative"
    if ((rc == 0)); then
      cat "$out"
      fail "negative check: bash .ci/setup passed without $* — the fresh-root test would not notice them missing"
    fi
    grep -q "$pattern" "$out" || {
      cat "$out"
      fail "negative check: bash .ci/setup failed without $*, but not by naming '$pattern'"
    }
    say "negative check: ok, setup failed (exit $rc): $(grep -m1 "$pattern" "$out" | sed 's/^[[:space:]]*//')"
    cp "$root/apt-packages.txt.orig" "$root/src/excavatord/.ci/apt-packages.txt"
    in_root apt-get install -y -qq --no-install-recommends "$@" >/dev/null # from the cached .debs
  }
  start=$SECONDS
  cp "$root/src/excavatord/.ci/apt-packages.txt" "$root/apt-packages.txt.orig"
  negative yaml-cpp libyaml-cpp-dev
  negative OpenGL libgl-dev libglx-dev libopengl-dev
  times+=("negative $((SECONDS - start)) s")

  say "phase times: ${times[*]/%/;}"
  grep -h '^setup: \(packages installed\|built\) in' "$root/demo.log" | sed 's/^/fresh: demo /'
  exit 0
fi

# ---- outside: checks, the cached base, the temporary root, the clone -----------------------------
[ "${EXC_SKIP_FRESH:-}" != 1 ] || skip "EXC_SKIP_FRESH=1 is set"
src=${1:?usage: fresh_root_test.sh SOURCE_DIR}
[ "$(id -u)" -eq 0 ] || skip "needs root (debootstrap, chroot, mount); run ctest -L fresh as root"
for tool in debootstrap chroot unshare mount tar git flock timeout sha256sum; do
  command -v "$tool" >/dev/null || skip "$tool is not installed (apt-get install debootstrap git util-linux)"
done
top=$(git -C "$src" rev-parse --show-toplevel 2>/dev/null) || skip "$src is not a git checkout: nothing committed to clone"
sha=$(git -C "$top" rev-parse HEAD)
unshare --mount --pid --fork true 2>/dev/null || skip "cannot create a mount and PID namespace here (a container without CAP_SYS_ADMIN?)"

cache=${EXC_FRESH_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/excavatord-fresh}
mkdir -p "$cache/roots" "$cache/apt-archives/partial" "$cache/apt-lists/partial"
cache=$(cd "$cache" && pwd)
case $cache/ in "$top"/*) fail "the cache $cache is inside the repository $top; set EXC_FRESH_CACHE elsewhere" ;; esac
# One run at a time per cache: the base, the apt cache and the roots/ folder are shared.
exec 9>"$cache/lock"
if ! flock -n 9; then
  say "waiting for another fresh-root test ($cache/lock)"
  flock -w 3600 9 || fail "another fresh-root test holds $cache/lock"
fi
log=$cache/last-run.log
exec > >(tee "$log") 2>&1
mounted_under() { awk -v r="$1/" 'index($5 "/", r) == 1 { n++ } END { exit n ? 0 : 1 }' /proc/self/mountinfo; }
for stale in "$cache"/roots/root.*; do # left by a run that was killed before its cleanup
  [ -d "$stale" ] || continue
  mounted_under "$stale" && fail "$stale (a leftover root) still has mounts; unmount it by hand"
  say "removing the leftover root $stale"
  rm -rf --one-file-system "$stale"
done

total_start=$SECONDS
mirror=${EXC_FRESH_MIRROR:-}
if [ -z "$mirror" ] && [ -f /etc/apt/sources.list.d/debian.sources ]; then
  mirror=$(awk '/^URIs:/ { print $2; exit }' /etc/apt/sources.list.d/debian.sources)
fi
if [ -z "$mirror" ] && [ -f /etc/apt/sources.list ]; then
  mirror=$(awk '$1 == "deb" && $0 !~ /security/ { for (i = 2; i <= NF; i++) if ($i ~ /^[a-z]+:\/\//) { print $i; exit } }' /etc/apt/sources.list)
fi
mirror=${mirror:-http://deb.debian.org/debian}
dargs=(--variant=minbase bookworm)
key=$(printf '%s' "${dargs[*]} $mirror" | sha256sum | cut -c1-12)
base=$cache/base-$key.tar.gz

root=$(mktemp -d "$cache/roots/root.XXXXXX")
inner=""
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [ -n "$inner" ] && kill -0 "$inner" 2>/dev/null; then
    kill "$inner" 2>/dev/null || true # unshare --kill-child takes the whole namespace with it
    wait "$inner" 2>/dev/null || true
  fi
  if mounted_under "$root"; then
    echo "fresh: $root still has mounts; NOT deleted" >&2
    rc=1
  else
    rm -rf --one-file-system "$root"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 143' INT TERM

start=$SECONDS
if [ ! -f "$base" ]; then
  say "debootstrap ${dargs[*]} into the cache (once per set of arguments; a few minutes), mirror $mirror"
  tmp=$cache/roots/root.debootstrap
  rm -rf --one-file-system "$tmp"
  timeout 1800 debootstrap "${dargs[@]}" "$tmp" "$mirror" >"$cache/debootstrap-$key.log" 2>&1 || {
    tail -20 "$cache/debootstrap-$key.log"
    rm -rf --one-file-system "$tmp"
    fail "debootstrap ${dargs[*]} failed (log $cache/debootstrap-$key.log)"
  }
  tar czf "$base.part" -C "$tmp" . && mv "$base.part" "$base"
  rm -rf --one-file-system "$tmp"
  base_phase="debootstrap $((SECONDS - start)) s, "
else
  base_phase="cached, "
fi
start=$SECONDS
tar xzf "$base" -C "$root"
base_phase+="unpack $((SECONDS - start)) s"
say "base root: $(cat "$root/etc/debian_version") ($base_phase, $base)"

# apt as on this machine (same Debian mirror), names resolved as here; nothing else.
if [ -f /etc/apt/sources.list.d/debian.sources ]; then
  cp /etc/apt/sources.list.d/debian.sources "$root/etc/apt/sources.list.d/"
  rm -f "$root/etc/apt/sources.list"
elif [ -f /etc/apt/sources.list ]; then
  cp /etc/apt/sources.list "$root/etc/apt/sources.list"
fi
cp /etc/resolv.conf "$root/etc/resolv.conf" 2>/dev/null || true
# A throw-away root: dpkg need not fsync every file it unpacks (as Debian's Docker images do).
echo force-unsafe-io >"$root/etc/dpkg/dpkg.cfg.d/excavatord-fresh-unsafe-io"

start=$SECONDS
git clone -q --no-checkout "$top" "$root/src/excavatord"
git -C "$root/src/excavatord" checkout -q --detach "$sha"
say "checking commit $(git -C "$top" log -1 --format='%h %s' "$sha") of $top (clone $((SECONDS - start)) s)"
[ -z "$(git -C "$top" status --porcelain --untracked-files=no 2>/dev/null)" ] ||
  say "note: $top has uncommitted changes; they are not part of this check (it tests HEAD)"

budget=${EXC_FRESH_BUDGET:-3600}
cp "${BASH_SOURCE[0]}" "$root/fresh_root_test.sh" # the inside half runs from a copy: editing this file mid-run is safe
timeout --kill-after=30 "$budget" unshare --mount --pid --fork --kill-child --propagation private \
  bash "$root/fresh_root_test.sh" --inside "$root" "$cache" &
inner=$!
rc=0
wait "$inner" || rc=$?
inner=""
((rc != 124)) || fail "over the budget of $budget s (EXC_FRESH_BUDGET)"
((rc == 0)) || fail "see above (exit $rc)"
say "passed in $((SECONDS - total_start)) s (base: $base_phase); log $log"
