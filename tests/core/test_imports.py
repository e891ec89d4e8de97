"""No import cycles between the modules of the packages core and app.

The graph is read from the source with ast, not by importing anything: an edge a -> b is an
import of b that runs when a is imported, i.e. at module level (inside a module-level if,
try, with or class body too), not inside a function and not under `if TYPE_CHECKING:`.
`import x.y` is an edge to x.y; `from x import y` is an edge to x.y when that is a module
(a submodule imported by name), else to x. A package's __init__ is a module of its own,
reached by importing a name from the package; the parent packages Python initialises on
the way to a submodule are not edges (they are being imported already, or will be whole
before the submodule is used).
"""

from __future__ import annotations

import ast
from collections import deque
from pathlib import Path

from tests.conftest import ROOT

PACKAGES = ("core", "app")

Edges = dict[str, dict[str, list[str]]]  # module -> imported module -> where ("path:line")


def module_names(root: Path, packages=PACKAGES) -> dict[str, Path]:
    """Every module of `packages` under `root`: its dotted name (a package's __init__ under
    the package's name) and its file."""
    found = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


def _type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def module_level_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    """The imports that run when the module is imported."""
    out: list[ast.Import | ast.ImportFrom] = []

    def visit(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, ast.Import | ast.ImportFrom):
                out.append(node)
            elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue  # runs when called, not when imported
            elif isinstance(node, ast.If) and _type_checking(node.test):
                visit(node.orelse)  # the body is for the type checker only
            else:
                for field in ("body", "orelse", "finalbody"):
                    visit(getattr(node, field, []))
                for handler in getattr(node, "handlers", []):
                    visit(handler.body)
                for case in getattr(node, "cases", []):
                    visit(case.body)

    visit(tree.body)
    return out


def _known(name: str, modules) -> str | None:
    """`name` if it is a module of the project, else its longest prefix that is (a name
    imported from a namespace folder), else None (not the project's)."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in modules:
            return candidate
        parts.pop()
    return None


def every_import(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    """Every import of the module, those inside functions and for the type checker too."""
    return [n for n in ast.walk(tree) if isinstance(n, ast.Import | ast.ImportFrom)]


def import_graph(root: Path = ROOT, packages=PACKAGES, deferred: bool = False) -> Edges:
    """Module -> the modules it imports (module level; with `deferred`, every import)."""
    modules = module_names(root, packages)
    graph: Edges = {m: {} for m in modules}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        where = f"{path.relative_to(root)}:"
        for node in every_import(tree) if deferred else module_level_imports(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [_known(a.name, modules) for a in node.names]
            else:
                if node.level:  # relative: from the module's package, one level up per extra dot
                    package = name.split(".") if is_package else name.split(".")[:-1]
                    base = package[: len(package) - (node.level - 1)]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module or ""
                for a in node.names:
                    sub = f"{source}.{a.name}"
                    targets.append(sub if sub in modules else _known(source, modules))
            for t in targets:
                if t is None or t == name:
                    continue
                at = graph[name].setdefault(t, [])
                if f"{where}{node.lineno}" not in at:  # once for `from x import a, b`
                    at.append(f"{where}{node.lineno}")
    return graph


def strongly_connected(graph: Edges) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:  # recursive: the graph is a few hundred modules deep at most
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def cycles_of(graph: Edges, component: list[str]) -> list[list[str]]:
    """A shortest cycle through each module of a component (without repeats), as chains
    that end where they start."""
    inside = set(component)
    chains: list[list[str]] = []
    seen: set[frozenset[tuple[str, str]]] = set()
    for start in component:
        back = {start: start}
        queue = deque([start])
        chain = None
        while queue and chain is None:
            v = queue.popleft()
            for w in sorted(graph[v]):
                if w not in inside:
                    continue
                if w == start:
                    chain = [v]
                    while chain[-1] != start:
                        chain.append(back[chain[-1]])
                    chain = [start, *reversed(chain[:-1]), start]
                    break
                if w not in back:
                    back[w] = v
                    queue.append(w)
        if chain is None:
            continue
        key = frozenset(zip(chain, chain[1:]))
        if key not in seen:
            seen.add(key)
            chains.append(chain)
    return chains


def describe(graph: Edges, components: list[list[str]]) -> str:
    lines = []
    for component in components:
        lines.append(f"{len(component)} modules import each other: {', '.join(component)}")
        for chain in cycles_of(graph, component):
            lines.append("  " + " -> ".join(chain))
            for a, b in zip(chain, chain[1:]):
                lines.append(f"      {a} -> {b}: {', '.join(graph[a][b])}")
    return "\n".join(lines)


def test_core_and_app_have_no_import_cycle():
    graph = import_graph()
    assert "core.transition" in graph and "app.cli" in graph  # the graph covers both packages
    components = strongly_connected(graph)
    assert not components, "import cycles:\n" + describe(graph, components)


def test_no_knot_is_tied_by_an_import_inside_a_function_either():
    """The knots this test was written for (app.cli and its commands, the database and its
    search and graph, the graph and the join) were cycles closed by imports inside
    functions or under TYPE_CHECKING: a module that needs another's names that late still
    leans on it. Lazy imports stay (the CLI's commands, the editor), without a cycle."""
    graph = import_graph(deferred=True)
    components = strongly_connected(graph)
    assert not components, "import cycles through imports inside functions:\n" + describe(graph, components)


# --- the checker, on a package written for it ------------------------------------------


def write_package(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


ACYCLIC = {
    "pkg/__init__.py": "from .a import A\n",
    "pkg/a.py": "from . import b\nfrom .sub import c\nA = 1\n",
    "pkg/b.py": (
        "from __future__ import annotations\n"
        "import os\n"
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n"
        "    from pkg.a import A\n"  # for the type checker only
        "def late():\n"
        "    from pkg import a\n"  # when called
        "    return a\n"
    ),
    "pkg/sub/__init__.py": "",
    "pkg/sub/c.py": "import pkg.b\nfrom .. import b as bb\n",
}


def test_the_checker_finds_no_cycle_where_there_is_none(tmp_path):
    write_package(tmp_path, ACYCLIC)
    graph = import_graph(tmp_path, ("pkg",))
    assert graph == {
        "pkg": {"pkg.a": ["pkg/__init__.py:1"]},
        "pkg.a": {"pkg.b": ["pkg/a.py:1"], "pkg.sub.c": ["pkg/a.py:2"]},
        "pkg.b": {},
        "pkg.sub": {},
        "pkg.sub.c": {"pkg.b": ["pkg/sub/c.py:1", "pkg/sub/c.py:2"]},
    }
    assert strongly_connected(graph) == []


def test_the_checker_finds_a_cycle_and_says_where(tmp_path):
    files = dict(ACYCLIC)
    # b imports a name of the package's __init__, which imports a, which imports b
    files["pkg/b.py"] = "try:\n    from pkg import A\nexcept ImportError:\n    A = None\n"
    files["pkg/sub/d.py"] = "from . import e\n"
    files["pkg/sub/e.py"] = "if True:\n    from pkg.sub.d import *\n"
    write_package(tmp_path, files)
    graph = import_graph(tmp_path, ("pkg",))
    components = strongly_connected(graph)
    assert components == [["pkg", "pkg.a", "pkg.b", "pkg.sub.c"], ["pkg.sub.d", "pkg.sub.e"]]
    text = describe(graph, components)
    assert "  pkg -> pkg.a -> pkg.b -> pkg\n" in text
    assert "  pkg.sub.c -> pkg.b -> pkg -> pkg.a -> pkg.sub.c\n" in text
    assert "  pkg.sub.d -> pkg.sub.e -> pkg.sub.d\n" in text
    assert "pkg.b -> pkg: pkg/b.py:2" in text


def test_the_strict_checker_counts_imports_inside_functions(tmp_path):
    # ACYCLIC's b imports a inside a function and for the type checker: a knot only then
    write_package(tmp_path, ACYCLIC)
    graph = import_graph(tmp_path, ("pkg",), deferred=True)
    assert graph["pkg.b"] == {"pkg.a": ["pkg/b.py:5", "pkg/b.py:7"]}
    assert strongly_connected(graph) == [["pkg.a", "pkg.b", "pkg.sub.c"]]  # a -> b -> a, a -> c -> b
