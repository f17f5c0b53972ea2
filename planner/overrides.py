"""Spec overrides from the command line: ``planner solve SPEC --set solver.planner=dp``.

:func:`apply_overrides` edits the raw spec mapping (as read from the YAML file, before any
validation) with ``KEY=VALUE`` items: ``KEY`` is a dotted path of mapping keys, each optionally
followed by list indices (``gait.apex_velocity``, ``com_path.waypoints[1].z``,
``terrain.points[0]``), ``VALUE`` is one YAML value read by the spec file's own safe loader
(:mod:`planner.yaml_io`), so that the same refusals apply: ``010`` (octal in YAML 1.1),
base-60 numbers, merge keys, aliases that expand too far, integers of thousands of digits.

A missing (or empty, null) mapping on the way is created, so that ``solver.planner=dp`` works on
a spec without a ``solver`` section; the last key may be new. Whether a key is allowed is the
loader's business: the mapping is then validated like a file, unknown keys included. A path that
runs through a value that is not a mapping (a number, a list without an index), or an index
past a list's end, is a :class:`~planner.errors.SpecError` naming the dotted key.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping, Sequence
from typing import Any

import yaml

from .errors import SpecError
from .yaml_io import MAX_FILE_BYTES, one_line, parse_text, printable, yaml_error_message

__all__ = ["apply_overrides", "apply_values", "parse_override", "parse_value", "OVERRIDE_HELP"]

#: How a ``--set`` item is written (shown in messages and ``--help``).
OVERRIDE_HELP = ("KEY=VALUE, a dotted spec key and a YAML value, e.g. solver.planner=dp, "
                 "gait.apex_velocity=[0.7,1.3], robot.friction=null, "
                 "com_path.waypoints[0].z=1.0")

#: One key of a dotted path: a name, then any number of ``[index]``.
_PART = re.compile(r"^(?P<key>[A-Za-z0-9_-]+)(?P<indices>(?:\[[0-9]+\])*)$")
_INDEX = re.compile(r"\[([0-9]+)\]")


def _short(text: str, limit: int = 40) -> str:
    """``text`` quoted and escaped for a message, cut to about ``limit`` characters."""
    text = printable(text)
    return repr(text if len(text) <= limit else text[:limit - 3] + "...")


def _bad_item(item: str, what: str) -> SpecError:
    return SpecError(f"{_short(item)} {what}; write {OVERRIDE_HELP}", field="--set")


def _error(key: str, message: str, source: str = "--set") -> SpecError:
    """An error about the override of ``key``: ``SOURCE: KEY: message`` (``--set`` by
    default)."""
    return SpecError(message, source=source, field=key)


def parse_key(key: str, item: str | None = None) -> list[str | int]:
    """The steps of a dotted key: mapping keys (str) and list indices (int).

    ``com_path.waypoints[1].z`` -> ``["com_path", "waypoints", 1, "z"]``.
    """
    item = key if item is None else item
    if not key:
        raise _bad_item(item, "has an empty key")
    steps: list[str | int] = []
    for part in key.split("."):
        match = _PART.match(part)
        if match is None:
            what = ("has an empty part in its key (two dots, or a dot at an end)" if not part
                    else f"has the key part {printable(part)!r}, which is not a name (letters, "
                         "digits, _ and -) with optional [index]")
            raise _bad_item(item, what)
        steps.append(match["key"])
        steps.extend(int(i) for i in _INDEX.findall(match["indices"]))
    return steps


def parse_value(text: str, key: str) -> Any:
    """One YAML value (a scalar, ``[a, b]``, ``{k: v}``) read with the spec file's loader and
    its refusals; the error names ``key``."""
    def fail(message: str, cause: BaseException | None = None):
        raise _error(key, f"value {_short(text)}: {message}") from cause

    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        fail(f"over the {MAX_FILE_BYTES} byte limit of a spec; a value is short")
    try:
        return parse_text(text)
    except yaml.MarkedYAMLError as exc:
        fail(yaml_error_message(exc, "", "value", "write the values out",
                                "quote a text value, write a list as [a, b]"), exc)
    except (yaml.YAMLError, RecursionError, UnicodeError) as exc:
        fail(f"not a valid YAML value ({one_line(exc)}); fix it", exc)


def parse_override(item: str) -> tuple[str, list[str | int], Any]:
    """``KEY=VALUE`` -> (the dotted key as written, its steps, the parsed value).

    Raises
    ------
    SpecError
        No ``=``, an empty or malformed key (field ``--set``), or a value the loader refuses
        (field: the key).
    """
    if not isinstance(item, str):
        raise SpecError(f"expected a KEY=VALUE string, got {type(item).__name__}",
                        field="--set")
    if "=" not in item:
        raise _bad_item(item, "has no '='")
    key, _, text = item.partition("=")
    key = key.strip()
    steps = parse_key(key, item)
    return key, steps, parse_value(text, key)


def _shown(steps: list[str | int]) -> str:
    out = ""
    for s in steps:
        out += f"[{s}]" if isinstance(s, int) else (f".{s}" if out else s)
    return out


def _kind(value: Any) -> str:
    return "null" if value is None else type(value).__name__


def _set(root: dict, steps: list[str | int], value: Any, key: str,
         source: str = "--set") -> None:
    def err(message: str) -> SpecError:
        return _error(key, message, source)

    node: Any = root
    for depth, step in enumerate(steps):
        last = depth == len(steps) - 1
        where = _shown(steps[:depth]) or "the spec"
        if isinstance(step, int):
            if not isinstance(node, list):
                raise err(f"{where} is a {_kind(node)}, not a list, so it has no "
                          f"[{step}]; remove the index")
            if step >= len(node):
                raise err(f"{where} has {len(node)} item(s), so no [{step}]; give "
                          f"an index below {len(node)}")
        elif not isinstance(node, dict):
            fix = ("give an index first, such as " + _shown(steps[:depth] + [0, step])
                   if isinstance(node, list) else f"set {where} itself")
            raise err(f"{where} is a {_kind(node)}, not a mapping, so it has no "
                      f"key {step!r}; {fix}")
        if last:
            node[step] = value
            return
        child = node[step] if isinstance(step, int) or step in node else None
        if child is None:                 # missing or empty: a new mapping (or list: no index)
            if isinstance(steps[depth + 1], int):
                raise err(f"{_shown(steps[:depth + 1])} is missing or null, so it "
                          f"has no [{steps[depth + 1]}]; set the whole list")
            child = {}
        elif isinstance(child, Mapping):  # copied, so that the caller's mapping is unchanged
            child = dict(child)
        elif isinstance(child, (list, tuple)):
            child = list(child)
        node[step] = child
        node = child


def apply_overrides(mapping: Mapping[str, Any] | None, items: Sequence[str]) -> dict[str, Any]:
    """``mapping`` with every ``KEY=VALUE`` of ``items`` applied, in order (a later item wins).

    The input mapping is not changed (the parts on each path are copied). The result is the raw
    spec to validate with :func:`planner.spec.loader.load_problem` (``source=`` the file, so
    that messages still name it).

    Raises
    ------
    SpecError
        A malformed item (field ``--set``), a value the YAML loader refuses, or a path through a
        value that is not a mapping or list (field: the dotted key).
    """
    if mapping is None:
        root: dict[str, Any] = {}
    elif isinstance(mapping, Mapping):
        root = dict(mapping)
    else:
        raise SpecError(f"the spec is a {_kind(mapping)}, not a mapping, so --set cannot "
                        "apply; write a mapping", field="--set")
    for item in items:
        key, steps, value = parse_override(item)
        _set(root, steps, value, key)
    return root


def apply_values(mapping: Mapping[str, Any], values: Mapping[str, Any],
                 source: str) -> dict[str, Any]:
    """``mapping`` with each dotted key of ``values`` set to its value (already parsed, such as
    a sweep file's ``vary`` lists give), in order; like :func:`apply_overrides`, the input is
    not changed and errors name ``source`` and the key."""
    root = dict(mapping)
    for key, value in values.items():
        _set(root, parse_key(key), copy.deepcopy(value), key, source)
    return root
