"""Contracts at the edges of the command line: plan.json versions, partial plans (exit 3),
the export format and the output files a run may replace."""

from __future__ import annotations

import hashlib
import json
import os
import stat
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from planner.cli.main import main
from planner.results.io import NotRegularFile, write_atomic
from planner.results.serialize import READ_VERSIONS, SCHEMA_VERSION
from planner.results.trajectory import read_trajectory

PROBLEMS = Path(__file__).resolve().parents[2] / "planner" / "problems"


@pytest.fixture
def plan_file(shipped_plan, tmp_path):
    path = tmp_path / "plan.json"
    shipped_plan("flat").save(path)
    return path


@pytest.fixture(scope="module")
def partial(tmp_path_factory):
    """The plan.json of a problem that fails part-way (steps too short for the gap): 8 steps."""
    root = tmp_path_factory.mktemp("partial")
    data = yaml.safe_load((PROBLEMS / "gap.yaml").read_text())
    data["robot"]["step_length"] = [0.05, 0.12]
    spec = root / "short.yaml"
    spec.write_text(yaml.safe_dump(data))
    assert main(["solve", str(spec), "--out", str(root / "out"), "--quiet",
                 "--no-figures"]) == 3
    return root / "out" / "plan.json"


# -- 7: schema_version ----------------------------------------------------------------------------
@pytest.mark.parametrize("version", ["999", "3", "abc", "", 2, None])
@pytest.mark.parametrize("command", ["verify", "export"])
def test_unknown_schema_version_is_refused(plan_file, tmp_path, capsys, command, version):
    data = json.loads(plan_file.read_text())
    data["schema_version"] = version
    plan_file.write_text(json.dumps(data))
    argv = [command, str(plan_file)] + (["--out", str(tmp_path / "t.csv")]
                                        if command == "export" else [])
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "schema_version" in err and repr(version) in err
    assert all(v in err for v in READ_VERSIONS), err
    if version in ("999", "3"):
        assert "newer" in err
    assert not (tmp_path / "t.csv").exists()


@pytest.mark.parametrize("version", READ_VERSIONS + ("absent",))
def test_known_schema_versions_are_read(plan_file, capsys, version):
    data = json.loads(plan_file.read_text())
    assert data["schema_version"] == SCHEMA_VERSION
    if version == "absent":
        del data["schema_version"]
    else:
        data["schema_version"] = version
    plan_file.write_text(json.dumps(data))
    status = main(["verify", str(plan_file)])
    err = capsys.readouterr().err
    assert "schema_version" not in err or status != 2, err
    assert status != 2


# -- 9: partial plans -----------------------------------------------------------------------------
def test_verify_of_a_partial_plan_exits_3(partial, capsys):
    data = json.loads(partial.read_text())
    assert data["status"] == "infeasible" and data["verification"]["ok"]
    k = len(data["steps"])
    assert main(["verify", str(partial)]) == 3
    err = capsys.readouterr().err.strip()
    assert f"partial plan, certified up to step {k}, infeasible at step {k + 1}: " in err
    assert data["message"] in err and "\n" not in err


def test_export_of_a_partial_plan_writes_it_and_exits_3(partial, tmp_path, capsys):
    k = len(json.loads(partial.read_text())["steps"])
    out = tmp_path / "t.csv"
    assert main(["export", str(partial), "--out", str(out)]) == 3
    captured = capsys.readouterr()
    assert f"partial plan, certified up to step {k}, infeasible at step {k + 1}: " in captured.err
    assert "wrote" in captured.out and out.stat().st_size > 0


def test_partial_plan_without_a_path_names_the_path(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["solve", str(PROBLEMS / "infeasible_corridor.yaml"), "--out", str(out),
                 "--quiet", "--no-figures"]) == 3
    capsys.readouterr()
    assert main(["verify", str(out / "plan.json")]) == 3
    err = capsys.readouterr().err
    # (its chords through the waypoints are no smooth path: reported, not judged)
    assert "partial plan, certified up to step 0, infeasible at the CoM path: " in err


def test_an_ok_plan_still_exits_0(plan_file, tmp_path, capsys):
    assert main(["verify", str(plan_file)]) == 0
    assert main(["export", str(plan_file), "--out", str(tmp_path / "t.csv")]) == 0
    assert "partial" not in capsys.readouterr().err


# -- 4: the export format follows the extension ---------------------------------------------------
@pytest.mark.parametrize("fmt", ["csv", "npz", "json"])
def test_export_format_follows_the_extension(plan_file, tmp_path, capsys, fmt):
    out = tmp_path / f"fi.{fmt}"
    assert main(["export", str(plan_file), "--out", str(out)]) == 0
    assert f"({fmt}," in capsys.readouterr().out
    ref = tmp_path / f"ref.{fmt}"
    assert main(["export", str(plan_file), "--out", str(ref), "--format", fmt]) == 0
    back, ref_back = read_trajectory(out), read_trajectory(ref)
    for name in ("t", "x", "z"):
        np.testing.assert_array_equal(back[name], ref_back[name])


@pytest.mark.parametrize("argv, flag", [(["--out", "fi.npz", "--format", "csv"], "--format"),
                                        (["--out", "fi.xlsx"], "--out")])
def test_export_format_and_extension_disagreeing_is_refused(plan_file, tmp_path, capsys, argv,
                                                             flag):
    argv = [a if not a.startswith("fi.") else str(tmp_path / a) for a in argv]
    assert main(["export", str(plan_file)] + argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and f"{flag}: " in err
    assert not any(tmp_path.glob("fi.*"))


def test_export_without_out_or_format_is_csv_beside_the_plan(plan_file, capsys):
    assert main(["export", str(plan_file)]) == 0
    assert (plan_file.parent / "trajectory.csv").is_file()


# -- 1: never replace what is not a regular file --------------------------------------------------
def _special(tmp_path, kind):
    path = tmp_path / f"special_{kind}"
    if kind == "fifo":
        os.mkfifo(path)
    else:
        try:
            os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))     # as /dev/null
        except (PermissionError, AttributeError):
            pytest.skip("no permission to make a device node here")
    return path


def _still(path, kind):
    mode = os.lstat(path).st_mode
    return stat.S_ISFIFO(mode) if kind == "fifo" else stat.S_ISCHR(mode)


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_export_onto_a_special_file_is_refused(plan_file, tmp_path, capsys, kind):
    target = _special(tmp_path, kind)
    assert main(["export", str(plan_file), "--out", str(target), "--format", "csv"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--out: " in err and str(target) in err
    assert "not a regular file" in err and _still(target, kind)


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_solve_refuses_a_special_plan_json_before_planning(tmp_path, capsys, small_spec,
                                                           monkeypatch, kind):
    out = tmp_path / "out"
    out.mkdir()
    special = _special(tmp_path, kind)
    os.rename(special, out / "plan.json")
    from planner.cli import common
    monkeypatch.setattr(common, "solve", lambda *a, **k: pytest.fail("planned"))
    assert main(["solve", str(small_spec), "--out", str(out), "--quiet", "--no-figures"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(out / "plan.json") in err and _still(out / "plan.json", kind)


def test_atomic_write_never_replaces_a_fifo(tmp_path):
    target = _special(tmp_path, "fifo")
    with pytest.raises(NotRegularFile) as info:
        write_atomic(target, "x")
    assert info.value.filename == str(target) and _still(target, "fifo")
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]   # no temporary left


def test_a_symlink_is_replaced_not_followed(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("mine")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    write_atomic(link, "new")
    assert real.read_text() == "mine" and not link.is_symlink() and link.read_text() == "new"


# -- 10: messages ---------------------------------------------------------------------------------
def test_unwritable_folder_names_the_target_not_the_temporary(tmp_path, monkeypatch):
    import tempfile

    def refuse(prefix, suffix, dir):
        raise PermissionError(13, "Permission denied", os.path.join(dir, prefix + "x" + suffix))
    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(PermissionError) as info:
        write_atomic(tmp_path / "t.csv", "x")
    assert info.value.filename == str(tmp_path / "t.csv")


def test_out_on_a_file_says_it_is_a_file(tmp_path, capsys, small_spec):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    assert main(["solve", str(small_spec), "--out", str(blocker), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--out: " in err and "is a file, not a folder" in err and "File exists" not in err


# -- 2 and 3: an output folder is one run's -------------------------------------------------------
def _outputs(folder):
    return json.loads((folder / "plan.json").read_text())["outputs"]


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_plan_json_lists_every_file_the_run_wrote(tmp_path, capsys, small_spec, schema):
    out = tmp_path / "out"
    assert main(["solve", str(small_spec), "--out", str(out), "--quiet", "--no-figures",
                 "--export", "npz"]) == 0
    data = json.loads((out / "plan.json").read_text())
    jsonschema.validate(data, schema)
    assert data["outputs"] == [{"path": "trajectory.npz", "sha256": _sha(out / "trajectory.npz")}]
    assert main(["verify", str(out / "plan.json")]) == 0


def test_verify_tells_a_file_of_another_run(tmp_path, capsys, small_spec):
    out, other = tmp_path / "out", tmp_path / "other"
    assert main(["solve", str(small_spec), "--out", str(out), "--quiet", "--no-figures",
                 "--export", "csv"]) == 0
    assert main(["solve", str(small_spec), "--out", str(other), "--quiet", "--no-figures",
                 "--export", "csv", "--set", "gait.apex_velocity=0.8"]) == 0
    capsys.readouterr()
    os.replace(other / "trajectory.csv", out / "trajectory.csv")     # another run's file
    assert main(["verify", str(out / "plan.json")]) == 3
    err = capsys.readouterr().err
    assert "outputs[0] 'trajectory.csv': not the file this plan's run wrote" in err
    (out / "trajectory.csv").unlink()      # as a plan.json copied alone: nothing foreign
    assert main(["verify", str(out / "plan.json")]) == 0
    err = capsys.readouterr().err
    assert "note: " in err and "outputs[0] 'trajectory.csv': not beside the plan" in err


def test_a_second_run_into_a_held_folder_is_refused(tmp_path, capsys, small_spec, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    from planner.cli import common
    from planner.cli.outputs import folder_lock
    monkeypatch.setattr(common, "solve", lambda *a, **k: pytest.fail("planned"))
    with folder_lock(out):                  # another run holds it
        assert main(["solve", str(small_spec), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--out: another planner run is writing into" in err and "\n" not in err
    assert list(out.iterdir()) == []
    monkeypatch.undo()
    assert main(["solve", str(small_spec), "--out", str(out), "--quiet", "--no-figures"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["plan.json"]      # released, nothing left


def test_a_run_removes_only_the_previous_runs_files_it_does_not_write(tmp_path, capsys,
                                                                       small_spec):
    out = tmp_path / "out"
    assert main(["solve", str(small_spec), "--out", str(out), "--quiet", "--no-figures",
                 "--export", "csv"]) == 0
    # the previous run's manifest, as a run with more pages would have left it
    data = json.loads((out / "plan.json").read_text())
    files = {"landscapes_2.png": b"page 2", "plan.png": b"its figure",
             "landscapes_3.png": b"a user's", "notes.txt": b"a user's notes"}
    for name, content in files.items():
        (out / name).write_bytes(content)
    (tmp_path / "plan.png").write_bytes(b"outside")
    data["outputs"] += [{"path": n, "sha256": _sha(out / n)}
                        for n in ("landscapes_2.png", "plan.png", "notes.txt")]
    data["outputs"].append({"path": "../plan.png", "sha256": _sha(tmp_path / "plan.png")})
    (out / "plan.png").write_bytes(b"changed by a user since")
    (out / "plan.json").write_text(json.dumps(data))
    assert main(["solve", str(small_spec), "--out", str(out), "--quiet", "--no-figures"]) == 0
    left = sorted(p.name for p in out.iterdir())
    # gone: the listed, unchanged files a run writes; kept: changed, unlisted, not a run's name
    assert left == ["landscapes_3.png", "notes.txt", "plan.json", "plan.png"]
    assert (tmp_path / "plan.png").exists() and _outputs(out) == []


@pytest.mark.slow
def test_stale_landscape_page_is_removed(tmp_path, capsys, small_spec, small_yaml):
    """The issue's case: a run of many steps (two landscape pages), then one of few steps into
    the same folder: the second page goes, and the folder is the second run's alone."""
    data = yaml.safe_load(small_yaml)
    data["robot"]["step_length"] = [0.05, 0.08]
    # many 5-8 cm steps (two landscape pages): too short for 0.1 s of double support, so the
    # instant switch
    data["gait"].update(goal_x=0.45, max_steps=30, double_support=0)
    long = tmp_path / "long.yaml"
    long.write_text(yaml.safe_dump(data))
    out = tmp_path / "S"
    assert main(["solve", str(long), "--out", str(out), "--quiet"]) == 0
    assert (out / "landscapes_2.png").is_file()
    assert main(["solve", str(small_spec), "--out", str(out), "--quiet"]) == 0
    assert not (out / "landscapes_2.png").exists()
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["plan.json"] + [o["path"] for o in _outputs(out)])
    assert main(["verify", str(out / "plan.json")]) == 0


def test_a_file_name_not_utf8_gives_a_printable_default_name(tmp_path, small_yaml):
    from planner.spec.loader import load_problem
    name = os.fsdecode(b"plan\xff")
    path = tmp_path / f"{name}.yaml"
    path.write_text(small_yaml)
    problem = load_problem(path)
    assert problem.name == "plan\ufffd" and problem.name.isprintable()


def test_export_sample_budget_names_dt_and_the_smallest_it_takes(plan_file, tmp_path, capsys):
    assert main(["export", str(plan_file), "--dt", "4e-7", "--out", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("--dt: ") and "GB of arrays" in err and "use a dt of at least" in err
    assert not (tmp_path / "t.csv").exists()
