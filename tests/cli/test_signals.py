"""The command line under signals, closed pipes and paths in the way: Ctrl-C ends with one
line ``interrupted`` (130), SIGTERM with one line ``terminated`` (143) and no temporary file
left, a closed stdout quietly (141), a FIFO as the spec or a folder where an output file goes
as bad input (2) (planner/cli/signals.py, main.py, common.py; planner/results/io.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from planner import SpecError
from planner.cli import common
from planner.cli import problems as problems_cli
from planner.cli.signals import (
    EXIT_BROKEN_PIPE,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    Terminated,
    signals_raise,
)
from planner.cli.main import EXIT_SPEC, main

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and FIFOs")

SCRIPT = Path(sys.executable).with_name("planner")
#: The installed console script, or the same entry point when it is not installed.
PLANNER = [str(SCRIPT)] if SCRIPT.exists() else [
    sys.executable, "-c", "import sys; from planner.cli.entry import main; main()"]
COMMANDS = {"script": PLANNER, "module": [sys.executable, "-m", "planner"]}

#: A problem whose planning lasts a few seconds (about 100 steps): a signal sent once its
#: output folder exists lands in the middle of planning.
LONG = """\
name: long
terrain: {generator: rough, x_range: [-1.0, 40.0], spacing: 0.25, amplitude: 0.02, seed: 3}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints: [{x: 39.0, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 38.0, max_steps: 1000}
"""


def _popen(args: list[str]) -> subprocess.Popen:
    """``args`` running with text pipes, SIGINT at its default even if this process ignores
    it (a background job's does), so that Python in the child turns it into Ctrl-C."""
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)  # noqa: PLW1509 - one thread here


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_for(condition, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail("timed out waiting for the command")
        time.sleep(0.01)


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".tmp" in p.name) if folder.exists() else []


# -- signals during planning, through the real command --------------------------------------------
@pytest.mark.slow   # about 3 s each: the command imports, then plans for a while
@pytest.mark.parametrize("command", COMMANDS, ids=list(COMMANDS))
@pytest.mark.parametrize("signum,status,line", [
    (signal.SIGINT, EXIT_INTERRUPTED, "interrupted"),
    (signal.SIGTERM, EXIT_TERMINATED, "terminated"),
], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_planning_ends_with_one_line(tmp_path, command, signum, status, line):
    spec = tmp_path / "long.yaml"
    spec.write_text(LONG)
    out = tmp_path / "out"
    proc = _popen([*COMMANDS[command], "solve", str(spec), "--out", str(out), "--quiet"])
    try:
        _wait_for(lambda: out.exists() or proc.poll() is not None)   # planning has begun
        time.sleep(0.3)
        proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == status, stderr
    assert stderr == f"{line}\n" and stdout == ""
    assert _leftovers(out) == [] and not (out / "plan.json").exists()


@pytest.mark.slow   # about 1.5 s: a child process imports the package
def test_ctrl_c_while_the_command_imports_is_one_line(tmp_path):
    """The console entry handles Ctrl-C while it imports the command's module (made to hang
    here), the heavy import of a run."""
    code = textwrap.dedent("""
        import importlib, sys, time
        from planner.cli import entry
        real = importlib.import_module
        def slow(name, package=None):
            if name == "planner.cli.problems":      # the chosen command's module
                print("importing", flush=True)
                time.sleep(60)
            return real(name, package)
        importlib.import_module = slow
        sys.exit(entry.run(["problems"]))
    """)
    for signum, status, line in [(signal.SIGINT, EXIT_INTERRUPTED, "interrupted"),
                                 (signal.SIGTERM, EXIT_TERMINATED, "terminated")]:
        proc = _popen([sys.executable, "-c", code])
        try:
            assert proc.stdout.readline() == "importing\n"
            proc.send_signal(signum)
            _, stderr = proc.communicate(timeout=60)
        finally:
            proc.kill()
        assert (proc.returncode, stderr) == (status, f"{line}\n")
        assert "Traceback" not in stderr


# -- a signal while a file is being written --------------------------------------------------------
WRITER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from planner.cli import entry, problems
    from planner.results.io import atomic_target

    def run(args):
        with atomic_target(Path(sys.argv[1]) / "plan.json") as tmp:
            tmp.write_text("{}")
            print("writing", flush=True)
            time.sleep(60)
        return 0

    problems.run = run
    sys.exit(entry.run(["problems"]))
""")


@pytest.mark.slow   # about 1.5 s each: a child process imports the package
@pytest.mark.parametrize("signum,status,line", [
    (signal.SIGTERM, EXIT_TERMINATED, "terminated"),
    (signal.SIGINT, EXIT_INTERRUPTED, "interrupted"),
], ids=["SIGTERM", "SIGINT"])
def test_a_signal_while_writing_leaves_no_temporary_file(tmp_path, signum, status, line):
    proc = _popen([sys.executable, "-c", WRITER, str(tmp_path)])
    try:
        assert proc.stdout.readline() == "writing\n"
        assert len(_leftovers(tmp_path)) == 1          # .plan.*.tmp.json, while writing
        proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert (proc.returncode, stderr) == (status, f"{line}\n")
    assert list(tmp_path.iterdir()) == []               # no temporary file, no plan.json


@pytest.mark.skipif(signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL,
                    reason="SIGTERM is handled by the test runner")
def test_sigterm_raises_only_inside_and_the_handler_comes_back():
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Terminated), signals_raise():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(1.0)                                 # the handler raises before this ends
    assert signal.getsignal(signal.SIGTERM) is before


# -- closed pipes -----------------------------------------------------------------------------------
@pytest.mark.slow   # about 1 s each: a child process imports the package
@pytest.mark.parametrize("args", [["problems"], ["solve", "flat", "--no-figures", "--quiet"]],
                         ids=["problems", "solve"])
def test_a_closed_stdout_ends_quietly(tmp_path, args):
    if args[0] == "solve":
        args = [*args, "--out", str(tmp_path)]
    proc = _popen([*PLANNER, *args])
    proc.stdout.close()                         # like `| head -1` done, before the first line
    try:
        stderr = proc.stderr.read()
        proc.wait(timeout=120)
    finally:
        proc.kill()
    assert (proc.returncode, stderr) == (EXIT_BROKEN_PIPE, "")


@pytest.mark.slow   # about 1.5 s: planning flat through a shell pipe
def test_solve_piped_to_head_has_no_error(tmp_path):
    command = " ".join([*(f"'{a}'" for a in PLANNER), "solve", "flat", "--out", f"'{tmp_path}'",
                        "--no-figures", "| head -1; exit ${PIPESTATUS[0]}"])
    res = subprocess.run(["bash", "-c", command], capture_output=True, text=True, timeout=300,
                         check=False)
    assert res.returncode in (0, EXIT_BROKEN_PIPE), res.stderr
    lines = res.stdout.splitlines()        # the summary's first line, nothing after it
    assert len(lines) == 1 and lines[0].startswith("problem flat: ok"), res.stdout
    assert "error" not in res.stderr and "Traceback" not in res.stderr


# -- paths in the way ---------------------------------------------------------------------------------
@pytest.mark.slow   # about 1 s: a child process imports the package
def test_a_fifo_as_the_spec_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "spec.yaml"
    os.mkfifo(fifo)
    res = subprocess.run([*PLANNER, "solve", str(fifo)], capture_output=True, text=True,
                         timeout=120, check=False)
    assert res.returncode == EXIT_SPEC
    assert res.stderr == (f"{fifo}: is not a regular file (a FIFO, device or socket); give the "
                          "path of a YAML spec file\n")


@pytest.fixture
def no_planning(monkeypatch):
    """Planning fails the test: the refusals below come before it."""
    def solve(*args, **kwargs):
        raise AssertionError("planned although the output cannot be written")
    monkeypatch.setattr(common, "solve", solve)


@pytest.mark.parametrize("name", ["plan.json", "plan.png", "phase.png", "landscapes.png",
                                  "landscapes_3.png", "timeline.svg", "trajectory.csv"])
def test_a_folder_where_an_output_file_goes_is_refused_before_planning(
        tmp_path, capsys, small_spec, no_planning, name):
    out = tmp_path / "out"
    (out / name).mkdir(parents=True)
    assert main(["solve", str(small_spec), "--out", str(out)]) == EXIT_SPEC
    err = capsys.readouterr().err
    assert err == (f"--out: {str(out / name)!r} is a folder, where the file {name} is to be "
                   "written; remove it or choose another --out folder\n")


def test_a_link_where_an_output_file_goes_is_not_in_the_way(tmp_path):
    """A symbolic link is replaced by the rename, not followed: no refusal."""
    out = tmp_path / "out"
    out.mkdir()
    (tmp_path / "elsewhere").mkdir()
    (out / "plan.json").symlink_to(tmp_path / "elsewhere")
    assert common.writable(out) == out


@pytest.mark.parametrize("exc,shown", [
    (IsADirectoryError(21, "Is a directory", "out/plan.json"), "out/plan.json"),
    (IsADirectoryError(21, "Is a directory", "out/.plan.x.tmp.json", None, "out/plan.json"),
     "out/plan.json"),
    (PermissionError(13, "Permission denied", "out/phase.png"), "out/phase.png"),
], ids=["open", "rename", "permission"])
def test_an_os_error_on_a_path_is_bad_output_in_one_line(monkeypatch, capsys, exc, shown):
    def run(args):
        raise exc
    monkeypatch.setattr(problems_cli, "run", run)
    assert main(["problems"]) == EXIT_SPEC
    err = capsys.readouterr().err
    assert err.startswith(f"{shown}: cannot write or read it ({exc.strerror}); ")
    assert err.count("\n") == 1 and "choose another --out folder" in err


def test_an_os_error_without_a_path_is_still_internal(monkeypatch, capsys):
    def run(args):
        raise OSError(5, "Input/output error")
    monkeypatch.setattr(problems_cli, "run", run)
    assert main(["problems"]) == 1
    assert capsys.readouterr().err.startswith("planner: internal error: OSError")


def test_failure_lines_are_escaped(monkeypatch, capsys):
    def run(args):
        raise SpecError("bad \x1b[2J name", source="a\u202eb.yaml")
    monkeypatch.setattr(problems_cli, "run", run)
    assert main(["problems"]) == EXIT_SPEC
    assert capsys.readouterr().err == "a\\u202eb.yaml: bad \\x1b[2J name\n"
