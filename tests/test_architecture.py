"""The package's layering, checked from its source: each folder imports only the folders below
it, no import cycles (function-local imports included), no library module imports the command
line, and function-local imports are kept for heavy, optional dependencies (each says why in a
comment)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "planner"

#: The floors, lowest first: a module may import its own floor and those below.
LAYERS = ["errors", "yaml_io", "overrides", "caching", "arrays", "geometry", "spec", "problems",
          "model", "phase", "compath", "step", "results", "certify", "planners", "viz", "sweep", "sim", "bench", "cli"]
#: The upward imports allowed, inside a function: a result's one-line ``.plot()`` delegating
#: to the figures (matplotlib loads on first use; planning never needs it), and ``.verify()``
#: to the certificate, which judges plans from above.
UPWARD_OK = {("planner.results.plan", "planner.viz.plots"),
             ("planner.results.plan", "planner.certify.certificate")}
#: What may be imported inside a function (heavy or optional, loaded on first use).
LAZY_OK = {"matplotlib", "matplotlib.pyplot", "cvxpy", "casadi", "scipy", "scipy.integrate",
           "scipy.optimize", "jsonschema", "dask", "distributed", "pyarrow", "pyarrow.parquet",
           "pandas", "tqdm", "qpsolvers"}


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).with_suffix("")
        parts = [p for p in rel.parts if p != "__init__"]
        yield path, ".".join(["planner", *parts]), path.name == "__init__.py"


def _imports(path: Path, name: str, is_package: bool):
    """(imported planner module, line, inside a function) for every import in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if is_package else name.rpartition(".")[0]
    out = []

    def visit(node, local):
        for child in ast.iter_child_nodes(node):
            inner = local or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[:len(base) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                targets = [target] if child.module else [f"{target}.{a.name}" for a in child.names]
                out.extend((t, child.lineno, local) for t in targets)
            elif isinstance(child, ast.Import):
                out.extend((a.name, child.lineno, local) for a in child.names)
            visit(child, inner)

    visit(tree, False)
    return out


def _floor(module: str) -> int | None:
    parts = module.split(".")
    if parts[0] != "planner" or len(parts) < 2:
        return None
    return LAYERS.index(parts[1]) if parts[1] in LAYERS else None


MODULES = list(_modules())


@pytest.mark.parametrize("path,name,is_package", MODULES, ids=[m[1] for m in MODULES])
def test_each_module_imports_only_its_floor_and_below(path, name, is_package):
    own = _floor(name)
    if own is None:          # planner/__init__.py and __main__.py sit above everything
        return
    for target, line, _local in _imports(path, name, is_package):
        floor = _floor(target)
        if (name, target) in UPWARD_OK:
            continue
        assert floor is None or floor <= own, (
            f"{name}:{line} imports {target} ({LAYERS[floor]} is above {LAYERS[own]})")


@pytest.mark.parametrize("path,name,is_package", MODULES, ids=[m[1] for m in MODULES])
def test_function_local_imports_are_heavy_optional_dependencies(path, name, is_package):
    lines = path.read_text(encoding="utf-8").splitlines()
    for target, line, local in _imports(path, name, is_package):
        if not local:
            continue
        ok = target.split(".")[0] != "planner" and target in LAZY_OK
        said = "#" in lines[line - 1] or (line >= 2 and lines[line - 2].strip().startswith("#"))
        assert ok or (target.startswith("planner.") and said), (
            f"{name}:{line} imports {target} inside a function")


def _import_graph(local: bool) -> dict[str, set[str]]:
    """Every planner module -> the planner modules it imports (a name imported from a package
    counts as its ``__init__``); with ``local``, imports inside functions count too."""
    names = {m[1] for m in MODULES} | {"planner"}
    graph: dict[str, set[str]] = {}
    for path, name, is_package in MODULES:
        deps = set()
        for target, _line, inside in _imports(path, name, is_package):
            if inside and not local:
                continue
            while target and target not in names:
                target = target.rpartition(".")[0]
            if target and target != name:
                deps.add(target)
        graph[name] = deps
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of ``graph`` with more than one module (Tarjan's),
    each sorted; a module importing itself counts as well."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def connect(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for dep in sorted(graph.get(node, ())):
            if dep not in index:
                connect(dep)
                low[node] = min(low[node], low[dep])
            elif dep in on_stack:
                low[node] = min(low[node], index[dep])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1 or node in graph.get(node, ()):
                out.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            connect(node)
    return out


def test_the_cycle_finder_finds_cycles():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": {"e"}, "f": set()}
    assert sorted(_cycles(graph)) == [["a", "b", "c"], ["e"]]
    assert _cycles({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []


def test_no_import_cycles_function_local_imports_included():
    """A function-local import hides a circle from the interpreter, not from the design: the
    graph of every import, wherever it stands, has no cycle."""
    cycles = _cycles(_import_graph(local=True))
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


PACKAGES = sorted(p for p in PACKAGE.rglob("__init__.py") if "__pycache__" not in p.parts)


@pytest.mark.parametrize("init", PACKAGES, ids=[str(p.parent.relative_to(PACKAGE.parent))
                                                for p in PACKAGES])
def test_each_room_says_what_it_holds_and_what_it_may_import(init):
    """Each package's ``__init__`` docstring names its modules and what the room may import, so
    that the room for a change is found from the folder names and these docstrings alone."""
    doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))) or ""
    assert "may import" in doc, f"{init}: say what the room may import"
    modules = sorted(p.stem for p in init.parent.glob("*.py")
                     if p.stem not in ("__init__", "__main__"))
    missing = [m for m in modules if m not in doc]
    if init.parent != PACKAGE:      # the top names its rooms, not its few loose modules
        assert not missing, f"{init}: the docstring does not name {missing}"


#: Most lines of one source file.
MAX_LINES = 600
#: The files still over it, each to be split (a ratchet: the list only shrinks; a file that
#: got under the limit must leave it).
STILL_LONG: set[str] = set()


def test_no_source_file_is_over_600_lines():
    lines = {str(p.relative_to(PACKAGE.parent)): len(p.read_text(encoding="utf-8").splitlines())
             for p in PACKAGE.rglob("*.py")}
    long = {name for name, n in lines.items() if n > MAX_LINES}
    assert long <= STILL_LONG, f"over {MAX_LINES} lines: {sorted(long - STILL_LONG)}: split them"
    assert STILL_LONG <= long, f"under {MAX_LINES} lines now: {sorted(STILL_LONG - long)}: " \
                               "take them off STILL_LONG"
