"""Hostile spec input refused with one line naming the file, the field or line, and the fix:
huge integers, YAML 1.1 surprises (octal, base 60, merge keys), surrogates and control
characters, big alias-free terrains accepted, FIFOs (planner/yaml_io.py, planner/spec/model.py)."""

from __future__ import annotations

import os
import threading
import time
from fractions import Fraction
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

from planner import SpecError, load_problem
from planner.results.report import plan_summary
from planner import yaml_io
from planner.spec import bounds
from planner.yaml_io import printable, read_yaml

SMALL = """\
terrain: {points: [[-1.0, 0.0], [2.0, 0.0]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints: [{x: 0.6, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: -0.2, max_steps: 5}
solver: {foot_search: grid, grid_step: 0.01}
"""


def _write(tmp_path: Path, text: str, name: str = "spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _refused(path: Path) -> str:
    with pytest.raises(SpecError) as info:
        load_problem(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path)), message
    return message


# -- 1. integers too big for a float ------------------------------------------------------------
BIG = "1" + "0" * 400          # 401 digits: float() overflows


@pytest.mark.parametrize("old,new,field", [
    ("goal_x: -0.2", f"goal_x: {BIG}", "gait.goal_x"),
    ("goal_x: -0.2", f"goal_x: -{BIG}", "gait.goal_x"),
    ("com_offset: [0.85, 1.10]", f"com_offset: [0.85, {BIG}]", "robot.com_offset[1]"),
    ("max_steps: 5", f"max_steps: {BIG}", "gait.max_steps"),
    ("max_steps: 5", f"max_steps: -{BIG}", "gait.max_steps"),
    ("heading: 0}\n", f"heading: {BIG}}}\n", "com_path.start.heading"),
], ids=["number", "negative", "pair", "integer", "negative-integer", "heading"])
def test_a_401_digit_integer_names_its_field(tmp_path, old, new, field):
    assert old in SMALL
    message = _refused(_write(tmp_path, SMALL.replace(old, new, 1)))
    assert f": {field}: " in message and "401 digits" in message, message


def test_a_huge_integer_seed_is_refused(tmp_path):
    text = SMALL.replace("terrain: {points: [[-1.0, 0.0], [2.0, 0.0]]}",
                         "terrain: {generator: rough, x_range: [-1, 2], spacing: 0.1, "
                         f"amplitude: 0.0, seed: {BIG}}}")
    message = _refused(_write(tmp_path, text))
    assert "terrain.seed" in message and "128 bits" in message


def test_a_huge_integer_in_a_mapping_names_its_field():
    data = yaml.safe_load(SMALL)
    data["gait"]["goal_x"] = 10 ** 400
    with pytest.raises(SpecError, match=r"<mapping>: gait\.goal_x: .*401 digits"):
        load_problem(data)
    data["gait"]["goal_x"] = 10 ** 5000         # str() refuses it: the message must not need it
    with pytest.raises(SpecError, match=r"gait\.goal_x: .*over 3000 digits"):
        load_problem(data)
    data["gait"]["goal_x"] = Fraction(10 ** 400, 3)
    with pytest.raises(SpecError, match=r"gait\.goal_x: .*too large for a float"):
        load_problem(data)
    data["gait"]["goal_x"] = -0.2
    data["gait"]["max_steps"] = 10 ** 5000
    with pytest.raises(SpecError, match=r"gait\.max_steps: .*<= 100000.*over 3000 digits"):
        load_problem(data)


def test_more_digits_than_python_reads_is_refused_at_its_line(tmp_path):
    message = _refused(_write(tmp_path, SMALL.replace("goal_x: -0.2", "goal_x: 1" + "0" * 5000)))
    assert "5001 digits at line 6" in message


# -- 3. surrogates and control characters --------------------------------------------------------
def test_a_lone_surrogate_is_refused_at_read_time(tmp_path):
    message = _refused(_write(tmp_path, 'name: "\\ud800"\n' + SMALL))
    assert "surrogate \\ud800 at line 1" in message and "write the character itself" in message
    message.encode("utf-8")                     # the message itself prints anywhere
    pair = _write(tmp_path, 'name: "\\ud83d\\ude00"\n' + SMALL, "pair.yaml")
    assert "surrogate" in _refused(pair)        # PyYAML does not join pairs: two lone halves
    assert load_problem(_write(tmp_path, 'name: "\\U0001F600"\n' + SMALL, "ok.yaml")).name == (
        "\U0001F600")


@pytest.mark.parametrize("name,shown", [("a\\x1b[31mred", "\\x1b"), ("tab\\there", "\\t"),
                                        ("bell\\a", "\\x07"), ("del\\x7f", "\\x7f"),
                                        ("line\\Lsep", "\\u2028")],
                         ids=["escape", "tab", "bell", "delete", "line-separator"])
def test_control_characters_in_the_name_are_refused(tmp_path, name, shown):
    message = _refused(_write(tmp_path, f'name: "{name}"\n' + SMALL))
    assert f": name: holds the control character {shown};" in message, message
    assert message.isprintable()


def test_printable_escapes_only_what_is_not_printable():
    assert printable("step-up é ü 雪") == "step-up é ü 雪"
    assert printable("a\x1b[2Jb\u202ec\ud800\n") == "a\\x1b[2Jb\\u202ec\\ud800\\n"
    assert printable(ValueError("x\ty")) == "x\\ty"


def test_an_accepted_name_with_a_format_character_is_escaped_when_shown(tmp_path):
    """U+202E (right-to-left override) is not a control character: accepted, never shown raw."""
    problem = load_problem(_write(tmp_path, 'name: "evil\\u202Eeman"\n' + SMALL))
    assert problem.name == "evil\u202eeman"

    report = SimpleNamespace(planned=True, family_length=None, nlp_length=None,
                             max_abs_d2z=None)
    plan = SimpleNamespace(name=problem.name, status="ok", message="", steps=[], warnings=[],
                           verification=None, cost_name="strain_energy", total_cost=0.0,
                           timings={}, path_report=report,
                           path=SimpleNamespace(segments=(), length=0.0))
    header = plan_summary(plan).splitlines()[0]
    assert header == "problem evil\\u202eeman: ok"


# -- 4. big terrains without aliases; aliases limited by what they add --------------------------
def _terrain_spec(n: int) -> str:
    """SMALL with a terrain of ``n`` points 1 m apart, written as tightly as YAML allows."""
    points = "[" + ",".join(f"[{i},0]" for i in range(-1, n - 1)) + "]"
    return SMALL.replace("{points: [[-1.0, 0.0], [2.0, 0.0]]}", "{points: " + points + "}")


@pytest.mark.slow   # 8 s and 12 s: the pure-Python YAML reader builds 210k and 300k nodes
@pytest.mark.parametrize("n", [70_000, bounds.MAX_TERRAIN_POINTS])
def test_a_big_terrain_without_aliases_is_accepted(tmp_path, n):
    """100,000 points fit in the 1 MiB limit written as ``[i,0]`` (989,185 bytes)."""
    path = _write(tmp_path, _terrain_spec(n))
    assert path.stat().st_size <= bounds.MAX_FILE_BYTES
    assert len(load_problem(path).terrain.vertices_x) == n


def test_values_written_out_do_not_count_against_the_alias_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(yaml_io, "MAX_YAML_NODES", 100)
    path = _write(tmp_path, "a: [" + ", ".join(["1"] * 1000) + "]\n")
    assert read_yaml(path, "x")["a"] == [1] * 1000
    # Each alias use adds the 11 values of its list: 10 uses add 110 > 100.
    text = "a: &a [" + ", ".join(["1"] * 10) + "]\nb: [" + ", ".join(["*a"] * 10) + "]\n"
    with pytest.raises(SpecError, match="aliases that add more than 100 values"):
        read_yaml(_write(tmp_path, text, "aliases.yaml"), "x")
    text = "a: &a [" + ", ".join(["1"] * 10) + "]\nb: [" + ", ".join(["*a"] * 9) + "]\n"
    assert len(read_yaml(_write(tmp_path, text, "fewer.yaml"), "x")["b"]) == 9


def test_billion_laughs_is_still_refused_fast(tmp_path):
    text = 'a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n'
    for i in range(1, 10):
        text += f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]\n"
    start = time.perf_counter()
    message = _refused(_write(tmp_path, text))
    assert time.perf_counter() - start < 0.5
    assert f"aliases that add more than {bounds.MAX_YAML_NODES} values" in message


# -- 5. YAML 1.1 surprises ------------------------------------------------------------------------
@pytest.mark.parametrize("value,expected", [
    ("010", ("010 has a leading zero, which YAML 1.1 reads as octal (8, YAML 1.2 as 10) at "
             "line 6, column 71; write 10 or 8 explicitly, or quote it if it is text")),
    ("-0_7", "reads as octal (-7"),
    ("1:30", "1:30 is a base-60 number in YAML 1.1 (read as 90) at line 6"),
    ("1:30.5", "1:30.5 is a base-60 number in YAML 1.1 at line 6"),
    ("!!int 09", "09 is not a valid integer at line 6"),
], ids=["octal", "octal-underscore", "base-60", "base-60-float", "tagged"])
def test_yaml_1_1_numbers_are_refused_at_their_line(tmp_path, value, expected):
    message = _refused(_write(tmp_path, SMALL.replace("max_steps: 5", f"max_steps: {value}")))
    assert expected in message, message


def test_explicit_prefixes_and_quoted_text_are_read_as_written(tmp_path):
    problem = load_problem(_write(tmp_path, 'name: "010"\n'
                                  + SMALL.replace("max_steps: 5", "max_steps: 0x10")))
    assert (problem.name, problem.gait.max_steps) == ("010", 16)
    assert load_problem(_write(tmp_path, SMALL.replace("max_steps: 5", "max_steps: 0b101"),
                               "bin.yaml")).gait.max_steps == 5
    message = _refused(_write(tmp_path, SMALL.replace("max_steps: 5", "max_steps: 0"),
                              "zero.yaml"))
    assert "gait.max_steps: must be an integer >= 1, got 0" in message     # not octal
    message = _refused(_write(tmp_path, SMALL.replace("max_steps: 5", "max_steps: 0o10"),
                              "o.yaml"))
    assert "gait.max_steps: must be an integer, got str '0o10'" in message


def test_merge_keys_are_refused_clearly(tmp_path):
    text = ("base: &b {x: 0.6}\n"
            + SMALL.replace("waypoints: [{x: 0.6, heading: 0}]",
                            "waypoints: [{<<: *b, heading: 0}]"))
    message = _refused(_write(tmp_path, text))
    assert "merge keys (<<) are not supported at line 6" in message
    assert message.endswith("write the keys out")


# -- 6. files that are not regular files ---------------------------------------------------------
@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "spec.yaml"
    os.mkfifo(fifo)
    outcome = {}

    def load():
        try:
            load_problem(fifo)
        except SpecError as exc:
            outcome["message"] = str(exc)

    reader = threading.Thread(target=load, daemon=True)
    reader.start()
    reader.join(5.0)
    if reader.is_alive():                       # blocked in open(): release it, then fail
        with open(fifo, "w"):
            pass
        pytest.fail("load_problem blocked on a FIFO")
    assert outcome["message"] == (f"{fifo}: is not a regular file (a FIFO, device or socket); "
                                  "give the path of a YAML spec file")
