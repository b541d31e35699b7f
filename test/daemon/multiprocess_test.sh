#!/usr/bin/env bash
# excavatord and exc-sim as separate processes, as on the machine: the plant behind a cannelloni
# UDP bus on 127.0.0.1, the daemon on the other end, and an operator's exc-teleop publishing
# signed commands over LCM udpm, all inside a private network namespace (nothing leaves it).
# Checks: control is taken by a signed enable, the arm moves under joint teleop (the plant's own
# truth log says so), an unsigned client is dropped, and the daemon ends neutral and fault-free.
# Then a replay attack: the session recorded by lcm-logger is played back with
# lcm-logplayer to a restarted daemon: every command is of another session, nothing moves.
# usage: multiprocess_test.sh BUILD_DIR SOURCE_DIR      (exit 77 = skipped: no namespaces)
set -euo pipefail
build=$1
src=$2
. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter bash "$@"
url=$EXC_UDPM_URL
tmp=$(mktemp -d -t exc_multiprocess.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  echo "--- excavatord"; cat "$tmp/daemon.log" || true
  echo "--- exc-sim"; cat "$tmp/sim.log" || true
  echo "--- exc-teleop"; cat "$tmp/teleop.log" || true
  exit 1
}
teleop=$build/src/teleop/exc-teleop
# The machine file with its staleness rules widened: two real-time processes on a shared CI VM can be
# stalled for ~100 ms (measured here: a bare SCHED_FIFO sleeper saw 93 ms), and this test is about
# the processes, the bus and the commands, not the timing rules (those are tested deterministically
# in lock-step, closed_loop_test.cpp). Each rule stays active, just with room for the host. The
# loop's own rule is the shipped one: a late cycle is counted, not a fault; what faults is a
# command gap beyond the PLC's watchdog, which stops the machine anyway.
sed -e 's/^\(  sensor_stale_periods:\) 2.5/\1 15/' -e 's/^\(  teleop_timeout_s:\) 0.2/\1 0.5/' \
    -e 's/^\(  status_timeout_s:\) 0.1/\1 0.3/' \
    "$src/config/machines/ze205e.yaml" > "$tmp/machine.yaml"
for rule in "sensor_stale_periods: 15" "teleop_timeout_s: 0.5" "status_timeout_s: 0.3"; do
  grep -q "$rule" "$tmp/machine.yaml" || fail "could not widen $rule in the machine file"
done
"$teleop" keygen "$tmp/key" >/dev/null
"$teleop" keygen "$tmp/wrong.key" >/dev/null
cat > "$tmp/script" <<'SCRIPT'
0.0 joint 0.0 0.0 0.0 0 1
1.5 joint 0.5 0.0 0.0 0 1
3.5 joint 0.0 0.0 0.0 0 1
4.0 joint 0.0 0.0 0.0 0 0
SCRIPT

# One run of the session. Returns 0 on success, 3 when a check failed in a run where the host
# stalled one of the real-time processes (this kernel and VM can miss whole cycles under load, and
# the daemon is right to stop the arm then), after which the session is retried; any other
# failure fails the test at once.
check() {  # check STATUS MESSAGE: a failure counts as timing-induced when either process
  [ "$1" -eq 0 ] && return 0  # reported missed cycles (the host stalled it), and is retried
  local d s
  d=$(sed -n 's/.*, late cycles \([0-9]*\),.*/\1/p' "$tmp/daemon.log" 2>/dev/null)
  s=$(sed -n 's/.*, \([0-9]*\) overruns$/\1/p' "$tmp/sim.log" 2>/dev/null)
  if [ "${d:-0}" -gt 0 ] || [ "${s:-0}" -gt 0 ]; then
    echo "retry: $2, in a run with late cycles (daemon ${d:-0}, plant overruns ${s:-0}):" \
      "$(sed -n 's/.*faults latched [0-9]*, last: //p' "$tmp/daemon.log")"
    return 3
  fi
  fail "$2"
}
run_once() {
  rm -f "$tmp"/*.log "$tmp/truth.csv" "$tmp/session.lcmlog"
  # lcm-logger records every channel, as a user debugging the machine would.
  lcm-logger --lcm-url="$url" -f "$tmp/session.lcmlog" > /dev/null 2>&1 &
  local logger=$!
  # Both ends run in real time; SCHED_FIFO where permitted (root, as in CI), as on a cab PC.
  local rt=""
  chrt -f 70 true 2>/dev/null && rt="chrt -f 70"
  $rt "$build/sim/exc-sim" --bus cannelloni:127.0.0.1:21000:21001 --duration 8 --truth-csv "$tmp/truth.csv" \
    --lcm "$url" > "$tmp/sim.log" 2>&1 &
  "$build/src/daemon/excavatord" --bus cannelloni:127.0.0.1:21001:21000 --lcm "$url" --key "$tmp/key" \
    --machine "$tmp/machine.yaml" --realtime=try --duration 6 --status-interval 1 \
    > "$tmp/daemon.log" 2>&1 &
  local daemon=$!
  sleep 0.5
  "$teleop" --lcm "$url" --key "$tmp/key" --client-id op --quiet --script "$tmp/script" > "$tmp/teleop.log" 2>&1 &
  # An intruder without the key streams the same commands: every one must be dropped.
  "$teleop" --lcm "$url" --key "$tmp/wrong.key" --client-id op --quiet --script "$tmp/script" \
    >> "$tmp/teleop.log" 2>&1 &
  sleep 0.7
  "$teleop" --lcm "$url" --key "$tmp/key" --client-id op task enable >> "$tmp/teleop.log" 2>&1
  local rc=0
  wait "$daemon" || rc=$?
  sleep 0.3
  kill "$logger" 2>/dev/null || true
  wait || true
  [ "$rc" -eq 0 ] || fail "excavatord exited with $rc"
  grep -q "summary:" "$tmp/daemon.log" || fail "no summary from excavatord"

  local moving dropped faults rise
  moving=$(sed -n 's/.*moving in \([0-9]*\),.*/\1/p' "$tmp/daemon.log")
  dropped=$(sed -n 's/.*commands dropped \([0-9]*\),.*/\1/p' "$tmp/daemon.log")
  faults=$(sed -n 's/.*faults latched \([0-9]*\),.*/\1/p' "$tmp/daemon.log")
  [ "${dropped:-0}" -gt 100 ] || fail "the unsigned client's commands were not dropped (${dropped:-0})"
  for ch in EXC_STATE EXC_TELEOP EXC_TASK EXC_TASK_STATUS EXC_SIM_TRUTH; do
    grep -qa "$ch" "$tmp/session.lcmlog" || fail "lcm-logger recorded nothing on $ch"
  done
  check "$([ "${faults:-1}" -eq 0 ]; echo $?)" "faults were latched" || return 3
  check "$([ "${moving:-0}" -gt 100 ]; echo $?)" "the daemon drove the valves in only ${moving:-0} cycles" || return 3
  # The plant's truth log: the boom (theta1 [rad]) rose by more than 0.15 rad.
  rise=$(/usr/bin/python3 -c '
import csv, sys
vals = [float(r["theta1"]) for r in csv.DictReader(open(sys.argv[1]))]
print(f"{max(vals) - vals[0]:.3f}")' "$tmp/truth.csv")
  /usr/bin/python3 -c "import sys; sys.exit(0 if float('$rise') > 0.15 else 1)" || fail "the boom rose only $rise rad"
  echo "ok: moving cycles $moving, commands dropped $dropped, boom rose $rise rad (truth)"
}
replay_after_restart() {
  rm -f "$tmp/daemon.log" "$tmp/sim.log" "$tmp/truth.csv"
  "$build/sim/exc-sim" --bus cannelloni:127.0.0.1:21000:21001 --duration 7 --truth-csv "$tmp/truth.csv" \
    --lcm "$url" > "$tmp/sim.log" 2>&1 &
  "$build/src/daemon/excavatord" --bus cannelloni:127.0.0.1:21001:21000 --lcm "$url" --key "$tmp/key" \
    --machine "$tmp/machine.yaml" --realtime=try --duration 5 --status-interval 1 \
    > "$tmp/daemon.log" 2>&1 &
  local daemon=$!
  sleep 0.3
  lcm-logplayer --regexp='EXC_TELEOP|EXC_TASK' --lcm-url="$url" "$tmp/session.lcmlog" \
    || fail "lcm-logplayer could not play the recorded session"
  local rc=0
  wait "$daemon" || rc=$?
  wait || true
  [ "$rc" -eq 0 ] || fail "excavatord (restarted) exited with $rc"
  local moving dropped rise
  moving=$(sed -n 's/.*moving in \([0-9]*\),.*/\1/p' "$tmp/daemon.log")
  dropped=$(sed -n 's/.*commands dropped \([0-9]*\),.*/\1/p' "$tmp/daemon.log")
  [ "${moving:-1}" -eq 0 ] || fail "the replayed session drove the valves in ${moving:-?} cycles"
  [ "${dropped:-0}" -gt 100 ] || fail "the replayed commands were not dropped (${dropped:-0})"
  rise=$(/usr/bin/python3 -c '
import csv, sys
vals = [float(r["theta1"]) for r in csv.DictReader(open(sys.argv[1]))]
print(f"{max(abs(v - vals[0]) for v in vals):.4f}")' "$tmp/truth.csv")
  /usr/bin/python3 -c "import sys; sys.exit(0 if float('$rise') < 0.01 else 1)" \
    || fail "the replay after a restart moved the boom by $rise rad"
  echo "ok: replay after restart: moving cycles $moving, commands dropped $dropped, boom moved $rise rad (truth)"
}
for attempt in 1 2 3; do
  if run_once; then
    replay_after_restart
    exit 0
  fi
  echo "attempt $attempt stopped by a timing fault"
done
fail "three runs in a row were stopped by timing faults"
