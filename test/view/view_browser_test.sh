#!/usr/bin/env bash
# The guidance page in headless Chromium while excavatord grades on the simulated machine: exc-sim
# behind a cannelloni UDP bus, excavatord on its other end, exc-view serving the page, LCM udpm in
# a private network namespace (as teleop.trajectory_oneshot_e2e). The machine file is the shipped
# ZE205E's with the site e-fence switched on at values this test chose, and the shared-host timing
# rules widened as in the other process tests (sensor staleness, PLC deadline, teleop timeout:
# the page is judged here, not the daemon's timing on a loaded host). A station (exc-teleop --script) holds the deadman
# with centred sticks; `task enable`, then `task grade 7.0 -2.05 0 3.0`. browser_check.py then
# reads the page's DOM against view_probe's record of EXC_STATE (its docstring lists the checks)
# and keeps the screenshots in OUT_DIR (view_grade.png mid-grade, view_fault.png).
# usage: view_browser_test.sh BUILD_DIR SOURCE_DIR VIEW_PROBE OUT_DIR
# Exit 77 (skipped) only when no chromium is installed or no network namespace can be made;
# .ci/apt-packages.txt installs chromium, so where the README's commands ran it is there.
set -euo pipefail
build=$1
src=$2
probe=$3
out=$4
chromium=$(command -v chromium || true)
[ -n "$chromium" ] || { echo "SKIP: no chromium (Debian package chromium, in .ci/apt-packages.txt)"; exit 77; }
# A private network namespace: nothing of this test leaves it (test/support/netns.sh).
. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter bash "$@"
url=$EXC_UDPM_URL
mkdir -p "$out"
rm -f "$out"/*.png
tmp=$(mktemp -d -t exc_view_browser.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  for f in daemon sim view stream one; do echo "--- $f"; tail -15 "$tmp/$f.log" 2>/dev/null || true; done
  exit 1
}
teleop=$build/src/teleop/exc-teleop
# The e-fence this test draws: near wall, far wall, floor, ceiling [m] (inside the workspace box,
# around the grade's line from x 7.0 to 4.0 at z -2.05).
fence=(2.5 9.0 -3.0 4.5)
awk -v n="${fence[0]}" -v f="${fence[1]}" -v fl="${fence[2]}" -v c="${fence[3]}" '
  /^  efence:/ { in_fence = 1; print; next }
  in_fence && /^  [a-z]/ { in_fence = 0 }
  in_fence && /^    enabled:/ { print "    enabled: true"; next }
  in_fence && /^    near_wall_m:/ { print "    near_wall_m: " n; next }
  in_fence && /^    far_wall_m:/ { print "    far_wall_m: " f; next }
  in_fence && /^    depth_floor_m:/ { print "    depth_floor_m: " fl; next }
  in_fence && /^    height_ceiling_m:/ { print "    height_ceiling_m: " c; next }
  { print }' "$src/config/machines/ze205e.yaml" |
  sed -e 's/^\(  sensor_stale_periods:\) 2.5/\1 15/' \
      -e 's/^\(  status_timeout_s:\) 0.1/\1 0.3/' -e 's/^\(  watchdog_s:\) 0.05 /\1 0.3 /' \
      -e 's/^\(  teleop_timeout_s:\) 0.2 /\1 0.5 /' > "$tmp/machine.yaml"
grep -q "^    enabled: true" "$tmp/machine.yaml" || fail "the test could not switch the e-fence on in its machine file"
# The plant's PLC watchdog widened as the daemon's (a loaded host stalls a cycle now and then).
sed -e 's/^\(  plc_watchdog_ms:\) 50/\1 300/' "$src/sim/plants/ze205e.yaml" > "$tmp/plant.yaml"
grep -q "plc_watchdog_ms: 300" "$tmp/plant.yaml" || fail "the test could not widen the plant's PLC watchdog"
"$teleop" keygen "$tmp/key" > /dev/null
op=(--lcm "$url" --key "$tmp/key" --client-id op)

"$probe" --lcm "$url" --out "$tmp/states.csv" --duration 90 > "$tmp/probe.log" 2>&1 &
"$build/sim/exc-sim" --plant "$tmp/plant.yaml" --bus cannelloni:127.0.0.1:22000:22001 --duration 88 --lcm "$url" > "$tmp/sim.log" 2>&1 &
sim=$!
"$build/src/daemon/excavatord" --bus cannelloni:127.0.0.1:22001:22000 --lcm "$url" --key "$tmp/key" \
  --machine "$tmp/machine.yaml" --duration 86 --status-interval 1 > "$tmp/daemon.log" 2>&1 &
"$build/src/view/exc-view" --lcm "$url" --listen 127.0.0.1:18080 --duration 86 > "$tmp/view.log" 2>&1 &
for _ in $(seq 50); do grep -q "serving http" "$tmp/view.log" && break; sleep 0.1; done
grep -q "serving http://127.0.0.1:18080/ (read-only)" "$tmp/view.log" || fail "exc-view did not start"
grade=(7.0 -2.05 0 3.0)
# Run by browser_check.py once the page shows the daemon (the browser's start-up is over by then):
# control, the deadman held with centred sticks, the grade.
{
  echo 'set -e'
  printf '%q ' "$teleop" "${op[@]}" task enable; echo '> "$1/one.log" 2>&1'
  echo 'printf "0 j 0 0 0 0 1\n80 j 0 0 0 0 1\n" > "$1/hold.txt"'
  printf '%q ' "$teleop" "${op[@]}" --quiet --script; echo '"$1/hold.txt" > "$1/stream.log" 2>&1 &'
  echo 'sleep 0.5'
  printf '%q ' "$teleop" "${op[@]}" task grade "${grade[@]}"; echo '> "$1/one.log" 2>&1'
} > "$tmp/start.sh"

python3 "$src/test/view/browser_check.py" --chromium "$chromium" --url http://127.0.0.1:18080/ \
  --states "$tmp/states.csv" --grade "${grade[@]}" --efence "${fence[@]}" --sim-pid "$sim" \
  --out "$out" --profile "$tmp" --start "$tmp/start.sh" || fail "the page did not show what the daemon published"
ls "$out"/view_grade.png "$out"/view_fault.png > /dev/null || fail "no screenshot kept"
echo "screenshots: $out/view_grade.png $out/view_fault.png"
echo PASS
