#!/usr/bin/env bash
# exc-teleop's keyboard under tmux: the program runs in an 80x24 tmux pane, keys arrive with
# `tmux send-keys` (a held key = the key sent again every 40 ms, as a terminal's auto-repeat), and
# a recording stand-in for the daemon (teleop_recorder) gets the commands over LCM udpm inside a
# private network namespace. Checks: sticks alone send no motion (deadman off), space + a held key
# sends the ISO lever's axis at the speed scale with the deadman, release stops (deadman off, axes
# zero) within the repeat gap, Cartesian mode, E / D / P / R send signed task commands (enable,
# dig, pause, resume), the view shows the link, the deadman, the recorder's REJECTED answer, a
# PAUSED task and its fault, and closing the terminal
# (SIGHUP) sends the stop: deadman released, then DISABLE.
# usage: keyboard_tmux_test.sh EXC_TELEOP TELEOP_RECORDER TMUX        (exit 77: no namespaces)
set -euo pipefail
teleop=$1
recorder=$2
tmux_exe=$3
. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter bash "$@"
url=$EXC_UDPM_URL
tmp=$(mktemp -d -t exc_teleop_tmux.XXXXXX)
tm() { "$tmux_exe" -S "$tmp/tmux.sock" "$@"; }
trap 'tm kill-server 2>/dev/null || true; kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  echo "--- screen"; cat "$tmp/screen.txt" 2>/dev/null || tm capture-pane -p -t op 2>/dev/null || true
  echo "--- exc-teleop stderr"; cat "$tmp/teleop.err" 2>/dev/null || true
  echo "--- commands (last 30)"; tail -30 "$tmp/cmd.csv" 2>/dev/null || true; cp "$tmp/cmd.csv" "${TMPDIR:-/tmp}/exc_teleop_tmux_last.csv" 2>/dev/null || true
  exit 1
}
"$teleop" keygen "$tmp/key" > /dev/null
# Key repeat widened for a loaded CI host, where one `tmux send-keys` can take 150 ms (measured
# at load 15 on 2 cores): the rule is the same, only its times are longer.
cat > "$tmp/map.yaml" <<'MAP'
keyboard:
  repeat_delay_ms: 900
  repeat_gap_ms: 600
MAP
"$recorder" --lcm "$url" --key "$tmp/key" --out "$tmp/cmd.csv" --duration 100 --fault "recorder fault text" \
  > "$tmp/rec.out" 2>&1 &
for _ in $(seq 100); do grep -q ready "$tmp/rec.out" 2>/dev/null && break; sleep 0.05; done
grep -q ready "$tmp/rec.out" || fail "recorder did not start"

tm new-session -d -s op -x 80 -y 24 \
  "exec '$teleop' --lcm '$url' --key '$tmp/key' --client-id kb --map '$tmp/map.yaml' --dig 5 -1 0.5 2> '$tmp/teleop.err'"
screen() { tm capture-pane -p -t op > "$tmp/screen.txt" 2>/dev/null || true; }
wait_screen() {  # wait_screen TEXT: up to 5 s for TEXT on the screen
  for _ in $(seq 100); do screen; grep -qF "$1" "$tmp/screen.txt" && return 0; sleep 0.05; done
  fail "'$1' never appeared on the screen"
}
wait_screen "link OK"
wait_screen "recorder fault text"
now() { echo "$EPOCHREALTIME"; }  # the recorder's clock (CLOCK_REALTIME), without a process
hold() {  # hold KEY SECONDS: the key sent again and again (a terminal's auto-repeat)
  local end=$(( ${EPOCHREALTIME/./} + ${2/./} * 100000 ))  # SECONDS as d.d
  while [ "${EPOCHREALTIME/./}" -lt "$end" ]; do tm send-keys -t op -l "$1"; sleep 0.03; done
}
# check FROM TO EXPR MESSAGE: EXPR over rows / tel (teleop rows) received in [FROM, TO]
# (CLOCK_REALTIME seconds); f(r, k) is a float field, t(r) the receive time.
check() {
  python3 - "$tmp/cmd.csv" "$1" "$2" "$3" <<'PY' || fail "$4"
import csv, sys
lo, hi = float(sys.argv[2]), float(sys.argv[3])
rows = [r for r in csv.DictReader(open(sys.argv[1])) if lo <= float(r["t_s"]) <= hi]
tel = [r for r in rows if r["channel"] == "EXC_TELEOP"]
f = lambda r, k: float(r[k])
t = lambda r: float(r["t_s"])
ok = eval(sys.argv[4])
print(f"{len(tel):4d} teleop samples in [{lo:.2f}, {hi:.2f}]: {sys.argv[4][:90]} -> {ok}")
sys.exit(0 if ok else 1)
PY
}
moving='r["deadman"] == "1" and (f(r,"a1"), f(r,"a2"), f(r,"a3"))'

# 1. A held stick key without the deadman moves nothing; every sample signed for the session.
a=$(now); hold w 1.0; b=$(now)
check "$a" "$b" 'len(tel) >= 10 and all(r["deadman"] == "0" and f(r,"a2") == 0 for r in tel) and all(r["mac_ok"] == "1" and r["session_ok"] == "1" for r in tel)' \
  "a stick key without the deadman sent motion (or a sample unsigned / of another session)"
sleep 1.2
# 2. space, then w held: ISO left stick forward = stick out, axis 2 at the speed scale 0.5.
a=$(now); tm send-keys -t op -l ' '; hold w 2.0
screen; cp "$tmp/screen.txt" "$tmp/screen_held.txt"
b=$(now)
grep -q "DEADMAN on" "$tmp/screen_held.txt" || fail "the view did not show the deadman held"
check "$a" "$b" "sum(1 for r in tel if $moving == (0, 0.5, 0) and r['mode'] == '1') >= 20" \
  "space + w did not stream stick-out 0.5 with the deadman"
# 3. Release: deadman off and axes zero within the repeat gap (0.6 s) + 0.3 s, and it stays so.
sleep 2.0; c=$(now)
check "$b" "$c" "len(tel) >= 20 and all(r['deadman'] == '0' and f(r,'a2') == 0 for r in tel if t(r) > $b + 0.9)" \
  "motion went on more than 0.9 s after the keys were released"
check "$b" "$c" "any(r['deadman'] == '0' for r in tel if t(r) <= $b + 0.9)" "no stop within 0.9 s of the release"
# 4. The right stick (i = forward = ISO boom down), and Cartesian mode (m): w = tip x out.
a=$(now); tm send-keys -t op -l ' '; hold i 1.2; b=$(now)
check "$a" "$b" "sum(1 for r in tel if $moving == (-0.5, 0, 0)) >= 10" "i did not send boom down"
sleep 1.2
tm send-keys -t op -l m
wait_screen "CARTESIAN"
a=$(now); tm send-keys -t op -l ' '; hold w 1.2; b=$(now)
check "$a" "$b" "sum(1 for r in tel if $moving == (0.5, 0, 0) and r['mode'] == '2') >= 10" \
  "cartesian w did not send tip x out"
sleep 1.2
# 5. Tasks: E (enable), D (the --dig preset), answered by the recorder; the view shows REJECTED.
a=$(now); tm send-keys -t op -l E; sleep 0.3; tm send-keys -t op -l D; sleep 0.5; b=$(now)
check "$a" "$b" '[(r["kind"], r["num_params"], r["mac_ok"], r["session_ok"]) for r in rows if r["channel"] == "EXC_TASK"] == [("1","0","1","1"), ("4","3","1","1")]' \
  "E, D did not send enable, dig (3 params) signed for the session"
wait_screen "DIG #"
wait_screen "REJECTED"
wait_screen "recorder: no controller"
# 5b. P (pause) and R (resume): signed KIND_PAUSE / KIND_RESUME; the view shows the task PAUSED.
a=$(now); tm send-keys -t op -l P; sleep 0.3
wait_screen "PAUSED"
screen; cp "$tmp/screen.txt" "$tmp/screen_paused.txt"
grep -q "task   PAUSE #[0-9]* PAUSED" "$tmp/screen_paused.txt" || fail "the task row does not read PAUSE ... PAUSED"
tm send-keys -t op -l R; sleep 0.5; b=$(now)
check "$a" "$b" '[(r["kind"], r["num_params"], r["mac_ok"], r["session_ok"]) for r in rows if r["channel"] == "EXC_TASK"] == [("8","0","1","1"), ("9","0","1","1")]' \
  "P, R did not send pause, resume signed for the session"
wait_screen "RESUME #"
screen; grep -q "PAUSED" "$tmp/screen.txt" && fail "still PAUSED after the resume"
# 6. The terminal goes away while the deadman is held: the stop, then DISABLE.
a=$(now); tm send-keys -t op -l ' '; hold w 0.6
tm kill-session -t op
sleep 1.0; b=$(now)
check "$a" "$b" 'rows[-1]["channel"] == "EXC_TASK" and rows[-1]["kind"] == "2" and rows[-1]["mac_ok"] == "1" and all(r["deadman"] == "0" for r in tel[-3:]) and any(r["deadman"] == "1" for r in tel)' \
  "closing the terminal did not send deadman-off samples and then DISABLE"
grep -q "hung up (SIGHUP): stop sent" "$tmp/teleop.err" || fail "no 'stop sent' on SIGHUP in stderr"
cat "$tmp/screen_held.txt"
echo "PASS"
