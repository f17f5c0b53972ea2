"""Sweeps with a simulate: section: the section's checks (one line, exit 2), its runs crossed
with the sweep's, each row's simulation against the same simulation run directly, and the
push-recovery map over a 2x2 grid of pushes, with and without replanning (point robot, a short
plan)."""

from __future__ import annotations

import csv
import math

import pytest

import planner
from planner.cli.main import main
from planner.sim.push_recovery import speed_error
from planner.sim.run import Push, simulate
from planner.sim.sweep_runs import execute_simulated
from planner.sweep.push_map import push_map
from planner.sweep.results import FIELDS, SIM_FIELDS
from planner.sweep.run import Task
from planner.sweep.spec import load_sweep, run_spec, spec_hash

GRID = """\
base: base.yaml
vary:
  gait.apex_velocity: [1.0]
simulate:
  robot: point
  pushes: {time: [0.15, 0.35], dvx: [-0.2, 0.2]}
  replan: [true, false]
"""


def _write(folder, text, name="sim.yaml"):
    (folder / name).write_text(text)
    return folder / name


@pytest.mark.parametrize("section, field, words", [
    ("simulate: {robots: point}", "simulate.robots", "unknown key"),
    ("simulate: {robot: walker9}", "simulate.robot", "unknown robot 'walker9'"),
    ("simulate: {mass_error: [-1.0]}", "simulate.mass_error", "> -1"),
    ("simulate: {friction: [0]}", "simulate.friction", "> 0"),
    ("simulate: {replan: [yes, 'no']}", "simulate.replan", "true, false"),
    ("simulate: {replan: []}", "simulate.replan", "an empty list"),
    ("simulate: {mass_error: [0.1, 0.1]}", "simulate.mass_error", "twice"),
    ("simulate: {pushes: {time: [0.2]}}", "simulate.pushes", "time and dvx"),
    ("simulate: {pushes: {time: [-0.1], dvx: [0.2]}}", "simulate.pushes.time", ">= 0"),
    ("simulate: {pushes: {time: [0.1], dvx: [.nan]}}", "simulate.pushes.dvx", "m/s"),
    ("simulate: {pushes: {time: [0.1], dvx: [0.2], when: 1}}", "simulate.pushes.when",
     "unknown key"),
    ("simulate: [point]", "simulate", "expected a mapping"),
])
def test_bad_simulate_section_exits_2_with_one_line(sweep_dir, capsys, section, field, words):
    path = _write(sweep_dir, f"base: base.yaml\nvary: {{gait.apex_velocity: [1.0]}}\n{section}\n")
    assert main(["sweep", str(path), "--out", str(sweep_dir / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert f"sim.yaml: {field}: " in err and words in err and "\n" not in err
    assert not (sweep_dir / "o" / "results.csv").exists()


def test_simulation_keys_are_refused_among_the_spec_keys(sweep_dir, capsys):
    path = _write(sweep_dir, "base: base.yaml\nvary: {simulate.replan: [true, false]}\n")
    assert main(["sweep", str(path), "--dry-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert "vary.simulate.replan: simulation settings go in the simulate: section" in err


def test_a_bare_simulate_section_simulates_with_the_defaults(sweep_dir):
    bare = load_sweep(_write(sweep_dir, "base: base.yaml\nvary: {gait.apex_velocity: [0.9]}\n"
                                        "simulate:\n"))
    empty = load_sweep(_write(sweep_dir, "base: base.yaml\nvary: {gait.apex_velocity: [0.9]}\n"
                                         "simulate: {}\n"))
    assert bare.simulated and empty.simulated and bare.columns == empty.columns
    none = load_sweep(_write(sweep_dir, "base: base.yaml\nvary: {gait.apex_velocity: [0.9]}\n"))
    assert not none.simulated


def test_pushes_as_tuples_in_python(shipped_plan):
    plan = shipped_plan("flat")
    as_text = simulate(plan, pushes=["0.5:0.1"], replan=False)
    as_tuple = simulate(plan, pushes=[(0.5, 0.1)], replan=False)
    assert as_tuple.to_dict()["pushes"] == as_text.to_dict()["pushes"]
    with pytest.raises(planner.SpecError, match=r"push \(0.5,\): expected \(T, DVX"):
        simulate(plan, pushes=[(0.5,)])
    for one in ((0.5, 0.1), "0.5:0.1"):        # one push, not in a list
        with pytest.raises(planner.SpecError, match="expected a list of pushes"):
            simulate(plan, pushes=one)


def test_the_section_crosses_the_runs_and_leaves_the_spec_alone(sweep_dir):
    sweep = load_sweep(_write(sweep_dir, GRID.replace("[1.0]", "[0.9, 1.0]")))
    runs = list(sweep.runs())
    assert len(sweep) == len(runs) == 2 * 2 * 2 * 2
    assert len({r.run_id for r in runs}) == len(runs)
    assert sweep.simulated and sweep.group_by == ("gait.apex_velocity",)
    assert sweep.metric == "completed"
    hashes = {}
    for run in runs:
        assert set(run.overrides) == {"gait.apex_velocity"}
        mapping, _ = run_spec(sweep, run)
        assert "simulate" not in mapping
        hashes.setdefault(run.values["gait.apex_velocity"], set()).add(spec_hash(mapping))
    assert all(len(h) == 1 for h in hashes.values()) and len(hashes) == 2


def test_a_row_reports_the_simulation_of_its_plan(sweep_dir):
    sweep = load_sweep(_write(sweep_dir, GRID))
    run = next(r for r in sweep.runs() if r.values["simulate.push_dvx"] == 0.2
               and r.values["simulate.push_time"] == 0.15 and r.values["simulate.replan"])
    mapping, label = run_spec(sweep, run)
    outcome = execute_simulated(Task(run.run_id, mapping, label, run.values))
    f = outcome.fields
    assert f["status"] == "ok", f["message"]
    # the same simulation, independently: plan the spec, push it, read sim.json's measures
    plan = planner.solve(planner.load_problem(mapping))
    result = simulate(plan, "point", pushes=[Push(0.15, 0.2)], replan=True)
    doc = result.to_dict()
    assert f["completed"] is doc["completed"] and f["fell"] is doc["fell"]
    assert f["replans"] == len(doc["replans"]) >= 1
    assert f["com_error_max"] == pytest.approx(doc["com_error"]["max"], rel=1e-6, abs=1e-9)
    assert f["foothold_error_max"] == pytest.approx(doc["foothold_error"]["max"], rel=1e-6,
                                                    abs=1e-9)
    assert f["final_speed_error"] == pytest.approx(speed_error(result, plan), rel=1e-6,
                                                   abs=1e-9)
    # unpushed and without replanning, the plan's own run: no replans, a small speed error
    quiet = next(r for r in sweep.runs() if not r.values["simulate.replan"])
    calm = dict(quiet.values, **{"simulate.push_dvx": 0.0})
    g = execute_simulated(Task("q", mapping, label, calm)).fields
    assert g["replans"] == 0 and g["completed"] is True
    assert g["final_speed_error"] < 0.02


def test_sweep_tabulates_the_grid_draws_the_map_and_resumes(sweep_dir, capsys):
    path = _write(sweep_dir, GRID)
    out = sweep_dir / "o"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    with open(out / "results.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    header = list(table[0])
    assert header[-len(FIELDS) - len(SIM_FIELDS):] == list(FIELDS[:-1] + SIM_FIELDS + ("run_id",))
    assert len(table) == 8
    assert all(r["status"] in ("ok", "error") for r in table)
    simulated = [r for r in table if r["status"] == "ok"]
    assert len(simulated) >= 6 and all(r["completed"] in ("true", "false") for r in simulated)
    assert (out / "push_map.png").stat().st_size > 0
    # the map's cells are the rows' verdicts (one run per cell here)
    rows = [{"simulate.push_time": float(r["simulate.push_time"]),
             "simulate.push_dvx": float(r["simulate.push_dvx"]),
             "simulate.replan": r["simulate.replan"] == "true",
             "completed": r["completed"] == "true",
             "final_speed_error": float(r["final_speed_error"]) if r["final_speed_error"]
             else None} for r in simulated]
    data = push_map(rows, load_sweep(path).columns)
    assert data["times"] == [0.15, 0.35] and data["magnitudes"] == [-0.2, 0.2]
    for r in rows:
        cell = data["modes"]["replan" if r["simulate.replan"] else "fixed"]
        i = data["magnitudes"].index(r["simulate.push_dvx"])
        j = data["times"].index(r["simulate.push_time"])
        assert cell["runs"][i, j] == 1
        assert cell["survived"][i, j] == (1.0 if r["completed"] else 0.0)
        if r["completed"] and r["final_speed_error"] is not None:
            assert cell["speed_error"][i, j] == pytest.approx(r["final_speed_error"])
        else:
            assert math.isnan(cell["speed_error"][i, j])
    capsys.readouterr()
    assert main(["sweep", str(path), "--out", str(out), "--dry-run"]) == 0
    said = capsys.readouterr().out
    assert "8 runs over" in said and "8 done" in said and "0 to run" in said


def test_the_simulation_measures_are_summary_metrics_only_with_the_section(sweep_dir, capsys):
    from planner.sweep.simulate import plotted_columns
    sweep = load_sweep(_write(sweep_dir, GRID + "summary: {metric: final_speed_error}\n"))
    assert sweep.metric == "final_speed_error"
    # a single robot, mass error and friction are no axes of the summary figure
    assert plotted_columns(sweep.columns, sweep.vary) == (
        "gait.apex_velocity", "simulate.push_time", "simulate.push_dvx", "simulate.replan")
    plain = _write(sweep_dir, "base: base.yaml\nvary: {gait.apex_velocity: [1.0, 1.1]}\n"
                              "summary: {metric: final_speed_error}\n", "plain.yaml")
    assert main(["sweep", str(plain), "--dry-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert "plain.yaml: summary.metric: unknown metric 'final_speed_error'" in err


def test_a_run_without_a_plan_is_not_simulated(sweep_dir):
    sweep = load_sweep(_write(sweep_dir, GRID))
    run = next(iter(sweep.runs()))
    mapping, label = run_spec(sweep, run)
    mapping["gait"]["apex_velocity"] = -1.0
    f = execute_simulated(Task("bad", mapping, label, run.values)).fields
    assert f["status"] == "bad_input" and "apex_velocity" in f["message"]
    assert all(f[k] is None for k in SIM_FIELDS if k != "sim_message")
    assert f["sim_message"] == "not simulated: the run is bad_input"


def test_runs_of_one_spec_solve_it_once_per_worker(sweep_dir, monkeypatch):
    from planner.sim import sweep_runs
    sweep = load_sweep(_write(sweep_dir, GRID.replace("time: [0.15, 0.35]", "time: [0.5]")))
    solved = []
    real = sweep_runs.execute
    monkeypatch.setattr(sweep_runs, "execute", lambda task: solved.append(task) or real(task))
    monkeypatch.setattr(sweep_runs, "_solved", type(sweep_runs._solved)())
    rows = []
    for run in sweep.runs():
        mapping, label = run_spec(sweep, run)
        rows.append(execute_simulated(Task(run.run_id, mapping, label, run.values)).fields)
    assert len(rows) == 4 and len(solved) == 1
    assert all(r["status"] == "ok" and r["steps"] == rows[0]["steps"] for r in rows)
    assert all(r["total_cost"] == rows[0]["total_cost"] for r in rows)
