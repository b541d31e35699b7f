#!/bin/sh
# A real lcm-logger file of the daemon's calibration sweeps: the daemon's loop on the simulated
# plant publishes EXC_STATE over udpm (inside a private network namespace, nothing leaves it),
# lcm-logger records it, and the log reader of exc-fit-joints (--from-log) must give back exactly
# the rows of what was published; then the same log cut short and with a foreign first byte must
# be refused with FILE:EVENT errors by exc-fit-joints itself, the machine file untouched.
# usage: sweep_log_udpm_test.sh EXC_SWEEP_STATE_PUB EXC_FIT_JOINTS MACHINE.yaml
# Exit 77 (CTest SKIP_RETURN_CODE) only if a network namespace cannot be created.
set -eu

PUB=$1
FIT=$2
MACHINE=$3

. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter sh "$@"
URL=$EXC_UDPM_URL

TMP=$(mktemp -d -t exc_sweep_log_test.XXXXXX)
LOGGER_PID=
cleanup() {
  [ -n "$LOGGER_PID" ] && kill "$LOGGER_PID" 2>/dev/null || true
  rm -rf "$TMP"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }

lcm-logger --quiet --force --channel='EXC_STATE' --lcm-url="$URL" "$TMP/sweeps.lcmlog" &
LOGGER_PID=$!
sleep 0.3
"$PUB" publish "$URL" "$TMP/rows.csv" || fail "publisher"
sleep 0.3
kill -INT "$LOGGER_PID"; wait "$LOGGER_PID" || true; LOGGER_PID=
[ -s "$TMP/sweeps.lcmlog" ] || fail "lcm-logger wrote nothing"
"$PUB" check "$TMP/sweeps.lcmlog" "$TMP/rows.csv" || fail "the log's rows are not the published ones"

# Bad logs through the CLI: the error names the file and the event, nothing is written.
cp "$MACHINE" "$TMP/m.yaml"
size=$(stat -c %s "$TMP/sweeps.lcmlog")
head -c $((size - 100)) "$TMP/sweeps.lcmlog" > "$TMP/cut.lcmlog"
if "$FIT" --machine "$TMP/m.yaml" --from-log "$TMP/cut.lcmlog" --no-plots > "$TMP/out" 2> "$TMP/err"; then
  fail "a truncated log was accepted"
fi
grep -q "^$TMP/cut.lcmlog:[0-9]*: truncated event" "$TMP/err" || { cat "$TMP/err"; fail "no FILE:EVENT error for the cut log"; }
printf 'X' | dd of="$TMP/cut.lcmlog" bs=1 count=1 conv=notrunc 2>/dev/null
if "$FIT" --machine "$TMP/m.yaml" --from-log "$TMP/cut.lcmlog" --no-plots > "$TMP/out" 2> "$TMP/err"; then
  fail "a foreign file was accepted"
fi
grep -q "^$TMP/cut.lcmlog:1: not an LCM log" "$TMP/err" || { cat "$TMP/err"; fail "no FILE:1 error for a foreign file"; }
cmp -s "$MACHINE" "$TMP/m.yaml" || fail "the machine file was touched"
[ ! -e "$TMP/m.yaml.bak" ] || fail "a backup was written"
echo "PASS"
