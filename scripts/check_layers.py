#!/usr/bin/env python3
"""Checks the include graph of include/stance against its layers (docs/design.md#layers).

Every header may include headers of its own folder and of lower layers only, and the graph has no
cycle. Exit status 0 when both hold; otherwise each offending include (file:line) is printed and the
status is 1. Usage: check_layers.py [ROOT] (default: the repository this script is in).
"""
import pathlib
import re
import sys

# Rank of each part of include/stance/: a header may include a lower rank or its own part.
# Parts of equal rank are peers and must not include each other.
LAYERS = {
    "common.hpp": 0,
    "autodiff": 1, "spatial": 1, "signal": 1,
    "model": 2,
    "algorithm": 3, "samples": 3,
    "solver": 4, "muscle": 4,
    "contact": 5, "io": 5,
    "iaa": 6,
    "trial": 7,
    "stance.hpp": 8,
}
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"](stance/[^">]+)[">]')


def part_of(relative):
    """The layer part of a path relative to include/stance ('model', 'common.hpp', ...)."""
    return relative.parts[0]


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent)
    base = root / "include" / "stance"
    headers = sorted(p for p in base.rglob("*.hpp"))
    problems = []
    graph = {}
    for header in headers:
        relative = header.relative_to(base)
        part = part_of(relative)
        if part not in LAYERS:
            problems.append(f"{header}: part '{part}' has no layer in scripts/check_layers.py")
            continue
        graph[relative] = []
        for number, line in enumerate(header.read_text(encoding="utf-8").splitlines(), 1):
            match = INCLUDE.match(line)
            if not match:
                continue
            target = pathlib.Path(match.group(1)).relative_to("stance")
            if not (base / target).is_file():
                problems.append(f"{header}:{number}: includes {match.group(1)}, which does not exist")
                continue
            graph[relative].append(target)
            target_part = part_of(target)
            if target_part == part:
                continue
            if LAYERS.get(target_part, 99) >= LAYERS[part]:
                problems.append(f"{header}:{number}: {part} (layer {LAYERS[part]}) includes {match.group(1)} "
                                f"({target_part}, layer {LAYERS.get(target_part)}): only lower layers may be included")
    # Cycles: depth-first search with colours.
    state = {}

    def visit(node, path):
        state[node] = 1
        for target in graph.get(node, []):
            if state.get(target) == 1:
                cycle = path[path.index(target):] + [target] if target in path else [node, target]
                problems.append("include cycle: " + " -> ".join(str(p) for p in cycle))
            elif state.get(target) is None:
                visit(target, path + [target])
        state[node] = 2

    for node in graph:
        if state.get(node) is None:
            visit(node, [node])
    for p in problems:
        print(p)
    print(f"check_layers: {len(graph)} headers, {sum(len(v) for v in graph.values())} includes, "
          f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
