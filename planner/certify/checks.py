"""One entry of a certificate's ``checks`` and the JSON-safe numbers in it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

_SENSES = {"<=": lambda v, t: v <= t, "<": lambda v, t: v < t,
           ">=": lambda v, t: v >= t, ">": lambda v, t: v > t}


def check(value, tolerance, sense: str = "<=", enforced: bool = True, field: str | None = None,
          **extra) -> dict[str, Any]:
    """``ok`` iff ``value`` is on the right side of ``tolerance``; a missing (None) or NaN value
    fails an enforced check. ``field`` names the plan.json field of the worst value."""
    if value is not None and not math.isfinite(float(value)) and not math.isinf(float(value)):
        value = None
    if value is None or tolerance is None:
        ok = (value is not None and tolerance is None) or not enforced
    else:
        ok = bool(_SENSES[sense](float(value), float(tolerance)))
    out = {"value": num(value), "tolerance": num(tolerance), "sense": sense,
           "ok": bool(ok), "enforced": bool(enforced)}
    if field is not None:
        out["field"] = field
    out.update(extra)
    return out


#: Round-off allowed on a position of magnitude |x| [m], in units of eps * max(1, |x|): a problem
#: at x ~ 3e5 m cannot hold its positions to 1e-9 m absolute (one ulp there is 6e-11 m).
POSITION_ULPS = 64.0


def rounding(base: float, scale: float, ulps: float = POSITION_ULPS) -> float:
    """A position tolerance [m]: ``base`` plus ``ulps`` round-offs of a coordinate of ``scale``."""
    return float(base + ulps * np.finfo(float).eps * max(1.0, scale))


def num(v):
    """A JSON-safe float (None for missing or non-finite values)."""
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def worst(values, default=0.0):
    """The largest of ``values`` (None skipped; NaN wins: a missing number must fail)."""
    values = [float(v) for v in values if v is not None]
    if any(math.isnan(v) for v in values):
        return math.nan
    return max(values) if values else default


class Worst:
    """The largest error seen so far and the field it came from (a NaN, a missing number, wins)."""

    def __init__(self) -> None:
        self.value: float | None = None
        self.field: str | None = None
        self.against: str | None = None

    def see(self, error, field: str, against: str | None = None) -> None:
        error = math.nan if error is None else float(error)
        if self.value is not None and (math.isnan(self.value) or
                                       not (math.isnan(error) or error > self.value)):
            return
        self.value, self.field, self.against = error, field, against

    def entry(self, tolerance, sense: str = "<=", enforced: bool = True, **extra):
        """The check: 0 when nothing was compared."""
        if self.against is not None:
            extra["against"] = self.against
        return check(0.0 if self.value is None else self.value, tolerance, sense, enforced,
                     self.field, **extra)


def failure_lines(report: dict[str, Any]) -> list[str]:
    """One line per failed enforced check: name, field, value vs tolerance, and any note; the
    ``document`` check gives one line per field it names (missing or not of its type)."""
    lines = []
    for name, c in report.get("checks", {}).items():
        if not c.get("enforced") or c.get("ok"):
            continue
        fields = c.get("fields")
        if name == "document" and fields:
            # one line per field missing or not of its type
            lines += [f"{name} at {f}: missing or not of its type" for f in fields]
            if c.get("value") is not None and c["value"] > len(fields):
                lines.append(f"{name}: {int(c['value']) - len(fields)} more fields missing or "
                             "not of their type")
            continue
        where = f" at {c['field']}" if c.get("field") else ""
        against = f" (against {c['against']})" if c.get("against") else ""
        if c.get("value") is None:      # nothing to compare: what it reads is not there
            line = f"{name}{where}{against}: " + (c.get("note") or "not computed: a field it "
                                                  "reads is missing or not of its type")
        else:
            tol = "" if c.get("tolerance") is None else f" {c.get('sense')} {c['tolerance']:.6g}"
            line = f"{name}{where}{against}: {c['value']:.6g} (must be{tol or ' present'})"
            if c.get("note"):
                line += f"; {c['note']}"
        lines.append(line)
    return lines


def shape_floor(path, base: float = 1e-9) -> float:
    """The smallest |g''| [1/m] a path's power-basis coefficients resolve: ``base``, or the
    rounding of coordinates as large as the path's (a path 1e6 m from the origin resolves
    |g''| only to about 1e-8 / piece width^2: the coefficients' rounding, some 40 eps times the
    coordinates, over the 1% the shape is held to) when that is larger."""
    points = [abs(float(v)) for seg in path.segments for p in (seg.p0, seg.p1) for v in p]
    widths = [abs(float(seg.p1[0] - seg.p0[0])) for seg in path.segments]
    narrowest = min((w for w in widths if w > 0), default=1.0)
    return max(base, 1e4 * np.finfo(float).eps * max(points, default=0.0) / narrowest ** 2)
