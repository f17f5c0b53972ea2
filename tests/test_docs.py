"""The documentation is executable and its links resolve.

Every ```python block of README.md and docs/*.md runs (the blocks of one file in order, in one
namespace, in a fresh working directory, as a reader pasting them would), and so does every
complete ``planner`` command line of their text blocks (with the exit status its comment gives,
a ``$ `` prompt's output lines printed); a block not meant
to run is fenced ```text (or yaml, json, ...), and a fence without a language is an error, so
that no block escapes by omission. Every relative link (and image) resolves to a file of the
repository, and a link's #anchor to a heading of the file it points to. docs/cli.md names
every sub-command and every option of the command line.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^(?P<indent> {0,3})(?P<fence>`{3,}|~{3,})(?P<info>[^`\n]*)$")
#: [text](target) and ![alt](target); the target up to a space or the closing parenthesis.
LINK = re.compile(r"!?\[(?P<text>[^\]\n]*)\]\((?P<target>[^)\s]+)(?:\s+\"[^\"]*\")?\)")
#: The two commands a newcomer runs, as the README's first code lines.
NEWCOMER = ('python3 -m venv .venv && . .venv/bin/activate && pip install -e . && planner solve '
            'step_up',
            'python3 -m venv .venv && . .venv/bin/activate && pip install -e ".[test]" && '
            'python -m pytest -q')


def blocks(text: str) -> list[tuple[str, int, str]]:
    """(language, first line, code) of every fenced block of a Markdown text."""
    out, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, lang, start = m["fence"], m["info"].strip().split(" ")[0], i + 1
        body, i = [], i + 1
        while i < len(lines) and not (lines[i].strip().startswith(fence)
                                      and set(lines[i].strip()) == {fence[0]}):
            body.append(lines[i])
            i += 1
        out.append((lang, start, "\n".join(body) + "\n"))
        i += 1
    return out


def outside_code(text: str, spans: bool = True) -> str:
    """The text with its fenced blocks (and, with ``spans``, inline code spans) left out."""
    kept, inside = [], None
    for line in text.splitlines():
        m = FENCE.match(line)
        if m and inside is None:
            inside = m["fence"]
            continue
        if inside is not None:
            if line.strip().startswith(inside) and set(line.strip()) == {inside[0]}:
                inside = None
            continue
        kept.append(re.sub(r"`[^`]*`", "", line) if spans else line)
    return "\n".join(kept)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    text = outside_code(path.read_text(encoding="utf-8"), spans=False)
    return {slug(m.group(1)) for m in re.finditer(r"^#{1,6}\s+(.+?)\s*#*$", text, re.M)}


def _name(path: Path) -> str:
    return str(path.relative_to(ROOT))


def test_the_documents_are_there():
    names = {_name(p) for p in DOCS}
    assert {"README.md", "docs/guide.md", "docs/cli.md", "docs/formats.md",
            "docs/performance.md", "docs/math.md", "docs/spec.md", "docs/sweep.md"} <= names


def test_readme_is_a_front_page():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 250
    code = [line.strip() for line in text.splitlines() if line.startswith("    ")]
    assert list(NEWCOMER) == code[:2], "the two newcomer commands come first, unchanged"
    assert [lang for lang, _, _ in blocks(text)].count("python") >= 1


@pytest.mark.parametrize("path", DOCS, ids=_name)
def test_every_fence_names_its_language(path):
    bare = [line for lang, line, _ in blocks(path.read_text(encoding="utf-8")) if not lang]
    assert not bare, (f"{_name(path)}: blocks at lines {bare} have no language: ```python "
                      "for code that runs, ```text for output or code not meant to run")


@pytest.mark.parametrize("path", DOCS, ids=_name)
def test_relative_links_resolve(path):
    bad = []
    for m in LINK.finditer(outside_code(path.read_text(encoding="utf-8"))):
        target = m["target"]
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):      # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        dest = (path.parent / file).resolve() if file else path
        if not dest.exists():
            bad.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            bad.append(f"{target}: no heading #{anchor} in {dest.name}")
    assert not bad, f"{_name(path)}: " + "; ".join(bad)


PYTHON_DOCS = [p for p in DOCS
               if any(lang == "python" for lang, _, _ in blocks(p.read_text(encoding="utf-8")))]


@pytest.mark.parametrize("path", PYTHON_DOCS, ids=_name)
def test_python_blocks_run(path, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    # a reader runs them from a clone: shipped names work anywhere, problems/ from the root
    (tmp_path / "problems").symlink_to(ROOT / "planner" / "problems")
    namespace: dict = {"__name__": "__docs__"}
    for lang, line, code in blocks(path.read_text(encoding="utf-8")):
        if lang == "python":
            exec(compile(code, f"{_name(path)}:{line}", "exec"), namespace)  # noqa: S102
    import matplotlib.pyplot as plt  # noqa: PLC0415 - loaded by the blocks, closed here
    plt.close("all")


def _cli_tokens(text: str) -> set[str]:
    return set(re.findall(r"--[a-z][a-z0-9-]*", text))


def test_cli_md_names_every_command_and_option():
    from planner.cli.main import SUBCOMMANDS, build_parser  # noqa: PLC0415

    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    sections = dict(re.findall(r"^## `planner (\w+)`(.*?)(?=^## |\Z)", text, re.M | re.S))
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")    # noqa: SLF001
    missing = []
    for name in SUBCOMMANDS:
        if name not in sections:
            missing.append(f"section ## `planner {name}`")
            continue
        said = _cli_tokens(sections[name])
        for action in sub.choices[name]._actions:                    # noqa: SLF001
            for option in action.option_strings:
                if option.startswith("--") and option != "--help" and option not in said:
                    missing.append(f"planner {name} {option}")
    assert not missing, "docs/cli.md does not describe: " + ", ".join(missing)
    assert re.search(r"^## Exit status", text, re.M), "docs/cli.md: a section ## Exit status"


def test_formats_md_names_every_field_of_a_real_plan():
    """Every key plan.json has (top level, a step, the certificate, its integrator), taken from
    a plan planned now, is described in docs/formats.md."""
    import planner  # noqa: PLC0415

    from planner.problems import resolve_spec  # noqa: PLC0415

    problem = planner.load_problem(resolve_spec("flat"))
    doc = planner.solve(problem, planner="greedy").verify().to_dict()
    text = (ROOT / "docs" / "formats.md").read_text(encoding="utf-8")
    said = set(re.findall(r"`([a-z_0-9]+)`", text))
    keys = (set(doc) | set(doc["steps"][0]) | set(doc["steps"][0]["transition"])
            | set(doc["verification"]) | set(doc["verification"]["integrator"])
            | set(doc["com_path"]) | set(doc["contacts"][0]))
    assert not keys - said, f"docs/formats.md does not describe {sorted(keys - said)}"


def test_readme_lists_every_command():
    from planner.cli.main import SUBCOMMANDS  # noqa: PLC0415

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `planner (\w+)", text, re.M)
    assert set(SUBCOMMANDS) <= set(rows), f"README's commands lack {set(SUBCOMMANDS) - set(rows)}"
    assert len(rows) == len(set(rows))


#: A line of a text block that is a usage synopsis, not a command to run: a placeholder in
#: capitals (SPEC, PLAN.json, DIR), an optional [--flag], an ellipsis or a choice bar.
SYNOPSIS = re.compile(r"\[--|\b[A-Z][A-Z_]{2,}\b|\.\.\.|\|")
#: Commands of the docs not run here: the benchmarks take minutes (tests/test_bench.py runs
#: them once, quick).
NOT_RUN = ("planner bench",)


def command_lines(path: Path) -> list[tuple[int, str, int, list[str]]]:
    """(line, command, expected exit status, output) of every ``planner`` command line of the
    text blocks of ``path``: 3 where its comment says ``exit 3``, else 0; after a ``$ `` prompt
    the lines up to the next prompt are its output, each a run of fragments between ``...``
    that it must print."""
    out = []
    for lang, line, code in blocks(path.read_text(encoding="utf-8")):
        if lang not in ("text", "sh", "bash", "shell", "console"):
            continue
        for k, raw in enumerate(code.splitlines()):
            text = raw.strip()
            if out and out[-1][3] is not None and not text.startswith("$ "):
                out[-1][3].append(text)          # the output of the prompt before
                continue
            prompt = text.startswith("$ ")
            command, _, comment = text.removeprefix("$ ").partition("#")
            command = command.strip()
            if command.startswith("planner ") and not SYNOPSIS.search(command) \
                    and not command.startswith(NOT_RUN):
                out.append((line + 1 + k, command, 3 if "exit 3" in comment else 0,
                            [] if prompt else None))
    return out


COMMAND_DOCS = [p for p in DOCS if command_lines(p)]


@pytest.mark.slow
@pytest.mark.parametrize("path", COMMAND_DOCS, ids=_name)
def test_command_lines_run(path, tmp_path, monkeypatch, capsys):
    """Every complete ``planner`` command line of the docs' text blocks, in the file's order in
    one fresh working directory (a later one reads what an earlier one wrote), exits as its
    comment says (0 unless it says exit 3)."""
    import shlex  # noqa: PLC0415

    from planner.cli.main import main  # noqa: PLC0415
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    (tmp_path / "problems").symlink_to(ROOT / "planner" / "problems")
    for line, command, expected, output in command_lines(path):
        status = main([*shlex.split(command)[1:], "--quiet"] if "--quiet" not in command
                      and not command.startswith("planner problems") else
                      shlex.split(command)[1:])
        printed = capsys.readouterr()
        err = printed.err.strip().splitlines()
        assert status == expected, f"{_name(path)}:{line}: {command} -> {status}: {err[-1:]}"
        said = printed.out + printed.err
        for fragment in (f.strip() for shown in output or () for f in shown.split("...")):
            assert fragment in said, f"{_name(path)}:{line}: {command} does not print {fragment!r}"


def test_view_md_shows_the_lines_a_solve_prints(tmp_path, monkeypatch, capsys):
    """docs/view.md's "Watching a solve" block is what ``planner solve step_up`` prints: the
    same lines in the same order, the same step count, only the times [s] differ."""
    from planner.cli.main import main  # noqa: PLC0415
    text = (ROOT / "docs" / "view.md").read_text(encoding="utf-8")
    shown = next(code for lang, _line, code in blocks(text)
                 if lang == "text" and "CoM path ..." in code)
    monkeypatch.chdir(tmp_path)
    assert main(["solve", "step_up", "--no-figures"]) == 0
    # (a slow machine adds the search's heartbeat, "... s of about ... s estimated")
    printed = [ln for ln in capsys.readouterr().err.splitlines()
               if ln.startswith("  ") and "estimated" not in ln]

    def shape(line: str) -> str:
        return re.sub(r"\d+\.\d+ s", "T s", line.rstrip())
    assert [shape(ln) for ln in printed] == [shape(ln) for ln in shown.splitlines()]
