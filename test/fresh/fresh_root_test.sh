#!/usr/bin/env bash
# The fresh-root test: the README's two commands (`bash .ci/demo`, `bash .ci/run`) as a new user
# runs them, on a minimal Debian 12 root (debootstrap --variant=minbase bookworm) holding nothing
# but what .ci/apt-packages.txt installs; then a negative check that the same root fails to
# configure once a needed package is dropped from the list (libyaml-cpp-dev, then the GL trio
# libgl-dev/libglx-dev/libopengl-dev, once missing from it).
#
# usage: fresh_root_test.sh SOURCE_DIR
#   SOURCE_DIR is a git checkout; its *committed* HEAD is cloned into the root (as CI has it: a
#   fresh clone), so uncommitted changes are not part of the check. The clone sits at the
#   checkout's own absolute path inside the root: the build's command lines are then the ones
#   the outer build just ran, so the compiler cache serves them (see ccache below).
#
# Cache (never inside the repository): ${EXC_FRESH_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/excavatord-fresh}
#   base-<key>.tar.gz   the debootstrapped base root, <key> = hash of the debootstrap arguments
#   apt-archives/       downloaded .debs, bind-mounted at the root's /var/cache/apt/archives
#   apt-lists/          apt's package lists, bind-mounted at /var/lib/apt/lists
#   ccache/             the root's own compiler cache, used only where this machine has no ccache
#                       (or with EXC_FRESH_CCACHE=own); otherwise the machine's cache directory
#                       (`ccache -k cache_dir`) is bind-mounted at the root's /var/cache/ccache
#   roots/              the temporary roots (deleted on every exit; a leftover of a killed run is
#                       deleted by the next run)
#   last-run.log        the output of the last run
# Env: EXC_SKIP_FRESH=1 skips; EXC_FRESH_DEMO_SECONDS (default 8) demo length;
#      EXC_FRESH_FUZZ_SECONDS (default 1) per fuzz target; EXC_FRESH_BUDGET (default 3600 s) a
#      wall-time limit below CTest's TIMEOUT so that cleanup always runs; EXC_FRESH_MIRROR;
#      EXC_FRESH_CCACHE (a directory, or "own" for ccache/ above; default this machine's cache);
#      EXC_FRESH_SKIP_LABELS (default "walkthrough|bench") and EXC_FRESH_SKIP_TESTS (default four
#      teleop process tests, a name regex), what the nested .ci/run leaves to the outer run besides
#      "fresh" ("" runs them too); EXC_FRESH_FUZZ_TARGETS (default machine_yaml) the fuzz targets
#      it builds and runs ("" all twelve). Why these, at the nested run below.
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
  root=$2 cache=$3 ccache_dir=$4 clone=$5
  mount -t proc proc "$root/proc"
  mount --rbind /dev "$root/dev"
  mount --make-rslave "$root/dev"
  mount -t sysfs sys "$root/sys"
  mount --bind "$cache/apt-archives" "$root/var/cache/apt/archives"
  mount --bind "$cache/apt-lists" "$root/var/lib/apt/lists"
  # The compiler cache survives the root; by default it is this machine's, which the outer
  # `.ci/run` filled with this very commit's objects minutes ago, at the same paths (the clone is
  # at the checkout's path): the root's build is then lookups and links. A hit still checks the
  # list: ccache hashes the root's compiler and every header the file includes, read in the root,
  # and a header the root lacks or holds in another version is a miss, compiled (or failing) there;
  # configure, linking and every program the tests run are never cached. The root stays fresh.
  mkdir -p "$root/var/cache/ccache"
  mount --bind "$ccache_dir" "$root/var/cache/ccache"
  in_root() {
    chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
      TERM=dumb DEBIAN_FRONTEND=noninteractive CCACHE_DIR=/var/cache/ccache "$@"
  }
  times=()
  phase() { # phase NAME LOG COMMAND...: runs COMMAND in the root's clone, timed, output also to LOG
    local name=$1 log=$2 start=$SECONDS rc=0
    shift 2
    say "=== $name: $*"
    in_root bash -c 'cd "$0" && "$@"' "$clone" "$@" 2>&1 | tee "$log" || rc=$?
    times+=("$name $((SECONDS - start)) s")
    say "=== $name: exit $rc after $((SECONDS - start)) s"
    return $rc
  }

  # 1. The README's first command, the demo (set-up included: packages and build).
  phase demo "$root/demo.log" env EXC_DEMO_SECONDS="${EXC_FRESH_DEMO_SECONDS:-8}" bash .ci/demo ||
    fail "bash .ci/demo failed in the fresh root (see above)"
  grep -q '^summary: ' "$root/demo.log" || fail "bash .ci/demo exited 0 but the daemon printed no summary"
  # The outer build's objects serve the root only where both hold the same headers: say which
  # packages with headers or compilers differ (the mirror moved on since this machine's upgrade).
  if [ "$ccache_dir" != "$cache/ccache" ] && command -v dpkg-query >/dev/null; then
    skew=$(join <(in_root dpkg-query -W -f='${Package} ${Version}\n' | sort) <(dpkg-query -W -f='${Package} ${Version}\n' | sort) |
      awk '$2 != $3 && $1 ~ /(-dev|^(g\+\+|gcc|cpp|clang)(-[0-9]+)?)$/ { printf "%s %s (here %s); ", $1, $2, $3 }' || true)
    if [ -n "$skew" ]; then
      say "compiler cache: the root's packages differ from this machine's, so the files that include their headers were compiled afresh: ${skew}apt-get upgrade here lets the next run reuse the outer build's"
    else
      say "compiler cache: the root's headers and compilers are this machine's versions (the outer build's objects serve it)"
    fi
  fi

  # 2. The README's second command as written, narrowed by its environment variables: every test
  # but this test's own ("fresh": no recursion) and those named below, the packaging build included
  # (it needs tools of the list too), then the fuzzing, 1 s per target. This run proves what the
  # outer one cannot: that the programs and modules the tests run (python3 and its can, canmatrix
  # and matplotlib, tmux, strace, systemd, iproute2, unshare, nc, script, dpkg-deb, cpack,
  # clang-format, clang with its fuzzing and sanitizer runtimes) come with the list. Left out are
  # the slow tests that run only this commit's own programs plus outside programs that the tests
  # kept here run too; the outer suite has just passed them on the same commit and Debian:
  #  - label bench: exc-bench's experiments in-process (python3's json; the plots' matplotlib runs
  #    in the root with the demo above);
  #  - label walkthrough: CALIBRATION.md's walk-through, excavatord and the tools over udpm in a
  #    netns (bash, unshare, ip, python3's json: as lcm_udpm_netns_test and calib.sweep_log_udpm);
  #  - teleop's answers, rectangle, trajectory and joystick process tests: exc-teleop, excavatord,
  #    exc-sim, unshare, ip, script, timeout, mkfifo, python3 (as teleop.keyboard_tmux,
  #    daemon.multiprocess_cannelloni_udpm and lcm_udpm_netns_test);
  #  - all fuzz targets but machine_yaml: one target proves clang, libFuzzer, ASan and UBSan and
  #    yaml-cpp built with them; the outer run fuzzes all twelve for longer.
  skip_labels=${EXC_FRESH_SKIP_LABELS-walkthrough|bench}
  exclude="^(fresh${skip_labels:+|$skip_labels})\$"
  skip_tests=${EXC_FRESH_SKIP_TESTS-'^teleop\.(answers_e2e|cartesian_rectangle_e2e|trajectory_oneshot_e2e|joystick_fifo)$'}
  phase tests "$root/run.log" env EXC_CTEST_EXCLUDE_LABELS="$exclude" EXC_CTEST_EXCLUDE_TESTS="$skip_tests" \
    EXC_FUZZ_TARGETS="${EXC_FRESH_FUZZ_TARGETS-machine_yaml}" \
    EXC_FUZZ_SECONDS="${EXC_FRESH_FUZZ_SECONDS:-1}" bash .ci/run || fail "bash .ci/run failed in the fresh root (see above)"
  last=$(tail -n 1 "$root/run.log")
  if ! [[ $last =~ ^tests:\ ([0-9]+)\ passed,\ 0\ failed$ ]] || ((BASH_REMATCH[1] == 0)); then
    fail "bash .ci/run did not close with 'tests: N passed, 0 failed' (N > 0): '$last'"
  fi
  # Every registered test but those left out ran: none lost to another label or not registered.
  skip_n=()
  [ -z "$skip_tests" ] || skip_n=(-E "$skip_tests")
  want=$(in_root ctest --test-dir "$clone/build" -N -LE "$exclude" "${skip_n[@]}" | sed -n 's/^Total Tests: //p')
  ran=$(sed -n 's/.* tests failed out of \([0-9]*\)$/\1/p' "$root/run.log" | tail -1)
  [ -n "$want" ] && [ "$want" = "$ran" ] || fail "the nested .ci/run ran ${ran:-?} tests of the ${want:-?} registered outside the labels $exclude and the names $skip_tests"
  grep -q 'packaging\.cab_pc_deb .*Passed' "$root/run.log" || fail "the nested .ci/run did not pass packaging.cab_pc_deb"
  ! grep -q 'fresh\.readme_commands' "$root/run.log" || fail "the nested .ci/run ran the fresh-root test itself"
  grep -qF "setup: built in $clone/build " "$root/run.log" ||
    fail "the nested .ci/run did not build the root's own clone ($clone/build)"

  # 3. Negative check: a package dropped from the list must break set-up (configure is enough).
  negative() { # negative PATTERN PACKAGE...: drop PACKAGEs from list and root; setup must fail naming PATTERN
    local pattern=$1 p
    shift
    for p in "$@"; do
      grep -qx "$p" <(in_root bash "$clone/.ci/packages") ||
        fail "negative check: $p is no longer in .ci/apt-packages.txt; choose a package configure needs"
    done
    cp "$root/apt-packages.txt.orig" "$root$clone/.ci/apt-packages.txt"
    for p in "$@"; do sed -i "/^$p\$/d" "$root$clone/.ci/apt-packages.txt"; done
    say "negative check: apt-get remove $* removes: $(in_root apt-get -s remove "$@" | awk '/^Remv/ { printf "%s ", $2 }')"
    in_root apt-get remove -y -qq "$@" >/dev/null || fail "negative check: apt-get remove $* failed"
    say "negative check: $* removed from the root and dropped from the list; bash .ci/setup must fail"
    local out="$root/negative.log" rc=0
    in_root bash -c 'cd "$0" && EXC_BUILD_DIR="$0/build-negative" EXC_SETUP_CONFIGURE_ONLY=1 bash .ci/setup' "$clone" \
      >"$out" 2>&1 || rc=$?
    rm -rf "$root$clone/build-negative"
    if ((rc == 0)); then
      cat "$out"
      fail "negative check: bash .ci/setup passed without $* — the fresh-root test would not notice them missing"
    fi
    grep -q "$pattern" "$out" || {
      cat "$out"
      fail "negative check: bash .ci/setup failed without $*, but not by naming '$pattern'"
    }
    say "negative check: ok, setup failed (exit $rc): $(grep -m1 "$pattern" "$out" | sed 's/^[[:space:]]*//')"
    cp "$root/apt-packages.txt.orig" "$root$clone/.ci/apt-packages.txt"
    in_root apt-get install -y -qq --no-install-recommends "$@" >/dev/null # from the cached .debs
  }
  start=$SECONDS
  cp "$root$clone/.ci/apt-packages.txt" "$root/apt-packages.txt.orig"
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
# The compiler cache the root's builds use (see --inside): this machine's unless told otherwise.
ccache_dir=${EXC_FRESH_CCACHE:-}
if [ -z "$ccache_dir" ] && command -v ccache >/dev/null; then ccache_dir=$(ccache -k cache_dir 2>/dev/null || true); fi
[ -n "$ccache_dir" ] && [ "$ccache_dir" != own ] || ccache_dir=$cache/ccache
mkdir -p "$ccache_dir"
ccache_dir=$(cd "$ccache_dir" && pwd)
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
# At the checkout's own path (see the usage above); $top is absolute (git rev-parse).
clone=$top
git clone -q --no-checkout "$top" "$root$clone"
git -C "$root$clone" checkout -q --detach "$sha"
say "checking commit $(git -C "$top" log -1 --format='%h %s' "$sha") of $top (clone $((SECONDS - start)) s; compiler cache $ccache_dir)"
[ -z "$(git -C "$top" status --porcelain --untracked-files=no 2>/dev/null)" ] ||
  say "note: $top has uncommitted changes; they are not part of this check (it tests HEAD)"

budget=${EXC_FRESH_BUDGET:-3600}
cp "${BASH_SOURCE[0]}" "$root/fresh_root_test.sh" # the inside half runs from a copy: editing this file mid-run is safe
timeout --kill-after=30 "$budget" unshare --mount --pid --fork --kill-child --propagation private \
  bash "$root/fresh_root_test.sh" --inside "$root" "$cache" "$ccache_dir" "$clone" &
inner=$!
rc=0
wait "$inner" || rc=$?
inner=""
((rc != 124)) || fail "over the budget of $budget s (EXC_FRESH_BUDGET)"
((rc == 0)) || fail "see above (exit $rc)"
say "passed in $((SECONDS - total_start)) s (base: $base_phase); log $log"
