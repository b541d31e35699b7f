#!/usr/bin/env bash
# The references gate must be able to fail: a scratch tree with one file per rule (and one clean
# file) must be refused, every planted line named as FILE:LINE, the clean file not named.
# Usage: check_references_selftest.sh CHECK_REFERENCES_SH
set -euo pipefail
check=$1
tmp=$(mktemp -d -t exc_refs_selftest.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
# The planted words are assembled at run time so that this file passes the gate itself.
w_issue="iss""ue"; w_session="sess""ion"; design="DES""IGN.md"; slash="/"
mkdir -p "$tmp/src"
printf '// ok\n// see %s 12 for why\n' "$w_issue" > "$tmp/src/a.cpp"
printf '# line one\n# %s 3 tuned this\nadd_test(NAME bench_%s11_names)\n' "$w_session" "$w_issue" > "$tmp/src/b.sh"
printf 'The layout is in %s "Wire", as %s says.\n' "$design" "DES""IGN" > "$tmp/c.md"
printf 'see ..%sshared%sreference\n' "$slash" "$slash" > "$tmp/d.md"
printf 'cache: %stmp%sh-x%sm.yaml\n' "$slash" "$slash" "$slash" > "$tmp/e.md"
printf 'built in %swork%smain\n' "$slash" "$slash" > "$tmp/f.md"
printf 'the pre-%s-9 model\nmeets %s%s goal\n' "$w_issue" "the $w_issue" "'s" > "$tmp/h.md"
printf 'clean: docs/OVERVIEW.md, $TMPDIR/x, %s 044e8be1, sessions are MACed, tissue 3\n' "$w_session" > "$tmp/g.md"
set +e
out=$(bash "$check" "$tmp" 2>&1)
rc=$?
set -e
echo "$out"
fail() { echo "check_references_selftest: $*" >&2; exit 1; }
[ "$rc" -eq 1 ] || fail "expected exit 1 on the planted tree, got $rc"
for want in src/a.cpp:2: src/b.sh:2: src/b.sh:3: c.md:1: d.md:1: e.md:1: f.md:1: h.md:1: h.md:2:; do
  grep -q "^\./$want\|^$want" <<<"$out" || fail "the planted line $want was not named"
done
if grep -q 'g.md' <<<"$out"; then fail "the clean file g.md was refused"; fi
echo "check_references_selftest: every planted reference named, the clean file passed"
