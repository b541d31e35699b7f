#!/usr/bin/env bash
# Every command gets an answer, and a station believes only what it can verify, end to end:
# excavatord on its embedded simulated excavator with per-station keys (a key directory),
# exc-teleop stations and an attacker publishing forged EXC_STATE, LCM udpm in a private network
# namespace.
#  1. a one-shot signed with a key the daemon does not have: no answer, exit 3, "no answer: wrong
#     key or no daemon?" (it said "sent" and exited 0);
#  2. a dig before any enable: exit 1 with the daemon's reason (nobody holds control);
#  3. op streams the deadman with centred sticks, `task enable` as op: exit 0, "accepted"; a dig
#     out of reach: exit 1, REJECTED with the task layer's reason;
#  4. op2's enable while op holds control: exit 1, "refused (not the controller)" naming op;
#  5. the attacker floods forged EXC_STATE (another session id, a daemon time a day ahead): op's
#     running stream is not locked out (the daemon keeps using its samples), and op2's
#     `task disable` (a stop, from a fresh station that hears the forgeries) is answered and
#     carried out: exit 0, and a following dig by op is refused because nothing is enabled;
#  6. the same with the real session id and the far-ahead time.
# usage: answers_netns_test.sh BUILD_DIR SOURCE_DIR STATE_FORGER       (77 = skipped)
set -euo pipefail
build=$1
src=$2
forger=$3
# A private network namespace: nothing of this test leaves it (test/support/netns.sh).
. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter bash "$@"
url=$EXC_UDPM_URL
tmp=$(mktemp -d -t exc_answers.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  for f in daemon stream one forger; do echo "--- $f"; tail -20 "$tmp/$f.log" 2>/dev/null || true; done
  exit 1
}
teleop=$build/src/teleop/exc-teleop
mkdir -m 700 "$tmp/keys"
"$teleop" keygen "$tmp/keys/op.key" > /dev/null
"$teleop" keygen "$tmp/keys/op2.key" > /dev/null
"$teleop" keygen "$tmp/wrong.key" > /dev/null
# As the rectangle test: sensor and PLC-status timing rules widened for a shared CI host.
sed -e 's/^\(  sensor_stale_periods:\) 2.5/\1 15/' \
    -e 's/^\(  status_timeout_s:\) 0.1/\1 0.3/' \
    "$src/config/machines/ze205e.yaml" > "$tmp/machine.yaml"
"$build/src/daemon/excavatord" --bus sim --lcm "$url" --key "$tmp/keys" --machine "$tmp/machine.yaml" \
  --realtime=ignore --duration 30 --status-interval 1 > "$tmp/daemon.log" 2>&1 &
daemon=$!
sleep 1.0
one() {  # one KEY CLIENT ARGS...: a one-shot; its output in one.log, its exit code echoed
  local key=$1 client=$2
  shift 2
  local rc=0
  "$teleop" --lcm "$url" --key "$key" --client-id "$client" task "$@" > "$tmp/one.log" 2>&1 || rc=$?
  cat "$tmp/one.log" >> "$tmp/all.log"
  echo "$rc"
}

# 1.
rc=$(one "$tmp/wrong.key" op enable)
[ "$rc" -eq 3 ] || fail "1: a wrong key exited $rc, expected 3"
grep -q "no answer: wrong key or no daemon?" "$tmp/one.log" || fail "1: no 'no answer' message"
# 2.
rc=$(one "$tmp/keys/op.key" op dig 6.5 -2.0 0.4)
[ "$rc" -eq 1 ] || fail "2: a dig before any enable exited $rc, expected 1"
grep -q "exc-teleop: dig refused (not the controller): refused: nobody holds control" "$tmp/one.log" \
  || fail "2: the refusal does not give the gate's reason"
# 3.
printf '0 j 0 0 0 0 1\n40 j 0 0 0 0 1\n' > "$tmp/hold.txt"
"$teleop" --lcm "$url" --key "$tmp/keys/op.key" --client-id op --script "$tmp/hold.txt" > "$tmp/stream.log" 2>&1 &
sleep 0.5
rc=$(one "$tmp/keys/op.key" op enable)
[ "$rc" -eq 0 ] || fail "3: op's enable exited $rc"
grep -q "task enable accepted as op: enabled" "$tmp/one.log" || fail "3: no 'accepted'"
# 3b. the task layer refuses a dig out of reach: exit 1, REJECTED with its reason.
rc=$(one "$tmp/keys/op.key" op dig 1000 0 0.4)
[ "$rc" -eq 1 ] || fail "3b: a dig out of reach exited $rc, expected 1"
grep -q "exc-teleop: dig REJECTED: ." "$tmp/one.log" || fail "3b: no REJECTED with a reason"
# 4.
rc=$(one "$tmp/keys/op2.key" op2 enable)
[ "$rc" -eq 1 ] || fail "4: op2's enable while op holds control exited $rc, expected 1"
grep -q "enable refused (not the controller): refused: client 'op' holds control" "$tmp/one.log" \
  || fail "4: the refusal does not say who holds control"
# 5. and 6.
for session in 4242 0; do
  rc=$(one "$tmp/keys/op.key" op enable)  # again enabled for this round
  [ "$rc" -eq 0 ] || fail "session $session: op's enable exited $rc"
  used_before=$(grep -c "" "$tmp/daemon.log")
  "$forger" --lcm "$url" --session "$session" --ahead-s 86400 --duration 4 > "$tmp/forger.log" 2>&1 &
  forger_pid=$!
  i=0
  until grep -q ready "$tmp/forger.log" 2>/dev/null; do
    i=$((i + 1)); [ $i -gt 100 ] && fail "the forger did not start"; sleep 0.05
  done
  sleep 1.0  # a second of forgeries: op's stream goes on
  rc=$(one "$tmp/keys/op2.key" op2 disable)
  [ "$rc" -eq 0 ] || fail "session $session: op2's disable among forged EXC_STATE exited $rc"
  grep -q "task disable accepted as op2" "$tmp/one.log" || fail "session $session: the disable was not accepted"
  rc=$(one "$tmp/keys/op.key" op dig 6.5 -2.0 0.4)
  [ "$rc" -eq 1 ] || fail "session $session: a dig after the disable exited $rc: the stop vanished"
  grep -q "exc-teleop: dig REJECTED: " "$tmp/one.log" || fail "session $session: the dig's refusal has no reason"
  wait "$forger_pid" || fail "the forger failed"
done
wait "$daemon" || fail "excavatord exited with an error"
grep summary "$tmp/daemon.log"
# The stream was never locked out: none of its samples dropped or lost. The daemon's "commands
# dropped" (every reason but not-in-control) is the wrong-key command, and at most one first
# attempt of each one-shot run among the forgeries (op2's disable and op's dig, two rounds: sent
# with the forged session or time, answered, corrected and sent again); a stream taken in by the
# forgeries would add hundreds.
dropped=$(sed -n 's/.*commands dropped \([0-9]*\),.*/\1/p' "$tmp/daemon.log")
lost=$(sed -n 's/.*, lost \([0-9]*\),.*/\1/p' "$tmp/daemon.log")
used=$(sed -n 's/.*teleop samples used \([0-9]*\),.*/\1/p' "$tmp/daemon.log")
echo "commands dropped $dropped, lost $lost, teleop samples used $used"
[ "${dropped:-99}" -le 5 ] || fail "$dropped commands dropped: the forged EXC_STATE cost the stations commands"
[ "${lost:-99}" -eq 0 ] || fail "$lost teleop samples counted lost on loopback"
[ "${used:-0}" -ge 500 ] || fail "only ${used:-0} teleop samples used"
# op2's refused enable and op's samples before its first enable are "not in control", apart from
# the drops that tell of trouble.
nic=$(sed -n 's/.*not in control \([0-9]*\),.*/\1/p' "$tmp/daemon.log")
[ "${nic:-0}" -ge 2 ] || fail "not in control ${nic:-0}: the refusals were not counted apart"
echo "ok: wrong key unanswered, refusals with reasons, forged EXC_STATE neither locked out nor swallowed a stop"
