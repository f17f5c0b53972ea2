"""``planner animate``: a small problem animated end to end; its formats are the library's."""

from __future__ import annotations

import pytest

from planner.cli.commands import ANIMATION_FORMATS
from planner.cli.main import main
from planner.viz import animate as animate_viz


#: A short walk over a 5 cm step, planned on a coarse grid in a fraction of a second.
WALK = """
terrain: {points: [[-1.0, 0.0], [0.0, 0.0], [0.2, 0.05], [1.0, 0.05]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.15, 0.35]}
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints: [{x: 0.9, z: 1.0, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 0.0}
solver: {foot_search: grid, grid_step: 0.02}
"""


@pytest.mark.slow   # about 1 s: the quick selection stays under 30 s
def test_cli_animate_small_problem(tmp_path, capsys):
    spec = tmp_path / "walk.yaml"
    spec.write_text(WALK)
    rc = main(["animate", str(spec), "--out", str(tmp_path / "o"), "--fps", "5", "--quiet"])
    assert rc == 0
    assert (tmp_path / "o" / "animation.gif").stat().st_size > 0
    assert "animation.gif" in capsys.readouterr().out
    assert main(["animate", str(spec), "--out", str(tmp_path / "o"), "--fps", "0"]) == 2


def test_fps_error_names_the_flag(capsys):
    assert main(["animate", "step_up", "--fps", "0"]) == 2
    assert capsys.readouterr().err.strip() == "--fps: must be a positive integer, got 0"


def test_cli_formats_are_the_librarys():
    assert ANIMATION_FORMATS == animate_viz.FORMATS


def test_mp4_without_ffmpeg_is_bad_input(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(animate_viz, "can_write", lambda fmt: fmt == "gif")
    spec = tmp_path / "walk.yaml"
    spec.write_text(WALK)
    assert main(["animate", str(spec), "--out", str(tmp_path / "o"), "--format", "mp4"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("--format: mp4 needs ffmpeg, which is not installed: install ffmpeg or use "
                   "--format gif")
    assert not (tmp_path / "o").exists()       # refused before planning or writing


def test_speed_must_be_positive(capsys):
    assert main(["animate", "step_up", "--speed", "0"]) == 2
    assert capsys.readouterr().err.strip() == "--speed: must be a positive number, got 0"


@pytest.mark.slow   # about 3 s
def test_cli_animate_prints_progress_in_slow_motion(tmp_path, capsys):
    spec = tmp_path / "walk.yaml"
    spec.write_text(WALK)
    assert main(["animate", str(spec), "--out", str(tmp_path), "--fps", "2",
                 "--speed", "0.5"]) == 0
    err = capsys.readouterr().err
    assert "rendering animation.gif" in err and "(100 %)" in err
