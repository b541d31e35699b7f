#!/usr/bin/env bash
# The style gate: every C++ source and header of the tree (include/ src/ sim/ calib/ test/) must be
# formatted exactly as the root .clang-format says (clang-format --dry-run --Werror).
# Usage: check_format.sh [SOURCE_DIR] [CLANG_FORMAT]
#   In a git checkout the files are git's (tracked plus untracked-but-not-ignored, so build dirs and
#   generated code never count); otherwise `find` walks the same folders.
# Exit: 0 all formatted, 1 some file is not (they are listed, with the command that fixes them),
#       77 clang-format is not installed (CTest reports the test as skipped).
# Formatting differs between clang-format releases: the reference is Debian 12's clang-format 14.
set -euo pipefail

root=$(cd "${1:-$(dirname "${BASH_SOURCE[0]}")/../..}" && pwd)
cf=${2:-clang-format}
if ! command -v "$cf" >/dev/null 2>&1; then
  echo "check_format: clang-format ('$cf') not found; install Debian's clang-format" >&2
  exit 77
fi
[ -f "$root/.clang-format" ] || { echo "check_format: no .clang-format in $root" >&2; exit 1; }
cd "$root"

dirs=(include src sim calib test)
files=()
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  specs=()
  for d in "${dirs[@]}"; do specs+=("$d/*.cpp" "$d/*.hpp"); done
  while IFS= read -r -d '' f; do
    [ -f "$f" ] && files+=("$f")  # a tracked file deleted in the work tree is not checked
  done < <(git ls-files -z --cached --others --exclude-standard -- "${specs[@]}" | sort -zu)
else
  existing=()
  for d in "${dirs[@]}"; do [ -d "$d" ] && existing+=("$d"); done
  while IFS= read -r -d '' f; do files+=("${f#./}"); done < <(
    find "${existing[@]}" -type f \( -name '*.cpp' -o -name '*.hpp' \) -print0 | sort -z)
fi
if ((${#files[@]} == 0)); then
  echo "check_format: no sources found under $root" >&2
  exit 1
fi

# One clang-format process for the whole tree (it checks every file even after a failure), then the
# files named in its diagnostics ("FILE:LINE:COL: warning: ...") are the unformatted ones.
rc=0
out=$("$cf" --style=file --dry-run --Werror "${files[@]}" 2>&1) || rc=$?
mapfile -t bad < <(printf '%s\n' "$out" | sed -n -E 's/^(.+):[0-9]+:[0-9]+: (warning|error):.*/\1/p' | uniq -c |
  awk '{ printf "%s (%d places)\n", $2, $1 }')
echo "check_format: $("$cf" --version | head -n1); ${#files[@]} files checked, ${#bad[@]} not formatted"
if ((rc != 0 || ${#bad[@]} != 0)); then
  printf '  %s\n' "${bad[@]}"
  echo "first differences:"
  printf '%s\n' "$out" | head -n 12
  echo "fix with: (cd $root && $cf -i$(printf ' %s' "${bad[@]%% (*}"))"
  exit 1
fi
