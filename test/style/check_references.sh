#!/usr/bin/env bash
# The references gate: no file of the repository may point at something a person who clones it
# cannot read. It fails on
#   - a ticket or work-log number (the word issue or session followed by a number): the history is
#     not in the repository; a comment says why the code is as it is, not who asked for it;
#   - the name of a design document kept outside the repository, or a folder of shared files
#     beside the checkout: the design lives in docs/ (docs/OVERVIEW.md);
#   - an absolute path of the machine the text was written on (a folder under the work or the
#     temporary directory root): generated pages print paths relative to the checkout or as
#     $TMPDIR/..., tests take their scratch folder from TMPDIR.
# Usage: check_references.sh [SOURCE_DIR]
#   In a git checkout the files are git's (tracked plus untracked-but-not-ignored, so build dirs
#   never count); otherwise `find` walks the tree without build*/ and .git. Binary files are skipped.
# Exit: 0 clean, 1 some line matches (each is printed as FILE:LINE: text, with the rule it breaks).
set -euo pipefail

root=$(cd "${1:-$(dirname "${BASH_SOURCE[0]}")/../..}" && pwd)
cd "$root"

# Perl regular expressions (grep -P), written with bracket expressions so that this file does not
# match its own patterns.
patterns=(
  '(?<![A-Za-z])[Ii]ssues?[ -]?#?[0-9]+(?![0-9A-Za-z])'    'a ticket number (say why the code is so, not which ticket asked)'
  '\b[Tt]he [i]ssue(?:'"'"'s)?\b'                  'a ticket a clone cannot read (say what the goal or the finding is)'
  '(?<![A-Za-z])[Ss]essions? ?#?[0-9]+(?![0-9A-Za-z])'  'a work-log number (say why the code is so, not which session did it)'
  '\bDESIGN\b'                       'a design document outside the repository (the design the code follows is docs/OVERVIEW.md)'
  '\bshared[/]'                      'a folder of shared files outside the repository'
  '(plant-parameters|can-and-safety)[.]md'  'reference notes outside the repository (cite the source they name, or docs/PLANT.md)'
  '(?<![\w}$.-])[/]work[/]'          'an absolute path of the machine it was written on'
  '(?<![\w}$.-])[/]tmp[/]'           'an absolute temporary path (use $TMPDIR, mktemp -t, or a path relative to the checkout)'
)

files=()
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  while IFS= read -r -d '' f; do
    [ -f "$f" ] && files+=("$f")
  done < <(git ls-files -z --cached --others --exclude-standard | sort -zu)
else
  while IFS= read -r -d '' f; do files+=("$f"); done < <(
    find . -path ./.git -prune -o -path './build*' -prune -o -type f -print0 | sort -z)
fi

bad=0
for ((i = 0; i < ${#patterns[@]}; i += 2)); do
  re=${patterns[i]}
  why=${patterns[i + 1]}
  # -I: binary files (images) are not text anyone reads as a reference.
  while IFS= read -r hit; do
    echo "$hit"
    echo "    ^ $why"
    bad=1
  done < <(printf '%s\0' "${files[@]}" | xargs -0 grep -InP -- "$re" 2>/dev/null || true)
done
if [ "$bad" -ne 0 ]; then
  echo "check_references: the lines above cite what a clone of the repository does not contain" >&2
  exit 1
fi
echo "check_references: ${#files[@]} files, no reference that leads outside the repository"
