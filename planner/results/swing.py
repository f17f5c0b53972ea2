"""The plan's swing-foot trajectories: the rule lives in the model (:mod:`planner.model.swing`),
which the certificate shares; re-exported here beside the plan that uses it."""

from ..model.swing import (COM_SAMPLES, LIFT_FRACTION, Swing, carry_clearance, headrooms,
                           minimum_jerk, minimum_jerk_rate, needed_lift, plan_swings,
                           swing_failures)

__all__ = ["COM_SAMPLES", "LIFT_FRACTION", "Swing", "carry_clearance", "headrooms",
           "minimum_jerk", "minimum_jerk_rate", "needed_lift", "plan_swings", "swing_failures"]
