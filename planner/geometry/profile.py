"""Height profiles as users have them: a list of (x, z) vertices where two at one x make a
vertical riser, and a CSV file of such rows (spreadsheet dialects accepted). Every mistake is
a :class:`~planner.errors.SpecError` built by the caller's ``err(field, message)``, naming the
point or the file's line."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path

from ..errors import SpecError
from ..yaml_io import MAX_FILE_BYTES
from .generators import VERTICAL_RISER
from .terrain import MAX_TERRAIN_POINTS

#: ``err(field, message)``: the error of a profile's field.
Err = Callable[[str, str], SpecError]
#: ``locate(i)`` -> (field, message prefix) of the i-th point of a profile.
Locate = Callable[[int], tuple[str, str]]


def polyline(err: Err, pts: list[tuple[float, float]], locate: Locate):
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
            raise err(field, f"{at}x ({x:g}) is below the previous point's x ({px:g}); "
                          "terrain x must increase (two points at one x make a vertical riser)")
        if z == pts[i - 1][1]:
            raise err(field, f"{at}repeats the previous point ({x:g}, {z:g}); remove it")
        if i == 1 or i == n - 1:
            raise err(field, f"{at}a vertical riser at x = {x:g} ends the terrain; add "
                          "ground beyond it")
        if pts[i + 1][0] == x:
            field, at = locate(i + 1)
            raise err(field, f"{at}a third point at x = {x:g}; a vertical riser is two "
                          "points at one x: remove the middle one")
        if not pts[i + 1][0] > x + w:
            raise err(field, f"{at}the vertical riser at x = {x:g} needs the next point "
                          f"more than {w * 1000:g} mm beyond it (it is modelled "
                          f"{w * 1000:g} mm wide); move the next point")
        out.append((x + w, z))
        risers.append((x, x + w))
    return out, risers


#: A unit after a column name (``x [m]``, ``z (m)``), ignored.
_UNIT = re.compile(r"\s*[\[(].*$")


def read_csv(err: Err, name: str, base: Path | None) -> tuple[list, Locate]:
    """The (x, z) rows of height profile ``name`` (columns ``x`` and ``z`` under a header
    line, separated by commas, semicolons (with decimal commas) or tabs; blank lines and ``#``
    comments skipped), and the locator of each row's line."""
    field = "terrain.csv"      # (``name``: a non-empty string, as the spec's model checks it)
    path = Path(name) if base is None or Path(name).is_absolute() else base / name
    try:
        size = path.stat().st_size if path.is_file() else None
    except (OSError, ValueError):
        size = None
    if size is None:
        raise err(field, f"file {name!r} not found (looked for {path}); the path is "
                      "relative to the spec file")
    if size > MAX_FILE_BYTES:
        raise err(field, f"{name} is {size} bytes, over the {MAX_FILE_BYTES} limit")
    try:
        text = path.read_text(encoding="utf-8-sig")        # a spreadsheet's BOM dropped
    except (OSError, UnicodeDecodeError) as exc:
        raise err(field, f"cannot read {name}: {exc}; give a UTF-8 text file") from None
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
                raise err(field, f"{name} line {number}: the header must name the columns "
                              f"x and z (such as 'x,z'), got {line.strip()[:40]!r}")
            columns = (names.index("x"), names.index("z"))
            continue
        if len(cells) <= max(columns):
            raise err(field, f"{name} line {number}: {len(cells)} column(s), the header "
                          f"has {max(columns) + 1}; give x and z on every line")
        values = []
        for label, k in zip("xz", columns):
            try:
                v = float(cells[k])
            except ValueError:
                raise err(field, f"{name} line {number}: {label} is {cells[k][:20]!r}, "
                              "not a number; give metres") from None
            if not math.isfinite(v):
                raise err(field, f"{name} line {number}: {label} is {v}; give a finite "
                              "number of metres")
            values.append(v)
        rows.append(tuple(values))
        lines.append(number)
    if len(rows) < 2:
        raise err(field, f"{name} has {len(rows)} row(s) of x,z; give at least 2")
    if len(rows) > MAX_TERRAIN_POINTS:
        raise err(field, f"{name} has {len(rows)} rows, over the {MAX_TERRAIN_POINTS} "
                      "limit; thin the profile")
    return rows, lambda i: (field, f"{name} line {lines[i]}: ")
