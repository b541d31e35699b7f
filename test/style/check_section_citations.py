#!/usr/bin/env python3
"""Every citation of a section of a Markdown page of the repository must name a section it has.

A citation is a page path followed by a quoted title: `docs/SAFETY.md "Starting motion"`,
`(calib/README.md, "Sweep data")`, or several titles in a row (`calib/README.md "exc-fit-joints",
"collect"`). A title matches a heading of that page when the heading contains it (ignoring case). Citations wrapped over comment lines (`//`, `///`, `#`) are joined first. A page that is not
in the repository is the references gate's business (check_references.sh), not this one's.

Usage: check_section_citations.py [SOURCE_DIR]
Exit: 0 every cited section exists, 1 some do not (each printed as FILE:LINE with the headings
the page has).
"""
import os
import re
import subprocess
import sys

TEXT = re.compile(r"\.(cpp|hpp|h|md|txt|cmake|py|sh|yaml|lcm|dbc|service)$|CMakeLists\.txt$")
CITE = re.compile(r"((?:[\w.-]+/)*[\w.-]+\.md)\)?((?:,? \"[^\"]+\")+)")


def files_of(root):
    try:
        out = subprocess.check_output(["git", "-C", root, "ls-files", "--cached", "--others",
                                       "--exclude-standard"], stderr=subprocess.DEVNULL).decode()
        return [f for f in out.split("\n") if f and os.path.isfile(os.path.join(root, f))]
    except (subprocess.CalledProcessError, FileNotFoundError):
        found = []
        for d, dirs, fs in os.walk(root):
            dirs[:] = [x for x in dirs if x != ".git" and not x.startswith("build")]
            found += [os.path.relpath(os.path.join(d, f), root) for f in fs]
        return found


def headings(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        return [re.sub(r"^#+\s*", "", line).strip() for line in f if line.startswith("#")]


def main(argv):
    root = os.path.abspath(argv[1] if len(argv) > 1 else os.path.join(os.path.dirname(__file__), "..", ".."))
    files = files_of(root)
    pages = {f: None for f in files if f.endswith(".md")}
    bad = 0
    for f in files:
        if not TEXT.search(f) or f.startswith("docs/results/"):
            continue
        with open(os.path.join(root, f), encoding="utf-8", errors="replace") as fh:
            raw = fh.read()
        # Join wrapped comment lines (keeping an index back to the original line numbers).
        joined, where = [], []
        for n, line in enumerate(raw.split("\n"), 1):
            part = re.sub(r"^\s*(//+|#+(?=\s)|\*)?\s*", "", line) if joined else line
            joined.append(part)
            where.append(n)
        text, starts, pos = "", [], 0
        for part, n in zip(joined, where):
            starts.append((len(text), n))
            text += part + " "
        for m in CITE.finditer(text):
            page = m.group(1)
            candidates = [page, os.path.normpath(os.path.join(os.path.dirname(f), page)), "docs/" + page]
            target = next((c for c in candidates if c in pages), None)
            if target is None:
                continue
            if pages[target] is None:
                pages[target] = headings(os.path.join(root, target))
            for title in re.findall(r"\"([^\"]+)\"", m.group(2)):
                title = re.sub(r"\s+", " ", title).strip()
                if any(title.lower() in h.lower() for h in pages[target]):
                    continue
                line = max(n for off, n in starts if off <= m.start())
                print(f"{f}:{line}: cites {target} \"{title}\", which has no such section "
                      f"(its headings: {'; '.join(pages[target][:12])}{' ...' if len(pages[target]) > 12 else ''})")
                bad += 1
    if bad:
        print(f"check_section_citations: {bad} citations name a section their page does not have", file=sys.stderr)
        return 1
    print("check_section_citations: every cited section exists")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
