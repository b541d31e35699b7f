#!/usr/bin/env python3
"""Checks one exc-bench JSON result: check_bench_json.py FILE EXPERIMENT [METRIC ...].

The object must have exactly the documented top-level keys (docs/OVERVIEW.md "exc-bench output":
experiment, plant, seed, metrics, paper; plus machine), name EXPERIMENT, and hold every listed
metric as a finite number (a METRIC written ?NAME must be present, a number or null: a figure no
plant delivered). Metric names must be snake_case. `generalization` also carries "plants", an
array of per-plant objects. Exit 0 when it does, 1 otherwise.
"""
import json
import math
import re
import sys


def fail(msg):
    print(f"check_bench_json: {msg}", file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) < 3:
        fail("usage: check_bench_json.py FILE EXPERIMENT [METRIC ...]")
    path, experiment, wanted = sys.argv[1], sys.argv[2], sys.argv[3:]
    try:
        with open(path, encoding="utf-8") as f:
            obj = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{path}: {e}")
    if not isinstance(obj, dict):
        fail(f"{path}: not a JSON object")
    keys = {"experiment", "plant", "machine", "seed", "metrics", "paper"}
    if experiment == "generalization":
        keys.add("plants")
        if not isinstance(obj.get("plants"), list) or not all(isinstance(p, dict) for p in obj["plants"]):
            fail(f"{path}: plants is not an array of objects")
    if set(obj) != keys:
        fail(f"{path}: keys {sorted(obj)} != {sorted(keys)}")
    if obj["experiment"] != experiment:
        fail(f"{path}: experiment {obj['experiment']!r} != {experiment!r}")
    if not isinstance(obj["seed"], int) or not isinstance(obj["plant"], str) or not obj["plant"]:
        fail(f"{path}: bad seed or plant")
    for section in ("metrics", "paper"):
        if not isinstance(obj[section], dict):
            fail(f"{path}: {section} is not an object")
        for name, value in obj[section].items():
            if not re.fullmatch(r"[a-z][a-z0-9_]*", name):
                fail(f"{path}: {section}.{name}: not snake_case")
            if value is not None and not isinstance(value, (int, float)):
                fail(f"{path}: {section}.{name}: not a number")
    for name in wanted:
        if name.startswith("?"):
            if name[1:] not in obj["metrics"]:
                fail(f"{path}: metrics.{name[1:]} missing")
            continue
        v = obj["metrics"].get(name)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            fail(f"{path}: metrics.{name} missing or not a finite number ({v!r})")
    print(f"check_bench_json: {path}: ok ({len(obj['metrics'])} metrics)")


if __name__ == "__main__":
    main()
