"""No import circle in sdf_engine/ or node_tree/: every module is parsed (not imported), its
imports resolved to the repository's modules, and the graph checked for cycles.

Function-level imports count as much as module-level ones: an import moved into a function
still ties the two modules together, the circle only waits for the call to close (the mesh
grid's circle, grids -> bake -> evaluate -> codegen -> registry -> grids, ran through two such
imports). Imports by name at run time (registry._discover's importlib) are not seen."""

from __future__ import annotations

import ast
from pathlib import Path

from support import ROOT

PACKAGES = ("sdf_engine", "node_tree")
TOP = "spheretracer"  # the repository's package name as Blender loads it (tools/addon_loader)


def module_files(root: Path = ROOT) -> dict[str, Path]:
    """Dotted module name (from the repository root) -> file, packages by their __init__."""
    found = {}
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _imported(name: str, path: Path, node: ast.Import | ast.ImportFrom, files) -> list[str]:
    """The repository's modules an import statement in module `name` names: `from p import x`
    names p.x where that is a module, else p."""
    if isinstance(node, ast.Import):
        found = [a.name.removeprefix(TOP + ".") for a in node.names]
        return [m for m in found if m in files]
    if node.level == 0:
        base = (node.module or "").removeprefix(TOP + ".")
    else:
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        up = node.level - 1
        assert up <= len(package), f"{path}: import beyond the repository's package"
        base = ".".join(package[: len(package) - up] + ([node.module] if node.module else []))
    named = [f"{base}.{a.name}" if base else a.name for a in node.names]
    modules = [m for m in named if m in files]
    return modules + ([base] if len(modules) < len(named) and base in files else [])


def import_graph(root: Path = ROOT) -> dict[str, dict[str, int]]:
    """module -> {imported module: line of the first import}, over module- and function-level
    imports. Importing a.b.c also runs a's and a.b's __init__: edges to them too, but to the
    importer's own packages, which Python always initialises before the importer."""
    files = module_files(root)
    graph: dict[str, dict[str, int]] = {name: {} for name in files}
    for name, path in files.items():
        ancestors = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 1)}
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(node, ast.Import | ast.ImportFrom):
                continue
            for target in _imported(name, path, node, files):
                parts = target.split(".")
                parents = {".".join(parts[:i]) for i in range(1, len(parts))} - ancestors
                for t in sorted(parents & files.keys()) + [target]:
                    if t != name:
                        graph[name].setdefault(t, node.lineno)
    return graph


def cycles(graph: dict[str, dict[str, int]]) -> list[tuple[list[str], list[str]]]:
    """Per strongly connected set of modules (Tarjan's algorithm, iterative): one cycle (its
    modules in order, the first repeated at the end) and all the set's modules."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                members = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    members.append(w)
                    if w == v:
                        break
                if len(members) > 1:
                    found.append((_cycle_through(graph, set(members)), sorted(members)))
    return found


def _cycle_through(graph: dict[str, dict[str, int]], members: set[str]) -> list[str]:
    """A shortest cycle through the first of `members` (by name), inside them."""
    first = min(members)
    paths = {first: [first]}
    queue = [first]
    for v in queue:
        for w in sorted(graph[v]):
            if w == first:
                return paths[v] + [first]
            if w in members and w not in paths:
                paths[w] = paths[v] + [w]
                queue.append(w)
    raise AssertionError("a strongly connected set has a cycle through each member")


def _described(graph: dict[str, dict[str, int]], cycle: list[str], members=()) -> str:
    steps = [f"{a} (line {graph[a][b]})" for a, b in zip(cycle, cycle[1:], strict=False)]
    others = sorted(set(members) - set(cycle))
    return " -> ".join(steps + [cycle[-1]]) + (
        f"; tied in too: {', '.join(others)}" if others else ""
    )


def test_sdf_engine_and_node_tree_import_no_circle():
    graph = import_graph()
    found = [_described(graph, c, members) for c, members in cycles(graph)]
    assert not found, "import circles:\n" + "\n".join(found)


def test_the_graph_holds_module_and_function_level_imports():
    graph = import_graph()
    assert "sdf_engine.evaluate" in graph["sdf_engine.bake"]  # from . import bounds, evaluate
    assert "sdf_engine.codegen.layout" in graph["sdf_engine.codegen.packing"]  # from . import
    assert "node_tree.sockets" in graph["node_tree.nodes"]  # from . import sockets
    assert "sdf_engine.registry" in graph["node_tree.to_ir"]  # from ..sdf_engine.registry
    # render_engine imports its heavy modules inside the methods that need them
    assert "sdf_engine.blender.viewport" in graph["sdf_engine.blender.render_engine"]
    assert "node_tree" not in graph["node_tree.nodes"]  # (a package before its own modules)


def test_a_circle_is_named_module_by_module():
    graph = {"a": {"b": 3}, "b": {"c": 5}, "c": {"a": 7, "d": 1}, "d": {}}
    ((cycle, members),) = cycles(graph)
    assert cycle == ["a", "b", "c", "a"] and members == ["a", "b", "c"]
    assert _described(graph, cycle) == "a (line 3) -> b (line 5) -> c (line 7) -> a"
    assert cycles({"a": {"b": 1}, "b": {}}) == []
