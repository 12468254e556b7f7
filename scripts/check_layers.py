#!/usr/bin/env python3
"""The layering test: every `#include "..."` between cwm's source folders runs down the layers.

The layers and what each may include are written once, in cmake/layers.txt (CMake builds one
library per layer from the same table). This script reads every .hpp/.cpp/.h under the folders
the table names, resolves each quoted include the way the build does (the including file's own
folder, then lib/, then the repository root, then studies/ and tests/, whose targets add those
include directories) and fails, naming the file and the line, when
  - a file includes a file of a layer its own layer may not include,
  - a source file or an included file lies in a folder no layer names, or
  - the second-level folders include each other in a cycle (also inside one layer).
Includes that resolve to no file in the tree (system and third-party headers) are not edges.

  check_layers.py [--root DIR]   check the tree at DIR (default: this script's repository)
  check_layers.py --self-test    check that a downward tree passes and that an upward include,
                                 an unplaced folder and a cycle inside a layer each fail
"""
import argparse
import os
import re
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.M)
SOURCE_SUFFIXES = (".hpp", ".cpp", ".h")
SEARCH_DIRS = ("lib", "", "studies", "tests")  # after the including file's own folder


def read_layers(path):
    """[(layer, [folders], {layers it may include})] in table order."""
    layers = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            cells = [c.strip() for c in line.split("|")]
            if len(cells) != 3 or not cells[0] or not cells[1]:
                raise SystemExit(f"{path}:{n}: expected 'layer | folders | may include'")
            layers.append((cells[0], cells[1].split(), set(cells[2].split()) | {cells[0]}))
    names = [l[0] for l in layers]
    for name, _, may in layers:
        for m in may - set(names):
            raise SystemExit(f"{path}: layer '{name}' may include unknown layer '{m}'")
    return layers


def folder_of(rel):
    """The second-level folder of a repository-relative path: lib/model, integrators/. (root files)."""
    parts = rel.split("/")
    return parts[0] + "/." if len(parts) == 2 else parts[0] + "/" + parts[1]


def layer_of(folder, layers):
    for name, folders, _ in layers:
        for f in folders:
            if folder == f or ("/" not in f and folder.startswith(f + "/")):
                return name
    return None


def sources(root, layers):
    tops = sorted({f.split("/")[0] for _, folders, _ in layers for f in folders})
    out = []
    for top in tops:
        for d, subdirs, files in os.walk(os.path.join(root, top)):
            subdirs[:] = sorted(s for s in subdirs if not s.startswith((".", "__")))
            out += [os.path.relpath(os.path.join(d, f), root) for f in sorted(files) if f.endswith(SOURCE_SUFFIXES)]
    return out


def resolve(root, src, name):
    for base in (os.path.dirname(src),) + SEARCH_DIRS:
        cand = os.path.normpath(os.path.join(base, name))
        if os.path.isfile(os.path.join(root, cand)):
            return cand
    return None


def cycles(edges):
    """Strongly connected components with more than one folder (Tarjan)."""
    adj = {}
    for a, b in edges:
        adj.setdefault(a, set()).add(b)
        adj.setdefault(b, set())
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(adj[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in sorted(adj):
        if v not in index:
            visit(v)
    return comps


def check(root, layers):
    """The list of problems (empty: the tree is layered)."""
    problems = []
    may = {name: allowed for name, _, allowed in layers}
    edges = {}  # (folder, folder) -> first "file:line -> target" that makes it
    for src in sources(root, layers):
        src_layer = layer_of(folder_of(src), layers)
        if src_layer is None:
            problems.append(f"{src}: folder {folder_of(src)} is in no layer of cmake/layers.txt")
            continue
        text = open(os.path.join(root, src), encoding="utf-8", errors="replace").read()
        for m in INCLUDE.finditer(text):
            target = resolve(root, src, m.group(1))
            if target is None:
                continue
            line = text.count("\n", 0, m.start()) + 1
            where = f"{src}:{line}: #include \"{m.group(1)}\""
            tgt_layer = layer_of(folder_of(target), layers)
            if tgt_layer is None:
                problems.append(f"{where}: {target} is in no layer of cmake/layers.txt")
            elif tgt_layer not in may[src_layer]:
                problems.append(f"{where}: layer {src_layer} may not include layer {tgt_layer} ({target})")
            a, b = folder_of(src), folder_of(target)
            if a != b:
                edges.setdefault((a, b), f"{where} ({target})")
    for comp in cycles(edges):
        members = set(comp)
        inside = [f"  {a} -> {b}: {why}" for (a, b), why in sorted(edges.items()) if a in members and b in members]
        problems.append("include cycle between folders " + ", ".join(comp) + ":\n" + "\n".join(inside))
    return problems


def self_test():
    """The checker must pass a downward tree and fail an upward include, an unplaced folder, a cycle."""
    table = "low | lib/a integrators/x |\nhigh | lib/b | low\n"
    trees = {
        "downward": ({"lib/a/a.hpp": "", "integrators/x/x.hpp": '#include "a/a.hpp"\n',
                      "lib/b/b.cpp": '#include "a/a.hpp"\n#include "integrators/x/x.hpp"\n#include <vector>\n'}, None),
        "upward include": ({"lib/a/a.hpp": '#include "b/b.hpp"\n', "lib/b/b.hpp": ""}, "may not include"),
        "unplaced folder": ({"lib/a/a.hpp": "", "lib/c/c.hpp": '#include "a/a.hpp"\n'}, "in no layer"),
        "cycle inside a layer": ({"lib/a/a.hpp": '#include "integrators/x/x.hpp"\n',
                                  "integrators/x/x.hpp": '#include "a/a.hpp"\n'}, "include cycle"),
    }
    failed = 0
    for name, (files, expect) in trees.items():
        with tempfile.TemporaryDirectory() as root:
            for rel, text in files.items():
                os.makedirs(os.path.join(root, os.path.dirname(rel)), exist_ok=True)
                with open(os.path.join(root, rel), "w") as f:
                    f.write(text)
            with open(os.path.join(root, "layers.txt"), "w") as f:
                f.write(table)
            problems = check(root, read_layers(os.path.join(root, "layers.txt")))
            ok = not problems if expect is None else any(expect in p for p in problems)
            print(f"{'ok  ' if ok else 'FAIL'} {name}: {len(problems)} problem(s)" + "".join("\n     " + p for p in problems))
            failed += not ok
    return 1 if failed else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("--self-test", action="store_true")
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    layers = read_layers(os.path.join(args.root, "cmake", "layers.txt"))
    problems = check(args.root, layers)
    for p in problems:
        print("layers: " + p, file=sys.stderr)
    if problems:
        print(f"layers: {len(problems)} include(s) against the layers of cmake/layers.txt", file=sys.stderr)
        return 1
    print("layers: every include runs down the layers of cmake/layers.txt; no folder cycle")
    return 0


if __name__ == "__main__":
    sys.exit(main())
