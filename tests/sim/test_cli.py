"""``planner simulate``: a spec is planned then simulated, a plan.json certified first (a
tampered one refused, exit 3), a run that slips exits 3, bad flags exit 2 with one line, the
video is written headless, pushes and --no-replan are recorded, a plan not made for the walker
is simulated with a warning."""

from __future__ import annotations

import json

import imageio_ffmpeg
import pytest

import planner
from planner.cli import simulate as command
from planner.cli.main import main
from planner.problems import PROBLEMS_DIR
from planner.sim.walker_model import prepare_problem

#: Four steps on flat ground, planned by the grid search in a fraction of a second.
SHORT = """\
terrain: {points: [[-1.0, 0.0], [2.0, 0.0]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints: [{x: 1.4, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 0.6, max_steps: 6}
solver: {foot_search: grid, grid_step: 0.01, planner: greedy}
"""


@pytest.fixture(scope="module")
def small_yaml():
    return SHORT


@pytest.fixture(scope="module")
def small_plan(tmp_path_factory):
    """A plan.json of :data:`SHORT`, written by ``planner solve``."""
    folder = tmp_path_factory.mktemp("small")
    spec = folder / "small.yaml"
    spec.write_text(SHORT)
    assert main(["solve", str(spec), "--out", str(folder), "--no-figures", "--quiet"]) == 0
    return folder / "plan.json"


def test_a_spec_is_planned_then_simulated(tmp_path, small_yaml, capsys):
    spec = tmp_path / "small.yaml"
    spec.write_text(small_yaml)
    out = tmp_path / "out"
    assert main(["simulate", str(spec), "--out", str(out)]) == 0
    for name in ("plan.json", "sim.json", "sim.csv", "sim.png"):
        assert (out / name).stat().st_size > 0, name
    assert not (out / "sim.mp4").exists()
    data = json.loads((out / "sim.json").read_text())
    assert data["completed"] is True and data["reason"] == ""
    assert data["plan"]["problem"] == "small"
    assert "completed" in capsys.readouterr().out


def test_a_plan_json_is_simulated_with_its_options_recorded(tmp_path, small_plan):
    out = tmp_path / "run"
    status = main(["simulate", str(small_plan), "--out", str(out), "--quiet", "--push",
                   "0.5:0.05", "--push", "0.9:-0.05:0.02", "--no-replan", "--timestep",
                   "0.0005", "--mass-error", "0.05"])
    data = json.loads((out / "sim.json").read_text())
    assert status == (0 if data["completed"] else 3)
    assert [(p["dvx"], p["dvz"]) for p in data["pushes"]] == [(0.05, 0.0), (-0.05, 0.02)]
    assert data["pushes"][0]["time"] == pytest.approx(0.5, abs=5e-4)
    assert data["replanning"]["enabled"] is False and data["replans"] == []
    assert data["engine"]["timestep"] == 0.0005
    assert data["mismatch"]["mass_error"] == 0.05
    assert not (out / "plan.json").exists()      # a plan.json input is not written again


def test_a_tampered_plan_is_refused(tmp_path, small_plan, capsys):
    data = json.loads(small_plan.read_text())
    data["footholds"][2][0] += 0.01
    tampered = tmp_path / "tampered.json"
    tampered.write_text(json.dumps(data))
    out = tmp_path / "out"
    assert main(["simulate", str(tampered), "--out", str(out), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "refused" in err and "nothing simulated" in err and "Traceback" not in err
    assert not (out / "sim.json").exists()


def test_too_little_friction_exits_3_with_the_reason(tmp_path, small_plan, capsys):
    out = tmp_path / "out"
    assert main(["simulate", str(small_plan), "--out", str(out), "--quiet", "--friction",
                 "0.05"]) == 3
    data = json.loads((out / "sim.json").read_text())
    assert data["completed"] is False and data["mismatch"]["friction"] == 0.05
    assert data["reason"] in capsys.readouterr().err


def test_an_infeasible_spec_exits_3_without_a_simulation(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", "infeasible_corridor", "--out", str(out), "--quiet"]) == 3
    assert "infeasible" in capsys.readouterr().err
    assert not (out / "sim.json").exists()
    # its partial plan.json is refused too
    assert main(["simulate", str(out / "plan.json"), "--out", str(tmp_path / "again"),
                 "--quiet"]) == 3
    assert "refused" in capsys.readouterr().err
    assert not (tmp_path / "again" / "sim.json").exists()


@pytest.mark.parametrize("flags,field", [
    (["--robot", "tripod"], "--robot"),
    (["--push", "abc"], "--push"),
    (["--push", "1.0"], "--push"),
    (["--push", "-1:0.3"], "the time must be >= 0"),      # a value argparse took for an option
    (["--mass-error", "-2"], "--mass-error"),
    (["--friction", "0"], "--friction"),
    (["--friction", "-0.5"], "--friction"),
    (["--timestep", "0"], "--timestep"),
    (["--timestep", "0.02"], "--timestep"),
    (["--friction", "abc"], "--friction"),
    (["--friction", "inf"], "must be a finite number > 0"),
    (["--mass-error", "inf"], "must be a finite number > -1"),
])
def test_bad_flags_exit_2_with_one_line(tmp_path, small_plan, capsys, flags, field):
    out = tmp_path / "out"
    with_exit = None
    try:
        with_exit = main(["simulate", str(small_plan), "--out", str(out), "--quiet", *flags])
    except SystemExit as exc:          # argparse's own type errors
        with_exit = exc.code
    assert with_exit == 2
    err = capsys.readouterr().err
    assert field in err and "Traceback" not in err
    assert err.strip().splitlines()[-1].count("\n") == 0
    assert not (out / "sim.json").exists()


def test_an_unreadable_plan_exits_2(tmp_path, capsys):
    bad = tmp_path / "plan.json"
    bad.write_text("{not json")
    assert main(["simulate", str(bad), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "not JSON" in capsys.readouterr().err


def test_the_video_is_drawn_without_gl(tmp_path, small_plan):
    out = tmp_path / "out"
    assert main(["simulate", str(small_plan), "--out", str(out), "--quiet", "--video"]) == 0
    data = json.loads((out / "sim.json").read_text())
    reader = imageio_ffmpeg.read_frames(str(out / "sim.mp4"))
    meta = reader.__next__()
    frames = sum(1 for _ in reader)
    assert meta["fps"] == pytest.approx(30.0)
    assert meta["size"] == (960, 544)
    assert frames == pytest.approx(30.0 * data["duration"], abs=2)


def test_a_plan_not_made_for_the_walker_is_simulated_with_a_warning(tmp_path, capsys):
    """step_up planned without the walker's foot radius and shank keep-out: one warning line
    naming both and the fix; the walker's own plan of the spec (prepared: preparing it again
    changes nothing) gets none."""
    problem = planner.load_problem(PROBLEMS_DIR / "step_up.yaml")
    plain = planner.solve(problem)
    command._warn_unprepared(tmp_path / "plan.json", plain, "walker")
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("warning: ") and "foot_radius" in err[0] \
        and "keep-out" in err[0] and "planner simulate SPEC --robot walker" in err[0]
    prepared, notes = prepare_problem(problem)
    assert len(notes) == 2 and prepare_problem(prepared)[1] == []
    command._warn_unprepared(tmp_path / "plan.json", plain, "point")
    assert capsys.readouterr().err == ""


def test_a_push_after_the_run_is_reported_and_view_finds_the_plan(tmp_path, small_plan, capsys):
    """A push at or after the end of the run: a warning line and sim.json's
    ``pushes_not_applied``; sim.json names the plan.json simulated, where ``planner view``
    finds it though no plan.json lies beside sim.json."""
    out = tmp_path / "run"
    assert main(["simulate", str(small_plan), "--out", str(out), "--quiet", "--push",
                 "99:0.3"]) == 0
    data = json.loads((out / "sim.json").read_text())
    assert data["pushes"] == [] and data["pushes_not_applied"] == [
        {"time": 99.0, "dvx": 0.3, "dvz": 0.0}]
    assert data["plan"]["file"] == str(small_plan.resolve())
    err = capsys.readouterr().err
    assert "warning: --push 99:0.3:0 not applied: the run ended at t = " in err
    assert not (out / "plan.json").exists()
    assert main(["view", str(out / "sim.json"), "--quiet"]) == 0
    assert (out / "view.html").stat().st_size > 0
