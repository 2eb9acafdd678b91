"""Layering: ``adeptsim.report`` and ``adeptsim.plot`` only read artefacts.

Every module of the two packages is parsed (not imported) and walked: none may import the
dynamics, the stages, the FE model, the store, the pipeline's run functions or the studies'
execution modules, nor call a function that computes a stage (``simulate``, ``obtain``,
``run_stage``, ``evaluate`` ...).  Reading artefacts (``adeptsim.artifacts``) and the pure
helpers of the study modules (labels, the Pareto front, table readers) stay allowed.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "adeptsim"
LAYERS = ("report", "plot")
#: Modules (and their submodules) report/ and plot/ must not import.
FORBIDDEN_MODULES = ("adeptsim.dynamics", "adeptsim.stages", "adeptsim.fe", "adeptsim.store",
                     "adeptsim.study.evaluate", "adeptsim.study.optimize_run", "adeptsim.study.optimize_cluster",
                     "adeptsim.study.sweep", "adeptsim.study.sweep_cluster", "adeptsim.study.reproduce")
#: Names that run a stage or a study: never imported from any adeptsim module, never called.
FORBIDDEN_NAMES = ("simulate", "simulate_cycle", "obtain", "run_stage", "run_for_cli", "Context", "evaluate",
                   "evaluate_many", "evaluate_references", "execute", "execute_all", "execute_study", "run_trials",
                   "run_sweep", "replay", "sensitivity_curves", "run_case")


def _modules():
    for layer in LAYERS:
        yield from sorted((SRC / layer).rglob("*.py"))


def _absolute(mod: Path, node: ast.ImportFrom) -> str:
    """The absolute module name of a ``from ... import`` in ``mod``."""
    if node.level == 0:
        return node.module or ""
    pkg = list(mod.relative_to(SRC.parent).with_suffix("").parts)[:-1]
    base = pkg[: len(pkg) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _forbidden(name: str) -> bool:
    return any(name == m or name.startswith(m + ".") for m in FORBIDDEN_MODULES)


def violations(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    out = []
    for node in ast.walk(tree):
        where = f"{path.relative_to(SRC.parent)}:{getattr(node, 'lineno', 0)}"
        if isinstance(node, ast.Import):
            out += [f"{where}: import {a.name}" for a in node.names if _forbidden(a.name)]
        elif isinstance(node, ast.ImportFrom):
            mod = _absolute(path, node)
            if _forbidden(mod):
                out.append(f"{where}: from {mod} import ...")
                continue
            for a in node.names:
                full = f"{mod}.{a.name}"
                if _forbidden(full) or (mod.startswith("adeptsim") and a.name in FORBIDDEN_NAMES):
                    out.append(f"{where}: from {mod} import {a.name} ({full})")
        elif isinstance(node, ast.Call):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
            if name in FORBIDDEN_NAMES:
                out.append(f"{where}: calls {name}()")
    return out


@pytest.mark.parametrize("path", list(_modules()), ids=lambda p: str(p.relative_to(SRC)))
def test_report_and_plot_only_read_artefacts(path):
    assert violations(path) == []


def test_the_walk_catches_each_kind_of_violation(tmp_path):
    """The checker itself: an import of the dynamics, a relative import of the store, a pipeline
    run function, a call of simulate through an attribute; a reader of artefacts passes."""
    pkg = tmp_path / "adeptsim" / "report"
    pkg.mkdir(parents=True)
    bad = pkg / "bad.py"
    bad.write_text("import adeptsim.dynamics.simulate\n"
                   "from ..store import link_view\n"
                   "from ..pipeline import run_stage\n"
                   "from .. import stages\n"
                   "def f(m, case):\n"
                   "    return m.simulate(case)\n")
    good = pkg / "good.py"
    good.write_text("from ..artifacts import read_artifact\nfrom .index import build_index\n"
                    "def f(p):\n    return read_artifact(p)\n")
    globals()["SRC"], old = tmp_path / "adeptsim", SRC
    try:
        found = violations(bad)
        assert violations(good) == []
    finally:
        globals()["SRC"] = old
    assert len(found) == 5, found
    assert any("adeptsim.dynamics.simulate" in v for v in found)
    assert any("adeptsim.store" in v for v in found)
    assert any("run_stage" in v for v in found)
    assert any("adeptsim.stages" in v for v in found)
    assert any("calls simulate()" in v for v in found)
