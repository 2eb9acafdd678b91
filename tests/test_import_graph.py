"""The packages of adeptsim import each other without a cycle.

Every import counts, at module level and inside functions (a function-level import is there
to keep a start lean, never to hide a cycle).  A package is a subpackage or top-level module
of ``adeptsim`` (``adeptsim.spec``, ``adeptsim.dynamics``, ``adeptsim.store``); imports within
one package are not edges.  The test fails naming one cycle, so it can fail: the graph of the
code before ``spec`` became a package had spec -> study -> spec, store <-> pipeline and
report <-> plot.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "src" / "adeptsim"


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(name: str) -> bool:
    rel = Path(*name.split(".")[1:])
    return (ROOT / rel).with_suffix(".py").is_file() or (ROOT / rel / "__init__.py").is_file()


def _targets(node: ast.AST, module: str, is_package: bool) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    assert isinstance(node, ast.ImportFrom)
    if node.level:
        base = module.split(".") if is_package else module.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        mod = ".".join(base + ([node.module] if node.module else []))
    else:
        mod = node.module or ""
    # `from adeptsim import kinematics` imports the module adeptsim.kinematics
    return [f"{mod}.{a.name}" if _is_module(f"{mod}.{a.name}") else mod for a in node.names]


def _package(name: str) -> str:
    return ".".join(name.split(".")[:2])


def package_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """package -> the packages it imports (any import, anywhere in its modules)."""
    graph: dict[str, set[str]] = {}
    for path in root.rglob("*.py"):
        module = _module_name(path)
        src = _package(module)
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for t in _targets(node, module, path.name == "__init__.py"):
                    if t.startswith("adeptsim.") and _package(t) != src:
                        graph.setdefault(src, set()).add(_package(t))
                    elif t == "adeptsim" and src != "adeptsim":
                        graph.setdefault(src, set()).add("adeptsim")
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes (first = last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def test_the_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_import_cycle_between_packages():
    graph = package_graph()
    assert "adeptsim.spec" in graph and "adeptsim.dynamics" in graph  # the walk sees the code
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle between packages: " + " -> ".join(cycle)


@pytest.mark.parametrize("core", ["adeptsim.path", "adeptsim.profile", "adeptsim.model", "adeptsim.dynamics",
                                  "adeptsim.fe", "adeptsim.kinematics", "adeptsim.trajectory", "adeptsim.spectral"])
def test_the_core_imports_nothing_above_it(core):
    above = {"adeptsim.spec", "adeptsim.stages", "adeptsim.store", "adeptsim.pipeline", "adeptsim.study",
             "adeptsim.report", "adeptsim.plot", "adeptsim.cli", "adeptsim.artifacts", "adeptsim.binding"}
    graph = package_graph()
    assert not graph.get(core, set()) & above, f"{core} imports {sorted(graph[core] & above)}"
