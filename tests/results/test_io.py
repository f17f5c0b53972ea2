"""Outputs written whole or not at all (planner/results/io.py), a plan with a NaN never
written (Plan.save), and the reproducible plan dict (Plan.to_dict)."""

from __future__ import annotations

import os
import stat
from dataclasses import replace

import numpy as np
import pytest

from planner.results.io import atomic_target, write_atomic


# -- atomic output ---------------------------------------------------------------------------
def test_write_atomic_keeps_the_old_file_on_failure(tmp_path):
    target = tmp_path / "plan.json"
    write_atomic(target, "old\n")
    with pytest.raises(RuntimeError):
        with atomic_target(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk full")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def test_write_atomic_uses_the_usual_permissions(tmp_path):
    target = write_atomic(tmp_path / "x.json", "{}\n")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask


def test_nan_plan_is_never_written(tmp_path, shipped_plan):
    plan = shipped_plan("flat")
    target = tmp_path / "plan.json"
    plan.save(target)
    before = target.read_bytes()
    bad = replace(plan, steps=(replace(plan.steps[0], cost=float("nan")),) + plan.steps[1:])
    with pytest.raises(ValueError):
        bad.save(target)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


# -- reproducible plan dict -------------------------------------------------------------------
def test_reproducible_dict_leaves_the_plan_alone(shipped_plan):
    plan = shipped_plan("flat").verify()
    plain = plan.to_dict()
    quiet = plan.to_dict(reproducible=True)
    assert "timings" in plain and "timings" not in quiet
    assert plan.timings["total"] > 0 and plan.verification["seconds"] > 0
    assert quiet["verification"]["seconds"] == 0.0
    assert quiet["footholds"] == plain["footholds"]
    assert np.isclose(quiet["total_cost"], plain["total_cost"], rtol=0, atol=0)
    assert plan.to_json(reproducible=True) == plan.to_json(reproducible=True)
