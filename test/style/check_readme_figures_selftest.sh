#!/usr/bin/env bash
# The README-figures check must be able to fail: a copy of README.md with one quoted figure made
# wrong in each of the three ways it checks (a metric pair, an annotated range, the goal count)
# must be refused, each wrong line named with the results file it disagrees with.
# Usage: check_readme_figures_selftest.sh SOURCE_DIR CHECK_PY
set -euo pipefail
src=$1
check=$2
tmp=$(mktemp -d -t exc_readme_selftest.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_readme_figures_selftest: $*" >&2; exit 1; }
python3 "$check" "$src" >/dev/null || fail "the committed README.md does not pass to begin with"
sed -E -e 's/(dig_cycle_time_s) [0-9.]+/\1 17.11/' \
       -e 's/[0-9.]+-([0-9.]+ cm<!-- fig: grade.grade_rms_deviation_m cm range main,)/0.5-\1/' \
       -e 's/([0-9]+) of the ([0-9]+) goal figures/1\1 of the \2 goal figures/' \
       "$src/README.md" > "$tmp/README.md"
cmp -s "$src/README.md" "$tmp/README.md" && fail "the planted edits did not change README.md"
set +e
out=$(python3 "$check" "$src" --readme "$tmp/README.md" 2>&1)
rc=$?
set -e
echo "$out"
[ "$rc" -eq 1 ] || fail "expected exit 1 on the planted README, got $rc"
grep -q "quotes dig_cycle_time_s 17.11, but docs/results/dig.json" <<<"$out" || fail "the metric pair was not named"
grep -q "grade.grade_rms_deviation_m over main," <<<"$out" || fail "the annotated range was not named"
grep -q "but docs/RESULTS.md says" <<<"$out" || fail "the goal count was not named"
echo "check_readme_figures_selftest: each planted figure refused, naming README.md and the results file"
