"""``planner view``: one self-contained HTML page (plotly.js inline, no network) of a plan or a
simulation, with the plan's footholds, a time slider and the forces; the other kind of file is
refused with one line."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.cli.main import main
from planner.viz.view import FOOTHOLDS_NAME, MAX_FRAMES, view_figure

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def plan_file(shipped_plan, tmp_path):
    path = tmp_path / "plan.json"
    shipped_plan("step_up").save(path)
    return path


def _self_contained(page: str) -> None:
    assert page.lstrip().lower().startswith(("<html", "<!doctype html"))
    assert not re.search(r"<script[^>]*\bsrc\s*=\s*[\"']?(https?:)?//", page, re.I)
    assert not re.search(r"<link[^>]*\bhref\s*=\s*[\"']?(https?:)?//", page, re.I)
    assert "Plotly.newPlot" in page and len(page) > 1_000_000    # plotly.js is inside


def test_view_writes_a_self_contained_page_with_the_footholds(plan_file, capsys):
    assert main(["view", str(plan_file)]) == 0
    page_path = plan_file.with_name("view.html")
    assert str(page_path) in capsys.readouterr().out
    page = page_path.read_text(encoding="utf-8")
    _self_contained(page)
    feet = planner.Plan.load(plan_file).footholds
    for x, z in feet:                       # the numbers themselves, as text in the page
        assert json.dumps(float(x)) in page and json.dumps(float(z)) in page


def test_view_figure_footholds_slider_and_forces(shipped_plan):
    plan = shipped_plan("step_up")
    fig = view_figure(plan)
    names = [t.name for t in fig.data]
    feet = next(t for t in fig.data if t.name == FOOTHOLDS_NAME)
    assert np.allclose(np.column_stack([feet.x, feet.y]), plan.footholds, atol=0, rtol=1e-15)
    assert {"terrain", "CoM", "f_x", "f_z", "stance leg"} <= set(names)
    frames, steps = fig.frames, fig.layout.sliders[0].steps
    assert 2 <= len(frames) <= MAX_FRAMES and len(steps) == len(frames)
    traj = plan.trajectory(0.01)
    times = [float(f.name) for f in frames]
    assert times == sorted(times) and times[0] == pytest.approx(traj.t[0], abs=1e-3)
    assert times[-1] == pytest.approx(traj.t[-1], abs=1e-3)
    for frame in frames:                     # the leg stands on a foothold, the CoM on the path
        leg = frame.data[0]
        foot, com = (leg.x[0], leg.y[0]), (leg.x[1], leg.y[1])
        assert np.min(np.hypot(*(plan.footholds - np.array(foot)).T)) < 1e-9
        gap = np.hypot(traj.x - com[0], traj.z - com[1])
        assert gap.min() < 1e-12
        assert traj.t[np.argmin(gap)] == pytest.approx(float(frame.name), abs=6e-5)


def test_view_of_an_infeasible_plan_marks_where_it_stopped(tmp_path, capsys):
    out = tmp_path / "out"
    main(["solve", str(ROOT / "planner" / "problems" / "infeasible_corridor.yaml"), "--out",
          str(out), "--no-figures", "--quiet"])
    assert main(["view", str(out / "plan.json"), "--out", str(tmp_path / "p.html")]) == 0
    page = (tmp_path / "p.html").read_text(encoding="utf-8")
    _self_contained(page)
    assert "infeasible: CoM path" in page


def test_view_of_a_simulation(plan_file, tmp_path, capsys):
    """A sim.json with its sim.csv: the simulated CoM against the plan given with --plan."""
    plan = planner.Plan.load(plan_file)
    traj = plan.trajectory(0.02)
    sim = tmp_path / "sim"
    sim.mkdir()
    (sim / "sim.json").write_text(json.dumps({"engine": {}, "reached_goal": True}))
    cols = {"t": traj.t, "x": traj.x + 0.001, "z": traj.z, "ref_x": traj.x, "ref_z": traj.z,
            "foot_x": traj.foot_x, "foot_z": traj.foot_z, "fx": 70 * traj.fx, "fz": 70 * traj.fz}
    rows = np.column_stack(list(cols.values()))
    np.savetxt(sim / "sim.csv", rows, delimiter=",", header=",".join(cols), comments="")
    assert main(["view", str(sim / "sim.json")]) == 2          # no plan.json beside it
    assert "--plan" in capsys.readouterr().err
    assert main(["view", str(sim / "sim.json"), "--plan", str(plan_file)]) == 0
    page = (sim / "view.html").read_text(encoding="utf-8")
    _self_contained(page)
    assert "simulated CoM" in page and "ground reaction force [N]" in page
    assert json.dumps(float(cols["x"][5])) in page


def test_view_refuses_a_spec(capsys):
    assert main(["view", str(ROOT / "planner" / "problems" / "flat.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "problem spec, not a plan.json" in err
