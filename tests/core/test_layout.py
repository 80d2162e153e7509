# SPDX-License-Identifier: GPL-3.0-or-later
"""The layout keeps its shape: packages only at the root, no import cycle, and the exporter
never imports the importer (what both need is in common/)."""

from __future__ import annotations

import ast

NOT_THE_EXTENSION = ("tests", "bench", "samples", "scripts", "build", "docs")


def _modules(root) -> dict[str, object]:
    out = {}
    for path in root.rglob("*.py"):
        rel = path.relative_to(root)
        if rel.parts[0] in NOT_THE_EXTENSION or "__pycache__" in rel.parts:
            continue
        parts = rel.with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def import_graph(root) -> dict[str, set[str]]:
    """Module -> the modules it imports relatively, at any place in the file (lazy ones too)."""
    mods = _modules(root)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        package = name.split(".") if path.name == "__init__.py" and name else name.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom) or not node.level:
                continue
            base = package[: len(package) - node.level + 1]
            target = ".".join(base + ([node.module] if node.module else []))
            subs = [f"{target}.{a.name}" if target else a.name for a in node.names]
            found = [s for s in subs if s in mods]
            if len(found) < len(subs):
                found.append(target)  # names defined in the module itself
            graph[name].update(f for f in found if f in mods and f != name)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_root_holds_packages_only(repo_root):
    assert sorted(p.name for p in repo_root.glob("*.py")) == ["__init__.py"]


def test_no_import_cycle(repo_root):
    assert cycles(import_graph(repo_root)) == []


def test_the_cycle_finder_finds_one():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_exporter_never_imports_the_importer(repo_root):
    graph = import_graph(repo_root)
    leaks = {m: sorted(t for t in targets if t == "importer" or t.startswith("importer."))
             for m, targets in graph.items() if m == "exporter" or m.startswith("exporter.")}
    assert {m: t for m, t in leaks.items() if t} == {}


def test_the_codec_imports_nothing_above_it(repo_root):
    graph = import_graph(repo_root)
    outside = {m: sorted(t for t in targets if not t.startswith("xfile_core"))
               for m, targets in graph.items() if m.startswith("xfile_core")}
    assert {m: t for m, t in outside.items() if t} == {}
