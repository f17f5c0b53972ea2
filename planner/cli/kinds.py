"""The kinds of file the commands read and write, told apart by their top-level keys: a problem
spec, a plan.json, a sim.json, a compare.json and a sweep file. A command given a file of
another kind says what the file is and which commands read it (one line, exit 2), instead of
judging it as the kind it wanted ("schema_version: unknown key")."""

from __future__ import annotations

from collections.abc import Mapping

#: A spec's sections (two of them and no ``footholds`` make a spec).
SPEC_KEYS = ("terrain", "robot", "com_path", "gait")
#: The keys every plan.json has (a spec has none of ``footholds`` and ``steps``).
PLAN_KEYS = ("status", "com_path", "footholds", "steps")
#: A sweep file's keys (:mod:`planner.sweep.spec`): some of them, ``vary`` or ``cases`` among.
SWEEP_KEYS = ("base", "vary", "cases", "summary", "name", "simulate")

#: Per kind: what it is, and which commands read it.
KINDS = {
    "spec": ("a problem spec", "a problem spec is read by planner solve, compare, animate, "
             "simulate and sweep"),
    "plan": ("a plan.json (written by planner solve)",
             "a plan.json is read by planner verify, export, view and simulate"),
    "sim": ("a sim.json (written by planner simulate)", "a sim.json is read by planner view"),
    "compare": ("a compare.json (written by planner compare)",
                "no command reads it: it is compare's report (its figure compare.png)"),
    "sweep": ("a sweep file", "a sweep file is read by planner sweep"),
}


def kind_of(data) -> str | None:
    """The kind (a key of :data:`KINDS`) of a mapping read from a file, or None."""
    if not isinstance(data, Mapping):
        return None
    if all(key in data for key in PLAN_KEYS):
        return "plan"
    if "engine" in data and "reached_goal" in data:
        return "sim"
    if "rows" in data and "best" in data and "problem" in data:
        return "compare"
    if sum(key in data for key in SPEC_KEYS) >= 2 and "footholds" not in data:
        return "spec"
    if data and all(key in SWEEP_KEYS for key in data) and ("vary" in data or "cases" in data):
        return "sweep"
    return None


def wrong_kind(path, kind: str, wanted: str) -> str:
    """The line for ``path``, a file of ``kind``, given where ``wanted`` was."""
    what, readers = KINDS[kind]
    return f"{path} is {what}, not {wanted}; {readers}"
