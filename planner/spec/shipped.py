"""The problems shipped with the package (``planner problems``; ``planner solve NAME``).

They are package data (``planner/problems/*.yaml``), so they resolve by name after any install,
editable or not, from any working directory. ``problems/`` at the repository's top is a link to
the same folder.
"""

from __future__ import annotations

import os
from pathlib import Path

PROBLEMS_DIR = Path(__file__).resolve().parent.parent / "problems"


def shipped_problems() -> dict[str, Path]:
    """Name -> file of every shipped problem, sorted by name."""
    return {p.stem: p for p in sorted(PROBLEMS_DIR.glob("*.yaml"))}


def shipped_problem(name: str) -> Path:
    """The file of the shipped problem ``name`` (``KeyError`` when there is none)."""
    return shipped_problems()[name]


def resolve_spec(spec: str | os.PathLike) -> str | os.PathLike:
    """A spec argument as given: an existing path stays a path; otherwise the name of a shipped
    problem (with or without ``.yaml``) becomes its file; anything else is returned unchanged,
    for the loader to report as a missing file."""
    if isinstance(spec, (str, os.PathLike)) and not Path(spec).exists():
        name = Path(spec).name
        stem = name[:-5] if name.endswith(".yaml") else name
        if str(spec) in (name,) or str(spec) == f"{stem}.yaml":
            problems = shipped_problems()
            if stem in problems:
                return problems[stem]
    return spec
