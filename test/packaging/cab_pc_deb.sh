#!/usr/bin/env bash
# packaging.cab_pc_deb: configure SRC with -DEXC_WITH_SIM=OFF -DBUILD_TESTING=ON in DIR, build only
# what the .deb installs, `cpack -G DEB`, then check that neither the built nor the packaged
# excavatord nor the package's Depends name MuJoCo or a GL library, that MuJoCo was not even looked
# for, and that `excavatord --bus sim` exits 2 saying the build has no simulator.
# Usage: cab_pc_deb.sh SRC DIR [COMPILER_LAUNCHER] [EXCAVATORD_WITH_SIM]
set -euo pipefail
src=$1
dir=$(realpath -m "$2")
launcher=${3:-}
with_sim=${4:-}
# Libraries the cab PC must not need: MuJoCo and the GL / windowing stack it brings.
forbidden='libmujoco|libGL\b|libGLX|libOpenGL|libEGL|libglfw|libGLEW|libX11|libgl1|libglx|libopengl|libegl'
fail() {
  echo "FAIL: $*" >&2
  exit 1
}

# The check itself must be able to fail: a build with the simulator links MuJoCo.
if [ -n "$with_sim" ] && [ -x "$with_sim" ]; then
  ldd "$with_sim" | grep -E "$forbidden" >/dev/null || fail "the check does not see MuJoCo in $with_sim (with simulator)"
fi

start=$(date +%s)
mkdir -p "$dir" # its logs go inside it (beside it they would be untracked files in a checkout)
args=(-S "$src" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DEXC_WITH_SIM=OFF -DBUILD_TESTING=ON
      -DSTRICT=ON -DCMAKE_SKIP_INSTALL_ALL_DEPENDENCY=ON)
if [ -n "$launcher" ]; then
  args+=(-DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" -DCMAKE_C_COMPILER_LAUNCHER="$launcher")
fi
cmake "${args[@]}" > "$dir/cab_pc_deb.configure.log" 2>&1 || { cat "$dir/cab_pc_deb.configure.log"; fail "configure with -DEXC_WITH_SIM=OFF"; }
# find_package(mujoco) leaves mujoco_DIR in the cache, found or not: it must not have run.
if grep -q '^mujoco_DIR' "$dir/CMakeCache.txt"; then
  fail "-DEXC_WITH_SIM=OFF still looked for MuJoCo: $(grep '^mujoco_DIR' "$dir/CMakeCache.txt")"
fi
for t in exc-sim exc-bench; do
  if ninja -C "$dir" -t targets all 2>/dev/null | grep "^$t:" >/dev/null; then fail "-DEXC_WITH_SIM=OFF still defines $t"; fi
done
# Only what the package installs (install() does not depend on `all` here): the programs and, where
# Java and lcm.jar were found at configure time, the LCM types' jar that install_jar() packages.
targets=(excavatord exc-teleop exc-view exc-log exc-kinematics exc-calibrate-arm exc-fit-joints)
if ninja -C "$dir" -t targets all 2>/dev/null | grep "^exc_lcm_types_jar:" >/dev/null; then targets+=(exc_lcm_types_jar); fi
cmake --build "$dir" -j2 --target "${targets[@]}" > "$dir/cab_pc_deb.build.log" 2>&1 ||
  { tail -50 "$dir/cab_pc_deb.build.log"; fail "build of the .deb's programs"; }
rm -f "$dir"/excavatord_*.deb
(cd "$dir" && cpack -G DEB > "$dir/cab_pc_deb.cpack.log" 2>&1) || { cat "$dir/cab_pc_deb.cpack.log"; fail "cpack -G DEB"; }
deb=$(ls "$dir"/excavatord_*.deb)
echo "package: $deb"
dpkg -I "$deb"
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
if echo "$depends" | grep -Ei "mujoco|libgl|libglx|libopengl|libegl|glfw|glew|libx11" >/dev/null; then
  fail "the package depends on MuJoCo or GL: $depends"
fi
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
dpkg-deb -x "$deb" "$root"
for bin in "$dir/src/daemon/excavatord" "$root/usr/bin/excavatord"; do
  [ -x "$bin" ] || fail "$bin missing"
  if ldd "$bin" | grep -E "$forbidden"; then fail "$bin links MuJoCo or GL"; fi
  if ldd "$bin" | grep "not found" >/dev/null; then ldd "$bin"; fail "$bin has unresolved libraries"; fi
done

# The cab PC build starts on the machine's bus (socketcan:can0), and refuses to start without a
# machine file rather than fall back to the source tree's nominal one.
"$dir/src/daemon/excavatord" --help | grep -F "(default: socketcan:can0)" >/dev/null ||
  fail "the cab build's --help does not show socketcan:can0 as the default bus"
set +e
msg=$("$dir/src/daemon/excavatord" --lcm memq:// --duration 0.1 2>&1)
rc=$?
set -e
echo "excavatord without --machine: exit $rc: $msg"
[ "$rc" -eq 2 ] || fail "excavatord without a machine file exited $rc, expected 2"
echo "$msg" | grep "no machine file given and none installed" >/dev/null ||
  fail "excavatord without a machine file did not say so"
# `--bus sim` on the cab PC build: exit 2 and say why.
set +e
msg=$("$dir/src/daemon/excavatord" --bus sim --machine "$src/config/machines/ze205e.yaml" --lcm memq:// --duration 0.1 2>&1)
rc=$?
set -e
echo "excavatord --bus sim: exit $rc: $msg"
[ "$rc" -eq 2 ] || fail "excavatord --bus sim exited $rc, expected 2"
echo "$msg" | grep "this build has no simulator (built with -DEXC_WITH_SIM=OFF)" >/dev/null ||
  fail "excavatord --bus sim did not say that the build has no simulator"
echo "packaging.cab_pc_deb: ok in $(( $(date +%s) - start )) s"
