"""Problem specs: load a YAML file (or a parsed mapping) into frozen, validated dataclasses.

Angles are degrees in YAML and radians in the dataclasses; lengths are metres, velocities m/s.
Every mistake raises :class:`~planner.errors.SpecError` with a one-line message of the form
``FILE: FIELD: what is wrong; how to fix it``. ``docs/spec.md`` lists every field.

The dataclasses live in :mod:`planner.spec.model`, the safe YAML reader in
:mod:`planner.spec.yaml_io`, the per-section checks in :mod:`planner.spec.sections`, the
terrain's forms (points, CSV file, generators) in :mod:`planner.spec.terrain_input`.
"""

from __future__ import annotations

import os
import unicodedata
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import SpecError
from .budget import check_budget
from .fields import SECTIONS
from .model import ComPathSpec, Gait, Problem, Robot, SolverOptions, Waypoint
from .sections import (Checker, check_geometry, kind, parse_com_path, parse_gait, parse_robot,
                       paper_default, parse_solver, show)
from .terrain_input import parse_terrain
from .yaml_io import printable, read_yaml, refused_in_name

__all__ = ["load_problem", "Problem", "Robot", "Waypoint", "ComPathSpec", "Gait", "SolverOptions"]


_TOP_REQUIRED, _TOP_OPTIONAL = SECTIONS["top"].keys


def load_problem(spec: str | os.PathLike | Mapping[str, Any], *,
                 source: str | os.PathLike | None = None, budget: bool = True) -> Problem:
    """Load and validate a problem spec.

    Parameters
    ----------
    spec
        Path to a YAML file (at most 1 MiB), or an already-parsed mapping with the same layout
        (messages then name the source ``<mapping>``).
    source
        With a mapping: the file it was read from (a spec file edited in memory, such as
        ``planner solve --set``). Messages name it, the problem keeps it as ``source``, the
        name defaults to its stem and a ``terrain.csv`` file is beside it, as if the file had
        been loaded.
    budget
        Whether to hold the problem to the solve budget (``solver.work_budget`` and
        ``memory_budget``, :mod:`planner.spec.budget`); False for a problem that is not solved
        but only read back, such as the spec a plan.json carries when it is verified.

    Returns
    -------
    Problem
        The validated problem; angles converted from degrees to radians.

    Raises
    ------
    SpecError
        The spec is unreadable or invalid; the one-line message names the file, the field,
        what is wrong and how to fix it.
    """
    if isinstance(spec, Mapping) and source is not None:
        label = source = os.fspath(source)
        raw, default_name, base = spec, os.fsencode(Path(source).stem).decode("utf-8", "replace"), \
            Path(source).parent
    elif isinstance(spec, Mapping):
        raw, label, source, default_name, base = spec, "<mapping>", None, "problem", None
    elif isinstance(spec, (str, os.PathLike)):
        path = Path(spec)
        label = source = os.fspath(spec)
        # (a file name of bytes that are not UTF-8: those bytes shown as U+FFFD in the name)
        raw = read_yaml(path, label)
        default_name, base = os.fsencode(path.stem).decode("utf-8", "replace"), path.parent
    else:
        raise SpecError(f"expected a path or a mapping, got {type(spec).__name__}; pass the "
                        "spec file's path")
    c = Checker(label)
    if not isinstance(raw, Mapping):
        what = "empty" if raw is None else f"a {kind(raw)}, not a mapping"
        raise c.error(None, f"the spec is {what}; write a mapping with the sections "
                      f"{', '.join(_TOP_REQUIRED)} (and optionally {', '.join(_TOP_OPTIONAL)})")
    top = c.mapping(raw, "", _TOP_REQUIRED, _TOP_OPTIONAL)
    name = top.get("name", default_name)
    if not isinstance(name, str) or not name.strip() or "\n" in name:
        raise c.error("name", f"must be a non-empty one-line string, got {show(name)}")
    bad = refused_in_name(name)
    if bad is not None:
        what = ("an unpaired surrogate" if unicodedata.category(bad) == "Cs" else
                "the control character")
        raise c.error("name", f"holds {what} {printable(bad)}; a name is one line of printable "
                      "text: remove it")
    terrain = parse_terrain(c, top["terrain"], base)
    robot = parse_robot(c, top["robot"])
    com_path = parse_com_path(c, top["com_path"])
    gait = parse_gait(c, top["gait"])
    solver = parse_solver(c, top.get("solver"))
    gait, notes = paper_default(gait, top["gait"], solver)
    check_geometry(c, terrain, robot, com_path, gait, solver)
    problem = Problem(name, terrain, robot, com_path, gait, solver, source, notes)
    if budget:
        check_budget(c, problem)
    return problem
