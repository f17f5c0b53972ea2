"""The shipped problems by name: ``planner problems`` lists them, and solve, compare and animate
take a name (with or without .yaml) from any working directory; a path that exists wins."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from planner import SpecError
from planner.cli.main import main
from planner.cli.problems import HEADER
from planner.problems import (PROBLEMS_DIR, SWEEP_FILES, describe, leading_comment,
                                  resolve_spec, shipped_problem)

ROOT = Path(__file__).resolve().parents[2]
#: The shipped problems: the YAML files beside them but the benchmark suite's sweep files.
YAMLS = sorted(p for p in (ROOT / "planner" / "problems").glob("*.yaml")
               if p.stem not in SWEEP_FILES)
NAMES = [p.stem for p in YAMLS]


def _without_pythonpath() -> dict:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    return env


def test_problems_dir_is_the_package_data():
    assert PROBLEMS_DIR == (ROOT / "planner" / "problems").resolve()
    assert (ROOT / "problems").resolve() == PROBLEMS_DIR      # the top-level link


def test_problems_lists_every_shipped_yaml(capsys):
    assert len(YAMLS) >= 10
    assert main(["problems"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == " ".join(HEADER).split()
    rows = {line.split()[0]: line for line in lines[1:]}
    assert sorted(rows) == NAMES
    for path in YAMLS:
        raw = yaml.safe_load(path.read_text())
        row = rows[path.stem]
        lo, hi = raw["robot"]["step_length"]
        assert row.endswith(str(path.resolve()))
        assert f"{lo:.2f} - {hi:.2f}" in row and f"{raw['gait']['goal_x']:.2f}" in row
        assert raw["terrain"].get("generator", "points") in row


def test_describe_reads_the_spec():
    d = describe("gap.yaml")
    assert (d.key, d.name, d.terrain, d.step_length, d.goal_x) == ("gap", "gap", "gap",
                                                                    (0.10, 0.40), 1.5)
    assert describe("step_up").terrain == "4 points"
    with pytest.raises(KeyError):
        describe("nosuch")


# -- resolving a spec argument ------------------------------------------------------------------
def test_resolve_a_shipped_name_with_or_without_suffix(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resolve_spec("step_up") == shipped_problem("step_up") == PROBLEMS_DIR / "step_up.yaml"
    assert resolve_spec("step_up.yaml") == shipped_problem("step_up.yaml")


def test_an_existing_file_wins_over_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("step_up.yaml").write_text("not used")
    assert resolve_spec("step_up.yaml") == Path("step_up.yaml")
    assert resolve_spec("step_up") == shipped_problem("step_up")   # no such file here
    Path("step_up").write_text("a file without suffix")
    assert resolve_spec("step_up") == Path("step_up")


def test_a_folder_does_not_hide_a_name(tmp_path, monkeypatch):
    """``planner solve step_up --out step_up`` twice: the second run still finds the problem."""
    monkeypatch.chdir(tmp_path)
    Path("step_up").mkdir()
    assert resolve_spec("step_up") == shipped_problem("step_up")
    assert resolve_spec(tmp_path) == tmp_path            # other folders: the loader says why


@pytest.mark.parametrize("spec", ["nosuch", "nosuch.yaml", "sub/step_up", "x" * 300, "a\0b"])
def test_neither_a_file_nor_a_name_lists_the_names(tmp_path, monkeypatch, spec):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SpecError) as info:
        resolve_spec(spec)
    message = str(info.value)
    assert "\n" not in message and "not the name of a shipped problem" in message
    assert all(name in message for name in NAMES)


# -- the sub-commands take names ------------------------------------------------------------------
@pytest.mark.parametrize("command", ["solve", "compare", "animate"])
def test_unknown_name_exits_2_with_one_line_listing_the_names(tmp_path, capsys, command):
    assert main([command, "nosuch", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("nosuch: ")
    assert all(name in err for name in NAMES)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("spec", ["step_up", "step_up.yaml"])
def test_solve_by_name_from_another_directory(tmp_path, monkeypatch, capsys, reuse_shipped_plans,
                                              spec):
    monkeypatch.chdir(tmp_path)
    assert main(["solve", spec, "--no-figures", "--quiet"]) == 0
    plan = json.loads((tmp_path / "out" / "step_up" / "plan.json").read_text())
    assert plan["status"] == "ok" and plan["problem"] == "step_up"
    assert "step_up" in capsys.readouterr().out


def test_a_local_file_wins_over_the_shipped_problem(tmp_path, monkeypatch, small_yaml):
    monkeypatch.chdir(tmp_path)
    Path("step_up.yaml").write_text("name: local\n" + small_yaml)
    assert main(["solve", "step_up.yaml", "--no-figures", "--quiet"]) == 0
    assert json.loads(Path("out/local/plan.json").read_text())["problem"] == "local"
    assert not Path("out/step_up").exists()


def test_animate_by_name(tmp_path, monkeypatch, capsys, reuse_shipped_plans):
    monkeypatch.chdir(tmp_path)
    assert main(["animate", "step_up", "--fps", "1", "--quiet"]) == 0
    assert (tmp_path / "out" / "step_up" / "animation.gif").stat().st_size > 0


def _fresh_process(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    """``python -m planner ARGS`` run from ``cwd``, outside the repository."""
    return subprocess.run([sys.executable, "-m", "planner", *args], cwd=cwd,
                          env=_without_pythonpath(), capture_output=True, text=True, timeout=300)


@pytest.mark.slow   # about 1 s: the quick selection stays under 30 s
def test_problems_in_a_fresh_process_elsewhere(tmp_path):
    listed = _fresh_process(tmp_path, "problems")
    assert listed.returncode == 0, listed.stderr
    assert all(f"{name} " in listed.stdout for name in NAMES)


@pytest.mark.slow
def test_solve_by_name_in_a_fresh_process_elsewhere(tmp_path):
    solved = _fresh_process(tmp_path, "solve", "step_up", "--out", "o", "--no-figures", "--quiet")
    assert solved.returncode == 0, solved.stderr
    assert json.loads((tmp_path / "o" / "plan.json").read_text())["status"] == "ok"


def test_each_problem_says_what_it_is_for(capsys):
    assert main(["problems"]) == 0
    lines = capsys.readouterr().out.splitlines()
    for path in YAMLS:
        d = describe(path.stem)
        comment = [ln.lstrip("# ").strip() for ln in path.read_text().splitlines()
                   if ln.startswith("#") and "yaml-language-server" not in ln]
        assert d.description and d.description.split()[:3] == comment[0].split()[:3], path
        assert d.description.endswith((".", ")")) and len(d.description) <= 120, d.description
        row = next(ln for ln in lines if ln.split()[0] == path.stem)
        assert d.description in row


def test_leading_comment_takes_the_first_sentence_after_the_schema_line():
    text = ("# yaml-language-server: $schema=x.json\n# Two stairs, then a gap. Tuned for\n"
            "# the dp planner.\n#\n# Details.\nterrain: {}\n")
    assert leading_comment(text) == "Two stairs, then a gap."
    assert leading_comment("# One line without a period\nterrain: {}\n") == \
        "One line without a period"
    assert leading_comment("terrain: {}\n# late comment\n") == ""
