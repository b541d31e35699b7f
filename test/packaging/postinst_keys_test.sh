#!/usr/bin/env bash
# packaging.postinst_keys: the shipped install uses per-station keys. The installed daemon config
# names the key directory /etc/excavatord/keys (it named one command.key shared by every
# station: a client id was not bound to a key, so any holder could sign as any station); the
# package's postinst, run in a scratch root, creates that directory (0700) with a first station's
# key (cab.key, 0400, 64 hex digits), keeps it on a second run, and excavatord starts on the
# directory it made.
# usage: postinst_keys_test.sh SOURCE_DIR EXC_TELEOP [EXCAVATORD]   (EXCAVATORD: a build with the simulator)
set -euo pipefail
src=$1
teleop=$2
daemon=${3:-}
fail() { echo "FAIL: $*"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

key_file=$(sed -n 's/^key_file: *\([^ #]*\).*/\1/p' "$src/config/excavatord.yaml")
[ "$key_file" = /etc/excavatord/keys ] || fail "config/excavatord.yaml: key_file is '$key_file', not the key directory"

EXC_POSTINST_ROOT=$tmp EXC_TELEOP=$teleop sh "$src/config/debian/postinst" configure || fail "postinst configure"
keys=$tmp/etc/excavatord/keys
[ -d "$keys" ] || fail "postinst made no key directory"
[ "$(stat -c %a "$keys")" = 700 ] || fail "key directory mode $(stat -c %a "$keys"), expected 700"
[ -f "$keys/cab.key" ] || fail "postinst made no first station key"
[ "$(stat -c %a "$keys/cab.key")" = 400 ] || fail "cab.key mode $(stat -c %a "$keys/cab.key"), expected 400"
grep -Eqx '[0-9a-f]{64}' "$keys/cab.key" || fail "cab.key is not 64 hex digits"
first=$(cat "$keys/cab.key")
EXC_POSTINST_ROOT=$tmp EXC_TELEOP=$teleop sh "$src/config/debian/postinst" configure || fail "postinst again"
[ "$(cat "$keys/cab.key")" = "$first" ] || fail "a second postinst replaced the station's key"
[ "$(ls "$keys")" = cab.key ] || fail "a second postinst added keys: $(ls "$keys")"

if [ -n "$daemon" ]; then
  out=$("$daemon" --key "$keys" --bus sim --lockstep --duration 0.1 --lcm memq:// --realtime=ignore 2>&1) \
    || fail "excavatord refused the key directory postinst made: $out"
fi
echo "packaging.postinst_keys: ok (key_file $key_file, $keys/cab.key)"
