"""Cost landscapes: the step cost (the strain energy S by default) for every candidate front
foot (docs/math.md section 5).

Everything is vectorised over the candidates; each infeasible candidate keeps its reason. The
landscape knows no particular cost or limit: it evaluates the model's cost and loops over the
model's limits (:mod:`planner.model.limits`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..arrays import every, some
from ..geometry.path import ComPath
from ..model.limits import Candidates, NoStep, Stance, StepLimit, StepWindow
from ..model.reasons import FIRST_USER_CODE, Reason, ReasonInfo, describe
from ..phase.curves import PhaseCurves, batched, phase_curve, propagate_joined
from ..phase.transition import Transitions, step_transitions
from .double_support import Support, check_legs, solve_supports, with_times
from .model import StepModel

OK = int(Reason.OK)
#: Rounding allowed on a step limit's excess [m] (the transition is exact to about 1e-15 m).
STEP_LIMIT_TOL = 1e-12
#: Nodes per panel of the curves that locate the transitions in the whole-sequence search
#: (``cost_landscape(..., transition_nodes=...)``): 12 Chebyshev-Lobatto nodes give the
#: transitions of 20 to about 2e-15 m (their times only to about 4e-8 s, which the search does
#: not read), at 0.6 of the nodes and 0.36 of the integration products.
SEARCH_TRANSITION_NODES = 12


@dataclass(frozen=True, eq=False)
class Landscape:
    """S for each candidate front foot; NaN and a reason where infeasible."""

    back: np.ndarray          # (2,) [m], or (B, 2): one back foot per candidate
    feet: np.ndarray          # (B, 2) [m]
    cost: np.ndarray          # (B,) the model's cost, NaN where infeasible
    reason: np.ndarray        # (B,) codes: planner.model.reasons.Reason, or a user limit's
    transitions: Transitions
    back_stance: PhaseCurves | None = field(repr=False)   # back foot's curve on [p1, x_tp]
    front_stance: PhaseCurves | None = field(repr=False)  # front foot's curve on [x_tp, p2]
    codes: dict[int, ReasonInfo] = field(default_factory=dict, repr=False)  # user limits' codes
    support: Support | None = field(default=None, repr=False)   # double supports (T > 0)

    @property
    def feasible(self) -> np.ndarray:
        return self.reason == OK

    def take(self, rows) -> Landscape:
        """The landscape of the candidates ``rows`` (an index array or a slice): the same
        costs, reasons, transitions and curves, as if only they had been evaluated."""
        pick = lambda c: None if c is None else c.take(rows)
        back = self.back if self.back.ndim == 1 else self.back[rows]
        return Landscape(back, self.feet[rows], self.cost[rows], self.reason[rows],
                         self.transitions.take(rows), pick(self.back_stance),
                         pick(self.front_stance), self.codes, pick(self.support))

    def describe(self, code: int) -> ReasonInfo:
        """Message and hint of a reason code of this landscape."""
        return describe(code, self.codes)

    def reasons(self) -> list[str]:
        return [self.describe(r).message for r in self.reason]

    def reason_counts(self) -> dict[str, int]:
        """Message -> number of candidates, over every reason present (``ok`` included)."""
        codes, counts = np.unique(self.reason, return_counts=True)
        return {self.describe(c).message: int(n) for c, n in zip(codes, counts)}

    def hints(self, most: int = 2) -> list[str]:
        """What to change, for the most frequent reasons candidates failed (at most ``most``)."""
        codes, counts = np.unique(self.reason[self.reason != OK], return_counts=True)
        hints = []
        for c in codes[np.argsort(-counts, kind="stable")]:
            hint = self.describe(c).hint
            if hint and hint not in hints:
                hints.append(hint)
        return hints[:most]


def stance(curves: PhaseCurves, slope) -> Stance:
    """The nodes of a batch of stance curves, as the limits see them (slope (B,) under each foot)."""
    px, pz = curves.foot[:, 0:1], curves.foot[:, 1:2]
    return Stance(curves.x, curves.z, px, pz, curves.w, curves.zdd, np.asarray(slope)[:, None])


#: The built-in candidate limits, whose verdict on a candidate reads its back foot elementwise
#: (the step window its x, the no-step zones none of it): :func:`candidate_ok` asks them once
#: for a batch with one back foot per candidate, the back feet given as columns (2, B).
BACK_ELEMENTWISE = (StepWindow, NoStep)


def candidate_ok(lim, back: np.ndarray, feet: np.ndarray, allowed) -> np.ndarray:
    """(B,) bool: the candidates a candidate limit allows. A limit sees one back foot (2,) at a
    time (:class:`~planner.model.limits.Candidates`), so a batch with one back foot per
    candidate (B, 2) is asked run by run of equal back feet (a limit of
    :data:`BACK_ELEMENTWISE` at once: the same verdicts)."""
    if back.ndim == 1 or type(lim) in BACK_ELEMENTWISE:
        return np.asarray(lim.candidate_ok(Candidates(back.T, feet, allowed)), bool)
    ok = np.zeros(len(feet), bool)
    starts = np.flatnonzero(np.append(True, np.any(back[1:] != back[:-1], axis=1)))
    for a, b in zip(starts, np.append(starts[1:], len(feet))):
        ok[a:b] = lim.candidate_ok(Candidates(back[a], feet[a:b],
                                              None if allowed is None else allowed[a:b]))
    return ok


def exceeded(excess, shape: tuple[int, int], valid: np.ndarray | None) -> np.ndarray:
    """(rows,) bool: a stance limit's excess (broadcast to the nodes' ``shape``) is positive at
    some valid node of each row (``valid`` None: every node is): the largest over the row's
    valid nodes is. The largest over the nodes of a transposed copy (numpy's maximum along
    short rows takes them one at a time, twice as slow; a maximum is exact, and NaN wins either
    way: the same verdicts)."""
    a = excess if np.shape(excess) == shape else np.broadcast_to(excess, shape)
    if valid is not None:
        a = np.where(valid, a, -np.inf)
    return np.ascontiguousarray(a.T).max(axis=0) > 0


def cost_landscape(path: ComPath, back, feet, v_back, v_front,
                   model: StepModel = StepModel(), back_slope=0.0,
                   front_slopes=None, allowed=None, curves: bool = True,
                   transition_nodes: int | None = None, support_guess=None) -> Landscape:
    """The cost landscape (``model.cost``, the strain energy S by default) for a back foot (2,)
    and candidate front feet (B, 2), each infeasible candidate with its reason.

    Parameters
    ----------
    back
        The back foot (2,) [m], or one back foot per candidate (B, 2): a batch of steps from
        several back feet in one evaluation (the whole-sequence planners), the same costs as
        one call per back foot.
    v_back, v_front
        Apex velocities [m/s] over the back and front foot: numbers, or one per candidate (B,).
    back_slope, front_slopes
        Terrain slopes at the feet (friction cone orientation); ``back_slope`` a number or one
        per candidate (B,).
    allowed
        Optional (B,) bool: False marks a candidate in a no-step zone.
    curves
        Keep every candidate's stance curves (``back_stance``, ``front_stance``; the figures
        draw them). With False, the stance curves and the cost are computed only for the
        candidates still feasible once the transitions, candidate and step limits are known
        (the same costs and reasons, less work where most fail: the whole-sequence search),
        and the landscape keeps no curves (None).
    transition_nodes
        Nodes per panel of the step's two curves over its whole span, which locate the
        transition (the exact phase; None: the model's). A search that reads no transition
        times passes :data:`SEARCH_TRANSITION_NODES`: the same transitions, verdicts and costs
        to rounding (docs/performance.md), the times less accurate (they converge more
        slowly; a record is evaluated again with the model's nodes).
    support_guess
        Optional ``(σ_td, σ_lo)`` (B,) where each candidate's double-support Newton starts
        (NaN: from the instant switch), e.g. the same step's solution at another resolution:
        the same solution to the solver's tolerances, in fewer iterations.
    """
    feet = np.atleast_2d(np.asarray(feet, dtype=float))
    B = len(feet)
    back = np.asarray(back, dtype=float)
    back = back.reshape(2) if back.size == 2 and back.ndim < 2 else back.reshape(B, 2)
    backs = batched(back, feet.shape)
    v_back, v_front = batched(v_back, (B,)), batched(v_front, (B,))
    opts = model.phase_options()
    pair_opts = opts if transition_nodes is None or model.phase != "exact" else \
        dict(opts, nodes=min(int(transition_nodes), opts["nodes"]))
    tr = step_transitions(path, backs, feet, v_back, v_front, method=model.transition,
                          phase=model.phase, **pair_opts)
    reason = tr.reason.copy()
    allowed = None if allowed is None else np.asarray(allowed, bool)
    stance_limits, step_limits = [], []
    double = model.double_support > 0
    for lim, code in model.coded_limits:
        if lim.stance:
            stance_limits.append((lim, code))
            continue
        if double and isinstance(lim, StepLimit):   # over the double support (solve_supports)
            step_limits.append((lim, code))
            continue
        if isinstance(lim, StepLimit):
            excess = np.max(np.array(lim.step_excess(backs[:, 0], feet[:, 0], tr.x,
                                                     lim.values()), float), axis=0)
            ok = excess <= STEP_LIMIT_TOL
        else:
            ok = candidate_ok(lim, back, feet, allowed)
        if not every(ok):
            reason[(reason == OK) & ~ok] = code
    slopes_front = np.zeros(B) if front_slopes is None else batched(front_slopes, (B,))
    slopes_back = batched(back_slope, (B,))
    support = None
    if double:
        if model.phase != "exact":
            raise ValueError("gait.double_support > 0 needs solver.phase: exact")
        support = solve_supports(path, tr, reason, model, backs, feet, step_limits,
                                 support_guess)
        check_legs(support, reason, stance_limits, slopes_back, slopes_front, exceeded)
    # The rows whose stance curves are computed: all, or the ones still feasible.
    rows = slice(None) if curves else np.flatnonzero(reason == OK)
    cost = np.empty(B)
    cost.fill(np.nan)
    c1 = c2 = joined = None
    if curves or rows.size:
        backs_r, feet_r, sub = backs[rows], feet[rows], reason[rows]
        # The stance curves end at the transition (the energy's quadrature splits there); an
        # infeasible candidate gets the mid-step instead, its cost is discarded below.
        if model.phase == "exact":   # the σ of the feet and of the transition are known already
            sig_b, sig_f = tr.sigma_back[rows], tr.sigma_front[rows]
            sig_tp = np.where(sub == OK, tr.sigma[rows], 0.5 * (sig_b + sig_f))
            sig_td = sig_lo = sig_tp
            if double:     # the back stance ends at the touchdown, the front's at the lift-off
                sig_td = np.where(sub == OK, support.sig_td[rows], sig_tp)
                sig_lo = np.where(sub == OK, support.sig_lo[rows], sig_tp)
            # Each stance spans part of its pair's span, from the same foot (grading grows
            # with the span): ungraded pair curves have ungraded stances (nothing to find).
            grade = 0 if tr.back.grade == 0 else None
            joined, (c1, c2) = propagate_joined(path, [(backs_r, v_back[rows], sig_b, sig_td),
                                                       (feet_r, v_front[rows], sig_f, sig_lo)],
                                                grade=grade, **opts)
        else:
            x_tp = np.where(sub == OK, tr.x[rows], 0.5 * (backs_r[:, 0] + feet_r[:, 0]))
            c1 = phase_curve(path, backs_r, v_back[rows], x_tp, method=model.phase, **opts)
            c2 = phase_curve(path, feet_r, v_front[rows], x_tp, method=model.phase, **opts)
        if double:
            idx = np.arange(B)[rows]
            ds = support.aligned(idx)
            cost_r = np.full(len(idx), np.nan) if ds is None else \
                model.cost.evaluate_double(c1, ds.curve, c2, backs_r[:, 0], feet_r[:, 0])
        elif joined is None:
            cost_r = model.cost.evaluate(c1, c2, backs_r[:, 0], feet_r[:, 0])
        else:
            cost_r = model.cost.evaluate_stances(joined, backs_r[:, 0], feet_r[:, 0])
        # A stance limit bounds every node of both stances: of their joined batch at once
        # where they were propagated together (the same nodes, back rows then front rows).
        if joined is not None:
            stances = [(stance(joined, np.concatenate([slopes_back[rows], slopes_front[rows]])),
                        joined.valid)]
        else:
            stances = [(stance(c1, slopes_back[rows]), c1.valid),
                       (stance(c2, slopes_front[rows]), c2.valid)]
        # (None where every node is valid, the usual case: nothing to mask)
        stances = [(st, valid.shape, None if every(valid) else valid) for st, valid in stances]
        for lim, code in stance_limits:
            values = lim.values()
            bad = np.zeros(len(feet_r), bool)
            for st, shape, valid in stances:
                worst = exceeded(lim.stance_excess(st, values), shape, valid)
                bad |= worst if joined is None else worst[:len(bad)] | worst[len(bad):]
            if some(bad):       # (most steps exceed no limit: nothing to mark)
                sub[(sub == OK) & bad] = code
        if any(valid is not None for _, _, valid in stances):
            bad_curve = ~(c1.valid.all(axis=1) & c2.valid.all(axis=1))
            first = np.where(c1.reason != OK, c1.reason, c2.reason)
            sub = np.where((sub == OK) & bad_curve, np.where(first != OK, first, 1), sub)
        reason[rows] = sub
        cost[rows] = cost_r
        if double:
            support = with_times(support, c1, c2, np.arange(B)[rows])
        if not curves:
            c1 = c2 = None
    cost = np.where(reason == OK, cost, np.nan)
    user_codes = {c: lim.info(c) for lim, c in model.coded_limits if c >= FIRST_USER_CODE}
    return Landscape(back, feet, cost, reason, tr, c1, c2, user_codes, support)
