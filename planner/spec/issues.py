"""pydantic's validation errors as the project's one-line :class:`SpecError`: the first mistake
by the order a reader meets them (unknown and missing keys first), its dotted field path, the
allowed keys, did-you-mean; pydantic's own wording never reaches the user."""

import typing
from collections.abc import Mapping
from typing import Any

from pydantic import ValidationError

from ..errors import SpecError, did_you_mean
from ..yaml_io import one_line
from .model import kind, show


#: pydantic's error types of a key a model does not have (models, dataclasses).
UNKNOWN = ("extra_forbidden", "unexpected_keyword_argument")


def fields_of(cls: Any) -> dict[str, Any]:
    """A model's or pydantic dataclass's fields (name -> FieldInfo); {} for anything else."""
    return dict(getattr(cls, "__pydantic_fields__", None) or {}) if isinstance(cls, type) else {}


def model_at(cls: Any, loc: tuple) -> Any:
    """The model at path ``loc`` below ``cls`` (through Optional, tuples, lists), or None."""
    def inner(annotation: Any) -> Any:
        if fields_of(annotation):
            return annotation
        return next(filter(None, map(inner, typing.get_args(annotation))), None)
    for part in (p for p in loc if not isinstance(p, int)):
        info = fields_of(cls).get(part)
        cls = inner(info.annotation) if info is not None else None
    return cls


def path(loc: tuple, key: Any = None) -> str:
    """The dotted field path of ``loc`` (``key``: a part below it, such as ``[1].x``)."""
    parts = (*loc, *([key] if key is not None else []))
    return "".join(f"[{p}]" if isinstance(p, int) else p if str(p).startswith("[") else f".{p}"
                   for p in parts).lstrip(".")


def message(cls: Any, error: dict) -> tuple[str, str]:
    """(field path, one-line message) of one pydantic error below model ``cls``."""
    loc, kind_, value = tuple(error["loc"]), error["type"], error.get("input")
    if kind_ == "spec":
        return path(loc, error["ctx"].get("key")), error["ctx"]["message"]
    if kind_ == "missing":
        return path(loc), "missing required key; add it"
    if kind_ in UNKNOWN:
        allowed = list(fields_of(model_at(cls, loc[:-1])))
        return path(loc), (f"unknown key{did_you_mean(loc[-1], allowed)}; allowed here: "
                           f"{', '.join(allowed)}; remove it or fix its spelling")
    if kind_.startswith(("dataclass", "model", "dict")) and not isinstance(value, Mapping):
        keys = ", ".join(fields_of(model_at(cls, loc)))
        return path(loc), f"must be a mapping with keys {keys}, got {kind(value)}"
    return path(loc), (f"{kind(value)} {show(value)} is not a value this key takes; see "
                       "docs/spec.md for it")


def order(cls: Any, error: dict) -> tuple:
    """Where a reader meets the error: the top's own keys first, then section by section,
    unknown keys before missing ones before values."""
    loc, kind_ = tuple(error["loc"]), error["type"]
    top = list(fields_of(cls))
    rank = 0 if kind_ in UNKNOWN else 1 if kind_ == "missing" else 2
    if len(loc) == 1 and rank < 2:
        return (0, rank, 0)
    return (1, top.index(loc[0]) if loc and loc[0] in top else len(top), rank)


def spec_error(exc: ValidationError, cls: Any, source: str | None,
               prefix: tuple = ()) -> SpecError:
    """The first of ``exc``'s errors (validating ``cls`` at field path ``prefix``)."""
    errors = exc.errors(include_url=False)
    first = min(errors, key=lambda e: order(cls, e))
    if isinstance(first.get("ctx", {}).get("error"), SpecError):     # a validator's own
        return first["ctx"]["error"]
    field, text = message(cls, first)
    sep = "." if prefix and field and not field.startswith("[") else ""
    return SpecError(one_line(text), source=source, field=path(prefix) + sep + field or None)
