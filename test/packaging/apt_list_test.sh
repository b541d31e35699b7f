#!/usr/bin/env bash
# Every external program and Python module the test suite runs comes from a Debian package that a
# fresh Debian 12 minbase root has after `bash .ci/setup`: one named in .ci/apt-packages.txt, or
# one of minbase's own (Priority: required, or Essential). A tool that only happens to be on the
# developer's machine (the `file` CPack's DEB generator runs was one) fails here, on any machine,
# before the fresh-root test would find it an hour later.
#
# usage: apt_list_test.sh SOURCE_DIR
# When a test starts using a new program, add it to TOOLS (and its package to the list).
set -euo pipefail
src=${1:?usage: apt_list_test.sh SOURCE_DIR}
fail() {
  echo "apt_list: FAILED: $*" >&2
  exit 1
}
command -v dpkg-query >/dev/null || fail "not a Debian system (no dpkg-query)"
mapfile -t listed < <(bash "$src/.ci/packages")
# What the list brings in: the listed packages and everything they depend on (no recommends:
# .ci/setup installs with --no-install-recommends).
mapfile -t closure < <(apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts \
  --no-breaks --no-replaces --no-enhances "${listed[@]}" 2>/dev/null | sed -n 's/^\([^ <][^ ]*\)$/\1/p' | sort -u)
((${#closure[@]} > ${#listed[@]})) || fail "apt-cache depends found no dependencies of the list"
declare -A brought
for l in "${closure[@]}"; do brought[$l]=1; done
# The system's programs only (a developer's ~/.local or pyenv shims are not what a root has).
export PATH=/usr/sbin:/usr/bin:/sbin:/bin

# The programs the suite runs (test/ scripts, CTest commands, CPack, .ci/): grep test/ and .ci/
# for a new one when adding a test.
TOOLS=(bash sh cmake ctest cpack ninja ccache c++ clang clang++ clang-format pkg-config
  file dpkg-deb dpkg-shlibdeps ldd strace systemd-analyze tmux ip unshare nsenter chrt mount chroot
  debootstrap git flock timeout sha256sum mkfifo stat realpath mktemp dd awk sed grep tar
  lcm-gen lcm-logger lcm-logplayer python3 chromium)
# The Python modules the suite's and the tools' scripts import (beyond the standard library).
MODULES=(can canmatrix matplotlib numpy)

ok_package() { # in the list or brought in by it, or part of minbase
  local p=$1
  [ -n "${brought[$p]:-}" ] && return 0
  [ "$(dpkg-query -W -f='${Priority} ${Essential}' "$p" 2>/dev/null)" = "required yes" ] && return 0
  [ "$(dpkg-query -W -f='${Priority}' "$p" 2>/dev/null)" = required ]
}
owner() { # owner PATH: the package holding PATH (tries the /usr-merged twin too)
  local f=$1 r
  r=$(readlink -f "$f")
  for c in "$f" "$r" "${f#/usr}" "/usr$f" "${r#/usr}" "/usr$r"; do
    dpkg -S "$c" 2>/dev/null | grep -v '^diversion by' | sed -n '1s/:.*//p' | sed 's/,.*//' | grep . && return 0
  done
  return 1
}

bad=0
for t in "${TOOLS[@]}"; do
  path=$(command -v "$t") || {
    echo "apt_list: $t: not installed here" >&2
    bad=1
    continue
  }
  pkg=$(owner "$path") || {
    echo "apt_list: $t ($path): no Debian package owns it" >&2
    bad=1
    continue
  }
  if ok_package "$pkg"; then echo "apt_list: $t: $pkg"; else
    echo "apt_list: $t ($path) comes from package '$pkg', which neither .ci/apt-packages.txt brings in nor a minbase root has" >&2
    bad=1
  fi
done
for m in "${MODULES[@]}"; do
  path=$(/usr/bin/python3 -c "import $m, os; print(os.path.dirname($m.__file__))" 2>/dev/null) || {
    echo "apt_list: python module $m: not importable by /usr/bin/python3" >&2
    bad=1
    continue
  }
  pkg=$(owner "$path") || {
    echo "apt_list: python module $m ($path): no Debian package owns it" >&2
    bad=1
    continue
  }
  if ok_package "$pkg"; then echo "apt_list: python $m: $pkg"; else
    echo "apt_list: python module $m comes from package '$pkg', which .ci/apt-packages.txt does not bring in" >&2
    bad=1
  fi
done
((bad == 0)) || fail "add the packages named above to .ci/apt-packages.txt"
echo "apt_list: ok, ${#TOOLS[@]} programs and ${#MODULES[@]} Python modules"
