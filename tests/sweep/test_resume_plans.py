"""A resumed sweep checks each finished row's plan file (there, a regular file, JSON, the
SHA-256 recorded in its row) and does the run again otherwise; an earlier release's
results.csv (no plan_sha256 column) is read and rewritten with it."""

from __future__ import annotations

import csv
import hashlib
import json

import pytest

from planner.sweep.execute import pending_runs, plan_file_problem
from planner.sweep.results import FIELDS, OLD_FIELDS, ResultStore
from planner.sweep.spec import load_sweep


def _finish(sweep, out):
    """Every run recorded done and ok, each with a plan file and its hash."""
    store = ResultStore(out, sweep.columns)
    store.open()
    (out / "plans").mkdir(exist_ok=True)
    for run in sweep.runs():
        text = json.dumps({"status": "ok", "run": run.run_id}) + "\n"
        name = f"plans/{run.run_id}.json"
        (out / name).write_text(text)
        store.append({**run.values, "status": "ok", "message": "", "steps": 3,
                      "total_cost": 1.0, "length": 2.0, "mean_speed": 1.0, "seconds": 0.1,
                      "verified": True, "plan": name,
                      "plan_sha256": hashlib.sha256(text.encode()).hexdigest(),
                      "spec_hash": "", "run_id": run.run_id})
    return ResultStore(out, sweep.columns).open()


@pytest.mark.parametrize("damage", ["deleted", "emptied", "truncated", "swapped", "folder"])
def test_a_row_whose_plan_file_is_damaged_is_done_again(sweep_dir, damage):
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    out = sweep_dir / "out"
    out.mkdir()
    finished = _finish(sweep, out)
    assert pending_runs(sweep, finished, out=out).count == 0
    runs = list(sweep.runs())
    victim, other = runs[1], runs[2]
    plan = out / f"plans/{victim.run_id}.json"
    if damage == "deleted":
        plan.unlink()
    elif damage == "emptied":
        plan.write_text("")
    elif damage == "truncated":
        plan.write_bytes(plan.read_bytes()[:-5])
    elif damage == "swapped":        # valid JSON, another run's plan
        plan.write_bytes((out / f"plans/{other.run_id}.json").read_bytes())
    else:
        plan.unlink()
        plan.mkdir()
    assert plan_file_problem(out, finished[victim.run_id]) is not None
    todo = pending_runs(sweep, finished, out=out)
    assert todo.count == 1 and todo.redo == {victim.run_id}
    assert [r.run_id for r in todo.runs()] == [victim.run_id]


def test_rows_without_a_plan_file_are_still_done(sweep_dir):
    """A run refused before planning has no plan file: nothing to check."""
    assert plan_file_problem(sweep_dir, {"plan": "", "plan_sha256": ""}) is None


def test_an_earlier_results_csv_is_read_and_rewritten(sweep_dir):
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    out = sweep_dir / "out"
    out.mkdir()
    finished = _finish(sweep, out)
    # as an earlier release wrote it: without the plan_sha256 column
    path = out / "results.csv"
    lines = path.read_text().splitlines()
    at = len(sweep.columns) + FIELDS.index("plan_sha256")
    rows = list(csv.reader(lines))
    assert rows[0][at] == "plan_sha256"
    path.write_text("".join(",".join(r[:at] + r[at + 1:]) + "\n" for r in rows))
    assert next(csv.reader([path.read_text().splitlines()[0]])) == \
        list(sweep.columns + OLD_FIELDS)
    again = ResultStore(out, sweep.columns).open()
    assert set(again) == set(finished)
    assert all(r["plan_sha256"] == "" and r["plan"] for r in again.values())
    assert path.read_text().splitlines()[0].split(",") == list(sweep.columns + FIELDS)
    # the plan files still there and JSON: done; one deleted: done again
    assert pending_runs(sweep, again, out=out).count == 0
    (out / next(iter(again.values()))["plan"]).unlink()
    assert pending_runs(sweep, again, out=out).count == 1


@pytest.mark.slow
def test_resume_redoes_the_run_whose_plan_was_deleted(sweep_dir):
    """The issue's case end to end: a finished sweep, one plan file deleted and one emptied;
    --resume does those two runs again, and the folder holds one row and one plan per run."""
    from planner.sweep import run_sweep
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    out = sweep_dir / "out"
    first = run_sweep(sweep, out, workers=1)
    assert first.ran == len(sweep)
    rows = {r["run_id"]: r for r in first.rows}
    deleted, emptied = list(rows)[:2]
    (out / rows[deleted]["plan"]).unlink()
    (out / rows[emptied]["plan"]).write_text("")
    again = run_sweep(sweep, out, workers=1)
    assert again.ran == 2 and again.skipped == len(sweep) - 2
    final = ResultStore(out, sweep.columns).open()
    assert len(final) == len(sweep) and len(again.rows) == len(sweep)
    for row in final.values():
        assert plan_file_problem(out, row) is None and row["plan_sha256"]


def test_a_torn_header_is_called_a_torn_header(sweep_dir):
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    out = sweep_dir / "out"
    out.mkdir()
    (out / "results.csv").write_text(",".join(sweep.columns)[:7])      # no line end
    store = ResultStore(out, sweep.columns)
    assert store.open() == {} and store.torn_header and store.repaired == 7
    store = ResultStore(out, sweep.columns)
    store.open()
    assert not store.torn_header and store.repaired == 0
