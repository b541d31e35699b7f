#!/bin/sh
# The service unit's sandbox: `systemd-analyze security --offline=true` must rate
# config/systemd/excavatord.service at most MAX (2.0), and `systemd-analyze verify` must accept it
# without a single warning (an unknown key or syscall group is only a warning there, and a
# silently ignored hardening line is exactly what this test is for). The loop's real-time needs
# must survive the lock-down: CPUSchedulingPolicy=fifo, LimitRTPRIO >= CPUSchedulingPriority,
# LimitMEMLOCK=infinity, and no RestrictRealtime=yes.
# usage: unit_security.sh UNIT EXCAVATORD [MAX=2.0]
# Exit 77 (CTest SKIP_RETURN_CODE) only if systemd-analyze is absent (Debian package: systemd).
set -eu
unit=$1
daemon=$2
max=${3:-2.0}
command -v systemd-analyze >/dev/null 2>&1 || { echo "SKIP: no systemd-analyze (apt-get install systemd)"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }
[ -f "$unit" ] || fail "no unit file $unit"

tmp=$(mktemp -d -t exc_unit_test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

# verify: the unit as installed, with ExecStart pointing at this build's daemon (verify checks
# that the program exists and is executable).
sed "s#^ExecStart=/usr/bin/excavatord#ExecStart=$daemon#" "$unit" >"$tmp/excavatord.service"
grep -q "^ExecStart=$daemon " "$tmp/excavatord.service" || fail "$unit: no ExecStart=/usr/bin/excavatord line"
if ! systemd-analyze verify "$tmp/excavatord.service" >"$tmp/verify.out" 2>&1; then
  cat "$tmp/verify.out" >&2
  fail "systemd-analyze verify refused $unit"
fi
if [ -s "$tmp/verify.out" ]; then
  sed "s#$tmp/#$(dirname "$unit")/#" "$tmp/verify.out" >&2
  fail "systemd-analyze verify warned about $unit (each warning is a setting systemd ignores)"
fi
echo "systemd-analyze verify: no warnings"

systemd-analyze security --offline=true "$unit" >"$tmp/security.out" 2>&1 || true
score=$(sed -n 's/.*Overall exposure level for .*: \([0-9.]*\) .*/\1/p' "$tmp/security.out" | tail -1)
[ -n "$score" ] || { cat "$tmp/security.out" >&2; fail "no exposure level in systemd-analyze security output"; }
grep '✗' "$tmp/security.out" || true
echo "systemd-analyze security --offline=true: $score (bound $max)"
awk -v s="$score" -v m="$max" 'BEGIN { exit !(s + 0 <= m + 0) }' || fail "exposure $score is above $max"

# Real time must still be possible under the sandbox.
value() { sed -n "s/^$1=//p" "$unit" | tail -1; }
[ "$(value CPUSchedulingPolicy)" = fifo ] || fail "CPUSchedulingPolicy is not fifo"
prio=$(value CPUSchedulingPriority)
rtprio=$(value LimitRTPRIO)
[ -n "$prio" ] && [ -n "$rtprio" ] && [ "$rtprio" -ge "$prio" ] ||
  fail "LimitRTPRIO ($rtprio) below CPUSchedulingPriority ($prio): the loop could not raise itself"
[ "$(value LimitMEMLOCK)" = infinity ] || fail "LimitMEMLOCK is not infinity: mlockall would fail"
case $(value RestrictRealtime) in yes | true | 1 | on) fail "RestrictRealtime would refuse SCHED_FIFO" ;; esac
[ "$(value LimitCORE)" = 0 ] || fail "LimitCORE is not 0: a core dump would hold the command keys"
echo "PASS"
