#!/usr/bin/env python3
"""Where things live (docs/ARCHITECTURE.md "Rooms"), checked over a source tree.

usage: check_rooms.py SOURCE_DIR

- An installed program is a product: no CMakeLists.txt under test/ installs anything.
- The LCM types' Java jar has one rule: exactly one CMake file runs `lcm-gen --java`.
- The command-line library every program links is its own room: `exc_cli` is defined in
  src/cli/CMakeLists.txt and nowhere else.
- One lock-step rig: the loop's command sources and state sinks are the product's (src/daemon),
  the rig's (include/exc/rig, src/rig), and the loop runner test's two empty stubs; a test that
  needs a daemon on the simulated plant builds it with exc/rig/lockstep_rig.hpp instead of a
  private copy.

Prints one line per finding (FILE: rule) and exits 1 when there is any, else 0.
"""
import os
import re
import sys

SKIP_DIRS = {".git", "build", "build-cab"}
SOURCE_EXT = (".cpp", ".hpp", ".h", ".cc")
SINK_OR_SOURCE = re.compile(r"\bpublic\s+(?:daemon::)?(?:CommandSource|StateSink)\b")
# Who may implement the loop's CommandSource / StateSink (paths relative to the tree's root).
SINK_OWNERS = ("src/daemon/", "src/rig/", "include/exc/rig/", "test/daemon/loop_runner_test.cpp")


def files(root):
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames if d not in SKIP_DIRS and not d.startswith("build")]
        for name in filenames:
            path = os.path.join(dirpath, name)
            yield os.path.relpath(path, root).replace(os.sep, "/"), path


def read(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        return f.read()


def uncommented_cmake(text):
    return "\n".join(line.split("#", 1)[0] for line in text.splitlines())


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    root = argv[1]
    findings = []
    java_rules = []
    cli_defined = []
    for rel, path in files(root):
        name = os.path.basename(rel)
        is_cmake = name == "CMakeLists.txt" or name.endswith(".cmake")
        if is_cmake:
            text = uncommented_cmake(read(path))
            if rel.startswith("test/") and name == "CMakeLists.txt" and re.search(r"\binstall\s*\(", text):
                findings.append(f"{rel}: installs a program or file from test/ (a product lives in src/)")
            if re.search(r"--java\b", text):
                java_rules.append(rel)
            if re.search(r"\badd_library\s*\(\s*exc_cli\b", text):
                cli_defined.append(rel)
        elif rel.endswith(SOURCE_EXT):
            if SINK_OR_SOURCE.search(read(path)) and not rel.startswith(SINK_OWNERS):
                findings.append(f"{rel}: a CommandSource / StateSink of its own (use exc/rig/lockstep_rig.hpp)")
    if len(java_rules) != 1:
        findings.append(
            f"{', '.join(java_rules) or '(none)'}: {len(java_rules)} rules run lcm-gen --java (want one, src/lcm)")
    if cli_defined != ["src/cli/CMakeLists.txt"]:
        findings.append(f"{', '.join(cli_defined) or '(none)'}: exc_cli is defined here (want src/cli alone)")
    for f in findings:
        print(f)
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
