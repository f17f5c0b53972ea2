"""The paper's foothold search: the cost at every terrain point in the step window."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..geometry.path import ComPath
from ..geometry.terrain import Terrain
from .landscape import Landscape, cost_landscape
from .model import StepModel
from .select import select


@dataclass(frozen=True, eq=False)
class GridResult:
    """The grid search of one step (``index`` is None when no candidate is feasible)."""

    landscape: Landscape = field(repr=False)
    index: int | None
    seconds: float

    @property
    def evaluated(self) -> int:
        return len(self.landscape.feet)

    @property
    def foot(self) -> np.ndarray | None:
        return None if self.index is None else self.landscape.feet[self.index]

    @property
    def cost(self) -> float | None:
        return None if self.index is None else float(self.landscape.cost[self.index])


def candidate_feet(terrain: Terrain, back_x: float, step_length: tuple[float, float],
                   spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Grid candidates in the step window: feet (B, 2) on the terrain and their slopes (B,)."""
    xs = terrain.candidates(spacing, back_x + step_length[0], back_x + step_length[1])
    feet = np.column_stack([xs, np.asarray(terrain.height(xs), float).reshape(-1)]) if len(xs) \
        else np.zeros((0, 2))
    slopes = np.asarray(terrain.slope(xs), float).reshape(-1) if len(xs) else np.zeros(0)
    return feet, slopes


def grid_search(path: ComPath, terrain: Terrain, back, v_back: float, v_front: float,
                model: StepModel, spacing: float, progress_weight: float = 0.0,
                tie_break: str = "progress") -> GridResult:
    """The paper's search: S at each terrain point in the step window, feasible minimum kept."""
    started = time.perf_counter()
    back = np.asarray(back, float)
    feet, slopes = candidate_feet(terrain, back[0], model.step_length, spacing)
    if len(feet) == 0:
        feet = np.array([[back[0] + model.step_length[1], float(terrain.height(back[0]))]])
        slopes = np.zeros(1)
        allowed = np.zeros(1, bool)
    else:
        allowed = None
    land = cost_landscape(path, back, feet, v_back, v_front, model,
                          back_slope=float(terrain.slope(back[0])), front_slopes=slopes,
                          allowed=allowed)
    index = select(land.cost, feet[:, 0] - back[0], progress_weight, tie_break)
    return GridResult(land, index, time.perf_counter() - started)
