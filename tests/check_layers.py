#!/usr/bin/env python3
"""Checks every #include "..." in the repository against the layer table of docs/architecture.md.

The table (section "Layers") is the one statement of the rules: each row names a layer, the
folders (or file patterns) that belong to it, and the layers it depends on. A file may include
files of its own layer and of the layers its layer depends on, directly or through other layers;
any other include is reported as FILE:LINE with the rule it breaks, and the exit status is 1.
Names in "depends on" that are not layers (Eigen, Vulkan, ...) are third-party libraries, which
are included with <...> and are not checked here.

Usage: check_layers.py [--root DIR] [--inject FILE:TEXT]...
  --inject appends the line TEXT to FILE as read (the file on disk is untouched), so that a test can
  show that a forbidden include is caught.
"""
import argparse
import fnmatch
import re
import sys
from pathlib import Path

SCANNED = ("engine", "shaders", "host", "tools", "tests")
SOURCE_SUFFIXES = {".h", ".hpp", ".c", ".cc", ".cpp", ".comp", ".glsl", ".in"}
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')


def read_table(doc: Path):
    """Returns ({layer: [patterns]}, {layer: [layer dependencies]}) from the doc's layer table."""
    lines = doc.read_text(encoding="utf-8").splitlines()
    try:
        start = lines.index("## Layers")
    except ValueError:
        sys.exit(f"{doc}: no '## Layers' section")
    rows = []
    for line in lines[start + 1:]:
        if line.startswith("## "):
            break
        if line.startswith("|"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    if len(rows) < 3:
        sys.exit(f"{doc}: no layer table under '## Layers'")
    header = [h.lower() for h in rows[0]]
    try:
        col_layer, col_folder, col_deps = header.index("layer"), header.index("folder"), header.index("depends on")
    except ValueError:
        sys.exit(f"{doc}: the layer table needs columns 'layer', 'folder' and 'depends on' (has {rows[0]})")
    folders, deps = {}, {}
    for row in rows[2:]:  # rows[1] is the |---| line
        layer = row[col_layer]
        folders[layer] = re.findall(r"`([^`]+)`", row[col_folder])
        deps[layer] = [d.strip() for d in row[col_deps].split(",")]
        if not folders[layer]:
            sys.exit(f"{doc}: layer '{layer}' names no folder (in `backticks`)")
    for layer in deps:
        deps[layer] = [d for d in deps[layer] if d in folders]
    return folders, deps


def closure(deps):
    """Every layer a layer may include: itself and what it depends on, transitively."""
    allowed = {}
    for layer in deps:
        seen, todo = {layer}, [layer]
        while todo:
            for d in deps[todo.pop()]:
                if d not in seen:
                    seen.add(d)
                    todo.append(d)
        allowed[layer] = seen
    return allowed


def layer_of(rel: str, folders):
    """The layer of a repository-relative path: a file pattern (`*_test.cpp`) matching its name
    wins, else the longest folder that contains it."""
    name = rel.rsplit("/", 1)[-1]
    best, best_len = None, -1
    for layer, patterns in folders.items():
        for p in patterns:
            if "*" in p:
                if fnmatch.fnmatchcase(name, p):
                    return layer
            elif (rel == p or rel.startswith(p + "/")) and len(p) > best_len:
                best, best_len = layer, len(p)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", type=Path, default=Path(__file__).resolve().parent.parent)
    ap.add_argument("--inject", action="append", default=[])
    args = ap.parse_args()
    root = args.root.resolve()
    doc = root / "docs/architecture.md"
    folders, deps = read_table(doc)
    allowed = closure(deps)
    injected = {}
    for spec in args.inject:
        file, _, text = spec.partition(":")
        injected.setdefault(file, []).append(text)

    problems, checked = [], 0
    files = sorted(p for top in SCANNED for p in (root / top).rglob("*")
                   if p.is_file() and p.suffix in SOURCE_SUFFIXES)
    for path in files:
        rel = path.relative_to(root).as_posix()
        layer = layer_of(rel, folders)
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines() + injected.pop(rel, [])
        for n, line in enumerate(lines, 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            if layer is None:
                problems.append(f"{rel}:{n}: the file is in no layer of {doc.name}'s table")
                break
            inc = m.group(1)
            # As the compilers resolve it: beside the including file first, then from the root.
            target = next((t for t in (path.parent / inc, root / inc) if t.is_file()), None)
            if target is None:
                problems.append(f"{rel}:{n}: #include \"{inc}\" names no file in the repository")
                continue
            target_rel = target.resolve().relative_to(root).as_posix()
            target_layer = layer_of(target_rel, folders)
            checked += 1
            if target_layer not in allowed[layer]:
                others = sorted(allowed[layer] - {layer})
                may = "its own files" + (" and " + ", ".join(others) if others else "")
                problems.append(f"{rel}:{n}: #include \"{inc}\" reaches layer '{target_layer}' ({target_rel}), "
                                f"but layer '{layer}' may include only {may} "
                                f"(docs/architecture.md, Layers)")
    for rel in injected:
        problems.append(f"--inject {rel}: no such source file")
    for p in problems:
        print(p)
    print(f"{len(files)} files, {checked} includes checked against {len(folders)} layers: "
          f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
