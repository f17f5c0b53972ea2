"""``planner compare``: the grid search against the NLP optimum, by path or by name."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from planner.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "planner" / "problems"


@pytest.mark.slow
def test_compare_prints_table(tmp_path, capsys, reuse_shipped_plans):
    out = tmp_path / "cmp"
    assert main(["compare", str(PROBLEMS / "step_up.yaml"), "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "spacing to match" in text
    rows = json.loads((out / "compare.json").read_text())
    assert rows and all(r["nlp_cost"] <= r["grid_cost"] + 1e-12 for r in rows)
    assert (out / "compare.png").exists()


@pytest.mark.slow   # about 1 s: the quick selection stays under 30 s
def test_compare_takes_a_shipped_name(tmp_path, monkeypatch, capsys, reuse_shipped_plans):
    monkeypatch.chdir(tmp_path)
    assert main(["compare", "step_up", "--no-spacing", "--quiet"]) == 0
    rows = json.loads((tmp_path / "out" / "step_up" / "compare.json").read_text())
    assert rows and all(r["matching_spacing"] is None for r in rows)
    assert "wrote" in capsys.readouterr().out


def test_compare_of_an_infeasible_problem_exits_3(tmp_path, capsys):
    assert main(["compare", "infeasible_corridor", "--out", str(tmp_path), "--quiet"]) == 3
    assert "infeasible" in capsys.readouterr().err
    assert not (tmp_path / "compare.json").exists()
