"""Sweep files: expansion into runs, run identities, and one-line errors naming the field."""

from __future__ import annotations

import pytest

from planner.errors import SpecError
from planner.sweep.spec import load_sweep, run_spec


def write(tmp_path, text, name="sweep.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_cross_product_in_order(sweep_dir):
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    runs = list(sweep.runs())
    assert len(sweep) == len(runs) == 4
    assert sweep.columns == ("gait.apex_velocity", "solver.planner")
    assert [r.values for r in runs] == [
        {"gait.apex_velocity": 0.8, "solver.planner": "greedy"},
        {"gait.apex_velocity": 0.8, "solver.planner": "dp"},
        {"gait.apex_velocity": 1.2, "solver.planner": "greedy"},
        {"gait.apex_velocity": 1.2, "solver.planner": "dp"}]
    assert len({r.run_id for r in runs}) == 4
    assert sweep.group_by == ("solver.planner",)          # the varied text


def test_run_ids_are_stable_and_spec_applied(sweep_dir):
    first = [r.run_id for r in load_sweep(sweep_dir / "sweep.yaml").runs()]
    again = [r.run_id for r in load_sweep(sweep_dir / "sweep.yaml").runs()]
    assert first == again
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    mapping, label = run_spec(sweep, next(iter(sweep.runs())))
    assert mapping["gait"]["apex_velocity"] == 0.8 and mapping["solver"]["planner"] == "greedy"
    assert label.endswith("base.yaml")
    assert sweep.bases[sweep.default_base].mapping["gait"]["apex_velocity"] == 1.0  # unchanged


def test_cases_cross_vary_with_their_own_base(sweep_dir):
    (sweep_dir / "other.yaml").write_text((sweep_dir / "base.yaml").read_text())
    path = write(sweep_dir, "base: base.yaml\ncases:\n  - {\"terrain.points[1]\": [0.2, 0.0]}\n"
                            "  - {base: other.yaml}\nvary: {gait.apex_velocity: [0.8, 1.0, 1.2]}\n")
    sweep = load_sweep(path)
    runs = list(sweep.runs())
    assert len(runs) == 6
    assert sweep.columns == ("terrain.points[1]", "base", "gait.apex_velocity")
    assert runs[0].values == {"terrain.points[1]": [0.2, 0.0], "gait.apex_velocity": 0.8}
    assert runs[3].base == "other.yaml" and runs[0].base == "base.yaml"
    assert run_spec(sweep, runs[0])[0]["terrain"]["points"][1] == [0.2, 0.0]


def test_shipped_base_and_inline_base(tmp_path):
    sweep = load_sweep(write(tmp_path, "base: step_up\nvary: {gait.apex_velocity: [1.0]}\n"))
    assert sweep.bases[sweep.default_base].label.endswith("step_up.yaml")
    inline = load_sweep(write(tmp_path, "base: {terrain: {points: [[0, 0], [1, 0]]}}\n"
                                        "vary: {gait.apex_velocity: [1.0]}\n", "inline.yaml"))
    assert inline.bases[inline.default_base].label.endswith("inline.yaml (base, inline)")


@pytest.mark.parametrize("text, field, words", [
    ("vary: {gait.apex_velocity: [1]}\n", "base", "missing"),
    ("base: nowhere.yaml\nvary: {gait.apex_velocity: [1]}\n", "base", "no such file"),
    ("base: rough\n", None, "nothing varies"),
    ("base: rough\nvary: {gait.apex_velocity: 1.0}\n", "vary.gait.apex_velocity",
     "non-empty list"),
    ("base: rough\nvary: {gait.apex_velocity: []}\n", "vary.gait.apex_velocity",
     "non-empty list"),
    ("base: rough\nvary: {gait..x: [1]}\n", "vary.gait..x", "empty part"),
    ("base: rough\nvary: {gait.apex_velocity: [1.0, 1.0]}\n", "vary.gait.apex_velocity",
     "twice"),
    ("base: rough\ncases: [{terrain.seed: 1}, {terrain.seed: 1}]\n", "cases[1]", "repeats"),
    ("base: rough\ncases: [{terrain.seed: 1}]\nvary: {terrain.seed: [2]}\n",
     "vary.terrain.seed", "also set by cases"),
    ("base: rough\nvary: {terrain.seed: [1]}\nsummary: {metric: speed}\n", "summary.metric",
     "unknown metric"),
    ("base: rough\nvary: {terrain.seed: [1]}\nsummary: {group_by: [x]}\n", "summary.group_by",
     "choose among terrain.seed"),
    ("base: rough\nvary: {terrain.seed: [1]}\nworkers: 3\n", "workers", "unknown key"),
    ("- 1\n", None, "is a mapping"),
])
def test_errors_name_file_and_field(tmp_path, text, field, words):
    path = write(tmp_path, text)
    with pytest.raises(SpecError) as info:
        load_sweep(path)
    message = str(info.value)
    assert message.startswith(str(path)) and words in message and "\n" not in message
    assert info.value.field == field


def test_too_many_runs_refused_before_expanding(tmp_path):
    values = list(range(1000))
    text = (f"base: rough\nvary:\n  terrain.seed: {values}\n  gait.first_foot: {values}\n"
            f"  gait.goal_x: {values[:11]}\n")
    with pytest.raises(SpecError, match="over the limit"):
        load_sweep(write(tmp_path, text))


@pytest.mark.parametrize("text, field, words", [
    ("base: rough\nvary: {}\n", None, "nothing varies"),
    ("base: rough\nvary: null\ncases: null\n", None, "nothing varies"),
    ("base: .\nvary: {gait.apex_velocity: [1.0]}\n", "base", "no such file"),
    ("base: rough\nvary: {base.terrain: [1]}\n", "vary.base.terrain", "not a spec key"),
])
def test_more_errors_name_the_field(tmp_path, text, field, words):
    path = write(tmp_path, text)
    with pytest.raises(SpecError) as info:
        load_sweep(path)
    assert words in str(info.value) and info.value.field == field
