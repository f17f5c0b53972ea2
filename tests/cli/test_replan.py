"""``planner replan``: a certified new plan.json from a written plan and a measured state,
the same footholds as the library call; bad flags exit 2 with one line; an unrecoverable state
exits 3 with the reason."""

from __future__ import annotations

import numpy as np
import pytest

import planner
from planner.cli.main import main
from planner.results.plan import Plan


@pytest.fixture
def plan_file(shipped_plan, tmp_path):
    path = tmp_path / "plan.json"
    shipped_plan("rough").save(path)
    return path


def test_replan_writes_a_certified_plan(plan_file, shipped_plan, tmp_path, capsys):
    out = tmp_path / "new"
    x, xd = -0.25, 1.25
    assert main(["replan", str(plan_file), "--stance", "1", "--x", str(x), "--xd", str(xd),
                 "--out", str(out), "--quiet"]) == 0
    assert str(out / "plan.json") in capsys.readouterr().out
    written = Plan.load(out / "plan.json")
    assert written.verify().verification["ok"]
    assert main(["verify", str(out / "plan.json"), "--quiet"]) == 0
    direct = planner.replan(Plan.load(plan_file), 1, x, xd)
    np.testing.assert_allclose(written.footholds, direct.footholds, atol=1e-12)
    np.testing.assert_allclose(written.footholds[0], shipped_plan("rough").footholds[1])


def test_default_folder_beside_the_plan(plan_file):
    assert main(["replan", str(plan_file), "--stance", "2", "--x", "0.2", "--xd", "1.0",
                 "--quiet"]) == 0
    assert (plan_file.parent / "replan" / "plan.json").is_file()


@pytest.mark.parametrize("args,named", [
    (["--stance", "one", "--x", "0", "--xd", "1"], "--stance"),
    (["--stance", "99", "--x", "0", "--xd", "1"], "--stance"),
    (["--stance", "1", "--x", "abc", "--xd", "1"], "--x"),
    (["--stance", "1", "--x", "0", "--xd", "inf"], "--xd"),
    (["--stance", "1", "--x", "50", "--xd", "1"], "--x"),
    (["--stance", "1", "--x", "0", "--xd", "1", "--horizon", "0"], "--horizon")])
def test_bad_flags_exit_2_with_one_line(plan_file, tmp_path, capsys, args, named):
    assert main(["replan", str(plan_file), *args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(named)


def test_unreadable_plan_exits_2(tmp_path, capsys):
    bad = tmp_path / "plan.json"
    bad.write_text("{not json")
    assert main(["replan", str(bad), "--stance", "1", "--x", "0", "--xd", "1"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_unrecoverable_state_exits_3(plan_file, tmp_path, capsys):
    assert main(["replan", str(plan_file), "--stance", "1", "--x", "-0.45", "--xd", "0.05",
                 "--out", str(tmp_path / "o")]) == 3
    err = capsys.readouterr().err
    assert "cannot recover: xdot 0.05 m/s" in err and "stalls before the apex" in err


def test_replan_recovery_flag(plan_file, tmp_path, capsys):
    """``--recovery``: the forward-pushed state of the test above comes back to the plan's
    speed; without it a line says the speed is kept."""
    args = ["replan", str(plan_file), "--stance", "1", "--x", "-0.25", "--xd", "1.25"]
    assert main([*args, "--out", str(tmp_path / "kept")]) == 0
    assert "comes back to" in capsys.readouterr().err
    assert main([*args, "--recovery", "--out", str(tmp_path / "back")]) == 0
    assert "recovery steps" in capsys.readouterr().err
    back = Plan.load(tmp_path / "back" / "plan.json")
    assert back.steps[-1].v_front == pytest.approx(1.0)
