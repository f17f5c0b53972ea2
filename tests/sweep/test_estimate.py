"""A sweep's up-front estimate: the spec budget's estimate of a sample of its runs, scaled."""

from __future__ import annotations

import pytest

from planner.cli.main import main
from planner.planners.budget import estimate
from planner.spec.loader import load_problem
from planner.sweep.estimate import estimate_sweep
from planner.sweep.spec import load_sweep, run_spec


def test_estimate_is_the_mean_of_the_runs_estimates(sweep_dir):
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    each = [estimate(load_problem(run_spec(sweep, r)[0])).seconds
            for r in sweep.runs()]
    guess = estimate_sweep(sweep)          # 4 runs: all sampled
    assert guess.runs == len(sweep) == 4 and guess.sampled == 4
    assert guess.run_seconds == pytest.approx(sum(each) / 4, rel=1e-12)
    assert estimate_sweep(sweep, sample=2).sampled == 2
    line = guess.line(2)
    assert f"{guess.runs * guess.run_seconds / 2:.3g} s on 2 worker(s)" in line


def test_sweep_says_its_estimate_before_it_starts(sweep_dir, capsys, monkeypatch):
    from planner.cli import sweep as sweep_cli

    def stop(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(sweep_cli, "run_sweep", stop)
    assert main(["sweep", str(sweep_dir / "sweep.yaml"), "--out", str(sweep_dir / "o"),
                 "--workers", "1"]) == 130
    err = capsys.readouterr().err
    assert "estimated at most" in err and "s on 1 worker(s)" in err and "of the 4 runs" in err
