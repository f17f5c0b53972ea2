"""``planner export`` and ``planner solve --export``: the plan in time as CSV, NPZ or JSON (read
back equal), bad input exit 2 with one line, and ``planner --version``."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import planner
from planner.cli.main import main
from planner.results.trajectory import COLUMNS, UNITS, read_trajectory


@pytest.fixture
def plan_file(shipped_plan, tmp_path):
    path = tmp_path / "plan.json"
    shipped_plan("step_up").save(path)
    return path


def same(a, b) -> bool:
    return np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)


@pytest.mark.parametrize("fmt", ["csv", "npz", "json"])
def test_export_reads_back_equal(plan_file, shipped_plan, tmp_path, capsys, fmt):
    out = tmp_path / f"traj.{fmt}"
    assert main(["export", str(plan_file), "--format", fmt, "--dt", "0.01", "--out",
                 str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    traj = planner.Plan.load(plan_file).trajectory(0.01)
    back = read_trajectory(out)
    names = COLUMNS if fmt == "csv" else tuple(UNITS)
    assert set(names) <= set(back)
    for name in names:
        assert same(back[name], getattr(traj, name)), name
    if fmt != "csv":
        assert back["contacts"] == shipped_plan("step_up").contacts
        assert back["duration"] == traj.duration


def test_csv_has_exactly_the_columns_and_a_header(plan_file, tmp_path):
    assert main(["export", str(plan_file), "--dt", "0.05"]) == 0
    out = plan_file.parent / "trajectory.csv"          # the default: beside the plan
    with open(out, newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == COLUMNS == ("t", "x", "z", "xd", "zd", "xdd", "zdd", "stance",
                                         "foot_x", "foot_z", "fx", "fz", "swing_x", "swing_z",
                                         "stance2", "foot2_x", "foot2_z", "fx1", "fz1", "fx2",
                                         "fz2")
    assert all(len(r) == len(COLUMNS) for r in rows)
    swing_z = COLUMNS.index("swing_z")
    assert float(rows[1][0]) == 0.0 and rows[1][swing_z] == "nan"   # no swing during F0's stance


def test_json_export_is_plain_json(plan_file, tmp_path):
    out = tmp_path / "t.json"
    assert main(["export", str(plan_file), "--format", "json", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["units"]["fx"].startswith("m/s^2") and doc["problem"] == "step_up"
    assert doc["planner_version"] == planner.__version__
    assert doc["columns"]["swing_x"][0] is None


@pytest.mark.parametrize("args,named", [
    (["--format", "xls"], "--format"),
    (["--dt", "0"], "--dt"),
    (["--dt", "-0.1"], "--dt"),
    (["--dt", "abc"], "--dt"),
    (["--dt", "nan"], "--dt"),
    (["--dt", "1e-12"], "--dt"),
])
def test_bad_option_exits_2_with_one_line(plan_file, capsys, args, named):
    assert main(["export", str(plan_file), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(named) and "Traceback" not in err


def test_unreadable_plan_exits_2(tmp_path, capsys):
    for name, content in (("missing.json", None), ("text.json", "not json {"),
                          ("list.json", "[1]"), ("other.json", '{"a": 1}'),
                          ("broken.json", '{"status": "ok", "com_path": {}, "footholds": [], '
                                          '"steps": []}')):
        p = tmp_path / name
        if content is not None:
            p.write_text(content)
        assert main(["export", str(p)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(p) in err and "Traceback" not in err


def test_out_folder_is_bad_input(plan_file, tmp_path, capsys):
    folder = tmp_path / "folder"
    folder.mkdir()
    assert main(["export", str(plan_file), "--out", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert "--out" in err and len(err.splitlines()) == 1


def test_solve_export_writes_the_trajectory(tmp_path, capsys, reuse_shipped_plans):
    out = tmp_path / "out"
    assert main(["solve", "flat", "--out", str(out), "--no-figures", "--quiet",
                 "--export", "npz"]) == 0
    assert "trajectory.npz" in capsys.readouterr().out
    back = read_trajectory(out / "trajectory.npz")
    plan = planner.Plan.load(out / "plan.json")
    assert same(back["x"], plan.trajectory().x)


def test_solve_bad_export_format_exits_2_before_planning(tmp_path, capsys):
    assert main(["solve", "flat", "--out", str(tmp_path), "--quiet", "--export", "xml"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("--export") and len(err.splitlines()) == 1
    assert not (tmp_path / "plan.json").exists()


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"planner {planner.__version__}"
