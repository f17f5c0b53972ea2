"""Why a candidate foothold (or a phase curve) is infeasible: one enum, with message and hint.

The integer values are what ``plan.json`` stores per landscape candidate (``"reason"``), so they
never change. A limit a user adds (:class:`planner.model.limits.Limit`) carries its own message
and hint and gets a code from :data:`FIRST_USER_CODE` on (see :class:`ReasonInfo`).
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

#: Codes from here on belong to the limits a user adds, in the order a step model lists them.
FIRST_USER_CODE = 100


class Reason(IntEnum):
    """A candidate's first failure; ``OK`` when it is feasible."""

    OK = 0
    SINGULAR = 1        # the phase curve's contact geometry (D <= 0)
    STOPS = 2           # the CoM stops or turns back (xd^2 <= 0)
    FOLDS = 3           # the path folds back in x
    NO_TRANSITION = 10  # the two sagittal phase curves do not meet
    OUTSIDE_PATH = 11   # a foothold or the transition beyond the CoM path
    ORDER = 12          # front foot not ahead of the back foot
    STEP_WINDOW = 20
    LEG_LENGTH = 21
    UNILATERAL = 22
    FRICTION = 23
    NO_STEP = 24
    TRANSITION_WINDOW = 25
    SWING_CLEARANCE = 26  # no swing of the family clears the terrain (planner.model.swing)
    DOUBLE_SUPPORT = 27   # no double support of gait.double_support seconds fits the step
    MIN_SWING = 28        # a stance's single support (a swing) under gait.min_swing_time

    @property
    def message(self) -> str:
        """What failed, in a few words (printed in reports and errors)."""
        return _TEXT[self][0]

    @property
    def hint(self) -> str:
        """What to change in the spec when many candidates fail for this reason."""
        return _TEXT[self][1]


_TEXT = {
    Reason.OK: ("ok", ""),
    Reason.SINGULAR: ("singular contact geometry (D <= 0)",
                      "raise robot.com_offset (the CoM is too low over the feet)"),
    Reason.STOPS: ("CoM stops or turns back (xd^2 <= 0)",
                   "raise the apex velocity or flatten the CoM path"),
    Reason.FOLDS: ("path folds back in x", "make the path headings point forward"),
    Reason.NO_TRANSITION: ("no transition: the sagittal phase curves do not meet",
                           "bring the apex velocities of consecutive footholds closer, or change "
                           "robot.step_length"),
    Reason.OUTSIDE_PATH: ("transition or foothold outside the CoM path",
                          "extend the CoM path beyond gait.goal_x"),
    Reason.ORDER: ("front foot not ahead of the back foot",
                   "raise the minimum of robot.step_length"),
    Reason.STEP_WINDOW: ("outside the step-length window", "widen robot.step_length"),
    Reason.LEG_LENGTH: ("leg length exceeded during the stance",
                        "raise robot.leg_length or lower robot.com_offset"),
    Reason.UNILATERAL: ("contact would pull on the ground (negative normal force)",
                        "lower the apex velocity or flatten the CoM path"),
    Reason.FRICTION: ("friction cone exceeded",
                      "raise robot.friction, lower the apex velocity or flatten the CoM path"),
    Reason.TRANSITION_WINDOW: ("transition outside gait.transition_window",
                               "widen gait.transition_window, or narrow the apex velocity "
                               "range"),
    Reason.SWING_CLEARANCE: ("the swing foot cannot clear the terrain by robot.swing_clearance "
                             "and stay below the CoM",
                             "lower robot.swing_clearance, raise robot.com_offset, or shorten "
                             "robot.step_length"),
    Reason.DOUBLE_SUPPORT: ("no double support of gait.double_support seconds fits the step "
                            "(p_b_x <= x_td < x_lo <= p_f_x)",
                            "lower gait.double_support, lower the apex velocity, or lengthen "
                            "robot.step_length"),
    Reason.MIN_SWING: ("the swing is shorter than gait.min_swing_time (the back stance from its "
                       "apex to x_td, or the front stance from x_lo to its apex, under half "
                       "of it)",
                       "lower gait.min_swing_time, lower the apex velocity, or raise the "
                       "minimum of robot.step_length"),
    Reason.NO_STEP: ("foothold in a keep-out zone (a no-step zone or terrain steeper than the "
                     "friction cone, widened by robot.foot_margin)",
                     "widen robot.step_length to reach past it, lower robot.foot_margin, raise "
                     "robot.friction, or move the no-step zone"),
}


class ReasonInfo(NamedTuple):
    """Message and hint of any reason code, built-in or a user limit's."""

    code: int
    message: str
    hint: str


def describe(code: int, extra: dict[int, ReasonInfo] | None = None) -> ReasonInfo:
    """Message and hint of ``code``: a :class:`Reason`, or one of ``extra`` (user limits)."""
    code = int(code)
    if extra and code in extra:
        return extra[code]
    try:
        reason = Reason(code)
    except ValueError:
        return ReasonInfo(code, f"infeasible (reason code {code})", "")
    return ReasonInfo(code, reason.message, reason.hint)
