"""The package's imports (docs/decisions.md, "Imports"): the module-level imports between bedload
modules form no cycle (``TYPE_CHECKING`` blocks excluded; ``from package import submodule``
counts as an import of the submodule), and a bedload module is imported inside a function only
by the command line and the package facades (``LAZY_IMPORTERS``)."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

LAZY_IMPORTERS = frozenset({"bedload.cli", "bedload", "bedload.upscaling"})
"""The modules that may import bedload modules inside functions: the command line (``bedload
--help`` and each command's start-up import only what that command needs) and the two package
facades, whose ``__init__`` every import of one of their submodules runs (``bedload.open_run``
and ``bedload.upscale`` leave h5py's run-file reader and the upscaling pipeline, with xarray
and scipy.stats, to their first call)."""


def module_paths() -> dict[str, Path]:
    names = {}
    for path in SRC.rglob("*.py"):
        parts = path.relative_to(SRC).with_suffix("").parts
        names[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return names


def targets(node: ast.Import | ast.ImportFrom, module: str, path: Path,
            names: dict[str, Path]) -> set[str]:
    """The bedload modules an import statement of ``module`` (file ``path``) imports."""
    if isinstance(node, ast.Import):
        return {a.name for a in node.names if a.name in names}
    base = node.module or ""
    if node.level:  # relative: from the module's package, one level up per extra dot
        package = module.split(".")[: None if path.name == "__init__.py" else -1]
        base = ".".join(package[: len(package) - node.level + 1] + ([base] if base else []))
    if not base.startswith("bedload"):
        return set()
    found = set()
    for alias in node.names:
        sub = f"{base}.{alias.name}"
        found.add(sub if sub in names else base)
    return {t for t in found if t in names}


def imports(module: str, path: Path, names: dict[str, Path]) -> tuple[set[str], list[tuple[int, str]]]:
    """The bedload modules ``module`` imports at its top level, and ``(line, module)`` of each
    bedload module it imports inside a function."""
    top: set[str] = set()
    inside: list[tuple[int, str]] = []

    def visit(body: list[ast.stmt], in_function: bool) -> None:
        for node in body:
            if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
                continue
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                found = targets(node, module, path, names) - {module}
                if in_function:
                    inside.extend((node.lineno, t) for t in sorted(found))
                else:
                    top.update(found)
                continue
            nested = in_function or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.ExceptHandler | ast.match_case):
                    visit(child.body, nested)
            for field in ("body", "orelse", "finalbody"):
                block = getattr(node, field, None)
                if isinstance(block, list) and all(isinstance(s, ast.stmt) for s in block):
                    visit(block, nested)

    visit(ast.parse(path.read_text()).body, False)
    return top, inside


def module_graph(names: dict[str, Path] | None = None) -> dict[str, set[str]]:
    names = names or module_paths()
    return {name: imports(name, path, names)[0] for name, path in names.items()}


def lazy_imports(names: dict[str, Path] | None = None) -> list[str]:
    """``path:line: module`` of every function-level import of a bedload module outside
    ``LAZY_IMPORTERS``."""
    names = names or module_paths()
    found = []
    for name, path in sorted(names.items()):
        if name not in LAZY_IMPORTERS:
            found += [f"{path.relative_to(SRC)}:{line}: {target}"
                      for line, target in imports(name, path, names)[1]]
    return found


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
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
            connect(v)
    return found


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_import_reader_sees_top_level_and_function_level_imports(tmp_path):
    package = tmp_path / "bedload"
    (package / "sub").mkdir(parents=True)
    for name in ("__init__.py", "low.py", "sub/__init__.py", "sub/leaf.py"):
        (package / name).write_text("")
    (package / "high.py").write_text(
        "from typing import TYPE_CHECKING\n"
        "from bedload.sub import leaf\n"
        "if TYPE_CHECKING:\n    from bedload import low\n"
        "def f():\n    try:\n        from .low import x\n    except ImportError:\n        pass\n"
        "class C:\n    def g(self):\n        import bedload.sub\n")
    names = {"bedload": package / "__init__.py", "bedload.low": package / "low.py",
             "bedload.high": package / "high.py", "bedload.sub": package / "sub/__init__.py",
             "bedload.sub.leaf": package / "sub/leaf.py"}
    top, inside = imports("bedload.high", names["bedload.high"], names)
    assert top == {"bedload.sub.leaf"}
    assert inside == [(7, "bedload.low"), (12, "bedload.sub")]


def test_no_import_cycles():
    graph = module_graph()
    assert "bedload.scenes.bedload_couette" in graph and graph["bedload.config"]
    assert cycles(graph) == []


def test_bedload_modules_are_imported_inside_functions_only_by_the_lazy_importers():
    names = module_paths()
    assert set(LAZY_IMPORTERS) <= set(names)
    assert lazy_imports(names) == []
