"""The package's import graph has no cycle, neither at module level nor hidden in a function.

The graph is read from the source (the AST of every ``pdnet/**/*.py`` and ``mdparams/**/*.py``), not
by importing anything: an edge A -> B for every ``import`` of B in A, plus an edge to each package
above B that is not above A (importing ``pdnet.x.y`` runs ``pdnet/x/__init__.py`` first). A name
imported from a package (``from pdnet import Simulation``) counts as an import of the module that
defines it: a submodule of that name, or the module named in the package's lazy ``_LAZY`` table.

Run as a script to print every cycle of both graphs: ``python tests/pdnet/test_imports.py``.
"""
from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("pdnet", "mdparams")


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            mods[".".join(parts)] = path
    return mods


def _lazy_table(tree: ast.Module) -> dict[str, str]:
    """``_LAZY = {"Name": ("module", "attr"), ...}`` of a package's __init__ (the names it loads on use)."""
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "_LAZY" for t in node.targets):
            table = ast.literal_eval(node.value)
            return {name: mod for name, (mod, _attr) in table.items()}
    return {}


def _imports(tree: ast.Module, module: str, is_package: bool, module_level: bool):
    """(imported module, line) for each import in ``tree``; only the top-level statements (those that
    run when the module is imported, ``if``/``try`` blocks included) when ``module_level``."""
    if module_level:
        nodes, stack = [], list(tree.body)
        while stack:
            node = stack.pop()
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                if isinstance(node, ast.ClassDef):      # a class body runs at import
                    stack.extend(node.body)
                continue
            nodes.append(node)
            stack.extend(ast.iter_child_nodes(node))
    else:
        nodes = list(ast.walk(tree))
    here = module.split(".") if is_package else module.split(".")[:-1]
    for node in nodes:
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, None, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for alias in node.names:
                yield target, alias.name, node.lineno


def import_graph(module_level: bool) -> dict[str, dict[str, int]]:
    """{module: {imported module: line}} over the modules of PACKAGES."""
    mods = _modules()
    trees = {m: ast.parse(p.read_text(), str(p)) for m, p in mods.items()}
    lazy = {m: _lazy_table(t) for m, t in trees.items() if mods[m].name == "__init__.py"}
    graph: dict[str, dict[str, int]] = {m: {} for m in mods}
    for m, tree in trees.items():
        is_pkg = mods[m].name == "__init__.py"
        own = {".".join(m.split(".")[:k]) for k in range(1, len(m.split(".")) + 1)}
        for target, name, line in _imports(tree, m, is_pkg, module_level):
            if target.split(".")[0] not in PACKAGES:
                continue
            if name is not None and f"{target}.{name}" in mods:
                target = f"{target}.{name}"
            elif name is not None and name in lazy.get(target, {}):
                target = lazy[target][name]
            parts = target.split(".")
            for k in range(1, len(parts) + 1):
                dep = ".".join(parts[:k])
                if dep in mods and dep not in own and dep != m:
                    graph[m].setdefault(dep, line)
    return graph


def cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in graph:
        if v not in index:
            visit(v)
    return out


def _describe(graph, comp) -> str:
    inside = set(comp)
    edges = [f"{a} -> {b} (line {line})" for a in comp for b, line in sorted(graph[a].items()) if b in inside]
    return "; ".join(edges)


def test_graph_sees_the_package():
    """The reader finds the modules and their edges (a check that cannot pass on an empty graph)."""
    g = import_graph(module_level=True)
    assert "pdnet.solver" in g and "pdnet.io.hdf5" in g
    assert "pdnet.bonds" in g["pdnet.solver"]                     # from .bonds import ...
    full = import_graph(module_level=False)
    assert "pdnet.io.hdf5" in full["pdnet.solver"]                # a function-level import is seen
    assert cycles({"a": {"b": 1}, "b": {"a": 2}, "c": {}}) == [["a", "b"]]


def test_no_import_cycle_at_module_level():
    g = import_graph(module_level=True)
    found = cycles(g)
    assert not found, "import cycles: " + " | ".join(_describe(g, c) for c in found)


def test_no_cycle_hidden_in_a_function():
    """With the function-level imports counted too there is still no cycle: a lazy import is there
    to keep a heavy dependency off ``pdnet --help``, never to break a cycle."""
    g = import_graph(module_level=False)
    found = cycles(g)
    assert not found, "import cycles through function-level imports: " + " | ".join(_describe(g, c) for c in found)


if __name__ == "__main__":
    for level, name in ((True, "module-level imports"), (False, "all imports, function-level included")):
        g = import_graph(module_level=level)
        found = cycles(g)
        print(f"{name}: {sum(map(len, g.values()))} edges among {len(g)} modules, {len(found)} cycle(s)")
        for c in found:
            print("  ", _describe(g, c))
