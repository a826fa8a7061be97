#!/usr/bin/env python3
"""Checks docs/architecture.md's module map against the configured build tree.

Catches a module map that no longer describes the tree: a library target missing from the table
or listed in the wrong folder, a dependency column that differs from the target's links, an
include prefix that is not the target's name, and a dependency loop between top-level folders.

usage: check_module_map.py SOURCE_DIR BINARY_DIR
"""
import os
import re
import sys


def read_graph(path):
    targets = {}
    with open(path, encoding="utf-8") as f:
        next(f)
        for line in f:
            name, folder, links, includes = (line.rstrip("\n").split("\t") + [""] * 4)[:4]
            links = {re.sub(r"^mvpd(::|_)", "", l) for l in links.split(";") if l}
            includes = [i for i in includes.split(";") if i]
            targets[re.sub(r"^mvpd_", "", name)] = (folder, links, includes)
    return targets


def read_table(path):
    rows = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"^\| `mvpd::([a-z_]+)` \| `([^`]+)`[^|]*\| ([^|]*) \|", line)
            if not m:
                continue
            deps = re.sub(r"\([^)]*\)", "", m.group(3))
            deps = {d.strip() for d in deps.split(",") if d.strip() and d.strip() != "—"}
            rows[m.group(1)] = (m.group(2).rstrip("/"), deps)
    return rows


def main():
    src, build = sys.argv[1], sys.argv[2]
    graph = read_graph(os.path.join(build, "module-graph.tsv"))
    table = read_table(os.path.join(src, "docs", "architecture.md"))
    problems = []
    modules = {n: v for n, v in graph.items()
               if not v[0].startswith(("tests", "python"))}
    for name, (folder, links, includes) in sorted(modules.items()):
        if name not in table:
            problems.append(f"mvpd::{name} ({folder}/) is not in the module map")
            continue
        doc_folder, doc_deps = table[name]
        if doc_folder != folder:
            problems.append(f"mvpd::{name}: the map says {doc_folder}/, the target is in {folder}/")
        links.discard(name)
        if doc_deps != links:
            problems.append(f"mvpd::{name}: the map says it depends on {sorted(doc_deps)}, "
                            f"it links {sorted(links)}")
        own = [i for i in includes if i.startswith(os.path.join(src, folder) + "/")]
        shared = any(i == inc for other, (_, _, incs) in modules.items() if other != name
                     for inc in incs for i in own)
        if own and not shared:
            prefix = os.path.join(own[0], "mvpd", *name.split("_"))
            if not os.path.isdir(prefix):
                problems.append(f"mvpd::{name}: no include prefix mvpd/{name.replace('_', '/')}/ "
                                f"under {os.path.relpath(own[0], src)}")
    for name in sorted(set(table) - set(modules)):
        problems.append(f"the module map lists mvpd::{name}, which is not a target of the tree")

    # Top-level folders must not depend on each other in a loop.
    top = {n: v[0].split("/")[0] for n, v in modules.items()}
    edges = {}
    for n, (folder, links, _) in modules.items():
        for l in links:
            if l in top and top[l] != top[n]:
                edges.setdefault(top[n], set()).add(top[l])
    state = {}

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                problems.append("folder loop: " + " -> ".join(path[path.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node, [node])

    for p in problems:
        print(p)
    print(f"{len(modules)} library targets, {len(table)} rows in the module map, "
          f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
