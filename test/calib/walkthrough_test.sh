#!/usr/bin/env bash
# A new user's walk-through of docs/CALIBRATION.md on the simulated machine, as the doc says it:
# the block between its "walkthrough: begin/end" markers is extracted and run as written (so the
# doc and this test cannot drift), two processes (excavatord --bus sim, the calibration tools)
# over LCM udpm inside a private network namespace (nothing leaves it). Then the machine file it
# wrote is judged by the plant's truth (exc-calib-sim-data evaluate): link lengths, bucket tip
# radius, the mean tip error over random poses; and the tools must have said what they wrote.
# usage: walkthrough_test.sh BUILD_DIR SOURCE_DIR        (exit 77 = skipped: no namespaces)
set -euo pipefail
build=$1
src=$2
. "$src/test/support/netns.sh"
exc_netns_enter bash "$@"
tmp=$(mktemp -d -t exc_walkthrough.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  echo "--- the doc's commands"; cat "$tmp/walkthrough.sh" || true
  echo "--- their output"; tail -n 60 "$tmp/out.log" || true
  echo "--- excavatord"; tail -n 20 "$tmp/work/excavatord.log" || true
  exit 1
}

# The commands, exactly as docs/CALIBRATION.md shows them.
awk '/<!-- walkthrough: begin/{on=1; next} /<!-- walkthrough: end/{on=0} on' "$src/docs/CALIBRATION.md" |
  sed -e '/^```/d' > "$tmp/walkthrough.sh"
[ "$(grep -c . "$tmp/walkthrough.sh")" -ge 8 ] || fail "no walkthrough block in docs/CALIBRATION.md"
for cmd in "exc-calibrate-arm collect" "exc-calibrate-arm solve" "exc-fit-joints collect" "exc-fit-joints --machine"; do
  grep -q "$cmd" "$tmp/walkthrough.sh" || fail "the walkthrough block has no '$cmd'"
done

mkdir "$tmp/work"
export PATH="$build/src/daemon:$build/src/teleop:$build/calib:$PATH" S="$src"
start=$(date +%s)
# The daemon the block starts in the background is that shell's job: ended with it however the
# block ends (a failed step skips the block's own kill), never left running after the test.
{ echo 'trap '"'"'kill $(jobs -p) 2>/dev/null || true'"'"' EXIT'; cat "$tmp/walkthrough.sh"; } > "$tmp/run.sh"
(cd "$tmp/work" && bash -e "$tmp/run.sh") > "$tmp/out.log" 2>&1 || fail "the doc's commands failed (exit $?)"
took=$(( $(date +%s) - start ))
echo "walkthrough: the doc's commands took ${took} s"
grep -q "^wrote arm.csv: 12 poses" "$tmp/out.log" || fail "exc-calibrate-arm collect did not say it wrote arm.csv"
grep -q "^wrote ze205e.yaml (previous version kept as ze205e.yaml.bak)" "$tmp/out.log" || fail "no machine file written"
grep -q "^wrote sweeps.csv: " "$tmp/out.log" || fail "exc-fit-joints collect did not say it wrote sweeps.csv"
[ "$(grep -c "^wrote ze205e.yaml" "$tmp/out.log")" -eq 2 ] || fail "both tools must have written the machine file"
grep -E "^(seconds of motion|paused|the fault|note:)" "$tmp/out.log" || true

# Judged by the plant's truth.
"$build/test/calib/exc-calib-sim-data" evaluate --plant "$src/sim/plants/ze205e.yaml" \
  --machine "$tmp/work/ze205e.yaml" --nominal "$src/config/machines/ze205e.yaml" > "$tmp/eval.json" ||
  fail "evaluate"
cat "$tmp/eval.json"
python3 - "$tmp/eval.json" "$tmp/work/ze205e.yaml" <<'PY' || fail "the calibrated machine file is off the plant's truth"
import json, sys
e = json.load(open(sys.argv[1]))
text = open(sys.argv[2]).read()
checks = [("l1_error_m", 0.01), ("l2_error_m", 0.01), ("bucket_tip_error_m", 0.02), ("tip_error_mean_m", 0.02)]
bad = [f"{k} {e[k]:.4f} > {lim}" for k, lim in checks if not e[k] <= lim]
if e["tip_error_mean_m"] >= e["nominal_tip_error_mean_m"]:
    bad.append("no better than the nominal file")
if "exc-fit-joints" not in text or "arm calibrated" not in text or "joint model fitted" not in text:
    bad.append("provenance/description do not say both calibrations")
print("; ".join(bad) if bad else "truth: every check met")
sys.exit(1 if bad else 0)
PY
echo "PASS (${took} s)"
