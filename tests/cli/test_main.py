"""The command line as a whole: the sub-commands it registers, the entry points, and how every
failure becomes an exit status with one line (0 ok, 1 internal, 2 bad input, 3 infeasible,
130 interrupted)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from planner import InfeasibleError, SpecError
from planner.cli import problems as problems_cli
from planner.cli.main import (
    EXIT_INFEASIBLE,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_SPEC,
    SUBCOMMANDS,
    build_parser,
    main,
)

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "planner" / "problems"


def test_every_subcommand_is_registered():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(sub.choices) == {"solve", "compare", "problems", "figures", "animate", "bench",
                                "verify", "export", "sweep", "schema",
                                "replan", "simulate", "view"}
    assert list(SUBCOMMANDS) == list(sub.choices)


def test_cli_registers_figures_and_animate():
    parser = build_parser()
    args = parser.parse_args(["figures", "--out", "x"])
    assert args.out == "x" and callable(args.func)
    args = parser.parse_args(["animate", "s.yaml", "--fps", "5", "--format", "gif"])
    assert (args.spec, args.fps, args.format) == ("s.yaml", 5, "gif")


def test_documented_flags_parse():
    args = build_parser().parse_args(["--debug", "solve", "x", "--out", "d", "--no-figures",
                                      "--quiet", "--reproducible"])
    assert (args.debug, args.out, args.no_figures, args.quiet, args.reproducible) == (
        True, "d", True, True, True)
    args = build_parser().parse_args(["compare", "x", "--no-spacing", "--quiet"])
    assert args.no_spacing and args.quiet and args.out is None
    args = build_parser().parse_args(["bench", "--quick", "--json", "b.json"])
    assert args.quick and args.json == "b.json"


# -- exit statuses ------------------------------------------------------------------------------
def _failing(monkeypatch, exc: BaseException) -> None:
    def run(args):
        raise exc
    monkeypatch.setattr(problems_cli, "run", run)


@pytest.mark.parametrize("exc,status,first", [
    (SpecError("must be a mapping", source="a.yaml", field="robot"), EXIT_SPEC,
     "a.yaml: robot: must be a mapping"),
    (InfeasibleError("step 3: no foothold"), EXIT_INFEASIBLE, "infeasible: step 3: no foothold"),
    (KeyboardInterrupt(), EXIT_INTERRUPTED, "interrupted"),
    (ZeroDivisionError("boom"), EXIT_INTERNAL, "planner: internal error: ZeroDivisionError: boom"),
], ids=["spec", "infeasible", "interrupt", "internal"])
def test_each_failure_is_one_line_and_its_exit_status(monkeypatch, capsys, exc, status, first):
    _failing(monkeypatch, exc)
    assert main(["problems"]) == status
    err = capsys.readouterr().err
    assert err.strip() == first or (status == EXIT_INTERNAL and err.startswith(first))
    assert err.count("\n") == 1 and "Traceback" not in err


def test_debug_shows_the_traceback_of_an_internal_error(monkeypatch, capsys):
    _failing(monkeypatch, ZeroDivisionError("boom"))
    assert main(["--debug", "problems"]) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "Traceback" in err and err.rstrip().endswith("(rerun with --debug for the traceback)")


def test_exit_statuses_are_the_documented_ones():
    assert (EXIT_OK, EXIT_INTERNAL, EXIT_SPEC, EXIT_INFEASIBLE, EXIT_INTERRUPTED) == (
        0, 1, 2, 3, 130)


# -- entry points -------------------------------------------------------------------------------
@pytest.mark.slow   # about 1 s: the quick selection stays under 30 s
def test_console_entry_point_runs(tmp_path):
    res = subprocess.run([sys.executable, "-m", "planner", "solve", str(PROBLEMS / "flat.yaml"),
                          "--out", str(tmp_path), "--no-figures", "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "plan.json").exists()


@pytest.mark.slow   # about 1 s: the quick selection stays under 30 s
def test_help_does_not_load_matplotlib():
    """``planner --help`` stays fast: drawing modules load only when a command draws."""
    code = ("import sys; from planner.cli.main import build_parser; build_parser().format_help(); "
            "print(sorted(m for m in sys.modules if m.startswith('matplotlib')))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


@pytest.mark.parametrize("argv, says", [
    (["simulate", "flat", "--timestep", "abc"], "--timestep: 'abc' is not a number"),
    (["simulate", "flat", "--friction", "x"], "--friction"),
    (["solve"], "the following arguments are required: spec"),
    (["solve", "step_up", "--bogus"], "unrecognized arguments: --bogus (see planner solve --help)"),
    (["frobnicate"], "unknown command 'frobnicate'; choose one of: solve,"),
    (["simulat", "flat"], "unknown command 'simulat' (did you mean 'simulate'?)"),
])
def test_argument_errors_are_one_line(capsys, argv, says):
    """argparse's own errors too: one line (no usage block), what is wrong, where the help is,
    exit 2."""
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err and "--help)" in err and "usage" not in err
