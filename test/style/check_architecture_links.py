#!/usr/bin/env python3
"""docs/ARCHITECTURE.md's picture of the rooms is drawn from the build files, not from memory.

Reads every product library's target_link_libraries() in src/, calib/ and sim/ (CMakeLists.txt),
and compares the "exc_X -> its rooms and packages" block between the two markers in
docs/ARCHITECTURE.md with what the build links. Fails naming the first line that differs; with
--write, rewrites the block (run it after changing a link, then read the picture).

Usage: check_architecture_links.py SOURCE_DIR [--write]
"""
import pathlib
import re
import sys

BEGIN = "<!-- links: drawn by test/style/check_architecture_links.py --write from the CMakeLists -->"
END = "<!-- end of links -->"
# Build-only helpers that are not rooms: the shared compile options.
NOT_ROOMS = {"exc_options"}


def strip_comments(text):
    return "\n".join(line.split("#", 1)[0] for line in text.splitlines())


def links(root):
    """{library: set of what it links} for every exc_ library defined by add_library()."""
    out = {}
    for cm in sorted(list(root.glob("src/*/CMakeLists.txt")) + [root / "calib/CMakeLists.txt",
                                                                  root / "sim/CMakeLists.txt"]):
        if not cm.exists():
            continue
        text = strip_comments(cm.read_text())
        for lib in re.findall(r"add_library\(\s*(exc_\w+)", text):
            out.setdefault(lib, set())
        for m in re.finditer(r"target_link_libraries\(\s*(exc_\w+)([^)]*)\)", text, re.S):
            lib, args = m.group(1), m.group(2).split()
            if lib not in out:
                continue  # a program's or a test's links
            out[lib].update(a for a in args if a not in ("PUBLIC", "PRIVATE", "INTERFACE") and a not in NOT_ROOMS)
    return {k: v for k, v in out.items() if k not in NOT_ROOMS}


def floors(deps):
    """Each room's floor: 1 + the highest floor of the rooms it uses (packages are floor 0)."""
    memo = {}

    def floor(lib, seen=()):
        if lib not in deps:
            return 0
        if lib in memo:
            return memo[lib]
        if lib in seen:
            raise SystemExit(f"check_architecture_links: a circle of links through {lib}")
        memo[lib] = 1 + max([floor(d, seen + (lib,)) for d in deps[lib]] + [0])
        return memo[lib]

    return {lib: floor(lib) for lib in deps}


def block(deps):
    fl = floors(deps)
    width = max(len(k) for k in deps)
    lines = ["```text", "floor  room" + " " * (width - 3) + "links (rooms first, then packages)"]
    for lib in sorted(deps, key=lambda k: (-fl[k], k)):
        rooms = sorted(d for d in deps[lib] if d in deps)
        pkgs = sorted(d for d in deps[lib] if d not in deps)
        lines.append(f"{fl[lib]:>5}  {lib:<{width}}  -> " + ", ".join(rooms + pkgs))
    lines.append("```")
    return "\n".join(lines)


def main():
    root = pathlib.Path(sys.argv[1])
    doc = root / "docs/ARCHITECTURE.md"
    text = doc.read_text()
    if BEGIN not in text or END not in text:
        print(f"check_architecture_links: {doc}: the markers of the links block are missing")
        return 1
    head, rest = text.split(BEGIN, 1)
    shown, tail = rest.split(END, 1)
    want = block(links(root))
    if "--write" in sys.argv:
        doc.write_text(head + BEGIN + "\n" + want + "\n" + END + tail)
        print(f"check_architecture_links: {doc} rewritten")
        return 0
    have = shown.strip("\n")
    if have != want:
        for a, b in zip(have.splitlines() + [""] * 99, want.splitlines()):
            if a != b:
                print(f"check_architecture_links: docs/ARCHITECTURE.md shows\n  {a}\nbut the build links\n  {b}")
                break
        print("check_architecture_links: run test/style/check_architecture_links.py . --write and read the picture")
        return 1
    print(f"check_architecture_links: {len(want.splitlines()) - 3} rooms, the picture matches the build's links")
    return 0


if __name__ == "__main__":
    sys.exit(main())
