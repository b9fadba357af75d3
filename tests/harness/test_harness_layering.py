"""The package's house: cli → (report, plots, compare) → master → backends → (can, plant,
controller), with the data modules (scenario, result) and the leaves (errors, fmu, outputs,
progress) below; comparisons (``unstick.compare``) are a room of their own above the master.

Read from the installed sources: every module-level import (not inside a function, not under
``if TYPE_CHECKING:``) between unstick modules must go down the layers (or stay inside one
layer), the import graph must have no circle, every module must import on its own in a fresh
interpreter, and nothing at the master's layer or below may load matplotlib.
"""

from __future__ import annotations

import ast
import importlib.util
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest
import unstick

#: Layer of every module (by name or package prefix); higher layers may import lower ones.
LAYERS: dict[str, int] = {
    "unstick.cli": 6,
    "unstick.report": 5,
    "unstick.plots": 5,
    "unstick.compare": 5,
    "unstick.sweep": 5,
    "unstick.master": 4,
    "unstick.event_master": 4,
    "unstick.backends": 3,
    "unstick.can": 2,
    "unstick.plant": 2,
    "unstick.controller": 2,
    "unstick.pil": 2,
    "unstick.result": 1,
    "unstick.scenario": 1,
    "unstick.errors": 0,
    "unstick.fmu": 0,
    "unstick.outputs": 0,
    "unstick.progress": 0,
}
#: A module not named above sits with the lowest peers (can, plant, controller).
DEFAULT_LAYER = 2
MASTER = LAYERS["unstick.master"]


def layer(module: str) -> int:
    parts = module.split(".")
    for i in range(len(parts), 1, -1):
        found = LAYERS.get(".".join(parts[:i]))
        if found is not None:
            return found
    return DEFAULT_LAYER


def modules() -> list[str]:
    """Every Python-source module of the installed package (compiled extensions excluded)."""
    names = ["unstick"]
    for info in pkgutil.walk_packages(unstick.__path__, "unstick."):
        spec = importlib.util.find_spec(info.name)
        if spec is not None and spec.origin is not None and spec.origin.endswith(".py"):
            names.append(info.name)
    return sorted(names)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _top_level_imports(body: list[ast.stmt], module: str, is_pkg: bool) -> set[str]:
    """unstick modules imported when ``module`` is imported (function bodies and ``if
    TYPE_CHECKING:`` excluded). ``from pkg import sub`` of a submodule is an import of
    ``pkg.sub`` only."""
    found: set[str] = set()
    package = module if is_pkg else module.rpartition(".")[0]
    for node in body:
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                up = parts[: len(parts) - (node.level - 1)]
                base = ".".join([*up, base] if base else up)
            for a in node.names:
                sub = f"{base}.{a.name}"
                found.add(sub if _is_pkg(base) and importlib.util.find_spec(sub) else base)
        elif isinstance(node, ast.If):
            if not _is_type_checking(node.test):
                found |= _top_level_imports(node.body, module, is_pkg)
            found |= _top_level_imports(node.orelse, module, is_pkg)
        elif isinstance(node, ast.Try):
            for stmts in (node.body, node.orelse, node.finalbody, *(h.body for h in node.handlers)):
                found |= _top_level_imports(stmts, module, is_pkg)
        elif isinstance(node, ast.ClassDef | ast.With):
            found |= _top_level_imports(node.body, module, is_pkg)
    return {m for m in found if m == "unstick" or m.startswith("unstick.")}


def _is_pkg(name: str) -> bool:
    if not (name == "unstick" or name.startswith("unstick.")):
        return False
    spec = importlib.util.find_spec(name)
    return spec is not None and spec.submodule_search_locations is not None


def import_graph() -> dict[str, set[str]]:
    graph = {}
    for name in modules():
        spec = importlib.util.find_spec(name)
        assert spec is not None and spec.origin is not None
        tree = ast.parse(Path(spec.origin).read_text(encoding="utf-8"))
        graph[name] = _top_level_imports(tree.body, name, _is_pkg(name)) - {name}
    return graph


def test_the_layering_finds_the_modules_and_their_imports() -> None:
    graph = import_graph()
    assert {"unstick.cli", "unstick.master", "unstick.result", "unstick.backends.sil"} <= set(graph)
    assert "unstick.result" in graph["unstick.master"]
    assert "unstick.backends" in graph["unstick.master"]
    assert "unstick.plant" not in graph["unstick.scenario"]  # function-level only


def test_module_level_imports_go_down_the_layers() -> None:
    bad = []
    for mod, deps in import_graph().items():
        for dep in deps:
            if dep == "unstick" or mod == "unstick":
                continue  # the package itself: checked below
            if layer(dep) > layer(mod):
                bad.append(f"{mod} (layer {layer(mod)}) imports {dep} (layer {layer(dep)})")
    assert not bad, "\n".join(bad)


def test_the_package_itself_imports_only_the_data_and_leaf_modules() -> None:
    deps = import_graph()["unstick"]
    assert deps and all(layer(d) <= LAYERS["unstick.scenario"] for d in deps), deps


def test_no_import_circle() -> None:
    graph = import_graph()
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for dep in graph.get(node, ()):
            if dep == "unstick":
                continue
            if state.get(dep) == 1:
                cycle = [*path[path.index(dep) :], dep] if dep in path else [node, dep]
                raise AssertionError("import circle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep, [*path, dep])
        state[node] = 2

    for name in graph:
        if name not in state:
            visit(name, [name])


_PROBE = (
    "import importlib, sys; importlib.import_module(sys.argv[1]); "
    "print(sorted(m for m in sys.modules if m == 'matplotlib' or m.startswith('unstick')))"
)


@pytest.mark.parametrize("name", modules())
def test_imports_alone_in_a_fresh_interpreter(name: str, tmp_path: Path) -> None:
    r = subprocess.run(
        [sys.executable, "-c", _PROBE, name],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    loaded = ast.literal_eval(r.stdout.strip().splitlines()[-1])
    if layer(name) <= MASTER and name != "unstick.cli":
        assert "matplotlib" not in loaded, f"{name} loads matplotlib"
