"""Replanning in a run: when to call a replanner, and where its plan's time starts.

The trigger (:class:`ReplanTrigger`). Once per stance, a little after the CoM has passed over
the stance foot (:data:`CHECK_FRACTION` of the way from that apex to the planned lift-off), and
at the first control after a push that lies past the apex, the apex velocity over the stance
foot is predicted from the measured state ``(x, xd)``: the phase curve of the plan's path
through that state (eq. (6), integrated in x back to the foot, :func:`predict_apex`). When it
differs from the plan's by more than :data:`THRESHOLD` (2 %), or a push came since the last
check, the replanner is called: ``replanner(plan, stance, x, xd) -> Plan``, a plan from that
stance foothold on whose apex over it is the predicted one; the controller follows it from the
next swing (:meth:`~planner.sim.controller.Controller.set_plan`). A nominal run stays within
the threshold and replans nothing.

The replan redirects the swing foot in flight (the new plan's first foothold is the one it
lands on), so the new first transition must leave it time: a replanner that takes the keyword
``earliest`` (:func:`planner.replan` does) is given ``earliest = x + xd * MIN_SWING``, the
transition past that x (without it a forward push made replanning choose a foothold whose
transition came 5 ms later, which the foot never reached; docs/replanning.md). A swing foot
due within :data:`MIN_REDIRECT` lands where planned, and the check (a push's replan too) waits
for the next stance, when the phase curve through the measured state on that foot passes its
apex at least as fast as planned (within the threshold): a forward push, after which the foot
would be sent much further in the few ms left. A slower CoM (a backward push) may not get over
it: the foot is redirected then, nearer.

A replan that no step of the spec's ``gait.min_swing_time`` can carry, or that cannot steer the
apex velocity back under it (a forward push: at 1.3 m/s a 0.4 m step has no room for a 0.2 s
swing beside its double support, nor a slowing one at 1.24 m/s), is made with recovery steps,
whose swing may be :data:`~planner.planners.replan_recovery.RECOVERY_SWING` of the first plan's
(``planner.replan(..., recovery=seconds)``: a replanned plan's is not cut again): the new plan's
problem says so (its
``gait.min_swing_time``), and the record's reason names it. A light leg (the point robot) takes
such a swing; without it the push is not replanned at all, or its speed is kept.

The new plan's time 0 is its apex over the stance foot; the same phase curve gives how long ago
the CoM passed it (:func:`time_to_apex`), which places the new plan in the run's time.
"""

from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..model.dynamics import dw_dx
from ..planners.replan_recovery import RECOVERY_SWING

#: Relative difference of the predicted apex velocity from the plan's that triggers a replan.
THRESHOLD = 0.02
#: Where in the stance past its apex the check runs (0: at the apex, 1: at lift-off).
CHECK_FRACTION = 0.3
#: RK4 steps of the prediction over the stance [-].
NODES = 64
#: The replanned first transition (the swing foot's touchdown on the new foothold) lies at
#: least this long [s] after the replan at the measured speed, ``earliest = x + xd * MIN_SWING``:
#: the swing foot in flight needs time to reach a new foothold.
MIN_SWING = 0.05
#: A swing foot due to touch down within this long [s] lands where it was planned: the check
#: waits for the next stance (a push is replanned from there, past its apex).
MIN_REDIRECT = 0.02
#: A swing foot due within this long [s] lands where it was planned whatever the CoM's speed
#: (no foot is redirected in 10 ms).
MIN_REDIRECT_ANY = 0.01


def predict_apex(path, foot, x: float, xd: float, nodes: int = NODES) -> tuple[float, float]:
    """Apex velocity [m/s] over ``foot`` of the phase curve through ``(x, xd)`` on ``path``,
    and the time [s] from that state to the apex (negative when the CoM is past the foot).

    RK4 on ``dw/dx`` (``w = xd^2``, :func:`planner.model.dynamics.dw_dx`) from ``x`` to the
    foot's x, the time ``integral dx / xd`` by the trapezoid rule on the same nodes. A curve
    that stalls before the apex gives ``(nan, inf)``.
    """
    px, pz = float(foot[0]), float(foot[1])
    if abs(px - x) < 1e-12:
        return abs(xd), 0.0
    xs = np.linspace(x, px, 2 * nodes + 1)
    g, dg, d2g = (np.asarray(v, float).tolist() for v in path.derivatives(xs))
    xs = xs.tolist()
    h = (px - x) / nodes
    w = xd * xd
    ws = [w]

    def f(i, wi):
        return dw_dx(xs[i], wi, g[i], dg[i], d2g[i], px, pz)

    for k in range(nodes):
        i = 2 * k
        k1 = f(i, w)
        k2 = f(i + 1, w + 0.5 * h * k1)
        k3 = f(i + 1, w + 0.5 * h * k2)
        k4 = f(i + 2, w + h * k3)
        w = w + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if not w > 0.0:
            return math.nan, math.inf
        ws.append(w)
    speeds = np.sqrt(ws)
    tau = float(np.sum(0.5 * h * (1.0 / speeds[1:] + 1.0 / speeds[:-1])))
    return float(math.sqrt(w)), tau


def time_to_apex(path, foot, x: float, xd: float) -> float:
    """[s] from the state ``(x, xd)`` to the apex over ``foot`` (:func:`predict_apex`)."""
    return predict_apex(path, foot, x, xd)[1]


@dataclass
class ReplanTrigger:
    """When a run calls its replanner (module docstring).

    Parameters
    ----------
    replanner
        ``(plan, stance, x, xd) -> Plan``.
    plan
        The plan being followed (replaced by each new one).
    """

    replanner: object
    plan: object
    threshold: float = THRESHOLD
    min_swing: float = MIN_SWING
    min_redirect: float = MIN_REDIRECT
    checked: set = field(default_factory=set)
    pushed: bool = False
    pushed_past_apex: bool = False
    #: [s] the first plan's ``gait.min_swing_time`` in force (None: a plan without its spec)
    spec_floor: float | None = None

    def __post_init__(self):
        problem = getattr(self.plan, "problem", None)
        if self.spec_floor is None and problem is not None:
            self.spec_floor = float(problem.gait.swing_time_floor)

    def due(self, t: float, reference, stance: int, x: float, xd: float | None = None) -> bool:
        """Whether to check now: the CoM has passed the stance's check point, or a push lies
        past the apex over the stance foot; not (given ``xd``) while the swing foot is due
        within :data:`MIN_REDIRECT` and the CoM, on that foot, gets over it at least as fast
        as planned, nor within :data:`MIN_REDIRECT_ANY` whatever the speed (module
        docstring). Positions and times are the plan's at the measured x (the reference may
        run on a phase clock), so a slower CoM leaves its swing foot more time."""
        feet = reference.footholds
        if stance >= len(feet) - 1 or x < feet[stance, 0]:
            return False     # the last stance, or the CoM before its apex (a double support)
        if stance < reference_offset(reference, self.plan):
            # a foot of a foothold before the followed plan's F0 (the new stance foot lifted
            # off for a moment while the old one is still down): nothing to replan from
            return False
        landing = float(reference.x_touch[stance + 1]) if hasattr(reference, "x_touch") \
            else math.nan
        if not math.isfinite(landing):
            landing = float(reference.at_time(reference.touchdown(stance + 1)).x) \
                if math.isfinite(reference.touchdown(stance + 1)) else math.inf
        if not self.pushed:
            if stance in self.checked:
                return False
            apex = float(feet[stance, 0])
            if not (math.isfinite(landing) and x >= apex + CHECK_FRACTION * (landing - apex)):
                return False
        if xd is not None and xd > 0.0 and math.isfinite(landing):
            left = (landing - x) / xd        # [s] until the swing foot lands
            if left < self.min_redirect:
                # the swing foot is about to land: a CoM at least as fast as planned over it
                # lets it land where planned, the check waits for the next stance
                ahead = predict_apex(self.plan.path, feet[stance + 1], x, xd)[0]
                planned = reference.apex_velocity(stance + 1)
                if left < MIN_REDIRECT_ANY or (math.isfinite(ahead)
                                               and ahead >= planned * (1.0 - self.threshold)):
                    return False
        return True

    def check(self, t: float, reference, stance: int, x: float, xd: float):
        """The replanned plan and its record, or None (module docstring)."""
        self.checked.add(stance)
        pushed, self.pushed = self.pushed, False
        planned = reference.apex_velocity(stance)
        predicted, _tau = predict_apex(self.plan.path, reference.footholds[stance], x, xd)
        off = abs(predicted / planned - 1.0) if math.isfinite(predicted) else math.inf
        if not pushed and off <= self.threshold:
            return None
        reason = "push" if pushed else (f"apex velocity {predicted:.3f} m/s predicted, "
                                        f"{planned:.3f} m/s planned")
        local = stance - reference_offset(reference, self.plan)
        start = time.perf_counter()
        new = self._call(self.plan, local, x, xd)
        floor = self.spec_floor
        if floor is not None and getattr(new, "problem", None) is not None \
                and new.problem.gait.swing_time_floor < floor:
            reason += (f" (recovery steps: gait.min_swing_time "
                       f"{new.problem.gait.swing_time_floor:g} s)")
        seconds = time.perf_counter() - start
        self.plan = new
        record = {"time": float(t), "stance": int(stance), "seconds": float(seconds),
                  "steps": len(new.steps), "reason": reason}
        return new, record


    def _call(self, plan, local: int, x: float, xd: float):
        """The replanner's plan, with ``earliest`` and ``recovery`` (half the first plan's floor)
        where it takes them."""
        options = {}
        if takes(self.replanner, "earliest"):
            options["earliest"] = float(x) + max(float(xd), 0.0) * self.min_swing
        if takes(self.replanner, "recovery") and self.spec_floor is not None:
            # half the first plan's floor: a replanned plan's floor is not cut again
            options["recovery"] = RECOVERY_SWING * self.spec_floor
        return self.replanner(plan, local, x, xd, **options)


def takes(replanner, keyword: str) -> bool:
    """Whether ``replanner`` takes ``keyword`` (:func:`planner.replan` takes ``earliest`` and
    ``recovery``; a replanner ``(plan, stance, x, xd)`` is called without them)."""
    try:
        params = inspect.signature(replanner).parameters.values()
    except (TypeError, ValueError):
        return False
    return any(p.name == keyword or p.kind is p.VAR_KEYWORD for p in params)



def reference_offset(reference, plan) -> int:
    """Index in the run's footholds of ``plan``'s F0 (a replanned plan starts on a later
    foothold; its footholds are the run's last ones)."""
    return len(reference.footholds) - len(plan.footholds)
