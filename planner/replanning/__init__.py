"""Replanning from the CoM state the robot is really in (docs/replanning.md): :func:`replan`
returns a certified-like plan from the stance foothold and the measured (x, xd)."""

from .replanner import DEFAULT_HORIZON, Replanner, replan, replanner_of
from .state import apex_velocity_through, apex_w_through

__all__ = ["replan", "Replanner", "replanner_of", "DEFAULT_HORIZON", "apex_velocity_through",
           "apex_w_through"]
