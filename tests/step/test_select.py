"""The selection rule (docs/math.md section 6): minimum score, the progress weight, ties and
their tolerance, infeasible steps."""

from __future__ import annotations

import numpy as np
import pytest

from planner.step.select import TIE_BREAKS, TIE_TOL, score, select


def pick(costs, steps, weight=0.0, tie_break="progress"):
    return select(np.array(costs, float), np.array(steps, float), weight, tie_break)


def test_score_is_cost_minus_the_progress_bonus():
    assert score(1.0, 0.2, 3.0) == pytest.approx(0.4, abs=1e-15)
    np.testing.assert_allclose(score(np.array([1.0, 1.5]), np.array([0.2, 0.4]), 2.0), [0.6, 0.7])
    assert score(2.0, 0.3, 0.0) == 2.0


def test_minimum_score_wins():
    assert pick([3.0, 1.0, 2.0], [0.1, 0.2, 0.3]) == 1
    assert pick([3.0, 1.0, 0.5], [0.1, 0.2, 0.3]) == 2
    assert pick([0.2, 0.7, 0.9], [0.3, 0.2, 0.1]) == 0


def test_progress_weight_trades_cost_for_step_length():
    """Costs 1.0 and 1.5 for steps 0.2 and 0.4 m: the longer step wins once the weight passes
    the break-even (1.5 - 1.0)/(0.4 - 0.2) = 2.5 per metre."""
    costs, steps = [1.0, 1.5], [0.2, 0.4]
    assert pick(costs, steps, 0.0) == 0
    assert pick(costs, steps, 2.0) == 0        # scores 0.6 / 0.7
    assert pick(costs, steps, 3.0) == 1        # scores 0.4 / 0.3
    # at the break-even the scores tie, and the tie rule decides
    assert pick(costs, steps, 2.5, "progress") == 1
    assert pick(costs, steps, 2.5, "nearest") == 0


def test_ties_go_to_the_longest_or_the_shortest_step():
    costs, steps = [0.0, 0.0, 0.0, 5.0], [0.2, 0.3, 0.1, 0.4]
    assert pick(costs, steps, tie_break="progress") == 1   # 0.4 m costs more: not a tie
    assert pick(costs, steps, tie_break="nearest") == 2


def test_tie_tolerance_absolute_part():
    """At a best score of 0 the tolerance is TIE_TOL = 1e-12 alone."""
    assert TIE_TOL == 1e-12
    steps = [0.1, 0.3]
    assert pick([0.0, 0.9e-12], steps, tie_break="progress") == 1   # within: a tie
    assert pick([0.9e-12, 0.0], steps, tie_break="nearest") == 0
    assert pick([0.0, 1.1e-12], steps, tie_break="progress") == 0   # just above: no tie
    assert pick([1.1e-12, 0.0], steps, tie_break="nearest") == 1


def test_tie_tolerance_relative_part():
    """At a best score of 1000 the tolerance is 1e-12 + 1e-9 * 1000 = 1.000000001e-6."""
    steps = [0.1, 0.3]
    assert pick([1000.0, 1000.0 + 0.9e-6], steps, tie_break="progress") == 1
    assert pick([1000.0 + 0.9e-6, 1000.0], steps, tie_break="nearest") == 0
    assert pick([1000.0, 1000.0 + 1.1e-6], steps, tie_break="progress") == 0
    assert pick([1000.0 + 1.1e-6, 1000.0], steps, tie_break="nearest") == 1


def test_tie_tolerance_of_a_negative_best_score():
    """The relative part uses |best|: scores -1000 and -1000 + 0.9e-6 tie."""
    costs = np.array([0.0, 0.9e-6])
    steps = np.array([0.1, 0.1])            # the same bonus for both
    weight = 10000.0                          # both scores near -1000
    assert pick(costs, steps, weight, "nearest") == 0
    steps = np.array([0.1, 0.1 + 1e-12])      # barely longer: still within the tolerance
    assert pick(costs, steps, weight, "progress") == 1
    assert pick(costs + [0.0, 1.2e-6], steps, weight, "progress") == 0


def test_infeasible_candidates_are_never_chosen():
    assert pick([np.nan, 2.0, np.nan], [0.4, 0.1, 0.2]) == 1
    assert pick([np.nan, 0.0, 0.0], [0.4, 0.1, 0.2], tie_break="progress") == 2
    assert pick([np.nan, np.nan], [0.1, 0.2]) is None
    assert pick([], []) is None


def test_unknown_tie_break_is_refused():
    assert TIE_BREAKS == ("progress", "nearest")
    with pytest.raises(ValueError, match="tie_break"):
        pick([1.0, 2.0], [0.1, 0.2], tie_break="longest")
    with pytest.raises(ValueError):
        pick([np.nan], [0.1], tie_break="")


def test_select_takes_plain_sequences():
    assert select([1.0, 2.0], [0.1, 0.2]) == 0
