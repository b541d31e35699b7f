#!/bin/sh
# Builds the libFuzzer targets (test/fuzz/CMakeLists.txt: CAN frames and logs, machine / plant /
# daemon YAML, exc-teleop input, LCM commands, calibration data) with clang + ASan/UBSan in a
# separate build dir and runs each for a bounded time, EXC_FUZZ_JOBS at once, each from its
# committed seed corpus (test/fuzz/corpus/<target>/, copied: what a run finds stays in the build
# dir) and its dictionary (test/fuzz/dict/<target>.dict) if there is one.
# usage: test/fuzz/run_fuzzers.sh [SECONDS_PER_TARGET=30] [TARGET...]
# Env: EXC_FUZZ_BUILD_DIR (default <source>/build-fuzz), EXC_FUZZ_JOBS (default 2).
# Prints per target "fuzz_NAME: executions N, seconds S, coverage C" (docs/RELIABILITY.md reads
# these lines). Exits non-zero on any crash, leak, timeout or invariant violation (the fuzzers
# trap), naming the target, its log and the crashing input.
set -eu
secs=${1:-30}
case $secs in '' | *[!0-9]*) echo "run_fuzzers.sh: seconds must be a whole number, got '$secs'" >&2; exit 64 ;; esac
[ $# -eq 0 ] || shift
src=$(cd "$(dirname "$0")/../.." && pwd)
build=${EXC_FUZZ_BUILD_DIR:-$src/build-fuzz}
jobs=${EXC_FUZZ_JOBS:-2}
case $jobs in '' | *[!0-9]* | 0) echo "run_fuzzers.sh: EXC_FUZZ_JOBS must be a positive whole number" >&2; exit 64 ;; esac
all="ssi2 ssi ari plc cannelloni candump machine_yaml plant_yaml daemon_yaml teleop_script lcm_commands calib_data"
targets=${*:-$all}
mkdir -p "$build"

launcher=""
if command -v ccache >/dev/null 2>&1; then
  launcher="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache"
fi
# shellcheck disable=SC2086 # $launcher is empty or two words
cmake -S "$src" -B "$build" -G Ninja -DEXC_FUZZ=ON -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang $launcher >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log" >&2; echo "run_fuzzers.sh: configure failed" >&2; exit 1; }
build_targets=""
for name in $targets; do build_targets="$build_targets fuzz_$name"; done
# shellcheck disable=SC2086
cmake --build "$build" --target $build_targets -j"$jobs"

# One fuzzer: its corpus (the committed seeds plus what earlier runs found), its dictionary, its
# log; the result line or the failure goes to $build/fuzz_NAME.result.
run_one() {
  one=$1
  corpus="$build/corpus/$one"
  mkdir -p "$corpus" "$build/artifacts/$one"
  [ ! -d "$src/test/fuzz/corpus/$one" ] || cp -p "$src/test/fuzz/corpus/$one/"* "$corpus/" 2>/dev/null || true
  dict=""
  [ ! -f "$src/test/fuzz/dict/$one.dict" ] || dict="-dict=$src/test/fuzz/dict/$one.dict"
  log="$build/fuzz_$one.log"
  # shellcheck disable=SC2086 # $dict is empty or one word
  if "$build/test/fuzz/fuzz_$one" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      $dict -artifact_prefix="$build/artifacts/$one/" "$corpus" >"$log" 2>&1; then
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | sed 's/cov: //')
    echo "fuzz_$one: executions ${execs:-0}, seconds $secs, coverage ${cov:-0}" >"$build/fuzz_$one.result"
  else
    {
      tail -40 "$log"
      echo "FAIL: fuzz_$one (log $log, crashing input in $build/artifacts/$one/)"
    } >"$build/fuzz_$one.result"
    return 1
  fi
}

status=0
pending=""
running=0
finish() {  # waits for the oldest running fuzzer and prints its result (sh has no locals:
  # these names are the function's own, the loop below keeps $name)
  set -- $pending
  fin_pid=${1%%:*}
  fin_name=${1#*:}
  shift
  pending="$*"
  running=$((running - 1))
  echo "== fuzz_$fin_name for ${secs}s"
  if wait "$fin_pid"; then
    cat "$build/fuzz_$fin_name.result"
  else
    cat "$build/fuzz_$fin_name.result" >&2
    status=1
  fi
}
for name in $targets; do
  [ -x "$build/test/fuzz/fuzz_$name" ] || { echo "run_fuzzers.sh: no target fuzz_$name" >&2; exit 64; }
  [ "$running" -lt "$jobs" ] || finish
  run_one "$name" &
  pending="$pending $!:$name"
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do finish; done
exit $status
