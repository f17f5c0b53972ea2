"""Edge cases, each with its expected outcome through the API and the command line.

Every case ends in one of three ways: a plan whose certificate says ok (exit 0), a
:class:`~planner.SpecError` with a one-line message naming the field (exit 2), or an
:class:`~planner.InfeasibleError` with a reason (exit 3). Never exit 1, never a traceback.
"""

from __future__ import annotations

import copy
import json
import warnings
from pathlib import Path

import pytest
import yaml

from planner import InfeasibleError, SpecError, load_problem, solve
from planner.cli.main import main

OK, SPEC, INFEASIBLE = "ok", "spec", "infeasible"
EXIT = {OK: 0, SPEC: 2, INFEASIBLE: 3}

BASE = {
    "terrain": {"points": [[-1.0, 0.0], [2.0, 0.0]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.6, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": -0.1, "max_steps": 6},
    "solver": {"foot_search": "grid", "grid_step": 0.01},
}


def spec_with(**sections) -> dict:
    """BASE with whole sections, or ``section__key`` entries, replaced."""
    out = copy.deepcopy(BASE)
    for key, value in sections.items():
        if "__" in key:
            sec, sub = key.split("__")
            out[sec][sub] = value
        else:
            out[key] = value
    return out


def outcome(spec) -> tuple[str, str]:
    """('ok' | 'spec' | 'infeasible', message) of the API; fails on anything else."""
    try:
        problem = load_problem(spec)
    except SpecError as exc:
        return SPEC, str(exc)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            plan = solve(problem)
        except SpecError as exc:                        # found by the planner (e.g. dp)
            return SPEC, str(exc)
        except InfeasibleError as exc:
            if exc.partial is not None:
                exc.partial.verify().to_json()          # the partial plan still serialises
            return INFEASIBLE, str(exc)
    plan = plan.verify()
    failed = [k for k, c in plan.verification["checks"].items() if c["enforced"] and not c["ok"]]
    assert plan.verification["ok"], f"'ok' plan fails its certificate: {failed}"
    json.loads(plan.to_json())                          # finite: allow_nan=False
    return OK, ""


CASES = {
    # near-vertical tangents at the waypoints: +-89 deg is valid input; the curve folds back
    # in x or leaves the corridor, so the path planner says where and why
    "heading_+89": (spec_with(com_path={"start": {"x": -0.8, "z": 0.95, "heading": 0},
                                        "waypoints": [{"x": 0.6, "heading": 89}]}),
                    (OK, INFEASIBLE)),
    "heading_-89_start": (spec_with(com_path={"start": {"x": -0.8, "z": 0.95, "heading": -89},
                                              "waypoints": [{"x": 0.6, "heading": 0}]}),
                          (OK, INFEASIBLE)),
    "heading_90": (spec_with(com_path={"start": {"x": -0.8, "z": 0.95, "heading": 90},
                                       "waypoints": [{"x": 0.6, "heading": 0}]}), (SPEC,)),
    # contact geometry near D = 0: the CoM 0.5-1.5 mm above a 35 deg ramp, so the lever
    # D = (z - p_z) - (x - p_x) g' is about 1 mm; still certified (D > 0 everywhere); no swing
    # clearance: a foot cannot swing 5 cm high under a CoM 1 mm above the ground
    "lever_near_zero": (spec_with(
        terrain={"points": [[-1.0, 0.0], [2.0, 2.1]]},
        robot={"com_offset": [0.0005, 0.0015], "step_length": [0.05, 0.40], "friction": None,
               "swing_clearance": 0.0},
        com_path={"start": {"x": -0.8, "z": 0.141, "heading": 34.99202019855866},
                  "waypoints": [{"x": 1.0, "heading": 34.99202019855866}]},
        # the instant switch: a double support at this lever is infeasible at every candidate
        gait={"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.0, "max_steps": 10,
              "double_support": 0}),
        (OK,)),
    # D <= 0: the front foot on a 0.3 m step top is above the low CoM before the riser
    "lever_negative": (spec_with(
        terrain={"generator": "step", "x_range": [-1.0, 2.0], "at": -0.45, "rise": 0.3,
                 "riser_width": 0.01},
        robot={"com_offset": [0.1, 0.12], "step_length": [0.1, 0.4]},
        com_path={"start": {"x": -0.8, "z": 0.11, "heading": 0},
                  "waypoints": [{"x": -0.5, "heading": 0}]},
        gait={"apex_velocity": 1.0, "first_foot": -0.7, "goal_x": -0.5, "max_steps": 4}),
        (OK, INFEASIBLE)),
    "tiny_apex_velocity": (spec_with(gait__apex_velocity=0.05), (OK,)),
    "large_apex_velocity": (spec_with(gait__apex_velocity=5.0), (OK, INFEASIBLE)),
    "per_step_velocities": (spec_with(gait__apex_velocities=[0.05, 5.0, 0.3, 2.0],
                                      solver__planner="greedy"), (OK, INFEASIBLE)),
    # the whole-sequence planners need one velocity or a range: bad input, naming the fix
    "per_step_velocities_whole_sequence": (spec_with(gait__apex_velocities=[0.8, 1.2]),
                                           (SPEC,)),
    "steep_riser": (spec_with(
        terrain={"generator": "step", "x_range": [-1.0, 2.0], "at": -0.2, "rise": 0.2,
                 "riser_width": 0},
        com_path={"start": {"x": -0.8, "z": 0.95, "heading": 0},
                  "waypoints": [{"x": 0.6, "heading": 0}]},
        gait={"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 0.2, "max_steps": 6}),
        (OK, INFEASIBLE)),
    "very_rough": (spec_with(
        terrain={"generator": "rough", "x_range": [-1.0, 2.0], "spacing": 0.03,
                 "amplitude": 0.12, "seed": 3},
        robot={"com_offset": [0.75, 1.20], "step_length": [0.10, 0.40]},
        com_path={"start": {"x": -0.8, "z": 1.0, "heading": 0},
                  "waypoints": [{"x": 0.6, "heading": 0}]},
        gait={"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": -0.1, "max_steps": 6}),
        (OK, INFEASIBLE)),
    "goal_behind_start": (spec_with(gait__goal_x=-0.9), (SPEC,)),
    "waypoint_outside_terrain": (spec_with(com_path={
        "start": {"x": -0.8, "z": 0.95, "heading": 0},
        "waypoints": [{"x": 2.5, "heading": 0}]}), (SPEC,)),
    "start_below_corridor": (spec_with(com_path={
        "start": {"x": -0.8, "z": 0.5, "heading": 0},
        "waypoints": [{"x": 0.6, "heading": 0}]}), (SPEC,)),
    "corridor_too_thin": (spec_with(
        terrain={"points": [[-1.0, 0.0], [0.0, 0.0], [0.1, 0.3], [2.0, 0.3]]},
        robot={"com_offset": [0.90, 0.905], "step_length": [0.10, 0.40]},
        com_path={"start": {"x": -0.8, "z": 0.90, "heading": 0},
                  "waypoints": [{"x": 0.6, "heading": 0}]}), (INFEASIBLE,)),
    "no_step_window": (spec_with(
        terrain={"points": [[-1.0, 0.0], [2.0, 0.0]], "no_step": [[-0.59, 0.5]]}),
        (INFEASIBLE,)),
    "max_steps_too_few": (spec_with(gait__max_steps=1, gait__goal_x=0.5), (SPEC,)),
    "huge_grid": (spec_with(solver={"grid_step": 1e-9}), (SPEC,)),
}


@pytest.mark.parametrize("name", list(CASES))
def test_edge_case_outcome(name):
    spec, allowed = CASES[name]
    kind, message = outcome(spec)
    assert kind in allowed, f"{name}: {kind} ({message})"
    if kind != OK:
        assert message.strip() and "\n" not in message, message
    if kind == SPEC:
        assert "; " in message, f"no hint on what to change: {message}"


@pytest.mark.parametrize("name", ["tiny_apex_velocity", "goal_behind_start",
                                  "corridor_too_thin", "waypoint_outside_terrain",
                                  "no_step_window", "heading_+89", "huge_grid"])
def test_edge_case_cli_exit_status(tmp_path, capsys, name):
    spec, allowed = CASES[name]
    kind, _ = outcome(spec)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec))
    status = main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet",
                   "--no-figures"])
    err = capsys.readouterr().err
    assert status == EXIT[kind] and status != 1, err
    assert "Traceback" not in err and "internal error" not in err
    if status == 2:
        assert len(err.strip().splitlines()) == 1 and str(path) in err
    if status == 3:
        assert "infeasible" in err
    plan_json = tmp_path / "out" / "plan.json"
    if status == 0:
        assert json.loads(plan_json.read_text())["verification"]["ok"] is True
    if status == 2:
        assert not plan_json.exists()


def test_goal_behind_start_message_names_the_fix():
    kind, message = outcome(CASES["goal_behind_start"][0])
    assert kind == SPEC and "gait.goal_x" in message and "ahead of the first foot" in message


def test_thin_corridor_message_says_where():
    kind, message = outcome(CASES["corridor_too_thin"][0])
    assert kind == INFEASIBLE and "com_path" in message and "corridor" in message


def test_tiny_velocity_times_are_certified():
    """At 0.05 m/s the stance takes about a second; the recorded times hold to 1e-6 s."""
    problem = load_problem(CASES["tiny_apex_velocity"][0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        plan = solve(problem).verify()
    check = plan.verification["checks"]["transition_time"]
    assert check["ok"] and check["value"] <= 1e-6
    assert plan.steps[0].transition.t_back > 0.5


def test_cli_wrong_file_kinds(tmp_path, capsys):
    """A directory, an empty file, a binary file and a JSON array: exit 2, one line each."""
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    binary = tmp_path / "blob.yaml"
    binary.write_bytes(bytes(range(256)))
    array = tmp_path / "array.json"
    array.write_text("[1, 2, 3]")
    for target in (tmp_path, empty, binary, array, tmp_path / "missing.yaml"):
        status = main(["solve", str(target), "--out", str(tmp_path / "o"), "--quiet"])
        err = capsys.readouterr().err.strip()
        assert status == 2, err
        assert len(err.splitlines()) == 1 and str(target) in err and "Traceback" not in err


def test_examples_dir_is_untouched_by_refused_spec(tmp_path):
    """A refused spec writes nothing."""
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(spec_with(gait__goal_x=-0.9)))
    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert not (tmp_path / "out").exists()
    assert sorted(p.name for p in Path(tmp_path).iterdir()) == ["bad.yaml"]


def test_cli_never_passes_an_uncertified_plan(tmp_path, capsys, monkeypatch):
    """If a plan ever failed its certificate, the CLI marks it infeasible and exits 3."""
    import planner.certify.certificate

    real = planner.certify.certificate.verify_plan

    def failing(plan, *args, **kwargs):
        report = real(plan, *args, **kwargs)
        report["ok"] = False
        report["checks"]["dynamics_residual"]["ok"] = False
        return report

    # Plan.verify looks the name up in planner.certify.certificate at each call.
    monkeypatch.setattr(planner.certify.certificate, "verify_plan", failing)
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(BASE))
    status = main(["solve", str(path), "--out", str(tmp_path / "out"), "--quiet",
                   "--no-figures"])
    err = capsys.readouterr().err
    assert status == 3 and "fails its certificate" in err and "dynamics_residual" in err
    data = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert data["status"] == "infeasible" and data["verification"]["ok"] is False
