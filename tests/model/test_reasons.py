"""Reason codes: the integers plan.json has always stored, and a message and hint for each."""

from __future__ import annotations

import pytest

from planner.model.reasons import FIRST_USER_CODE, Reason, ReasonInfo, describe

#: The codes of plan.json's landscape "reason" (docs/math.md section 5); they never change.
STORED = {"OK": 0, "SINGULAR": 1, "STOPS": 2, "FOLDS": 3, "NO_TRANSITION": 10,
          "OUTSIDE_PATH": 11, "ORDER": 12, "STEP_WINDOW": 20, "LEG_LENGTH": 21,
          "UNILATERAL": 22, "FRICTION": 23, "NO_STEP": 24}


@pytest.mark.parametrize("name, code", list(STORED.items()))
def test_reason_keeps_its_stored_code(name, code):
    assert int(Reason[name]) == code
    assert Reason(code).name == name


def test_codes_are_unique_and_below_the_user_range():
    values = [int(r) for r in Reason]
    assert len(values) == len(set(values))
    assert max(values) < FIRST_USER_CODE == 100


@pytest.mark.parametrize("reason", [r for r in Reason if r is not Reason.OK], ids=lambda r: r.name)
def test_every_failure_has_a_message_and_a_hint(reason):
    assert isinstance(reason.message, str) and reason.message.strip()
    assert isinstance(reason.hint, str) and reason.hint.strip()
    assert "\n" not in reason.message and "\n" not in reason.hint


def test_messages_tell_the_reasons_apart():
    messages = [r.message for r in Reason]
    assert len(set(messages)) == len(messages)
    assert Reason.OK.message == "ok"


def test_describe_a_built_in_code():
    info = describe(23)
    assert info == ReasonInfo(23, Reason.FRICTION.message, Reason.FRICTION.hint)
    assert describe(Reason.NO_STEP).code == 24      # an enum member works as well


def test_describe_an_unknown_code():
    info = describe(57)
    assert info.code == 57
    assert "57" in info.message and info.hint == ""
    assert describe(101).message == describe(101, {100: ReasonInfo(100, "a", "b")}).message


def test_describe_a_user_code():
    extra = {100: ReasonInfo(100, "force above the cap", "raise the cap"),
             101: ReasonInfo(101, "too close to the edge", "move the edge")}
    assert describe(100, extra) == extra[100]
    assert describe(101.0, extra) == extra[101]    # codes read back from JSON as numbers
    # a user code never hides a built-in one it does not define
    assert describe(21, extra) == describe(21)
