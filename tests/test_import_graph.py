"""The import graph of src/syntrack: no cycles, the plant side never imports the controllers, and
no module takes another's private names.

Every `import` and `from ... import` of every module counts, at module level or inside a
function (a lazy import is still a dependency), relative imports resolved. `from pkg import
name` depends on the submodule pkg.name where there is one, else on pkg itself.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = "syntrack"
PLANT_SIDE = ("sensors", "models", "robot", "actuators", "disturbances", "mujoco_plant")
CONTROLLERS = f"{PACKAGE}.controllers"


def module_files(src: Path = SRC) -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package under src."""
    out = {}
    for path in sorted((src / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _imported(node: ast.AST, module: str, is_package: bool, modules) -> set[str]:
    """The package's modules that one import statement of `module` depends on."""
    def known(name: str) -> str | None:  # name, or its longest prefix that is a module
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    if isinstance(node, ast.Import):
        found = {known(alias.name) for alias in node.names}
    else:
        base = node.module or ""
        if node.level:
            anchor = module.split(".")
            anchor = anchor[:len(anchor) - node.level + (1 if is_package else 0)]
            base = ".".join([*anchor, *([base] if base else [])])
        found = {f"{base}.{a.name}" if f"{base}.{a.name}" in modules else known(base)
                 for a in node.names}
    return {m for m in found if m is not None and m != module}


def import_graph(src: Path = SRC) -> dict[str, set[str]]:
    """module -> the package's modules it imports (anywhere in its code)."""
    files = module_files(src)
    graph = {}
    for module, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        graph[module] = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                graph[module] |= _imported(node, module, path.name == "__init__.py", files)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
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
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def reachable(graph: dict[str, set[str]], start: str) -> dict[str, str]:
    """Every module that start imports, directly or not -> the module that imports it."""
    via, todo = {}, [start]
    while todo:
        v = todo.pop()
        for w in sorted(graph.get(v, ())):
            if w not in via and w != start:
                via[w] = v
                todo.append(w)
    return via


def test_the_cycle_finder_finds_cycles():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"d", "f"}, "f": {"e"},
             "g": {"g", "a"}}
    assert cycles(graph) == [["a", "b", "c"], ["e", "f"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
    assert reachable(graph, "e") == {"d": "e", "f": "e"}


def test_the_graph_reads_every_kind_of_import(tmp_path):
    pkg = tmp_path / PACKAGE
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from syntrack.sub import b\n")
    (pkg / "sub" / "__init__.py").write_text("from .b import x\n")
    (pkg / "sub" / "b.py").write_text("import syntrack.a\nfrom .. import c\nx = 1\n")
    (pkg / "c.py").write_text("from syntrack.sub.b import x\nfrom syntrack import sub\n")
    assert import_graph(tmp_path) == {
        "syntrack": set(), "syntrack.a": {"syntrack.sub.b"}, "syntrack.c": {"syntrack.sub.b",
                                                                           "syntrack.sub"},
        "syntrack.sub": {"syntrack.sub.b"}, "syntrack.sub.b": {"syntrack.a", "syntrack.c"}}
    assert cycles(import_graph(tmp_path)) == [["syntrack.a", "syntrack.c", "syntrack.sub",
                                               "syntrack.sub.b"]]


def test_no_import_cycles():
    graph = import_graph()
    assert len(graph) > 50 and f"{PACKAGE}.simulate" in graph
    found = cycles(graph)
    assert not found, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in found)


def test_the_plant_side_never_imports_the_controllers():
    graph = import_graph()
    problems = []
    for name in PLANT_SIDE:
        module = f"{PACKAGE}.{name}"
        assert module in graph
        via = reachable(graph, module)
        for target in sorted(via):
            if target == CONTROLLERS or target.startswith(CONTROLLERS + "."):
                chain = [target]
                while chain[-1] != module:
                    chain.append(via[chain[-1]])
                problems.append(" -> ".join(reversed(chain)))
    assert not problems, "the plant side imports the controllers:\n" + "\n".join(problems)


def test_no_module_imports_another_modules_private_names():
    taken = []
    for module, path in module_files().items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith(
                    PACKAGE)):
                taken += [f"{module}: {a.name} from {node.module}" for a in node.names
                          if a.name.startswith("_") and not a.name.startswith("__")]
    assert not taken, "private names imported:\n" + "\n".join(taken)
