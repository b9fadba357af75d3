"""The harness's layering, read from the sources (python_harness/unstick) and held against the
layer table and the module table of docs/architecture.md ("Harness"), so that neither the code
nor the document can drift from the other.

Every import counts: module-level, inside a function, under ``if TYPE_CHECKING:``, in a class
body or a ``try``. Between the package's own modules an import must point down the layer
table (to a lower layer, or inside its own table entry), and the imports must form no circle.
Inside a function only the heavy third-party modules that the document names may be imported
(the lazy allow-list); a project module is imported at module level or through one of the
three registries (python-can style tables of modules loaded by name: the API names of
``unstick``, the transports of ``unstick.backends`` and the subcommands of
``unstick.cli.parser``), whose string entries are read as imports too. Every module imports
alone in a fresh interpreter and loads none of the heavy third-party modules there. The
module table's job descriptions name only what their modules hold (each backticked Python
name occurs in the module's source).
"""

from __future__ import annotations

import ast
import importlib.util
import itertools
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "python_harness" / "unstick"
DOC = REPO / "docs" / "architecture.md"
#: The dynamic import sites, python-can style tables of modules loaded by name: (the module that
#: loads, the module that holds the table, the table's name). Their entries are read as imports.
REGISTRIES = (
    ("unstick", "unstick", "_API"),  # the Python API's names, loaded when first used
    ("unstick.backends", "unstick.backends.base", "BACKENDS"),  # the transports
    ("unstick.cli.parser", "unstick.cli.parser", "COMMANDS"),  # the subcommands
)
#: Heavy third-party packages no module may load when it is imported (checked in a fresh
#: interpreter); python-can and cantools are allowed only under unstick.can and the CAN
#: backends, which the registry loads when a CAN transport runs.
HEAVY = ("matplotlib", "PIL", "pandas", "pyarrow", "distributed", "dask", "scipy")
CAN_HEAVY = ("can", "cantools")
CAN_MODULES = ("unstick.can", "unstick.backends.can", "unstick.backends.pil")


# ---- the sources ------------------------------------------------------------------------------
def source_modules(root: Path = SRC) -> dict[str, Path]:
    """Dotted name -> file of every Python source module of the package."""
    found = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


@dataclass(frozen=True)
class Import:
    """One import statement (or registry entry): who imports what, where and how."""

    source: str
    target: str
    line: int
    lazy: bool  # inside a function body
    type_only: bool  # under ``if TYPE_CHECKING:``

    def __str__(self) -> str:
        how = " (in a function)" if self.lazy else " (TYPE_CHECKING)" if self.type_only else ""
        return f"{self.source}:{self.line} imports {self.target}{how}"


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


class _Reader(ast.NodeVisitor):
    """Every import of one module's AST, with the context it stands in."""

    def __init__(self, module: str, is_pkg: bool, known: set[str]) -> None:
        self.module, self.known = module, known
        self.package = module if is_pkg else module.rpartition(".")[0]
        self.lazy = 0
        self.type_only = 0
        self.imports: list[Import] = []
        self.dynamic: list[tuple[int, str]] = []

    def _add(self, target: str, node: ast.stmt) -> None:
        self.imports.append(
            Import(self.module, target, node.lineno, self.lazy > 0, self.type_only > 0)
        )

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self._add(alias.name, node)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        base = node.module or ""
        if node.level:
            parts = self.package.split(".")
            up = parts[: len(parts) - (node.level - 1)]
            base = ".".join([*up, base] if base else up)
        for alias in node.names:
            sub = f"{base}.{alias.name}"
            self._add(sub if sub in self.known else base, node)

    def _function(self, node: ast.AST) -> None:
        self.lazy += 1
        self.generic_visit(node)
        self.lazy -= 1

    visit_FunctionDef = visit_AsyncFunctionDef = visit_Lambda = _function

    def visit_If(self, node: ast.If) -> None:
        if _is_type_checking(node.test):
            self.type_only += 1
            for stmt in node.body:
                self.visit(stmt)
            self.type_only -= 1
            for stmt in node.orelse:
                self.visit(stmt)
        else:
            self.generic_visit(node)

    def visit_Call(self, node: ast.Call) -> None:
        fn = node.func
        name = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
        if name in ("import_module", "__import__"):
            self.dynamic.append((node.lineno, ast.unparse(node)))
        self.generic_visit(node)


def read_imports(
    module: str, text: str, is_pkg: bool, known: set[str]
) -> tuple[list[Import], list[tuple[int, str]]]:
    """The imports of one module's source, and its dynamic import calls (line, code)."""
    reader = _Reader(module, is_pkg, known)
    reader.visit(ast.parse(text))
    return reader.imports, reader.dynamic


def _registry_targets(modules: dict[str, Path], holder: str, name: str) -> list[str]:
    """The module names in a registry's table (a dict literal of tuples of strings, the module
    first)."""
    tree = ast.parse(modules[holder].read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        targets = [node.target] if isinstance(node, ast.AnnAssign) else getattr(node, "targets", [])
        if any(isinstance(t, ast.Name) and t.id == name for t in targets):
            table = ast.literal_eval(node.value)  # type: ignore[attr-defined]
            return sorted({entry[0] for entry in table.values()})
    raise AssertionError(f"{holder} has no {name} table")


@dataclass
class Graph:
    modules: dict[str, Path]
    imports: list[Import]  # between project modules (registry entries included)
    lazy_third_party: list[Import]
    dynamic: dict[str, list[tuple[int, str]]]

    def edges(self) -> dict[str, set[str]]:
        out: dict[str, set[str]] = {m: set() for m in self.modules}
        for imp in self.imports:
            if imp.target in self.modules and imp.target != imp.source:
                out[imp.source].add(imp.target)
        return out


def _is_project(name: str) -> bool:
    return name == "unstick" or name.startswith("unstick.")


def import_graph(root: Path = SRC) -> Graph:
    modules = source_modules(root)
    known = set(modules) | set(extension_modules())
    imports: list[Import] = []
    lazy: list[Import] = []
    dynamic: dict[str, list[tuple[int, str]]] = {}
    for name, path in modules.items():
        found, calls = read_imports(
            name, path.read_text(encoding="utf-8"), path.name == "__init__.py", known
        )
        imports += [i for i in found if _is_project(i.target)]
        lazy += [i for i in found if i.lazy and not _is_project(i.target)]
        if calls:
            dynamic[name] = calls
    for site, holder, table in REGISTRIES:
        if site in modules and holder in modules:
            targets = _registry_targets(modules, holder, table)
            imports += [Import(site, t, 0, True, False) for t in targets]
    return Graph(modules, imports, lazy, dynamic)


def extension_modules() -> list[str]:
    """The compiled cffi modules the package build installs (no Python source)."""
    return [
        "unstick._controller_double",
        "unstick._controller_float",
        "unstick._ecu_node",
        "unstick._baselines_double",
        "unstick._baselines_float",
        "unstick._cmaster",
    ]


# ---- the document -----------------------------------------------------------------------------
def _table_after(marker: str) -> list[list[str]]:
    """The cells of the first markdown table after ``<!-- marker -->`` in docs/architecture.md."""
    text = DOC.read_text(encoding="utf-8")
    start = text.index(f"<!-- {marker} -->")
    rows = []
    for line in text[start:].splitlines()[1:]:
        if not line.startswith("|"):
            if rows:
                break
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not set(cells[0]) <= set("-: "):
            rows.append(cells)
    return rows[1:]  # without the header


def _names(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


def _entry_prefix(name: str) -> str:
    """A table entry as a module-name prefix: ``cosim/`` -> unstick.cosim, ``runs.py`` ->
    unstick.runs, ``__init__.py`` -> unstick, ``_ecu_node`` -> unstick._ecu_node."""
    if name == "__init__.py":
        return "unstick"
    return "unstick." + name.removesuffix("/").removesuffix(".py").replace("/", ".")


def layer_table() -> dict[str, int]:
    """Table entry (a module-name prefix) -> layer, from docs/architecture.md."""
    table: dict[str, int] = {}
    for cells in _table_after("layers"):
        for name in _names(cells[1]):
            prefix = _entry_prefix(name)
            assert prefix not in table, f"{name} stands twice in the layer table"
            table[prefix] = int(cells[0])
    assert table, "docs/architecture.md has no layer table"
    return table


def module_table() -> dict[str, str]:
    """Source file (relative to python_harness/unstick) -> job, from docs/architecture.md."""
    return {_names(cells[0])[0]: cells[1] for cells in _table_after("modules")}


def lazy_allow_list() -> set[str]:
    text = DOC.read_text(encoding="utf-8")
    line = text[text.index("<!-- lazy -->") :].splitlines()[1]
    return set(_names(line))


def entry_of(module: str, table: dict[str, int]) -> str:
    """The table entry a module belongs to: its longest prefix among the entries."""
    if module == "unstick" and module in table:
        return module  # the package's own __init__.py: not the prefix of every module
    parts = module.split(".")
    for i in range(len(parts), 1, -1):
        prefix = ".".join(parts[:i])
        if prefix in table:
            return prefix
    raise AssertionError(f"{module} is in no entry of the layer table")


def upward(graph: Graph, table: dict[str, int]) -> list[str]:
    """Every import that does not point down the layer table."""
    bad = []
    for imp in graph.imports:
        if imp.target not in graph.modules and imp.target not in extension_modules():
            continue
        src, dst = entry_of(imp.source, table), entry_of(imp.target, table)
        if src != dst and table[dst] >= table[src]:
            bad.append(f"{imp} (layer {table[src]} -> {table[dst]})")
    return bad


def circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected set of more than one module (Tarjan), as one circle through it."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            scc = []
            while True:
                w = stack.pop()
                on.discard(w)
                scc.append(w)
                if w == v:
                    break
            if len(scc) > 1:
                found.append(_cycle_through(sorted(scc), edges))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def _cycle_through(scc: list[str], edges: dict[str, set[str]]) -> list[str]:
    """A shortest circle from the first module of ``scc`` back to itself (breadth first)."""
    start, members = scc[0], set(scc)
    paths = {start: [start]}
    queue = [start]
    while queue:
        v = queue.pop(0)
        for w in sorted(edges[v] & members):
            if w == start:
                return [*paths[v], start]
            if w not in paths:
                paths[w] = [*paths[v], w]
                queue.append(w)
    return scc


def _describe(cycle: list[str], graph: Graph) -> str:
    hops = []
    for a, b in itertools.pairwise(cycle):
        how = [i for i in graph.imports if i.source == a and i.target == b]
        hops.append(str(how[0]) if how else f"{a} imports {b}")
    return "import circle " + " -> ".join(cycle) + ":\n    " + "\n    ".join(hops)


# ---- the reader itself --------------------------------------------------------------------------
SAMPLE = """
from __future__ import annotations
import os
from typing import TYPE_CHECKING
from . import low
from .low import thing
if TYPE_CHECKING:
    from unstick.high import Hint
try:
    import unstick.optional
except ImportError:
    pass
class C:
    from unstick import other
def f():
    import matplotlib
    from unstick.late import x
    return importlib.import_module("unstick.hidden")
"""


def test_the_reader_sees_every_kind_of_import() -> None:
    known = {"unstick.pkg.low", "unstick.other"}
    found, dynamic = read_imports("unstick.pkg.mod", SAMPLE, False, known)
    got = {(i.target, i.lazy, i.type_only) for i in found}
    assert got == {
        ("__future__", False, False),
        ("os", False, False),
        ("typing", False, False),
        ("unstick.pkg.low", False, False),  # ``from . import low``: the submodule
        ("unstick.high", False, True),
        ("unstick.optional", False, False),
        ("unstick.other", False, False),  # ``from unstick import other``: the submodule
        ("matplotlib", True, False),
        ("unstick.late", True, False),
    }
    assert [line for line, _code in dynamic] == [18]


def test_the_circle_finder_finds_a_circle_and_only_circles() -> None:
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"d"}}
    assert circles(edges) == [["a", "b", "c", "a"]]
    assert circles({"a": {"b"}, "b": set()}) == []


# ---- the package against the document -----------------------------------------------------------
def test_the_layer_table_places_every_module_and_names_no_other() -> None:
    graph, table = import_graph(), layer_table()
    for module in graph.modules:
        entry_of(module, table)  # raises for a module outside every entry
    used = {entry_of(m, table) for m in [*graph.modules, *extension_modules()]}
    assert set(table) == used, f"entries naming no module: {sorted(set(table) - used)}"
    for name in extension_modules():
        assert importlib.util.find_spec(name) is not None, f"{name} is not installed"


def test_the_module_table_is_the_list_of_source_files() -> None:
    files = {p.relative_to(SRC).as_posix() for p in source_modules().values()}
    documented = module_table()
    assert sorted(set(documented) - files) == [], "documented modules that do not exist"
    assert sorted(files - set(documented)) == [], "modules docs/architecture.md leaves out"
    assert all(job for job in documented.values())


#: A backticked Python name in a job description, optionally called: ``accepts(impulse, ...)``.
_IDENT = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)(\(.*\))?")


def stale_names(table: dict[str, str], root: Path = SRC) -> list[str]:
    """Backticked Python names of the module table's job descriptions that their module's
    own source (a package's face: its ``__init__.py``, which imports what it shows) does not
    contain as a word."""
    stale = []
    for rel, job in table.items():
        text = (root / rel).read_text(encoding="utf-8")
        for cell_name in _names(job):
            match = _IDENT.fullmatch(cell_name)
            if match and not re.search(rf"\b{re.escape(match.group(1))}\b", text):
                stale.append(f"{rel}: `{cell_name}`")
    return stale


def test_the_module_table_names_what_its_modules_hold() -> None:
    assert stale_names(module_table()) == [], "names docs/architecture.md gives that are gone"
    # the check sees a name that is not there
    assert stale_names({"actuator.py": "`accepts(impulse)` and `no_such_function`"}) == [
        "actuator.py: `no_such_function`"
    ]


def test_every_import_points_down_the_layer_table() -> None:
    bad = upward(import_graph(), layer_table())
    assert not bad, "\n".join(bad)


def test_no_import_circle_among_the_project_modules() -> None:
    graph = import_graph()
    found = circles(graph.edges())
    assert not found, "\n".join(_describe(c, graph) for c in found)


def test_only_heavy_third_party_modules_are_imported_in_functions() -> None:
    graph = import_graph()
    allowed = lazy_allow_list()
    assert allowed, "docs/architecture.md names no lazy allow-list"
    project = [i for i in graph.imports if i.lazy and i.line]  # registry entries have no line
    other = [i for i in graph.lazy_third_party if i.target.split(".")[0] not in allowed]
    assert not project + other, "\n".join(map(str, project + other))


def test_the_registries_are_the_only_dynamic_imports() -> None:
    graph = import_graph()
    sites = {site for site, _holder, _table in REGISTRIES}
    stray = {m: calls for m, calls in graph.dynamic.items() if m not in sites}
    assert not stray, stray
    for site, holder, table in REGISTRIES:
        assert len(graph.dynamic.get(site, [])) == 1, site
        targets = _registry_targets(graph.modules, holder, table)
        assert targets and set(targets) <= set(graph.modules), (table, targets)


def test_the_installed_package_is_this_source_tree() -> None:
    """The probes below import the installed package: it must hold these modules."""
    import unstick

    installed = source_modules(Path(unstick.__file__).resolve().parent)
    assert sorted(installed) == sorted(source_modules())


_PROBE = (
    "import importlib, sys; importlib.import_module(sys.argv[1]); "
    "print(sorted({m.split('.')[0] for m in sys.modules}))"
)


@pytest.mark.parametrize("name", sorted(m for m in source_modules() if not m.endswith("__main__")))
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
    loaded = set(ast.literal_eval(r.stdout.strip().splitlines()[-1]))
    assert not loaded & set(HEAVY), f"{name} loads {sorted(loaded & set(HEAVY))}"
    if not any(name == m or name.startswith(m + ".") for m in CAN_MODULES):
        assert not loaded & set(CAN_HEAVY), f"{name} loads {sorted(loaded & set(CAN_HEAVY))}"
