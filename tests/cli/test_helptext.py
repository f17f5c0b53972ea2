"""The shipped help texts (planner/cli/helptext.py): current with the parser, printed by the entry
point without argparse for their terminal width, and argparse's own output for any other."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from planner import __version__
from planner.cli import entry, helptext
from planner.cli.main import COMMANDS, help_texts, helptext_source, parser_sources_crc

ROOT = Path(__file__).resolve().parents[2]

_PROBE = textwrap.dedent("""
    import io, json, sys
    from planner.cli.entry import run
    out = io.StringIO()
    stdout, sys.stdout = sys.stdout, out
    try:
        status = run(json.loads(sys.argv[1]))
    except SystemExit as exc:
        status = exc.code
    sys.stdout = stdout
    print(json.dumps({"status": status, "out": out.getvalue(), "modules": sorted(sys.modules)}))
""")


def _run(argv: list[str], columns: int | None) -> dict:
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}
    if columns is not None:
        env["COLUMNS"] = str(columns)
    done = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(argv)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.skipif(tuple(sys.version_info[:2]) != helptext.PYTHON,
                    reason="the texts are argparse's of the Python they were generated with")
def test_the_shipped_texts_are_current():
    assert (ROOT / "planner" / "cli" / "helptext.py").read_text() == helptext_source(), (
        "regenerate: python -m planner.cli.main --help-module > planner/cli/helptext.py")


def test_texts_of_other_parser_sources_are_not_printed(monkeypatch):
    """The texts record the CRC of the parser's sources: an edited commands.py or main.py
    (texts not regenerated) goes to argparse."""
    assert entry.sources_crc() == parser_sources_crc() == helptext.SOURCES_CRC
    monkeypatch.setenv("COLUMNS", str(helptext.COLUMNS))
    monkeypatch.setattr(helptext, "SOURCES_CRC", helptext.SOURCES_CRC ^ 1)
    assert entry.shipped_help(["--help"]) is None


def test_every_command_has_its_text():
    assert set(helptext.TEXTS) == {""} | {c.name for c in COMMANDS}


@pytest.mark.skipif(tuple(sys.version_info[:2]) != helptext.PYTHON, reason="another Python")
def test_shipped_help_is_argparses_at_its_width_and_nothing_at_another(monkeypatch):
    texts = help_texts(helptext.COLUMNS)
    monkeypatch.setenv("COLUMNS", str(helptext.COLUMNS))
    assert entry.shipped_help(["--help"]) == texts[""]
    assert entry.shipped_help(["-h"]) == texts[""]
    for c in COMMANDS:
        assert entry.shipped_help([c.name, "--help"]) == texts[c.name]
    for more in (["solve", "x.yaml", "--help"], ["--debug", "--help"], ["nosuch", "--help"],
                 ["solve"], []):
        assert entry.shipped_help(more) is None
    assert entry.shipped_help(["--version"]) == f"planner {__version__}\n"
    monkeypatch.setenv("COLUMNS", str(helptext.COLUMNS + 17))
    assert entry.terminal_columns() == helptext.COLUMNS + 17
    assert entry.shipped_help(["--help"]) is None


@pytest.mark.parametrize("argv", [["--help"], ["simulate", "--help"], ["--version"]],
                         ids=["help", "simulate-help", "version"])
def test_a_help_request_prints_argparses_text_without_argparse(argv):
    shipped = _run(argv, None)
    assert shipped["status"] == 0
    assert "argparse" not in shipped["modules"] and "planner.cli.main" not in shipped["modules"]
    if tuple(sys.version_info[:2]) == helptext.PYTHON and argv != ["--version"]:
        assert shipped["out"] == help_texts(80)["" if argv == ["--help"] else argv[0]]


def test_another_width_is_formatted_by_argparse():
    wide = _run(["solve", "--help"], 131)
    assert wide["status"] == 0 and "argparse" in wide["modules"]
    assert wide["out"] == help_texts(131)["solve"]
    assert os.environ.get("COLUMNS") != "131"      # (help_texts restores the environment)
