"""The progress of a solve: each phase as it starts and ends with its time, the greedy steps as
they are chosen (the footholds the plan keeps), bars on a terminal only; the summary table's
columns are those the planner used has."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
import yaml

import planner
from planner.cli.main import main
from planner.cli.progress import SolveProgress
from planner.results.report import plan_summary

BUMP = {
    "terrain": {"points": [[-1.0, 0.0], [0.0, 0.0], [0.2, 0.08], [0.6, 0.08], [1.5, 0.0]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.35]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.3, "heading": 5, "z": 1.05},
                               {"x": 1.2, "heading": 0, "z": 1.0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.3},
    "solver": {"foot_search": "grid", "grid_step": 0.05},
}


def _solve(planner_name: str, bars: bool = False, double_support: float | None = None):
    stream = io.StringIO()
    progress = SolveProgress(stream=stream, bars=bars)
    spec = BUMP if double_support is None else \
        {**BUMP, "gait": {**BUMP["gait"], "double_support": double_support}}
    plan = planner.solve(planner.load_problem(spec), progress=progress, planner=planner_name)
    progress.close()
    return plan, stream.getvalue()


def _events(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip()]


def test_nlp_phases_in_order_with_times_and_no_warm_start_footholds():
    # the whole-sequence NLP runs with the instant switch only (else it returns the dp plan)
    plan, text = _solve("nlp", double_support=0)
    lines = _events(text)
    order = ["CoM path ...", "CoM path: done", "landscapes and dp ...",
             "landscapes and dp: done", "whole-sequence NLP ...", "whole-sequence NLP: done"]
    at = [next(i for i, line in enumerate(lines) if line.startswith(o)) for o in order]
    assert at == sorted(at)
    assert f"landscapes and dp: done, {len(plan.steps)} steps" in text
    times = [float(t) for t in re.findall(r"\(at ([0-9.]+) s\)", text)]
    assert len(times) == 3 and times == sorted(times)
    assert not re.search(r"step +\d+: foot", text)     # the dp warm start is not listed


def test_greedy_steps_print_as_chosen_with_the_plan_footholds():
    plan, text = _solve("greedy")
    found = re.findall(r"step +(\d+): foot x=([-+0-9.]+) z=([-+0-9.]+).*\(([0-9.]+) s\)", text)
    assert [int(f[0]) for f in found] == [s.index for s in plan.steps]
    shown = np.array([[float(f[1]), float(f[2])] for f in found])
    assert np.allclose(shown, plan.footholds[1:], atol=5e-5, rtol=0)
    stamps = [float(f[3]) for f in found]
    assert stamps == sorted(stamps)
    assert text.index("steps ...") < text.index("step   1:") < text.index("steps: done")


def test_bars_only_when_asked_or_on_a_terminal():
    _, plain = _solve("dp")
    assert "%|" not in plain
    _, barred = _solve("dp", bars=True)
    assert "%|" in barred and "landscapes and dp: done" in barred


def test_quiet_prints_nothing():
    stream = io.StringIO()
    progress = SolveProgress(quiet=True, stream=stream, bars=True)
    planner.solve(planner.load_problem(BUMP), progress=progress, planner="nlp")
    progress.close()
    assert stream.getvalue() == ""


def test_summary_columns_are_the_planner_s():
    dp, _ = _solve("dp")
    head = plan_summary(dp).splitlines()[2]
    assert "grid ms" not in head and "nlp ms" not in head and "nlp status" not in head
    greedy, _ = _solve("greedy")
    head = plan_summary(greedy).splitlines()[2]
    assert "grid ms" in head and "nlp status" not in head
    assert all(s.grid is not None for s in greedy.steps)


@pytest.mark.parametrize("name", ["greedy", "nlp"])
def test_solve_command_progress_in_a_pipe(tmp_path, capsys, name):
    spec = tmp_path / "bump.yaml"
    spec.write_text(yaml.safe_dump(BUMP))
    assert main(["solve", str(spec), "--set", f"solver.planner={name}", "--out",
                 str(tmp_path / "o"), "--no-figures"]) == 0
    cap = capsys.readouterr()
    assert "%|" not in cap.err and "certificate: done" in cap.err
    assert "warning:" not in cap.out and "verification: ok" in cap.out
    plan = planner.Plan.load(tmp_path / "o" / "plan.json")
    table = [line.split() for line in cap.out.splitlines() if re.match(r"^ +\d+ ", line)]
    assert np.allclose([float(r[2]) for r in table], plan.footholds[1:, 0], atol=5e-5, rtol=0)
