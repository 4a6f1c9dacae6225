#!/usr/bin/env python3
"""The house has floors (style.md, principle 13): fails when the modules of the core crate
import each other in a circle.

The graph, read from the source text (comments dropped, so doc links do not count):

- Crate level: one node per top-level module of ``crates/skyroute-core/src`` (a file
  ``x.rs`` or a folder ``x/``; a folder and all its submodules are one node). A reference
  ``crate::x`` anywhere in node A is an edge A -> x.
- Folder level: inside a folder, one node per child module (file or subfolder). A
  reference ``super::y`` or ``crate::<folder>::y`` to a sibling ``y`` is an edge. The
  folder's ``mod.rs`` is its face (it declares, re-exports and dispatches to its
  children, and may hold helpers they share): references to and from it are not sibling
  edges.

Any cycle fails, except one within a set listed in ``EXEMPT`` (each with its reason).

    python3 tools/import_graph.py          # check; prints the cycles found
    python3 tools/import_graph.py --dot    # the crate-level graph in Graphviz form
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "crates" / "skyroute-core" / "src"

#: Cycles tolerated for now, as sets of node names, with the reason (none today: the APF
#: stepper knows no model since `planners::apf_model` took the dispatch by name).
EXEMPT: dict[frozenset[str], str] = {}

_COMMENT = re.compile(r"//.*$", re.M)
_BLOCK = re.compile(r"/\*.*?\*/", re.S)
_STRING = re.compile(r'"(?:\\.|[^"\\])*"')


def code(path: Path) -> str:
    """The file's text without comments and string literals."""
    text = _BLOCK.sub("", path.read_text(encoding="utf-8"))
    return _COMMENT.sub("", _STRING.sub('""', text))


def refs(text: str, head: str) -> list[str]:
    """The names that follow ``head::`` in `text`: ``head::x`` and each item of a group
    ``head::{x, y::z}``."""
    out = re.findall(rf"\b{head}::(\w+)", text)
    for m in re.finditer(rf"\b{head}::\{{", text):
        depth, item, i = 1, "", m.end()
        while i < len(text) and depth:
            c = text[i]
            depth += (c == "{") - (c == "}")
            if depth == 1 and c == ",":
                out += re.findall(r"^\s*(\w+)", item)
                item = ""
            elif depth >= 1:
                item += c
            i += 1
        out += re.findall(r"^\s*(\w+)", item)
    return out


def modules(folder: Path) -> dict[str, list[Path]]:
    """Child module name -> its files (a subfolder: all files below it)."""
    out: dict[str, list[Path]] = {}
    for p in sorted(folder.iterdir()):
        if p.is_dir():
            out[p.name] = sorted(p.rglob("*.rs"))
        elif p.suffix == ".rs" and p.stem not in ("mod", "lib"):
            out[p.stem] = [p]
    return out


def crate_graph() -> dict[str, set[str]]:
    mods = modules(ROOT)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, files in mods.items():
        for f in files:
            for target in refs(code(f), "crate"):
                if target in mods and target != m:
                    graph[m].add(target)
    return graph


def folder_graphs() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for folder in sorted(p for p in ROOT.rglob("*") if p.is_dir()):
        prefix = "::".join(folder.relative_to(ROOT).parts)
        kids = modules(folder)
        for k in kids:
            graph.setdefault(f"{prefix}::{k}", set())
        for k, files in kids.items():
            for f in files:
                text = code(f)
                names = refs(text, "super") if f.parent == folder else []
                names += refs(text, f"crate::{prefix}")
                for r in names:
                    if r in kids and r != k:
                        graph[f"{prefix}::{k}"].add(f"{prefix}::{r}")
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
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
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main(argv: list[str]) -> int:
    top = crate_graph()
    if "--dot" in argv:
        print("digraph core {")
        for a in sorted(top):
            for b in sorted(top[a]):
                print(f'  "{a}" -> "{b}";')
        print("}")
        return 0
    failed = False
    for graph, what in ((top, "crate"), (folder_graphs(), "folder")):
        for comp in cycles(graph):
            reason = next((r for k, r in EXEMPT.items() if set(comp) <= k), None)
            if reason:
                print(f"import cycle ({what} level, exempt: {reason}): {' <-> '.join(comp)}")
                continue
            failed = True
            edges = [f"{a} -> {b}" for a in comp for b in sorted(graph[a]) if b in comp]
            print(f"import cycle ({what} level): {', '.join(edges)}", file=sys.stderr)
    if not failed:
        print(f"import graph: {len(top)} core modules, no cycle")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
