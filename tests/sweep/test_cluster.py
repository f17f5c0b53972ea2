"""Sweeps on real Dask clusters: an embedded LocalCluster of 2 worker processes, and a
``dask scheduler`` with ``dask worker`` processes on localhost. Their rows equal separate
``planner solve`` runs of the same overrides; a resumed sweep adds nothing; a sweep killed with
SIGKILL and run again ends with exactly one row per run."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from planner.sweep import load_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p])}


def rows_of(out: Path) -> list[dict]:
    with open(out / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def planner_cli(*args, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "planner", *args], capture_output=True,
                          text=True, env=ENV, timeout=kw.pop("timeout", 300), **kw)


def solved_alone(base: Path, values: dict, out: Path) -> dict:
    """plan.json of ``planner solve BASE --set KEY=VALUE ...`` in a process of its own."""
    sets = [a for k, v in values.items() for a in ("--set", f"{k}={json.dumps(v)}")]
    done = planner_cli("solve", str(base), *sets, "--no-figures", "--quiet", "--out", str(out))
    assert done.returncode == 0, done.stderr
    return json.loads((out / "plan.json").read_text())


def check_rows_match_solve(rows: list[dict], out: Path, base: Path, tmp: Path) -> None:
    assert len(rows) == 4 and len({r["run_id"] for r in rows}) == 4
    for i, row in enumerate(rows):
        values = {"gait.apex_velocity": float(row["gait.apex_velocity"]),
                  "solver.planner": row["solver.planner"]}
        alone = solved_alone(base, values, tmp / f"alone{i}")
        mine = json.loads((out / row["plan"]).read_text())
        assert row["status"] == "ok" and row["verified"] == "true"
        assert int(row["steps"]) == len(alone["steps"])
        assert float(row["total_cost"]) == pytest.approx(alone["total_cost"], rel=1e-12)
        assert [s["to"] for s in mine["steps"]] == [s["to"] for s in alone["steps"]]
        assert mine["planner"] == alone["planner"] == values["solver.planner"]


def test_local_cluster_rows_equal_separate_solves_and_resume_adds_nothing(sweep_dir, tmp_path):
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    out = tmp_path / "out"
    report = run_sweep(sweep, out, workers=2)
    assert report.workers == 2 and report.ran == 4 and report.skipped == 0
    assert {p.name for p in report.written} == {"results.csv", "results.parquet"}
    rows = rows_of(out)
    check_rows_match_solve(rows, out, sweep_dir / "base.yaml", tmp_path)
    table = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["run_id"] for r in table] == [r["run_id"] for r in rows]
    assert [r["total_cost"] for r in table] == [float(r["total_cost"]) for r in rows]
    assert [r["gait.apex_velocity"] for r in table] == [float(r["gait.apex_velocity"])
                                                        for r in rows]
    before = (out / "results.csv").read_bytes()
    again = run_sweep(sweep, out, workers=2)
    assert again.ran == 0 and again.skipped == 4
    assert (out / "results.csv").read_bytes() == before


@pytest.mark.slow
def test_dask_scheduler_and_workers_give_the_same_rows(sweep_dir, tmp_path):
    scheduler_file = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--no-dashboard", "--scheduler-file", str(scheduler_file)],
            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True))
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(scheduler_file.read_text())["address"]
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "dask", "worker", address, "--nthreads", "1",
             "--nworkers", "2", "--no-dashboard"],
            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True))
        from distributed import Client
        with Client(address, timeout=60) as client:    # both workers joined before the sweep
            client.wait_for_workers(2, timeout=120)
        out = tmp_path / "out"
        done = planner_cli("sweep", str(sweep_dir / "sweep.yaml"), "--scheduler", address,
                           "--out", str(out), "--no-figures")
        assert done.returncode == 0, done.stderr
        assert "4 run now on 2 worker(s)" in done.stdout
        check_rows_match_solve(rows_of(out), out, sweep_dir / "base.yaml", tmp_path)
        again = planner_cli("sweep", str(sweep_dir / "sweep.yaml"), "--scheduler", address,
                            "--out", str(out), "--no-figures")
        assert again.returncode == 0 and "4 found done, 0 run now" in again.stdout
        assert len(rows_of(out)) == 4
    finally:
        for proc in reversed(procs):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(timeout=30)


@pytest.mark.slow
def test_killed_sweep_resumes_to_exactly_one_row_per_run(sweep_dir, tmp_path):
    # (1.3 m/s leaves no 0.2 s swing beside 0.1 s of double support in 0.4 m steps: 0.7 instead)
    (sweep_dir / "sweep.yaml").write_text(
        "base: base.yaml\nvary:\n  gait.apex_velocity: [0.7, 0.8, 0.9, 1.0, 1.1, 1.2]\n"
        "  gait.first_foot: [-0.62, -0.6]\n  solver.planner: [greedy]\n")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "planner", "sweep",
                             str(sweep_dir / "sweep.yaml"), "--out", str(out), "--workers", "2",
                             "--no-figures", "--quiet"],
                            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if (out / "results.csv").exists() and len(rows_of(out)) >= 3:
                break
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)            # the sweep's own process, as kill -9 does
        proc.wait(timeout=30)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)      # its worker processes
        except ProcessLookupError:
            pass
    killed_rows = len(rows_of(out))
    assert 3 <= killed_rows < 12
    done = planner_cli("sweep", str(sweep_dir / "sweep.yaml"), "--out", str(out),
                       "--workers", "2", "--no-figures")
    assert done.returncode == 0, done.stderr
    rows = rows_of(out)
    assert len(rows) == 12 and len({r["run_id"] for r in rows}) == 12
    assert {r["status"] for r in rows} == {"ok"}
    assert f"{killed_rows} found done, {12 - killed_rows} run now" in done.stdout
    assert len(list((out / "plans").glob("*.json"))) == 12


@pytest.mark.slow
def test_scaling_measures_both_worker_counts():
    from planner.sweep.scaling import format_scaling, measure_scaling
    rows = measure_scaling(seeds=1, workers=(1, 2))
    assert [r.workers for r in rows] == [1, 2] and all(r.runs == 3 for r in rows)
    assert rows[0].efficiency == pytest.approx(1.0)
    assert all(r.rate > 0 and r.median_run > 0 and r.overhead_per_run >= 0 for r in rows)
    assert "plans/s" in format_scaling(rows)
