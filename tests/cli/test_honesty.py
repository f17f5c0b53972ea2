"""What the command line says is what holds: the other kind of file is named, an edited plan is
certified before it is exported, a partial plan is not reported as verified, and a converged
whole-sequence NLP that finds no better plan is information, not a warning."""

from __future__ import annotations

import json
import warnings
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

import planner
from planner.cli.main import main
from planner.planners import PLANNERS, SequencePlanner

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "planner" / "problems"

#: A curved CoM path over a bump, a few coarse steps: a step cost the NLP can lower.
BUMP = {
    "terrain": {"points": [[-1.0, 0.0], [0.0, 0.0], [0.2, 0.08], [0.6, 0.08], [1.5, 0.0]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.35]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.3, "heading": 5, "z": 1.05},
                               {"x": 1.2, "heading": 0, "z": 1.0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.3},
    "solver": {"foot_search": "grid", "grid_step": 0.05},
}


@pytest.fixture
def plan_file(shipped_plan, tmp_path):
    path = tmp_path / "plan.json"
    shipped_plan("step_up").save(path)
    return path


@pytest.mark.parametrize("command", ["compare", "solve", "animate"])
def test_spec_commands_name_a_plan_json(plan_file, capsys, command):
    assert main([command, str(plan_file), "--out", str(plan_file.parent / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "is a plan.json" in err and "not a problem spec" in err
    assert "unknown key" not in err


def test_spec_command_names_a_plan_json_with_overrides(plan_file, capsys):
    assert main(["solve", str(plan_file), "--set", "robot.mass=3"]) == 2
    assert "is a plan.json" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["verify", "export"])
def test_plan_commands_name_a_spec(command, capsys):
    assert main([command, str(PROBLEMS / "step_up.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "is a problem spec, not a plan.json" in err
    assert "not JSON" not in err and "planner solve" in err


def _edited(plan_file: Path, dx: float = 0.03) -> Path:
    """The plan with foothold 2 moved by ``dx`` everywhere it is written (as a user would)."""
    data = json.loads(plan_file.read_text())
    data["footholds"][2][0] += dx
    data["steps"][1]["to"][0] += dx
    data["steps"][2]["from"][0] += dx
    edited = plan_file.with_name("edited.json")
    edited.write_text(json.dumps(data))
    return edited


def test_export_refuses_an_edited_plan(plan_file, tmp_path, capsys):
    edited, out = _edited(plan_file), tmp_path / "t.csv"
    assert main(["export", str(edited), "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert "not exported" in err and "--no-verify" in err and not out.exists()
    assert main(["export", str(edited), "--out", str(out), "--no-verify"]) == 0
    assert out.exists()


def test_export_of_an_untouched_plan_is_certified_and_written(plan_file, tmp_path, capsys):
    out = tmp_path / "t.csv"
    assert main(["export", str(plan_file), "--out", str(out)]) == 0
    assert out.exists() and "not exported" not in capsys.readouterr().err


@pytest.fixture(scope="module")
def short_spec(tmp_path_factory):
    """gap.yaml with a step window too short to cross the gap: steps before it are planned."""
    data = yaml.safe_load((PROBLEMS / "gap.yaml").read_text())
    data["robot"]["step_length"] = [0.05, 0.12]
    # steps of at most 12 cm at ~1 m/s cannot swing for the automatic 0.2 s (with the default
    # double support the first step would already fail): this test is about the gap
    data.setdefault("gait", {})["min_swing_time"] = 0
    spec = tmp_path_factory.mktemp("short") / "short.yaml"
    spec.write_text(yaml.safe_dump(data))
    return spec


def test_partial_plan_is_not_reported_verified(short_spec, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["solve", str(short_spec), "--out", str(out), "--no-figures", "--quiet"]) == 3
    text = capsys.readouterr().out
    steps = json.loads((out / "plan.json").read_text())["steps"]
    assert "verification: ok" not in text
    assert (f"partial plan, certified up to step {len(steps)}, infeasible at step "
            f"{len(steps) + 1}: ") in text
    main(["verify", str(out / "plan.json")])
    assert f"partial plan, certified up to step {len(steps)}, infeasible at" in \
        capsys.readouterr().err


def test_infeasible_path_says_no_step(tmp_path, capsys):
    assert main(["solve", str(PROBLEMS / "infeasible_corridor.yaml"), "--out",
                 str(tmp_path), "--no-figures", "--quiet"]) == 3
    text = capsys.readouterr().out
    assert "verification:" not in text and "no step planned; infeasible at the CoM path" in text


@pytest.mark.parametrize("chosen", [None, "dp"])
def test_a_plan_without_a_com_path_verifies_as_it_was_written(tmp_path, capsys, chosen):
    """The partial plan of a spec whose CoM path fails names the planner asked (its spec's) and
    reports its placeholder path (the waypoints' chords) without judging it: planner verify
    of the file says "partial plan, certified up to step 0", with no failed check."""
    out = tmp_path / "out"
    args = ["solve", str(PROBLEMS / "infeasible_corridor.yaml"), "--out", str(out),
            "--no-figures", "--quiet"] + (["--set", f"solver.planner={chosen}"] if chosen else [])
    assert main(args) == 3
    data = json.loads((out / "plan.json").read_text())
    assert data["planner"] == data["spec"]["solver"]["planner"] == (chosen or "nlp")
    checks = data["verification"]["checks"]
    assert not checks["corridor"]["enforced"] and "no CoM path was planned" in \
        checks["corridor"]["note"]
    capsys.readouterr()
    assert main(["verify", str(out / "plan.json")]) == 3
    err = capsys.readouterr().err
    assert "partial plan, certified up to step 0, infeasible at the CoM path" in err
    assert "must be" not in err


def test_a_planned_false_flag_does_not_spare_a_plan_with_steps(shipped_plan):
    """Only an infeasible plan without a step is spared its path checks: an ok plan.json
    whose com_path says planned: false is judged in full."""
    from planner.certify.certificate import verify_document
    data = shipped_plan("step_up").to_dict()
    data["com_path"]["planned"] = False
    checks = verify_document(data)["checks"]
    assert all(checks[k]["enforced"] for k in ("path_monotone", "path_g1", "corridor"))


def test_nlp_that_finds_no_better_plan_is_not_a_warning(monkeypatch):
    """Ipopt converges, but to a plan no cheaper than the warm start's: the plan says so in its
    message, with no warning (and none in the summary)."""
    class NoBetter(SequencePlanner):
        @staticmethod
        def _records(ctx, solution):
            records, why = SequencePlanner._records(ctx, solution)
            if records is None:
                return records, why
            return [replace(r, cost=r.cost + 1.0) for r in records], why

    monkeypatch.setitem(PLANNERS, "nlp", NoBetter)
    # the whole-sequence NLP runs with the instant switch only (else it returns the dp plan)
    problem = planner.load_problem({**BUMP, "gait": {**BUMP["gait"], "double_support": 0}})
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        plan = planner.solve(problem, planner="nlp")
    assert plan.ok and "kept the warm start's plan" in plan.message
    assert "not below the warm start's" in plan.message
    assert not plan.warnings and "warning:" not in plan.summary()


def test_plan_commands_name_a_sim_json(tmp_path, capsys):
    sim = tmp_path / "sim.json"
    sim.write_text(json.dumps({"schema_version": "1", "engine": {}, "reached_goal": True}))
    assert main(["verify", str(sim)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "is a sim.json" in err and "not a plan.json" in err
    assert "read by planner view" in err


@pytest.mark.parametrize("kind, text, says", [
    ("sim.json", json.dumps({"schema_version": "1", "engine": {}, "reached_goal": True}),
     "is a sim.json"),
    ("compare.json", json.dumps({"problem": "p", "best": "nlp", "rows": []}),
     "is a compare.json"),
    ("sweep.yaml", "name: s\nbase: step_up\nvary: {gait.apex_velocity: [0.8, 1.0]}\n",
     "is a sweep file"),
])
def test_the_commands_name_each_kind_of_file(tmp_path, capsys, kind, text, says):
    """A sim.json, a compare.json or a sweep file where a spec or a plan.json is wanted: one
    line saying what the file is and which command reads it (not "unknown key")."""
    path = tmp_path / kind
    path.write_text(text)
    for argv, wanted in ((["solve", str(path), "--out", str(tmp_path / "o")], "a problem spec"),
                         (["verify", str(path)], "a plan.json")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and says in err and f"not {wanted}" in err
        assert "unknown key" not in err


def test_verify_of_a_shipped_name_says_how_to_get_its_plan(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["verify", "step_up"]) == 2
    err = capsys.readouterr().err.strip()
    assert "shipped problem's name" in err and "planner solve step_up" in err
