"""The ``terrain`` section as users have it: inline points (two at one x make a vertical riser),
a height profile in a CSV file, one generator, or generated features combined; each form a
pydantic model (the schema's), each generator's read from its signature."""

import functools
import inspect
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, WithJsonSchema, create_model

from ..errors import SpecError, did_you_mean
from ..geometry.generators import GENERATORS, PARAMETER_DOCS, combine
from ..geometry.profile import Err, polyline, read_csv
from ..geometry.terrain import Terrain
from .bounds import MAX_TERRAIN_POINTS
from .issues import path, spec_error
from .model import SPEC, first, items, kind, num, pair, refuse, show, spec_field, two, whole

FORMS = ("points", "csv", "generator", "features")
_CONFIG = ConfigDict(extra="forbid", frozen=True, defer_build=True)


def _pairs(what: str, names: str, least: int = 0):
    def run(value: Any) -> tuple:
        got = items(value, f"{what} in m")
        refuse((len(got) < least, f"needs at least {least} points, got {len(got)}; add points so "
                "the terrain spans the path"), (len(got) > MAX_TERRAIN_POINTS, f"{len(got)} "
                f"points, over the {MAX_TERRAIN_POINTS} limit; thin the profile"))
        return tuple(items(got, what, lambda p: (_order if least == 0 else tuple)(pair(p, names))))
    return run


def _order(interval: tuple[float, float]) -> tuple[float, float]:
    refuse((not interval[0] < interval[1], f"x0 ({interval[0]:g}) must be < x1 "
            f"({interval[1]:g}); swap them"))
    return interval


_NO_STEP = spec_field(tuple[tuple[float, float], ...], _pairs("[x0, x1] intervals", "[x0, x1]"),
                      "[x0, x1] intervals where no foot may land", "m",
                      {"maxItems": MAX_TERRAIN_POINTS})


class TerrainPoints(BaseModel):
    """the polyline through [x, z] points [m]; two points at one x are a vertical riser"""
    model_config = _CONFIG
    points: spec_field(tuple[tuple[float, float], ...], _pairs("[x, z] pairs", "[x, z]", 2),
                       "[x, z] vertices", "m", {"minItems": 2, "maxItems": MAX_TERRAIN_POINTS})
    no_step: _NO_STEP = ()


def _file_name(value: Any) -> str:
    refuse((not isinstance(value, str) or not value.strip(), "must be a CSV file name (columns "
            f"x,z), got {show(value)}"))
    return value


class TerrainCsv(BaseModel):
    """a height profile in a CSV file (columns x,z)"""
    model_config = _CONFIG
    csv: spec_field(str, _file_name, "the file, relative to the spec file", schema={"minLength": 1})
    no_step: _NO_STEP = ()


class TerrainFeatures(BaseModel):
    """generated features, their heights added"""
    model_config = _CONFIG
    features: Annotated[tuple[Any, ...], WithJsonSchema({
        "type": "array", "items": {"x-ref": "#/$defs/generator"}, "minItems": 1,
        "description": "generators {generator: NAME, ...}"})]
    no_step: _NO_STEP = ()


@functools.cache
def generator_model(name: str) -> type[BaseModel]:
    """The model of generator ``name``'s section, from its signature: ``int`` hints are
    integers >= 0, tuples ``[x_start, x_end]`` pairs, the rest numbers [m] (``*_deg``: deg)."""
    gen = GENERATORS[name]
    hints = typing.get_type_hints(gen)
    doc = (gen.__doc__ or name).strip().splitlines()[0].replace("``", "")
    fields: dict[str, Any] = {"generator": (Literal[name], Field(description="the terrain "
                                                                 "generator"))}
    for key, par in inspect.signature(gen).parameters.items():
        text = PARAMETER_DOCS.get(key, key.replace("_", " "))
        hint = hints.get(key)
        kind = (whole(text, ge=0) if hint is int else two(text, "[x_start, x_end]")
                if typing.get_origin(hint) is tuple else
                num(text, "deg" if key.endswith("_deg") else "m"))
        fields[key] = (kind, ... if par.default is inspect.Parameter.empty else par.default)
    return create_model(f"generator_{name}", __config__=_CONFIG, __doc__=f"the {name} "
                        f"generator: {doc}", **fields)


def parse_terrain(raw: Any, base: Path | None, source: str | None) -> Terrain:
    """The terrain of section ``raw``; ``base`` is the folder a ``csv`` file name is relative to
    (the spec file's; the working directory when None)."""
    def err(where: str, message: str) -> SpecError:
        return SpecError(message, source=source, field=where)

    def check(model, value, where: tuple):
        try:
            return model.model_validate(value, context=SPEC)
        except ValidationError as exc:
            raise spec_error(exc, model, source, where) from None

    given = [k for k in FORMS if isinstance(raw, Mapping) and k in raw]
    first(err, (len(given) > 1, "terrain", f"gives both {' and '.join(given[:2])}; give one of: "
                f"{', '.join(FORMS)}"),
          (not isinstance(raw, Mapping), "terrain", f"must be a mapping, got {kind(raw)}; give "
           "one of: points: [[x, z], ...], csv: FILE, generator: NAME or features: "
           "[{generator: ...}]"))
    form = given[0] if given else "points"
    if form == "generator":
        return parse_generated(raw, ("terrain",), check, err)
    sec = check({"points": TerrainPoints, "csv": TerrainCsv, "features": TerrainFeatures}[form],
                raw, ("terrain",))
    if form == "features":
        terrain = parse_features(sec.features, check, err)
        return Terrain(terrain.points, terrain.no_step + sec.no_step) if sec.no_step else terrain
    pts, locate = (read_csv(err, sec.csv, base) if form == "csv" else
                   (list(sec.points), lambda i: (f"terrain.points[{i}]", "")))
    points, risers = polyline(err, pts, locate)
    return Terrain(np.array(points), tuple(risers) + sec.no_step)


def parse_features(raw: tuple, check, err: Err) -> Terrain:
    """Generated features combined (:func:`~planner.geometry.generators.combine`: heights
    added, each one's held beyond its range)."""
    if not raw:
        raise err("terrain.features", "is empty; give at least one {generator: NAME, ...}")
    terrains = []
    for i, item in enumerate(raw):
        where = f"terrain.features[{i}]"
        first(err, (not isinstance(item, Mapping) or "generator" not in item, where, "must be a "
                    f"mapping {{generator: NAME, ...}} with NAME one of: {', '.join(GENERATORS)}"))
        terrains.append(parse_generated(item, ("terrain", "features", i), check, err))
        first(err, (sum(len(t.vertices_x) for t in terrains) > MAX_TERRAIN_POINTS, where,
                    f"the features make over {MAX_TERRAIN_POINTS} vertices; ask them for fewer"))
    return combine(terrains)


def parse_generated(raw: Mapping, loc: tuple, check, err: Err) -> Terrain:
    """The terrain of generator section ``raw`` (``loc``: its field path)."""
    where = path(loc)
    name = raw["generator"]
    if not isinstance(name, str) or name not in GENERATORS:
        raise err(f"{where}.generator", f"unknown generator {show(name)}"
                  f"{did_you_mean(name, GENERATORS)}; choose one of: {', '.join(GENERATORS)}")
    kwargs = dict(check(generator_model(name), raw, loc))
    del kwargs["generator"]
    try:
        return GENERATORS[name](**kwargs)
    except ValueError as exc:       # (its message starts with the parameter's name)
        key = str(exc).split(" ", 1)[0]
        raise err(f"{where}.{key}" if key in kwargs else where,
                  f"generator '{name}': {exc}") from exc
