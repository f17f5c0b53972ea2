"""Add a terrain: a generator usable from YAML, or a terrain class of your own.

    python examples/custom_terrain.py

A terrain generator is a function of named, typed parameters (metres, counts, ``x_range`` as a
pair) returning a :class:`planner.Terrain`; put it in ``planner.GENERATORS`` and a spec can say
``terrain: {generator: NAME, ...}``: the loader checks its parameters by their names and types
like the built-in generators'. Anything that implements the small protocol
:class:`planner.TerrainModel` (height, slope, allowed, candidates, linear
pieces in a range, ...) can also be given to the planner directly (see docs/spec.md).
"""

from __future__ import annotations

import numpy as np

import planner


# -- 1. A generator: sinusoidal ground sampled into a polyline ------------------------------------
def sine(x_range: tuple[float, float], amplitude: float, wavelength: float,
         spacing: float = 0.02) -> planner.Terrain:
    """Ground ``amplitude * sin(2 pi x / wavelength)`` [m], vertices every ``spacing`` [m]."""
    x0, x1 = x_range
    if not (amplitude >= 0 and wavelength > 0 and spacing > 0 and x1 > x0):
        raise ValueError("need amplitude >= 0, wavelength > 0, spacing > 0 and x_start < x_end")
    xs = np.append(np.arange(x0, x1, spacing), x1)
    return planner.Terrain(np.column_stack([xs, amplitude * np.sin(2 * np.pi * xs / wavelength)]))


planner.GENERATORS["sine"] = sine

# -- 2. A spec that uses it (a YAML file would hold the same mapping) ------------------------------
SPEC = {
    "name": "sine",
    "terrain": {"generator": "sine", "x_range": [-1.0, 2.5], "amplitude": 0.08, "wavelength": 1.6},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.4, "heading": 0}, {"x": 2.2, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.5},
}


def main() -> planner.Plan:
    problem = planner.load_problem(SPEC)
    plan = planner.solve(problem).verify()
    print(f"{problem.name}: {len(problem.terrain.vertices_x)} terrain vertices, "
          f"{len(plan.steps)} steps, total S {plan.total_cost:.4g}, certificate "
          f"{'ok' if plan.verification['ok'] else 'FAILED'}")
    return plan


if __name__ == "__main__":
    main()
