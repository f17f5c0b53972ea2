"""``planner problems``: the shipped problems, one line each (name, step window, goal, terrain,
what it is for, file); ``planner solve NAME`` (and compare, animate) take any of these names."""

from __future__ import annotations

from ..problems import describe, shipped_problems
from .common import EXIT_OK, say

HEADER = ("NAME", "STEP WINDOW [m]", "GOAL x [m]", "TERRAIN", "WHAT IT IS FOR", "FILE")


def rows() -> list[tuple[str, ...]]:
    """One row of :data:`HEADER` per shipped problem, sorted by name."""
    out = []
    for key in shipped_problems():
        d = describe(key)
        name = d.key if d.name == d.key else f"{d.key} ({d.name})"
        lo, hi = d.step_length
        out.append((name, f"{lo:.2f} - {hi:.2f}", f"{d.goal_x:.2f}", d.terrain,
                    d.description or "-", str(d.path)))
    return out


def table(lines: list[tuple[str, ...]]) -> str:
    """``lines`` under :data:`HEADER`, in aligned columns."""
    body = [HEADER, *lines]
    widths = [max(len(r[k]) for r in body) for k in range(len(HEADER) - 1)]
    return "\n".join("  ".join([*(c.ljust(w) for c, w in zip(r, widths)), r[-1]]) for r in body)


def run(args) -> int:
    lines = rows()
    print(table(lines))
    say(f"{len(lines)} shipped problems: planner solve NAME (or compare, animate NAME)")
    return EXIT_OK
