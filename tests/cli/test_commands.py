"""The table of sub-commands (planner/cli/commands.py): every row runs its module, the module is
imported only when its command runs, ``--help``, ``problems`` and a command's ``--help`` load
none of the heavy libraries, and the constants the options show agree with the library's."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from planner.cli import commands
from planner.cli.main import build_parser

ROOT = Path(__file__).resolve().parents[2]
#: What a light start must not import (issue: CLI imports lazily).
HEAVY = ("casadi", "matplotlib", "scipy.integrate", "mujoco", "cvxpy")

_PROBE = textwrap.dedent("""
    import contextlib, io, json, sys
    from planner.cli.main import main
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        try:
            status = main(json.loads(sys.argv[1]))
        except SystemExit as exc:
            status = exc.code
    print(json.dumps({"status": status, "out": out.getvalue(), "modules": sorted(sys.modules)}))
""")


def _imports_of(argv: list[str]) -> dict:
    """Run ``planner ARGV`` in a fresh interpreter: its exit status, stdout and sys.modules."""
    done = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(argv)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.parametrize("argv,shows", [
    (["--help"], "solve"),
    (["problems"], "NAME"),
    (["verify", "--help"], "PLAN.json"),
    (["solve", "--help"], "--no-figures"),
    (["sweep", "--help"], "--workers"),
], ids=["help", "problems", "verify-help", "solve-help", "sweep-help"])
def test_a_light_start_imports_none_of_the_heavy_libraries(argv, shows):
    run = _imports_of(argv)
    assert run["status"] == 0 and shows in run["out"]
    loaded = set(run["modules"])
    assert not [m for m in HEAVY if m in loaded], f"planner {' '.join(argv)} loaded them"
    # and no command module either: they load when their command runs
    chosen = {f"planner.cli.{argv[0]}"} if argv[0] == "problems" else set()
    assert {f"planner.cli.{c.module}" for c in commands.COMMANDS} & loaded == chosen


def test_the_probe_sees_a_heavy_import():
    """The probe above can fail: a command that plans loads CasADi's planners."""
    run = _imports_of(["export", "no-such-plan.json"])
    assert run["status"] == 2 and "planner.cli.export" in run["modules"]
    assert "numpy" in run["modules"]


def test_parsing_imports_no_command_module():
    code = ("import sys; from planner.cli.main import build_parser; "
            "a = build_parser().parse_args(['export', 'p.json', '--format', 'npz']); "
            "print(a.format, 'planner.cli.export' in sys.modules, 'numpy' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, env={"PYTHONPATH": str(ROOT)})
    assert done.stdout.split() == ["npz", "False", "False"], done.stderr


def test_every_row_names_a_module_that_runs_it():
    names = [c.name for c in commands.COMMANDS]
    assert len(set(names)) == len(names)
    for c in commands.COMMANDS:
        module = importlib.import_module(c.module_name)
        assert callable(module.run), c.module_name
        assert commands.command(c.name) is c
        assert c.help and c.help == c.help.strip()
    with pytest.raises(KeyError, match="no command 'nope'"):
        commands.command("nope")


def test_the_chosen_row_runs_the_modules_run(monkeypatch):
    from planner.cli import problems
    seen = []
    monkeypatch.setattr(problems, "run", lambda args: seen.append(args.command) or 7)
    args = build_parser().parse_args(["problems"])
    assert args.func(args) == 7 and seen == ["problems"]


def test_the_constants_the_options_show_are_the_librarys():
    from planner.results import trajectory
    from planner.overrides import OVERRIDE_HELP
    from planner.sweep.execute import default_workers
    from planner.viz import animate, plots
    assert commands.FIGURE_FORMATS == tuple(plots.FIGURE_FORMATS)
    assert commands.ANIMATION_FORMATS == tuple(animate.FORMATS)
    assert commands.TRAJECTORY_FORMATS == tuple(trajectory.FORMATS)
    assert commands.DEFAULT_DT == trajectory.DEFAULT_DT
    from planner.sim import robots, run
    assert set(robots.ROBOTS) == set(commands.ROBOT_NAMES)
    assert commands.DEFAULT_TIMESTEP == run.DEFAULT_TIMESTEP
    assert commands.OVERRIDE_HELP == OVERRIDE_HELP
    assert commands._cores() == default_workers()


def test_the_kinds_of_file_mirror_their_owners():
    """planner/cli/kinds.py keeps the top-level keys of a sweep file and a spec's sections
    itself (the command line's light modules import no spec or sweep code): they are the
    sweep reader's and the spec model's."""
    from planner.cli import kinds
    from planner.spec.issues import fields_of
    from planner.spec.loader import Document
    from planner.sweep.spec import _TOP
    assert kinds.SWEEP_KEYS == _TOP
    required = [k for k, f in fields_of(Document).items() if f.is_required()]
    assert set(kinds.SPEC_KEYS) == set(required)
