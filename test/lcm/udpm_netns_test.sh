#!/bin/sh
# LCM over real UDP multicast, inside a private network namespace so nothing leaves this test:
#  - exc-teleop publishes signed teleop and task commands over udpm:// to lcm_probe (a
#    CommandReceiver + StatePublisher, the daemon's LCM side) and shows its EXC_STATE;
#  - a client with the wrong key is dropped (bad MAC), a second client's enable is refused;
#  - lcm-logger records EXC_TELEOP/EXC_TASK and lcm-logplayer replays the log into the still
#    running probe, which must drop every replayed command (stale by the daemon time it echoes,
#    or a replayed / out-of-order seq);
#  - a second probe (a restarted daemon: new session) gets the log replayed too and must drop
#    every command as of another session, and move nothing.
# usage: udpm_netns_test.sh EXC_TELEOP LCM_PROBE
# Exit 77 (CTest SKIP_RETURN_CODE) only if a network namespace cannot be created.
set -eu

TELEOP=$1
PROBE=$2

. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter sh "$@"
URL=$EXC_UDPM_URL

TMP=$(mktemp -d -t exc_udpm_test.XXXXXX)
PROBE_PID=
LOGGER_PID=
cleanup() {
  [ -n "$LOGGER_PID" ] && kill "$LOGGER_PID" 2>/dev/null || true
  [ -n "$PROBE_PID" ] && kill "$PROBE_PID" 2>/dev/null || true
  rm -rf "$TMP"
}
trap cleanup EXIT

fail() {
  echo "FAIL: $*"
  echo "--- probe output"; cat "$TMP/probe.out" 2>/dev/null || true
  echo "--- teleop output"; cat "$TMP/teleop.err" 2>/dev/null || true
  exit 1
}

"$TELEOP" keygen "$TMP/key" >/dev/null
"$TELEOP" keygen "$TMP/other.key" >/dev/null
cat > "$TMP/script.txt" <<'SCRIPT'
# t_s mode a1 a2 a3 lock deadman: one second of boom-up, then stop
0.0 joint 0.5 0 0 0 1
0.5 joint 0.5 -0.2 0 1 1
1.0 joint 0 0 0 0 0
SCRIPT

"$PROBE" --lcm "$URL" --key "$TMP/key" --duration 6 --state 600 > "$TMP/probe.out" 2>&1 &
PROBE_PID=$!
i=0
until grep -q ready "$TMP/probe.out" 2>/dev/null; do
  i=$((i + 1)); [ $i -gt 100 ] && fail "probe did not start"; sleep 0.05
done

# Long options: lcm-logger 1.3.1 does not accept the short -l.
lcm-logger --quiet --force --channel='EXC_TELEOP|EXC_TASK' --lcm-url="$URL" "$TMP/commands.lcmlog" &
LOGGER_PID=$!
sleep 0.3

"$TELEOP" --lcm "$URL" --key "$TMP/key" --client-id op1 --quiet task enable || fail "task enable"
"$TELEOP" --lcm "$URL" --key "$TMP/key" --client-id op1 --rate 50 --script "$TMP/script.txt" 2> "$TMP/teleop.err" \
  || fail "teleop script run"
"$TELEOP" --lcm "$URL" --key "$TMP/other.key" --client-id op1 --rate 50 --quiet --script "$TMP/script.txt" \
  || fail "intruder run"
# op2's enable is refused (op1 holds control): the one-shot says so, exit 1 with the reason (it
# used to print nothing and exit 0, the command fire-and-forget).
rc=0
"$TELEOP" --lcm "$URL" --key "$TMP/key" --client-id op2 --quiet task enable 2> "$TMP/op2.err" || rc=$?
[ "$rc" -eq 1 ] || fail "op2's refused enable exited $rc, expected 1"
grep -q "refused (not the controller): refused: client 'op1' holds control" "$TMP/op2.err" \
  || fail "op2's refusal does not give the daemon's reason: $(cat "$TMP/op2.err")"
sleep 0.3
kill -INT "$LOGGER_PID"; wait "$LOGGER_PID" || true; LOGGER_PID=
[ -s "$TMP/commands.lcmlog" ] || fail "lcm-logger wrote nothing"

lcm-logplayer --speed=2 --lcm-url="$URL" "$TMP/commands.lcmlog" || fail "lcm-logplayer"
wait "$PROBE_PID" || fail "probe exited with an error"; PROBE_PID=

# The daemon restarted: the same recording played to a new session (a replay across a restart).
"$PROBE" --lcm "$URL" --key "$TMP/key" --duration 3 --state 300 > "$TMP/probe2.out" 2>&1 &
PROBE_PID=$!
i=0
until grep -q ready "$TMP/probe2.out" 2>/dev/null; do
  i=$((i + 1)); [ $i -gt 100 ] && fail "second probe did not start"; sleep 0.05
done
lcm-logplayer --speed=2 --lcm-url="$URL" "$TMP/commands.lcmlog" || fail "lcm-logplayer into the new session"
wait "$PROBE_PID" || fail "second probe exited with an error"; PROBE_PID=

get() { awk -v k="$1" '$1 == k { print $2 }' "$TMP/probe.out"; }
cat "$TMP/probe.out"
grep "received" "$TMP/teleop.err" || true

at=$(get accepted_teleop); ak=$(get accepted_task)
bad=$(get dropped_bad_mac); nc=$(get dropped_not_controller)
rep=$(( $(get dropped_replayed) + $(get dropped_out_of_order) + $(get dropped_stale) ))
read_t=$(get teleop_read); dm=$(get deadman_samples); tasks=$(get tasks_read)

# 1 s at 50 Hz plus 3 stop samples: about 53 teleop messages per run.
[ "$ak" -eq 1 ] || fail "accepted_task $ak, expected 1 (op1's enable; op2's refused)"
[ "$tasks" -eq 1 ] || fail "tasks_read $tasks, expected 1"
[ "$at" -ge 45 ] && [ "$at" -le 60 ] || fail "accepted_teleop $at, expected about 53"
[ "$read_t" -ge 40 ] || fail "the loop side read only $read_t teleop samples"
[ "$dm" -ge 30 ] || fail "only $dm samples with the deadman held"
[ "$bad" -ge 45 ] || fail "dropped_bad_mac $bad: the wrong-key client was not dropped"
[ "$nc" -ge 1 ] || fail "op2's enable was not refused"
# Replay: every logged authentic command comes back too old (stale by its echoed daemon time) or
# with a seq already seen (replayed / out_of_order).
[ "$rep" -ge $((at + ak)) ] || fail "stale + replayed + out_of_order $rep < $((at + ak)) replayed authentic commands"
get2() { awk -v k="$1" '$1 == k { print $2 }' "$TMP/probe2.out"; }
cat "$TMP/probe2.out"
[ "$(get2 accepted_teleop)" -eq 0 ] && [ "$(get2 accepted_task)" -eq 0 ] \
  || fail "the restarted probe accepted replayed commands"
[ "$(get2 dropped_wrong_session)" -ge $((at + ak)) ] \
  || fail "dropped_wrong_session $(get2 dropped_wrong_session) < $((at + ak)) replayed authentic commands"
grep -q "received [1-9][0-9]* EXC_STATE" "$TMP/teleop.err" || fail "exc-teleop did not receive EXC_STATE"
# The kernel's drop counter of the receiving socket is found and read (0 here, not -1 = unknown).
[ "$(get receive_buffer_drops)" -ge 0 ] || fail "receive_buffer_drops unknown: the LCM socket was not found in /proc"
echo "PASS"
