"""The plan's swing-foot trajectories: the rule lives in the model (:mod:`planner.model.swing`),
which the certificate shares; re-exported here beside the plan that uses it."""

from ..model.swing import (ACCELERATION_RATIO, COM_SAMPLES, SPEED_RATIO, SWING_RELIEF, Swing,
                           carry_clearance, design_lift, headrooms, lift_shape, make_swing,
                           minimum_jerk, minimum_jerk_rate, minimum_snap, minimum_snap_rate,
                           needed_lift, plan_swings, swing_failures)

__all__ = ["ACCELERATION_RATIO", "COM_SAMPLES", "SPEED_RATIO", "SWING_RELIEF", "Swing",
           "carry_clearance", "design_lift", "headrooms", "lift_shape", "make_swing",
           "minimum_jerk", "minimum_jerk_rate", "minimum_snap", "minimum_snap_rate",
           "needed_lift", "plan_swings", "swing_failures"]
