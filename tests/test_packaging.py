"""The built wheel carries the package data: every shipped problem, the plan and spec schemas, every
module, and the ``planner`` command."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import zipfile
from importlib import metadata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "planner"


def _can_build_here() -> bool:
    """Whether this environment builds the wheel itself: setuptools >= 64 (the build-system
    requirement), and from 70.1 on by itself, before that with ``wheel``."""
    try:
        version = tuple(int(v) for v in metadata.version("setuptools").split(".")[:2])
    except (metadata.PackageNotFoundError, ValueError):
        return False
    return version >= (70, 1) or (version >= (64, 0)
                                  and importlib.util.find_spec("wheel") is not None)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> zipfile.ZipFile:
    """A wheel built from a copy of the source (so no build/ or egg-info lands in the tree)."""
    work = tmp_path_factory.mktemp("wheel")
    src = work / "src"
    shutil.copytree(PACKAGE, src / "planner",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    # Otherwise pip builds in an isolated environment with the build-system requirements.
    flags = ["--no-build-isolation"] if _can_build_here() else []
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", *flags,
                          "-w", str(work / "dist"), str(src)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    built, = (work / "dist").glob("planner-*.whl")
    with zipfile.ZipFile(built) as zf:
        yield zf


@pytest.mark.slow
def test_wheel_holds_every_shipped_problem_and_the_schema(wheel):
    names = set(wheel.namelist())
    problems = sorted(PACKAGE.glob("problems/*.yaml"))
    assert len(problems) >= 10
    missing = [p.name for p in problems if f"planner/problems/{p.name}" not in names]
    assert not missing, f"not in the wheel: {missing}"
    assert "planner/plan.schema.json" in names
    assert wheel.read("planner/spec.schema.json") == (PACKAGE / "spec.schema.json").read_bytes()
    for p in problems:
        assert wheel.read(f"planner/problems/{p.name}") == p.read_bytes()


@pytest.mark.slow
def test_wheel_holds_every_module_and_the_command(wheel):
    names = set(wheel.namelist())
    modules = [str(p.relative_to(ROOT)) for p in PACKAGE.rglob("*.py")
               if "__pycache__" not in p.parts]
    assert not [m for m in modules if m not in names]
    entry_points, = [n for n in names if n.endswith(".dist-info/entry_points.txt")]
    assert "planner = planner.cli.entry:main" in wheel.read(entry_points).decode()
