"""The apex velocities of the dp planner's states (docs/math.md section 7): the gait's constant
apex velocity, or with a range the ``solver.velocity_levels`` levels, F0 pinned to
``gait.start_velocity`` and the footholds at or past the goal to ``gait.end_velocity`` when
given (exactly, on a level or not)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SpecError
from .common import apex_velocity, velocity_levels

#: Velocities closer than this [m/s] are one level; |dv| is allowed this much over its bound.
VELOCITY_TOL = 1e-12


@dataclass
class Velocities:
    """The apex velocities a state can have (its *slots*) and where each is allowed."""

    values: np.ndarray      # (S,) [m/s]
    start: np.ndarray       # (S,) bool: allowed over F0
    inner: np.ndarray       # (S,) bool: allowed over a foothold short of the goal
    end: np.ndarray         # (S,) bool: allowed over a foothold at or past the goal
    max_change: float       # [m/s], inf when free

    @classmethod
    def of(cls, problem) -> "Velocities":
        gait = problem.gait
        if gait.velocity_range is None:
            given = set(gait.apex_velocities or ())
            if len(given) > 1:
                raise SpecError("the dp planner needs one apex velocity or a range: a step's "
                                "cost then depends on its two footholds alone, not on their "
                                "index; give gait.apex_velocity (a number or [v_min, v_max]) "
                                "without gait.apex_velocities, or use solver.planner: greedy "
                                "(the paper's loop takes them)", source=problem.source,
                                field="gait.apex_velocities")
            one = np.array([apex_velocity(gait, 0)])
            yes = np.ones(1, bool)
            return cls(one, yes, yes, yes, math.inf)
        levels = [float(v) for v in velocity_levels(gait, problem.solver.velocity_levels)]
        values = list(levels)

        def slot(v: float) -> int:
            for k, u in enumerate(values):
                if abs(u - v) <= VELOCITY_TOL:
                    return k
            values.append(float(v))
            return len(values) - 1

        start = None if gait.start_velocity is None else slot(gait.start_velocity)
        end = None if gait.end_velocity is None else slot(gait.end_velocity)
        S = len(values)
        inner = np.arange(S) < len(levels)

        def pinned(k):
            if k is None:
                return inner.copy()
            mask = np.zeros(S, bool)
            mask[k] = True
            return mask

        dv = math.inf if gait.max_velocity_change is None else float(gait.max_velocity_change)
        return cls(np.array(values), pinned(start), inner, pinned(end), dv)

    def __len__(self) -> int:
        return len(self.values)
