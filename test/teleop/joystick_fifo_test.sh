#!/usr/bin/env bash
# exc-teleop's gamepad input, fed through a FIFO in the kernel's own formats: struct js_event
# (u32 time_ms, s16 value, u8 type, u8 number; /dev/input/js*) and struct input_event (struct
# timeval, u16 type, u16 code, s32 value; /dev/input/event*). A recording stand-in for the daemon
# (teleop_recorder) gets the commands over LCM udpm inside a private network namespace.
# Checks, for each format: the driver's initial-state report fires no button action; without the
# deadman button the sticks send nothing; with it, a stick at full / half travel sends the
# pattern's axis (ISO for js, SAE for evdev) shaped by dead band and expo and the speed scale;
# the mode button switches to Cartesian only after the sticks were centred; releasing the
# deadman stops; the pause and resume buttons send KIND_PAUSE / KIND_RESUME; closing the FIFO
# (the device lost) sends deadman-off samples then DISABLE and
# exits 1. And: /dev/null and a FIFO without --joystick-format are refused (exit 1).
# usage: joystick_fifo_test.sh EXC_TELEOP TELEOP_RECORDER            (exit 77: no namespaces)
set -euo pipefail
teleop=$1
recorder=$2
. "$(dirname "$0")/../support/netns.sh"
exc_netns_enter bash "$@"
url=$EXC_UDPM_URL
tmp=$(mktemp -d -t exc_teleop_js.XXXXXX)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
fail() {
  echo "FAIL: $*"
  echo "--- exc-teleop stderr"; cat "$tmp/teleop.err" 2>/dev/null || true
  echo "--- commands (last 20)"; tail -20 "$tmp/cmd.csv" 2>/dev/null || true
  exit 1
}
"$teleop" keygen "$tmp/key" > /dev/null

# Not a device: refused, naming it, exit 1 (it used to run and exit 0).
rc=0; "$teleop" --key "$tmp/key" --lcm "$url" --joystick /dev/null 2> "$tmp/null.err" || rc=$?
[ "$rc" -eq 1 ] && grep -q "'/dev/null': not a joystick" "$tmp/null.err" || fail "/dev/null: exit $rc, $(cat "$tmp/null.err")"
mkfifo "$tmp/pad"
rc=0; "$teleop" --key "$tmp/key" --lcm "$url" --joystick "$tmp/pad" 2> "$tmp/fifo.err" < /dev/null || rc=$?
[ "$rc" -eq 1 ] && grep -q "joystick-format js|evdev" "$tmp/fifo.err" || fail "FIFO without a format: exit $rc"

"$recorder" --lcm "$url" --key "$tmp/key" --out "$tmp/cmd.csv" --duration 100 > "$tmp/rec.out" 2>&1 &
for _ in $(seq 100); do grep -q ready "$tmp/rec.out" 2>/dev/null && break; sleep 0.05; done
grep -q ready "$tmp/rec.out" || fail "recorder did not start"

# run_pad FORMAT PATTERN: feeds the event sequence, prints the phase times (CLOCK_REALTIME).
run_pad() {
  local format=$1 pattern=$2
  rm -f "$tmp/pad"; mkfifo "$tmp/pad"
  exec 3<> "$tmp/pad"  # the writer end exists before exc-teleop opens the FIFO (no early EOF)
  local rc=0
  "$teleop" --key "$tmp/key" --lcm "$url" --client-id pad --joystick "$tmp/pad" --joystick-format "$format" \
    --pattern "$pattern" --quiet < /dev/null 2> "$tmp/teleop.err" 3>&- &  # not a writer itself
  local pid=$!
  python3 - "$format" 3 > "$tmp/phases.txt" <<'PY'
import os, struct, sys, time
fmt, fd = sys.argv[1], int(sys.argv[2])
def js(typ, number, value):
    return struct.pack("<IhBB", int(time.monotonic() * 1000) & 0xffffffff, value, typ, number)
def ev(typ, code, value):
    t = time.time()
    return struct.pack("<qqHHi", int(t), int((t % 1) * 1e6), typ, code, value)
SYN = lambda: ev(0, 0, 0)
# The map's defaults (config/teleop/gamepad.yaml): js axes 1 = left y, 4 = right y, 3 = right x;
# buttons 4 deadman, 3 mode. evdev: ABS_Y 1, ABS_RY 4, BTN_TL 310 deadman, BTN_WEST 308 mode.
def axis(n, v):
    return js(2, n, v) if fmt == "js" else ev(3, n, v) + SYN()
def button(n_js, n_ev, v):
    return js(1, n_js, v) if fmt == "js" else ev(1, n_ev, v) + SYN()
def send(b):
    os.write(fd, b)
def phase(name):
    print(name, f"{time.time():.6f}", flush=True)
time.sleep(0.8)  # exc-teleop hears the recorder's EXC_STATE
if fmt == "js":  # the driver's initial-state report: mode button down, sticks centred
    send(js(0x81, 3, 1) + js(0x82, 1, 0) + js(0x82, 4, 0) + js(0x82, 3, 0))
phase("nodeadman")
send(axis(4, -32767))          # right stick fully forward, no deadman
time.sleep(0.6)
phase("full")
send(button(4, 310, 1))        # deadman held
time.sleep(0.8)
phase("half")
send(axis(4, 0) + axis(1, -16384))  # right centred, left stick half forward
time.sleep(0.8)
phase("mode")
send(button(3, 308, 0) + button(3, 308, 1))  # mode pressed while the left stick is deflected
time.sleep(0.6)
phase("centred")
send(axis(1, 0))
time.sleep(0.3)
phase("cart")
send(axis(1, -32767))          # left stick forward again: now Cartesian
time.sleep(0.8)
phase("release")
send(button(4, 310, 0))        # deadman released, stick still forward
time.sleep(0.8)
send(button(0, 304, 1) + button(0, 304, 0))    # pause: A (js 0, BTN_SOUTH)
time.sleep(0.2)
send(button(10, 318, 1) + button(10, 318, 0))  # resume: the right stick pressed (js 10, BTN_THUMBR)
time.sleep(0.4)
phase("close")
PY
  exec 3>&-  # the last writer goes: exc-teleop reads end of file = the device is lost
  wait "$pid" || rc=$?
  [ "$rc" -eq 1 ] || fail "$format: exit $rc after the device was lost, expected 1"
  grep -q "joystick '.*': disconnected (end of file): stop sent" "$tmp/teleop.err" || fail "$format: no stop message"
  sleep 0.3
}
check() {  # check FORMAT FROM TO EXPR MESSAGE (phase names; 0.25 s settling after FROM but 'close')
  python3 - "$tmp/cmd.csv" "$tmp/phases.txt" "$2" "$3" "$4" <<'PY' || fail "$1: $5"
import csv, sys
ph = dict(l.split() for l in open(sys.argv[2]))
last = sys.argv[3] == "close"  # the stop follows at once: no settling, no minimum count
lo = float(ph[sys.argv[3]]) + (0 if last else 0.25)
hi = float(ph[sys.argv[4]]) if sys.argv[4] in ph else 1e18
rows = [r for r in csv.DictReader(open(sys.argv[1])) if lo <= float(r["t_s"]) <= hi and r["client"] == "pad"]
tel = [r for r in rows if r["channel"] == "EXC_TELEOP"]
a = lambda r: (r["deadman"], r["mode"], round(float(r["a1"]), 3), round(float(r["a2"]), 3), round(float(r["a3"]), 3))
ok = (last or len(tel) >= 5) and eval(sys.argv[5])
print(f"{len(tel):3d} samples {sys.argv[3]}..{sys.argv[4]}: {sorted(set(a(r) for r in tel))[:4]} -> {ok}")
sys.exit(0 if ok else 1)
PY
}
# Half travel: dead band 0.08, expo 0.3: u = (16384/32767 - 0.08) / 0.92, 0.7 u + 0.3 u^3, x 0.5.
half=$(python3 -c 'u = (16384 / 32767 - 0.08) / 0.92; print(round(0.5 * (0.7 * u + 0.3 * u ** 3), 3))')

run_pad js iso
check js nodeadman full 'all(a(r) == ("0", "1", 0, 0, 0) for r in tel)' "a stick without the deadman sent motion"
check js full half 'all(a(r) == ("1", "1", -0.5, 0, 0) for r in tel)' "ISO right stick forward is not boom down at 0.5"
check js half mode "all(a(r) == ('1', '1', 0, $half, 0) for r in tel)" "ISO left stick half forward is not stick out $half"
check js mode centred 'all(a(r) == ("1", "2", 0, 0, 0) for r in tel)' "after the mode button a deflected stick moved"
check js cart release 'all(a(r) == ("1", "2", 0.5, 0, 0) for r in tel)' "Cartesian left stick forward is not tip x out"
check js release close 'all(a(r)[0] == "0" and a(r)[2:] == (0, 0, 0) for r in tel)' "releasing the deadman did not stop"
check js release close '[(r["kind"], r["mac_ok"]) for r in rows if r["channel"] == "EXC_TASK"] == [("8", "1"), ("9", "1")]' \
  "the pause and resume buttons did not send signed KIND_PAUSE, KIND_RESUME"
check js close end 'any(r["channel"] == "EXC_TASK" and r["kind"] == "2" and r["mac_ok"] == "1" for r in rows) and all(r["deadman"] == "0" for r in tel)' \
  "losing the device did not send DISABLE"
run_pad evdev sae
check evdev nodeadman full 'all(a(r) == ("0", "1", 0, 0, 0) for r in tel)' "a stick without the deadman sent motion"
check evdev full half 'all(a(r) == ("1", "1", 0, 0.5, 0) for r in tel)' "SAE right stick forward is not stick out at 0.5"
check evdev half mode "all(a(r) == ('1', '1', -$half, 0, 0) for r in tel)" "SAE left stick half forward is not boom down $half"
check evdev mode centred 'all(a(r) == ("1", "2", 0, 0, 0) for r in tel)' "after the mode button a deflected stick moved"
check evdev cart release 'all(a(r) == ("1", "2", 0, -0.5, 0) for r in tel)' "SAE Cartesian left stick forward is not tip down"
check evdev release close 'all(a(r)[0] == "0" and a(r)[2:] == (0, 0, 0) for r in tel)' "releasing the deadman did not stop"
check evdev release close '[(r["kind"], r["mac_ok"]) for r in rows if r["channel"] == "EXC_TASK"] == [("8", "1"), ("9", "1")]' \
  "the pause and resume buttons did not send signed KIND_PAUSE, KIND_RESUME"
check evdev close end 'any(r["channel"] == "EXC_TASK" and r["kind"] == "2" and r["mac_ok"] == "1" for r in rows)' \
  "losing the device did not send DISABLE"
echo "PASS"
