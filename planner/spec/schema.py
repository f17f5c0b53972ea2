"""The JSON Schema (draft 2020-12) of a problem spec, generated from the section declarations
(:mod:`planner.spec.fields`) and the terrain generators' signatures.

It ships as ``planner/spec.schema.json`` (``planner schema`` prints it): a spec starting with
``# yaml-language-server: $schema=<path or URL of that file>`` gets completion and checks in
editors that use yaml-language-server (VS Code's YAML extension, yamlls). The schema checks
keys, types and single-value bounds; the cross-field rules (the corridor, the geometry, the
budgets) are the loader's.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..geometry.generators import GENERATORS
from .bounds import MAX_MAGNITUDE, MAX_TERRAIN_POINTS
from .fields import REQUIRED, SECTIONS, Field, Section, generator_fields

DRAFT = "https://json-schema.org/draft/2020-12/schema"
#: The schema shipped with the package.
SCHEMA_FILE = Path(__file__).resolve().parent.parent / "spec.schema.json"
#: An identifier name (``solver.planner``): letters, digits, ``_`` and ``-``.
NAME_PATTERN = "^[A-Za-z0-9_-]+$"


def _number(f: Field, integer: bool = False) -> dict[str, Any]:
    out: dict[str, Any] = {"type": "integer" if integer else "number"}
    for bound, key in ((f.gt, "exclusiveMinimum"), (f.ge, "minimum"), (f.lt, "exclusiveMaximum"),
                       (f.le, "maximum")):
        if bound is not None:
            out[key] = bound
    if not integer and f.gt is None and f.ge is None:
        out["minimum"] = -MAX_MAGNITUDE
    if not integer and f.lt is None and f.le is None:
        out["maximum"] = MAX_MAGNITUDE
    return out


def _pair(item: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": item, "minItems": 2, "maxItems": 2}


def _bare(f: Field) -> dict[str, Any]:
    """The schema of ``f``'s value, without null or words."""
    if f.kind.startswith("section:"):
        return {"$ref": f"#/$defs/{f.kind.split(':', 1)[1]}"}
    if f.kind.startswith("list:"):
        return {"type": "array", "items": {"$ref": f"#/$defs/{f.kind.split(':', 1)[1]}"},
                "minItems": 1}
    if f.kind == "number":
        return _number(f)
    if f.kind == "integer":
        return _number(f, integer=True)
    if f.kind == "pair":
        return _pair(_number(f))
    if f.kind == "numbers":
        return {"type": "array", "items": _number(f), "minItems": 1}
    if f.kind == "velocity":
        return {"anyOf": [_number(f), _pair(_number(f))]}
    if f.kind == "window":
        return _pair(_number(f))
    if f.kind == "choice":
        return {"enum": list(f.words)}
    if f.kind == "name":
        return {"anyOf": [{"enum": list(f.words)},
                          {"type": "string", "pattern": NAME_PATTERN}]}
    if f.kind == "string":
        return {"type": "string", "pattern": r"^[^\n]*\S[^\n]*$"}
    raise ValueError(f"field kind {f.kind!r} has no schema")


def field_schema(f: Field) -> dict[str, Any]:
    """The schema of one key: its value's, with its words and null, description and default."""
    bare = _bare(f)
    alternatives = ([{"enum": list(f.words)}] if f.words and f.kind not in ("choice", "name")
                    else []) + ([{"type": "null"}] if f.nullable else [])
    out = {"anyOf": [bare, *alternatives]} if alternatives else dict(bare)
    out["description"] = f.doc + (f" [{f.unit}]" if f.unit else "")
    if f.default is not REQUIRED:
        out["default"] = list(f.default) if isinstance(f.default, tuple) else f.default
    return out


def section_schema(section: Section, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"type": "object", "description": section.doc,
                           "properties": {k: field_schema(f) for k, f in section.fields.items()}}
    out["properties"].update(extra or {})
    if section.required:
        out["required"] = list(section.required)
    out["additionalProperties"] = False
    return out


def terrain_defs() -> dict[str, Any]:
    """``$defs`` of the terrain: one per form (points, csv, each generator, features)."""
    pairs = {"type": "array", "items": _pair(_number(Field("number", ""))),
             "maxItems": MAX_TERRAIN_POINTS}
    no_step = {**pairs, "description": "[x0, x1] intervals where no foot may land [m]"}
    defs: dict[str, Any] = {
        "terrain_points": {
            "type": "object", "description": "the polyline through [x, z] points [m]; two "
            "points at one x are a vertical riser",
            "properties": {"points": {**pairs, "minItems": 2}, "no_step": no_step},
            "required": ["points"], "additionalProperties": False},
        "terrain_csv": {
            "type": "object", "description": "a height profile in a CSV file (columns x,z)",
            "properties": {"csv": {"type": "string", "minLength": 1, "description":
                                   "the file, relative to the spec file"},
                           "no_step": no_step},
            "required": ["csv"], "additionalProperties": False},
    }
    names = []
    for name, gen in GENERATORS.items():
        params = generator_fields(gen)
        sec = Section(f"the {name} generator", params)
        doc = (gen.__doc__ or name).strip().splitlines()[0].replace("``", "")
        entry = section_schema(Section(f"the {name} generator: {doc}", params))
        entry["properties"] = {"generator": {"const": name, "description": "the terrain "
                                             "generator"}, **entry["properties"]}
        entry["required"] = ["generator", *sec.required]
        defs[f"generator_{name}"] = entry
        names.append({"$ref": f"#/$defs/generator_{name}"})
    defs["generator"] = {"oneOf": names}
    defs["terrain_features"] = {
        "type": "object", "description": "generated features, their heights added",
        "properties": {"features": {"type": "array", "items": {"$ref": "#/$defs/generator"},
                                    "minItems": 1},
                       "no_step": no_step},
        "required": ["features"], "additionalProperties": False}
    defs["terrain"] = {"description": "the ground profile: points, csv, generator or features",
                       "anyOf": [{"$ref": "#/$defs/terrain_points"},
                                 {"$ref": "#/$defs/terrain_csv"},
                                 {"$ref": "#/$defs/generator"},
                                 {"$ref": "#/$defs/terrain_features"}]}
    return defs


def spec_schema() -> dict[str, Any]:
    """The JSON Schema of a problem spec."""
    top = section_schema(SECTIONS["top"])
    defs = {name: section_schema(sec) for name, sec in SECTIONS.items() if name != "top"}
    defs.update(terrain_defs())
    return {"$schema": DRAFT, "title": "planner problem spec", **top, "$defs": defs}


def schema_text() -> str:
    """:func:`spec_schema` as the shipped file holds it."""
    return json.dumps(spec_schema(), indent=2) + "\n"
