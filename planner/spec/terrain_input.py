"""The ``terrain`` section as users have it: inline points (two at one x make a vertical riser),
a height profile in a CSV file, one generator, or generated features combined."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry.generators import GENERATORS, VERTICAL_RISER, combine
from ..geometry.terrain import Terrain
from .bounds import MAX_FILE_BYTES, MAX_TERRAIN_POINTS
from .fields import TERRAIN_FORMS, generator_fields
from .sections import Checker, show
from .suggest import did_you_mean

FORMS = TERRAIN_FORMS
_HINT = (" (points: [[x, z], ...], csv: FILE, generator: NAME or features: [{generator: NAME, "
         "...}, ...])")

#: ``locate(i)`` -> (field, message prefix) of the i-th point of a profile.
Locate = Callable[[int], tuple[str, str]]


def parse_terrain(c: Checker, raw: Any, base: Path | None = None) -> Terrain:
    """The terrain of section ``raw``; ``base`` is the folder a ``csv`` file name is relative to
    (the spec file's; the working directory when None)."""
    given = [k for k in FORMS if isinstance(raw, Mapping) and k in raw]
    if len(given) > 1:
        raise c.error("terrain", f"gives both {given[0]} and {given[1]}; give one of: "
                      f"{', '.join(FORMS)}")
    if given == ["generator"]:
        return parse_generated(c, raw, "terrain")
    if given == ["features"]:
        sec = c.mapping(raw, "terrain", ("features",), ("no_step",))
        return _with_no_step(c, parse_features(c, sec["features"]), sec)
    if given == ["csv"]:
        sec = c.mapping(raw, "terrain", ("csv",), ("no_step",))
        pts, locate = read_csv(c, sec["csv"], base)
    else:
        sec = c.mapping(raw, "terrain", ("points",), ("no_step", "csv", "generator", "features"),
                        hint=_HINT)
        items = c.sequence(sec["points"], "terrain.points", "[x, z] pairs in m")
        if len(items) < 2:
            raise c.error("terrain.points", f"needs at least 2 points, got {len(items)}; "
                          "add points so the terrain spans the path")
        if len(items) > MAX_TERRAIN_POINTS:
            raise c.error("terrain.points", f"{len(items)} points, over the "
                          f"{MAX_TERRAIN_POINTS} limit; thin the profile")
        pts = [c.pair(p, f"terrain.points[{i}]", "[x, z]") for i, p in enumerate(items)]

        def locate(i: int) -> tuple[str, str]:
            return f"terrain.points[{i}]", ""
    points, risers = polyline(c, pts, locate)
    return Terrain(np.array(points), tuple(risers) + parse_no_step(c, sec.get("no_step", [])))


def _with_no_step(c: Checker, terrain: Terrain, sec: Mapping) -> Terrain:
    extra = parse_no_step(c, sec.get("no_step", []))
    return Terrain(terrain.points, terrain.no_step + extra) if extra else terrain


def parse_no_step(c: Checker, raw: Any) -> tuple[tuple[float, float], ...]:
    out = []
    for i, iv in enumerate(c.sequence(raw, "terrain.no_step", "[x0, x1] intervals in m")):
        a, b = c.pair(iv, f"terrain.no_step[{i}]", "[x0, x1]")
        if not a < b:
            raise c.error(f"terrain.no_step[{i}]", f"x0 ({a:g}) must be < x1 ({b:g}); swap them")
        out.append((a, b))
    return tuple(out)


def polyline(c: Checker, pts: list[tuple[float, float]], locate: Locate):
    """The vertices of a profile whose x never decreases, and the no-step intervals of its
    risers: two points at one x are a vertical riser, made a near-vertical one
    :data:`~planner.geometry.generators.VERTICAL_RISER` wide (the upper point moved ahead by
    that much) with no foothold inside it."""
    out, risers, n, w = [], [], len(pts), VERTICAL_RISER
    for i, (x, z) in enumerate(pts):
        if i == 0 or x > pts[i - 1][0]:
            out.append((x, z))
            continue
        field, at = locate(i)
        px = pts[i - 1][0]
        if x < px:
            raise c.error(field, f"{at}x ({x:g}) is below the previous point's x ({px:g}); "
                          "terrain x must increase (two points at one x make a vertical riser)")
        if z == pts[i - 1][1]:
            raise c.error(field, f"{at}repeats the previous point ({x:g}, {z:g}); remove it")
        if i == 1 or i == n - 1:
            raise c.error(field, f"{at}a vertical riser at x = {x:g} ends the terrain; add "
                          "ground beyond it")
        if pts[i + 1][0] == x:
            field, at = locate(i + 1)
            raise c.error(field, f"{at}a third point at x = {x:g}; a vertical riser is two "
                          "points at one x: remove the middle one")
        if not pts[i + 1][0] > x + w:
            raise c.error(field, f"{at}the vertical riser at x = {x:g} needs the next point "
                          f"more than {w * 1000:g} mm beyond it (it is modelled "
                          f"{w * 1000:g} mm wide); move the next point")
        out.append((x + w, z))
        risers.append((x, x + w))
    return out, risers


#: A unit after a column name (``x [m]``, ``z (m)``), ignored.
_UNIT = re.compile(r"\s*[\[(].*$")


def read_csv(c: Checker, name: Any, base: Path | None) -> tuple[list, Locate]:
    """The (x, z) rows of height profile ``name`` (columns ``x`` and ``z`` under a header
    line, separated by commas, semicolons (with decimal commas) or tabs; blank lines and ``#``
    comments skipped), and the locator of each row's line."""
    field = "terrain.csv"
    if not isinstance(name, str) or not name.strip():
        raise c.error(field, f"must be a CSV file name (columns x,z), got {show(name)}")
    path = Path(name) if base is None or Path(name).is_absolute() else base / name
    try:
        size = path.stat().st_size if path.is_file() else None
    except (OSError, ValueError):
        size = None
    if size is None:
        raise c.error(field, f"file {name!r} not found (looked for {path}); the path is "
                      "relative to the spec file")
    if size > MAX_FILE_BYTES:
        raise c.error(field, f"{name} is {size} bytes, over the {MAX_FILE_BYTES} limit")
    try:
        text = path.read_text(encoding="utf-8-sig")        # a spreadsheet's BOM dropped
    except (OSError, UnicodeDecodeError) as exc:
        raise c.error(field, f"cannot read {name}: {exc}; give a UTF-8 text file") from None
    rows, lines, columns, sep = [], [], None, ","
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if columns is None:                 # the header sets the separator: , ; or tab
            sep = next((d for d in (",", ";", "\t") if d in line), ",")
        cells = [s.strip() for s in line.split(sep)]
        if sep == ";":                      # a decimal comma goes with semicolons
            cells = [s.replace(",", ".") for s in cells]
        if columns is None:
            names = [_UNIT.sub("", s).strip().lower() for s in cells]
            if "x" not in names or "z" not in names:
                raise c.error(field, f"{name} line {number}: the header must name the columns "
                              f"x and z (such as 'x,z'), got {line.strip()[:40]!r}")
            columns = (names.index("x"), names.index("z"))
            continue
        if len(cells) <= max(columns):
            raise c.error(field, f"{name} line {number}: {len(cells)} column(s), the header "
                          f"has {max(columns) + 1}; give x and z on every line")
        values = []
        for label, k in zip("xz", columns):
            try:
                v = float(cells[k])
            except ValueError:
                raise c.error(field, f"{name} line {number}: {label} is {cells[k][:20]!r}, "
                              "not a number; give metres") from None
            if not math.isfinite(v):
                raise c.error(field, f"{name} line {number}: {label} is {v}; give a finite "
                              "number of metres")
            values.append(v)
        rows.append(tuple(values))
        lines.append(number)
    if len(rows) < 2:
        raise c.error(field, f"{name} has {len(rows)} row(s) of x,z; give at least 2")
    if len(rows) > MAX_TERRAIN_POINTS:
        raise c.error(field, f"{name} has {len(rows)} rows, over the {MAX_TERRAIN_POINTS} "
                      "limit; thin the profile")
    return rows, lambda i: (field, f"{name} line {lines[i]}: ")


def parse_features(c: Checker, raw: Any) -> Terrain:
    """Generated features combined (:func:`~planner.geometry.generators.combine`: heights
    added, each one's held beyond its range)."""
    items = c.sequence(raw, "terrain.features", "generators {generator: NAME, ...}")
    if not items:
        raise c.error("terrain.features", "is empty; give at least one {generator: NAME, ...}")
    terrains, total = [], 0
    for i, item in enumerate(items):
        where = f"terrain.features[{i}]"
        if not isinstance(item, Mapping) or "generator" not in item:
            raise c.error(where, f"must be a mapping {{generator: NAME, ...}} with NAME one of: "
                          f"{', '.join(GENERATORS)}")
        terrains.append(parse_generated(c, item, where))
        total += len(terrains[-1].vertices_x)
        if total > MAX_TERRAIN_POINTS:
            raise c.error(where, f"the features make over {MAX_TERRAIN_POINTS} vertices; ask "
                          "them for fewer")
    return combine(terrains)


def parse_generated(c: Checker, raw: Mapping, where: str) -> Terrain:
    """The terrain of generator section ``raw`` (``where``: its field path)."""
    name = raw["generator"]
    if not isinstance(name, str) or name not in GENERATORS:
        raise c.error(f"{where}.generator", f"unknown generator {show(name)}"
                      f"{did_you_mean(name, GENERATORS)}; choose one of: {', '.join(GENERATORS)}")
    params = generator_fields(GENERATORS[name])
    unknown = [k for k in raw if k != "generator" and k not in params]
    if unknown:
        raise c.error(f"{where}.{unknown[0]}", f"unknown parameter for generator '{name}'"
                      f"{did_you_mean(unknown[0], params)}; allowed: {', '.join(params)}; "
                      "remove it or fix its spelling")
    kwargs = {}
    for key, par in params.items():
        at = f"{where}.{key}"
        if key not in raw:
            if par.required:
                raise c.error(at, f"missing parameter of generator '{name}' (needs "
                              f"{', '.join(k for k, p in params.items() if p.required)})"
                              "; add it")
            continue
        if par.kind == "integer":
            kwargs[key] = c.integer(raw[key], at, ge=0)
        elif par.kind == "pair":
            kwargs[key] = c.pair(raw[key], at, "[x_start, x_end]")
        else:
            kwargs[key] = c.number(raw[key], at)
    check_generator_size(c, name, kwargs, where)
    try:
        terrain = GENERATORS[name](**kwargs)
    except ValueError as exc:
        raise c.error(where, f"generator '{name}': {exc}") from exc
    if len(terrain.vertices_x) > MAX_TERRAIN_POINTS:
        raise c.error(where, f"generator '{name}' made {len(terrain.vertices_x)} vertices, "
                      f"over the {MAX_TERRAIN_POINTS} limit; ask it for fewer")
    return terrain


def check_generator_size(c: Checker, name: str, kwargs: dict[str, Any], where: str) -> None:
    """Refuse generator parameters that would make more than MAX_TERRAIN_POINTS vertices."""
    x0, x1 = kwargs.get("x_range", (0.0, 0.0))
    if name == "rough" and kwargs.get("spacing", 0) > 0 and x1 > x0:
        n = (x1 - x0) / kwargs["spacing"]
        if n > MAX_TERRAIN_POINTS:
            raise c.error(f"{where}.spacing", f"spacing ({kwargs['spacing']:g} m) makes {n:.3g}"
                          f" vertices over x_range, over the {MAX_TERRAIN_POINTS} limit; "
                          "raise spacing or shorten x_range")
    if name == "stairs" and kwargs.get("count", 0) > MAX_TERRAIN_POINTS // 2:
        raise c.error(f"{where}.count", f"count ({kwargs['count']}) is over the "
                      f"{MAX_TERRAIN_POINTS // 2} limit; use fewer steps")
