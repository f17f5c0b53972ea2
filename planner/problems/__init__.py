"""The problems shipped with the package (``planner problems``; ``planner solve NAME``), and
the resolution of a spec argument to its file (a path, or a shipped problem's name).

They are package data (``planner/problems/*.yaml``) beside this module, so they resolve by name after any install,
editable or not, from any working directory. ``problems/`` at the repository's top is a link to
the same folder.

It may import the spec (its did-you-mean) and the rooms below it (PyYAML); never the model or
anything above it.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from ..errors import SpecError, did_you_mean

PROBLEMS_DIR = Path(__file__).resolve().parent
SUFFIX = ".yaml"
#: The sweep files beside the problems (``planner sweep problems/suite.yaml``; the suite's
#: base specs are in ``problems/suite/``): not problems themselves.
SWEEP_FILES = frozenset({"suite", "suite_1000"})


def shipped_problems() -> dict[str, Path]:
    """Name -> file of every shipped problem, sorted by name."""
    return {p.stem: p for p in sorted(PROBLEMS_DIR.glob(f"*{SUFFIX}"))
            if p.stem not in SWEEP_FILES}


def _stem(name: str) -> str:
    return name[:-len(SUFFIX)] if name.endswith(SUFFIX) else name


def shipped_problem(name: str) -> Path:
    """The file of the shipped problem ``name``, with or without ``.yaml``.

    Raises
    ------
    KeyError
        There is no shipped problem of that name.
    """
    return shipped_problems()[_stem(name)]


def _is_file(spec: str | os.PathLike) -> bool:
    try:
        return Path(spec).is_file()
    except (OSError, ValueError):           # a name too long for the file system, a NUL byte
        return False


def _exists(spec: str | os.PathLike) -> bool:
    try:
        return Path(spec).exists()
    except (OSError, ValueError):
        return False


def resolve_spec(spec: str | os.PathLike) -> Path:
    """The spec file a command-line argument names.

    An existing file always wins; otherwise a bare name (no folder part) of a shipped problem,
    with or without ``.yaml``, becomes the shipped file; any other existing path (a folder, a
    device) is returned as given, for the loader to report what is wrong with it.

    Raises
    ------
    SpecError
        ``spec`` is neither an existing path nor the name of a shipped problem; the one-line
        message lists the shipped names.
    """
    path = Path(spec)
    if _is_file(path):
        return path
    text = os.fspath(spec)
    if path.name == text:                   # no folder part: it may be a shipped name
        problems = shipped_problems()
        if _stem(text) in problems:
            return problems[_stem(text)]
    if _exists(path):
        return path
    names = ", ".join(shipped_problems()) or "none"
    near = did_you_mean(_stem(path.name), shipped_problems())
    raise SpecError(f"file not found, and not the name of a shipped problem{near}; give a spec "
                    f"file's path or one of: {names} (see planner problems)", source=text)


@dataclass(frozen=True)
class ShippedProblem:
    """What ``planner problems`` lists of one shipped problem.

    Attributes
    ----------
    key
        The name to give on the command line (the file's stem).
    name
        The spec's ``name`` (the key when the spec has none).
    terrain
        The terrain's kind: its generator's name, or ``N points`` for a polyline of N vertices.
    step_length
        The step window (min, max) [m].
    goal_x
        The goal [m].
    path
        The spec file.
    description
        What it is for: the first sentence of the comment the file starts with (after the
        ``yaml-language-server`` line), or ``""`` without one.
    """

    key: str
    name: str
    terrain: str
    step_length: tuple[float, float]
    goal_x: float
    path: Path
    description: str = ""


def describe(key: str) -> ShippedProblem:
    """The listing entry of shipped problem ``key`` (``KeyError`` when there is none), read
    from its YAML (the shipped specs are valid: their tests load every one)."""
    path = shipped_problem(key)
    text = path.read_text(encoding="utf-8")
    raw = yaml.safe_load(text)
    terrain = raw["terrain"]
    if "generator" in terrain:
        kind = str(terrain["generator"])
    elif "features" in terrain:
        kind = "+".join(str(f["generator"]) for f in terrain["features"])
    elif "csv" in terrain:
        kind = f"csv {terrain['csv']}"
    else:
        kind = f"{len(terrain['points'])} points"
    lo, hi = raw["robot"]["step_length"]
    return ShippedProblem(path.stem, str(raw.get("name", path.stem)), kind, (float(lo), float(hi)),
                          float(raw["gait"]["goal_x"]), path, leading_comment(text))


#: The editor's schema line a spec may start with (``# yaml-language-server: $schema=...``).
MODELINE = "yaml-language-server:"


def leading_comment(text: str) -> str:
    """The first sentence of the comment block ``text`` starts with (its ``#`` lines up to the
    first blank comment line or YAML line), the schema modeline skipped; ``""`` when none."""
    words = []
    for line in text.splitlines():
        body = line.strip()
        if not body.startswith("#"):
            break
        body = body.lstrip("#").strip()
        if body.startswith(MODELINE):
            continue
        if not body:
            if words:
                break
            continue
        words.append(body)
    joined = " ".join(words)
    return re.split(r"(?<=[.!?])\s+(?=[A-Z])", joined, maxsplit=1)[0] if joined else ""
