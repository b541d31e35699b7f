#!/bin/sh
# teleop.lcm_java_jar: see LcmJarCheck.java. usage: lcm_java_jar_test.sh JAVAC JAVA LCM_JAR TYPES_JAR DUMP SRC_DIR
set -eu
tmp=$(mktemp -d -t exc_lcm_jar.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
"$5" "$tmp/state.bin" > "$tmp/hashes.txt"
"$1" -nowarn -cp "$3:$4" -d "$tmp" "$6/LcmJarCheck.java"
"$2" -cp "$3:$4:$tmp" LcmJarCheck "$tmp/state.bin" < "$tmp/hashes.txt"
