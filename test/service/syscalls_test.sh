#!/bin/sh
# The unit's SystemCallFilter against the system calls the daemon really makes: strace -f -c of
# `excavatord --bus sim` for a few seconds, paced (clock_nanosleep), real-time asked for
# (sched_setscheduler, mlockall), a key file loaded, LCM over udpm inside a private network
# namespace when one can be made (memq:// otherwise). Every call it made must be allowed by the
# filter as systemd composes it (first line an allow list, "~" lines remove, later lines add back;
# groups expanded with `systemd-analyze syscall-filter`). Prints the calls made and their counts.
# usage: syscalls_test.sh UNIT EXCAVATORD SECONDS
# Exit 77 (CTest SKIP_RETURN_CODE) if strace or systemd-analyze is absent or ptrace is refused.
set -eu
unit=$1
daemon=$2
secs=${3:-3}
command -v systemd-analyze >/dev/null 2>&1 || { echo "SKIP: no systemd-analyze"; exit 77; }
command -v strace >/dev/null 2>&1 || { echo "SKIP: no strace (apt-get install strace)"; exit 77; }
strace -f -qq -o /dev/null true 2>/dev/null || { echo "SKIP: ptrace is not permitted here"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }

. "$(dirname "$0")/../support/netns.sh"
exc_netns_try sh "$@"
lcm="memq://"
if [ "${EXC_IN_NETNS:-}" = 1 ]; then lcm=$EXC_UDPM_URL; fi

tmp=$(mktemp -d -t exc_syscalls_test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
(umask 077 && printf '%064d\n' 0 | tr 0 a >"$tmp/command.key")

strace -f -qq -c -o "$tmp/strace.txt" "$daemon" --bus sim --lcm "$lcm" --key "$tmp/command.key" \
  --duration "$secs" --realtime try --status-interval 1 >"$tmp/daemon.out" 2>&1 ||
  { cat "$tmp/daemon.out" >&2; fail "excavatord under strace failed"; }
# strace -c table: "% time seconds usecs/call calls [errors] syscall"; the name is the last field.
awk '$NF ~ /^[a-z_0-9]+$/ && $NF != "total" && $1 ~ /^[0-9.]+$/ { print $NF, $4 }' "$tmp/strace.txt" |
  sort >"$tmp/used"
[ -s "$tmp/used" ] || { cat "$tmp/strace.txt" >&2; fail "strace reported no system calls"; }

# The unit's filter, composed as systemd does.
expand() {  # names or @groups -> one syscall name per line (no local variables in sh: the
  # for list is fixed when the loop starts, and members is used before the recursion changes it)
  for item in "$@"; do
    case $item in
      @*)
        members=$(systemd-analyze syscall-filter "$item" </dev/null 2>/dev/null |
          sed -n 's/^ *\([-@a-z_0-9]*\)$/\1/p' | grep -v -x -e "$item")
        [ -n "$members" ] || fail "systemd-analyze does not know the group $item"
        # shellcheck disable=SC2086 # one name per word
        expand $members ;;
      *) echo "$item" ;;
    esac
  done
}
: >"$tmp/allowed"
first=1
sed -n 's/^SystemCallFilter=//p' "$unit" >"$tmp/filter_lines"
[ -s "$tmp/filter_lines" ] || fail "$unit has no SystemCallFilter="
while read -r line; do
  case $line in
    "~"*)
      # shellcheck disable=SC2086 # word splitting of the group list is wanted
      expand ${line#\~} | sort -u >"$tmp/deny"
      sort -u "$tmp/allowed" | comm -23 - "$tmp/deny" >"$tmp/allowed.new"
      mv "$tmp/allowed.new" "$tmp/allowed"
      [ "$first" = 0 ] || fail "a deny list first is not what this test composes" ;;
    *)
      # shellcheck disable=SC2086
      expand $line >>"$tmp/allowed" ;;
  esac
  first=0
done <"$tmp/filter_lines"
sort -u "$tmp/allowed" -o "$tmp/allowed"

echo "system calls made by excavatord (--bus sim --lcm $lcm, ${secs} s; name(calls)):"
awk '{ printf "%s(%s) ", $1, $2 }' "$tmp/used" | fold -s -w 100
echo
cut -d' ' -f1 "$tmp/used" | sort -u | comm -23 - "$tmp/allowed" >"$tmp/refused"
if [ -s "$tmp/refused" ]; then
  fail "the unit's SystemCallFilter refuses calls the daemon makes: $(tr '\n' ' ' <"$tmp/refused")"
fi
for need in sched_setscheduler mlockall clock_nanosleep; do
  grep -qx "$need" "$tmp/allowed" || fail "the filter refuses $need"
done
echo "PASS: all $(wc -l <"$tmp/used") calls allowed by the unit's SystemCallFilter"
