"""The package's import graph (read with ast, nothing imported) has no cycle, and `import arso` stays light."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "python" / "arso"



def _is_type_checking(node: ast.If) -> bool:
    return isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"


def _imports(path: Path) -> set[str]:
    """The arso modules that ``path`` imports (relative or absolute), TYPE_CHECKING blocks excepted."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                continue
            if isinstance(child, ast.ImportFrom):
                module = child.module or ""
                if child.level == 1:
                    base = [module] if module else [alias.name for alias in child.names]
                    found.update(m.split(".")[0] for m in base)
                elif module == "arso":
                    found.update(alias.name for alias in child.names)
                elif module.startswith("arso."):
                    found.add(module.split(".")[1])
            elif isinstance(child, ast.Import):
                found.update(alias.name.split(".")[1] for alias in child.names if alias.name.startswith("arso."))
            elif isinstance(child, ast.Call) and getattr(child.func, "attr", "") == "import_module":
                arg = child.args[0] if child.args else None
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str) and arg.value.startswith("arso."):
                    found.add(arg.value.split(".")[1])
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8")))
    modules = {p.stem for p in PACKAGE.glob("*.py")} | {p.name for p in PACKAGE.iterdir() if p.is_dir()}
    return {m for m in found if m in modules and m != path.stem}


def import_graph() -> dict[str, set[str]]:
    """Module -> the modules it imports, over python/arso (the package __init__ and the
    deprecated aliases excepted: they only re-export)."""
    from arso._deprecated import RENAMED

    graph = {}
    for path in PACKAGE.glob("*.py"):
        if path.stem in ("__init__", "__main__") or path.stem in RENAMED:
            continue
        graph[path.stem] = _imports(path)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a path ``[a, b, ..., a]``, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)) is not None:
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)) is not None:
            return found
    return None


def test_no_import_cycle() -> None:
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_the_graph_sees_relative_absolute_and_lazy_imports() -> None:
    graph = import_graph()
    assert "observer_design" in graph["designs"] and "export" in graph["observer_design"]
    assert "runtime" in graph["export"] and "designs" not in graph["export"]
    assert "_common" in graph["runtime"]
    assert "plotting" in graph["paper"]  # imported inside a function


def test_import_arso_leaves_the_slow_scipy_modules_for_later() -> None:
    """``scipy.signal`` pulls in ``scipy.stats`` (about 1 s); only the functions that filter import it."""
    import subprocess
    import sys

    code = "import sys, arso; print(sorted(m for m in ('scipy.signal', 'scipy.stats', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out
