"""Sweep files: a base problem spec and the overrides of every run (``planner sweep``).

A sweep file is YAML::

    base: ../problems/rough.yaml      # a spec file (relative to this file), a shipped problem
                                      # name, or an inline spec mapping
    vary:                             # the cross product of these lists; keys are dotted paths
      gait.apex_velocity: [0.6, 0.8, 1.0]
      solver.planner: [greedy, dp]
    cases:                            # optional: an explicit list of override mappings, crossed
      - {terrain.seed: 1}             # with vary; a case may name its own base
      - {base: suite/block.yaml, terrain.height: 0.1}
    summary: {metric: total_cost, group_by: [solver.planner]}   # optional
    simulate: {robot: point, replan: [true, false]}             # optional: planner.sweep.simulate

Every run is identified by its values (the varied keys and their values, ``base`` included when
it varies): ``run_id`` is a hash of them, so a re-run of the same file recognises its finished
runs. Runs are generated lazily (a sweep may hold millions); the spec of a run is built only
when it is submitted (:func:`run_spec`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path
from typing import Any

from ..errors import SpecError
from ..overrides import apply_values, parse_key
from ..problems import resolve_spec
from ..yaml_io import printable, read_yaml
from .simulate import SIM_METRICS, is_simulate_key, parse_simulate

__all__ = ["Sweep", "Run", "Base", "load_sweep", "run_spec", "spec_hash", "MAX_RUNS",
           "METRICS"]

#: The most runs one sweep file may expand to (a cross product grows fast; split bigger studies):
#: resuming holds every finished row (about 1.4 kB each).
MAX_RUNS = 2_000_000
#: The row fields a summary can plot against the varied keys.
METRICS = ("total_cost", "steps", "seconds", "mean_speed", "length")

_TOP = ("base", "vary", "cases", "summary", "name", "simulate")


@dataclass(frozen=True)
class Base:
    """A base spec: its raw mapping (before validation) and the name messages give it."""

    label: str                       # the file (as found), or the sweep file's field
    mapping: Mapping[str, Any]


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its index in the sweep, its values and its base."""

    index: int
    values: dict[str, Any]           # dotted key -> value ("base" too when it varies)
    base: str                        # the key of its base in Sweep.bases

    @cached_property
    def run_id(self) -> str:
        return run_id(self.values)

    @property
    def overrides(self) -> dict[str, Any]:
        """The spec keys to set (the values but ``base`` and the ``simulate.*`` settings)."""
        return {k: v for k, v in self.values.items()
                if k != "base" and not is_simulate_key(k)}


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file; :meth:`runs` yields its runs in order."""

    source: str
    name: str
    columns: tuple[str, ...]                       # the varied keys, as the results name them
    bases: dict[str, Base]
    default_base: str | None
    cases: tuple[dict[str, Any], ...]
    vary: tuple[tuple[str, tuple[Any, ...]], ...]
    metric: str = "total_cost"
    group_by: tuple[str, ...] = ()
    simulated: bool = False                        # a simulate: section (planner.sweep.simulate)

    def __len__(self) -> int:
        return len(self.cases) * math.prod(len(values) for _, values in self.vary)

    def runs(self) -> Iterator[Run]:
        keys = [k for k, _ in self.vary]
        index = 0
        for case in self.cases:
            for combo in itertools.product(*(values for _, values in self.vary)):
                values = {**case, **dict(zip(keys, combo))}
                base = str(values.get("base", self.default_base))
                yield Run(index, values, base)
                index += 1


def run_id(values: Mapping[str, Any]) -> str:
    """The identity of a run: a hash of its varied keys and values (16 hex digits)."""
    return _digest(values)


def spec_hash(mapping: Mapping[str, Any]) -> str:
    """A hash of the spec mapping a run solved (its base with its overrides, before defaults
    are filled in), 16 hex digits: equal specs written alike hash alike."""
    return _digest(mapping)


def _digest(data: Any) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=repr,
                      ensure_ascii=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_spec(sweep: Sweep, run: Run) -> tuple[dict[str, Any], str]:
    """The spec mapping of ``run`` (its base with its overrides) and its base's label.

    Raises SpecError when an override's path does not fit the base (an index past a list's
    end, a key under a number): a bad input of this run alone."""
    base = sweep.bases[run.base]
    return apply_values(base.mapping, run.overrides, sweep.source), base.label


# -- reading the file ------------------------------------------------------------------------
def _error(source: str, field: str | None, message: str) -> SpecError:
    return SpecError(message, source=source, field=field)


def _load_base(spec: Any, folder: Path, source: str, field: str) -> tuple[str, Base]:
    """(key, Base) of a ``base`` value: an inline mapping, a file relative to the sweep file's
    folder, or a shipped problem's name."""
    if isinstance(spec, Mapping):
        return _digest(spec), Base(f"{source} ({field}, inline)", spec)
    if not isinstance(spec, str) or not spec.strip():
        raise _error(source, field, "expected a spec file, a shipped problem name or an inline "
                                    "spec mapping; write e.g. base: ../problems/rough.yaml")
    candidate = folder / spec
    try:
        path = candidate if candidate.exists() else resolve_spec(spec)
        if path.is_dir():
            raise SpecError("a folder")
    except SpecError as exc:
        raise _error(source, field, f"{printable(spec)!r}: no such file next to the sweep "
                                    "file, nor a shipped problem (planner problems lists them); "
                                    "give a path relative to the sweep file") from exc
    raw = read_yaml(path, os.fspath(path))
    if not isinstance(raw, Mapping):
        raise _error(os.fspath(path), None, "the spec is not a mapping; write a problem spec")
    return spec, Base(os.fspath(path), raw)


def _check_key(source: str, where: str, key: Any) -> str:
    if not isinstance(key, str):
        raise _error(source, where, f"the key {printable(repr(key))} is not a dotted spec path; "
                                    "write e.g. gait.apex_velocity")
    if key == "base":
        return key
    if is_simulate_key(key):
        raise _error(source, f"{where}.{key}", "simulation settings go in the simulate: "
                                               "section, not among the spec keys")
    if key.startswith(("base.", "base[")):
        raise _error(source, f"{where}.{key}", "base is the spec file itself, not a spec key; "
                                               "write the spec key (e.g. gait.apex_velocity)")
    try:
        parse_key(key)
    except SpecError as exc:
        message = str(exc).partition(": ")[2] or str(exc)
        raise _error(source, f"{where}.{key}", message.replace("write KEY=VALUE", "write KEY")) \
            from exc
    return key


def load_sweep(path: str | os.PathLike) -> Sweep:
    """Read and check a sweep file; every mistake is a one-line SpecError naming the file and
    the field."""
    path = Path(path)
    source = os.fspath(path)
    raw = read_yaml(path, source)
    if not isinstance(raw, Mapping):
        raise _error(source, None, "a sweep file is a mapping with base and vary (or cases); "
                                   "see docs/sweep.md")
    unknown = [k for k in raw if k not in _TOP]
    if unknown:
        raise _error(source, str(unknown[0]), f"unknown key; a sweep file has {', '.join(_TOP)}")
    if not raw.get("vary") and raw.get("cases") is None:
        raise _error(source, None, "nothing varies; give vary: {KEY: [values]} or cases: "
                                   "[{KEY: value}, ...]")
    folder = path.resolve().parent
    bases: dict[str, Base] = {}
    default_base = None
    if raw.get("base") is not None:
        default_base, base = _load_base(raw["base"], folder, source, "base")
        bases[default_base] = base

    vary = _parse_vary(source, raw.get("vary"))
    cases = _parse_cases(source, raw.get("cases"))
    columns: list[str] = []
    for case in cases:
        columns += [k for k in case if k not in columns]
    clash = next((k for k, _ in vary if k in columns), None)
    if clash is not None:
        raise _error(source, f"vary.{clash}", "also set by cases; set each key in one of them")
    columns += [k for k, _ in vary]

    def register(value: Any, field: str) -> str:
        """Load a base once, keep it under its key (an inline mapping's: its hash)."""
        key, base = _load_base(value, folder, source, field)
        bases.setdefault(key, base)
        return key

    cases = tuple({**c, "base": register(c["base"], f"cases[{i}].base")} if "base" in c else c
                  for i, c in enumerate(cases))
    vary = tuple((k, tuple(register(v, f"vary.base[{i}]") for i, v in enumerate(values)))
                 if k == "base" else (k, values) for k, values in vary)
    if default_base is None and not all("base" in c for c in cases) and \
            "base" not in dict(vary):
        raise _error(source, "base", "missing; give the problem every run starts from (a spec "
                                     "file, a shipped problem name or an inline spec)")

    name = raw.get("name", path.stem)
    if not isinstance(name, str) or not name.strip():
        raise _error(source, "name", "expected a text; write name: my_study")
    # (a bare "simulate:" is the defaults, as "simulate: {}" is)
    simulate = parse_simulate(source, {} if "simulate" in raw and raw["simulate"] is None
                              else raw.get("simulate"))
    vary += simulate
    columns += [k for k, _ in simulate]
    sweep = Sweep(source, name, tuple(columns), bases, default_base, cases, vary,
                  simulated=bool(simulate))
    if len(sweep) > MAX_RUNS:
        raise _error(source, "vary", f"{len(sweep)} runs, over the limit of {MAX_RUNS}; split "
                                     "the study into several sweep files")
    metric, group_by = _parse_summary(source, raw.get("summary"), sweep)
    sweep = replace(sweep, metric=metric, group_by=group_by)
    _check_distinct(sweep)
    return sweep


def _parse_vary(source: str, raw: Any) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    if raw is None:
        return ()
    if not isinstance(raw, Mapping):
        raise _error(source, "vary", "expected a mapping of dotted spec keys to lists of values; "
                                     "write vary: {gait.apex_velocity: [0.8, 1.0]}")
    out = []
    for key, values in raw.items():
        key = _check_key(source, "vary", key)
        if not isinstance(values, list) or not values:
            raise _error(source, f"vary.{key}", "expected a non-empty list of values; write "
                                                f"{key}: [a, b, ...]")
        out.append((key, tuple(values)))
    return tuple(out)


def _parse_cases(source: str, raw: Any) -> tuple[dict[str, Any], ...]:
    if raw is None:
        return ({},)
    if not isinstance(raw, list) or not raw:
        raise _error(source, "cases", "expected a non-empty list of override mappings; write "
                                      "cases: [{terrain.seed: 1}, {terrain.seed: 2}]")
    cases = []
    for i, case in enumerate(raw):
        if not isinstance(case, Mapping):
            raise _error(source, f"cases[{i}]", "expected a mapping of dotted spec keys to "
                                                "values; write {terrain.seed: 1}")
        cases.append({_check_key(source, f"cases[{i}]", k): v for k, v in case.items()})
    return tuple(cases)


def _parse_summary(source: str, raw: Any, sweep: Sweep) -> tuple[str, tuple[str, ...]]:
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise _error(source, "summary", "expected a mapping; write summary: {metric: total_cost}")
    unknown = [k for k in raw if k not in ("metric", "group_by")]
    if unknown:
        raise _error(source, f"summary.{unknown[0]}", "unknown key; summary has metric and "
                                                      "group_by")
    metric = raw.get("metric", "completed" if sweep.simulated else "total_cost")
    metrics = METRICS + (SIM_METRICS if sweep.simulated else ())
    if metric not in metrics:
        raise _error(source, "summary.metric", f"unknown metric {printable(repr(metric))}; "
                                               f"choose one of {', '.join(metrics)}")
    group_by = raw.get("group_by")
    if group_by is None:
        return metric, default_groups(sweep)
    if isinstance(group_by, str):
        group_by = [group_by]
    if not isinstance(group_by, list) or any(k not in sweep.columns for k in group_by):
        raise _error(source, "summary.group_by", "expected varied keys (a list of them); "
                                                 f"choose among {', '.join(sweep.columns)}")
    return metric, tuple(group_by)


def default_groups(sweep: Sweep) -> tuple[str, ...]:
    """The keys the summary table groups by: those whose values are texts (a planner, a base
    spec), else the varied key of fewest values."""
    columns = [k for k in sweep.columns if not is_simulate_key(k)]
    values: dict[str, set] = {k: set() for k in sweep.columns}
    for case in sweep.cases:
        for k, v in case.items():
            values[k].add(json.dumps(v, sort_keys=True, default=repr))
    for k, vs in sweep.vary:
        values[k].update(json.dumps(v, sort_keys=True, default=repr) for v in vs)
    texts = tuple(k for k in columns if all(v.startswith('"') for v in values[k]))
    if texts:
        return texts
    return (min(columns, key=lambda k: len(values[k])),) if columns else ()


def _check_distinct(sweep: Sweep) -> None:
    """Two runs with the same values would be one run twice: refused, naming the list."""
    for key, values in sweep.vary:
        seen = set()
        for v in values:
            text = json.dumps(v, sort_keys=True, default=repr)
            if text in seen:
                raise _error(sweep.source, f"vary.{key}", f"lists {printable(text)} twice; "
                                                          "each run must differ")
            seen.add(text)
    seen = {}
    for i, case in enumerate(sweep.cases):
        text = json.dumps(case, sort_keys=True, default=repr)
        if text in seen:
            raise _error(sweep.source, f"cases[{i}]", f"repeats cases[{seen[text]}]; each run "
                                                      "must differ")
        seen[text] = i
