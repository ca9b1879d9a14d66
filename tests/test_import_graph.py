"""No import circle in landlab_avalanche: the modules' imports, at module level and inside functions, form no cycle.

Edges are the explicit imports of each module (``import``/``from ... import`` in
the .py files, Python-level imports in the .pyx kernels; ``cimport`` is resolved
at compile time and is left out).  A package's ``__init__`` runs before any of
its modules, but that implicit edge is not a choice a module makes and is left
out too: a cycle here is two modules that each ask for the other.
"""
import ast
import pathlib
import re

PACKAGE = pathlib.Path(__file__).resolve().parent.parent / "landlab_avalanche"
NAME = PACKAGE.name


def _module_name(path):
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _resolve(module, is_package, level, target):
    """The absolute name of a relative import ``level`` dots up from ``module`` (its package if ``is_package``)."""
    base = module.split(".") if is_package else module.split(".")[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([target] if target else []))


def _known(name, modules):
    """The longest prefix of ``name`` that is a module of the package (``from .io import recorder``: io.recorder)."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def import_graph():
    """{module: set of package modules it imports}, from the sources."""
    files = {_module_name(p): p for p in [*PACKAGE.rglob("*.py"), *PACKAGE.rglob("*.pyx")] if "build" not in p.parts}
    graph = {}
    for module, path in files.items():
        is_package = path.name == "__init__.py"
        targets = set()
        if path.suffix == ".py":
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.ImportFrom):
                    base = (_resolve(module, is_package, node.level, node.module) if node.level
                            else node.module or "")
                    for alias in node.names:
                        targets.add(_known(f"{base}.{alias.name}", files) or _known(base, files))
                elif isinstance(node, ast.Import):
                    for alias in node.names:
                        targets.add(_known(alias.name, files))
        else:
            for level, target, names in re.findall(r"^\s*from (\.+)([\w.]*) import ([\w, ()]+)", path.read_text(),
                                                   flags=re.M):
                base = _resolve(module, is_package, len(level), target)
                for alias in re.findall(r"\w+", names):
                    targets.add(_known(f"{base}.{alias}", files) or _known(base, files))
        graph[module] = {t for t in targets if t and t != module and t.startswith(NAME)}
    return graph


def cycles(graph):
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_graph_sees_the_imports_it_should():
    graph = import_graph()
    assert "landlab_avalanche.parameters" in graph["landlab_avalanche.config"]
    assert "landlab_avalanche.runs" in graph["landlab_avalanche.cli"]
    assert "landlab_avalanche.physics.earth_pressure" in graph["landlab_avalanche.numerics.exchange"]  # a .pyx
    # and a cycle, when there is one
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_circle_in_the_package():
    assert cycles(import_graph()) == []
