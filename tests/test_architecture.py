"""The package's layering, checked from its source: each folder imports only the folders below
it, no import cycles, no library module imports the command line, and function-local imports
are kept for heavy, optional dependencies (each says why in a comment)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "planner"

#: The floors, lowest first: a module may import its own floor and those below.
LAYERS = ["errors", "caching", "arrays", "geometry", "spec", "model", "phase", "compath", "step",
          "results", "certify", "planners", "viz", "sweep", "bench_ds", "bench",
          "cli"]
#: The upward imports allowed, inside a function: a result's one-line ``.plot()`` delegating
#: to the figures (matplotlib loads on first use; planning never needs it), and ``.verify()``
#: to the certificate, which judges plans from above.
UPWARD_OK = {("planner.results.plan", "planner.viz.plots"),
             ("planner.results.plan", "planner.certify.certificate")}
#: What may be imported inside a function (heavy or optional, loaded on first use).
LAZY_OK = {"matplotlib", "matplotlib.pyplot", "cvxpy", "casadi", "scipy", "scipy.integrate",
           "scipy.optimize", "jsonschema", "dask", "distributed", "pyarrow", "pyarrow.parquet",
           "pandas"}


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


def test_no_import_cycles():
    graph: dict[str, set[str]] = {}
    names = {m[1] for m in MODULES}
    for path, name, is_package in MODULES:
        deps = set()
        for target, _line, local in _imports(path, name, is_package):
            if local:
                continue
            while target and target not in names:
                target = target.rpartition(".")[0]
            if target and target != name and target != "planner":
                deps.add(target)
        graph[name] = deps
    state: dict[str, int] = {}

    def visit(node, stack):
        state[node] = 1
        for dep in graph.get(node, ()):
            if state.get(dep) == 1:
                cycle = stack[stack.index(dep):] + [dep]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep, stack + [dep])
        state[node] = 2

    for node in graph:
        if node not in state:
            visit(node, [node])
