"""planner sweep on the command line: bad input is one line and exit 2, --dry-run counts."""

from __future__ import annotations

import pytest

from planner.cli.main import main


@pytest.mark.parametrize("args, words", [
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers: applies to the "
                                                             "embedded cluster only"),
    (["--workers", "0"], "--workers: 0 workers"),
])
def test_bad_options_exit_2_with_one_line(sweep_dir, capsys, args, words):
    status = main(["sweep", str(sweep_dir / "sweep.yaml"), "--out", str(sweep_dir / "o"), *args])
    err = capsys.readouterr().err.strip()
    assert status == 2 and words in err and "\n" not in err


def test_bad_sweep_file_exit_2(sweep_dir, capsys):
    (sweep_dir / "bad.yaml").write_text("base: base.yaml\nvary: {gait.apex_velocity: 1}\n")
    assert main(["sweep", str(sweep_dir / "bad.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert "bad.yaml: vary.gait.apex_velocity: expected a non-empty list" in err
    assert "\n" not in err


def test_unreachable_scheduler_exit_2(sweep_dir, capsys, monkeypatch):
    import planner.sweep.execute as execute
    monkeypatch.setattr(execute, "WORKER_WAIT", 2.0)
    status = main(["sweep", str(sweep_dir / "sweep.yaml"), "--out", str(sweep_dir / "o"),
                   "--scheduler", "tcp://127.0.0.1:9", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and "--scheduler: cannot reach a Dask scheduler" in err[-1]


def test_dry_run_counts_and_writes_nothing(sweep_dir, capsys):
    out = sweep_dir / "o"
    assert main(["sweep", str(sweep_dir / "sweep.yaml"), "--out", str(out), "--dry-run"]) == 0
    assert "4 runs over gait.apex_velocity, solver.planner; 0 done" in capsys.readouterr().out
    assert not out.exists()
