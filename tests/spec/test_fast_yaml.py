"""Large specs are parsed by libyaml with the spec loader's own rules: the same values as the
Python parser, the same refusals (a refusal's message is the Python parser's, read again)."""

from __future__ import annotations

import pytest
import yaml

from planner import yaml_io
from planner.spec.loader import load_problem

PAD = "\n#" + "-" * (yaml_io.FAST_BYTES + 10) + "\n"      # over the size of the fast path

pytestmark = pytest.mark.skipif(yaml_io._CLoader is None, reason="PyYAML without libyaml")

DOCUMENTS = [
    "a: &x [1, 2]\nb: [*x, *x]\n",
    "a: 1e-3\nb: 0x10\nc: 0b11\nd: .inf\ne: -0.0\nf: ~\ng: yes\nh: '010'\n",
    "a: {b: [1, {c: d}], e: 'text'}\n",
    "terrain: {points: [[0, 0], [1, 0.5]]}\n",
]
REFUSED = [
    "[" * 40 + "]" * 40 + "\n",                    # deeper than MAX_YAML_DEPTH
    "a: 010\n", "a: 1:20\n", "a: 1\na: 2\n", "a: {<<: {b: 1}}\n", "a: &a [*a]\n",
    'a: "\\ud800"\n', "a: !!python/object/apply:os.system [ls]\n", "a: [1, 2\n",
    "x: &a [1,1,1,1,1,1,1,1,1,1]\ny: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
    "z: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b]\nw: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c]\n"
    "v: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d]\nu: [*e,*e,*e,*e,*e,*e,*e,*e,*e,*e]\n",
]


@pytest.mark.parametrize("text", DOCUMENTS)
def test_fast_path_reads_what_the_python_parser_reads(text):
    fast = yaml_io._parse_fast(text + PAD)
    assert fast == yaml.load(text + PAD, Loader=yaml_io._Loader)
    assert yaml_io.parse_text(text + PAD, fast=True) == fast


@pytest.mark.parametrize("text", REFUSED)
def test_refusals_are_the_python_parsers(text):
    with pytest.raises(yaml.YAMLError) as slow:
        yaml_io.parse_text(text + PAD)
    with pytest.raises(yaml.YAMLError) as fast:
        yaml_io.parse_text(text + PAD, fast=True)
    assert type(fast.value) is type(slow.value) and str(fast.value) == str(slow.value)


def test_a_large_spec_file_is_loaded_by_libyaml(tmp_path, small_yaml, monkeypatch):
    data = yaml.safe_load(small_yaml)
    n = 20_000                       # about 1 MiB of terrain points
    data["terrain"]["points"] = [[-1.0 + 3.0 * i / (n - 1), 0.0] for i in range(n)]
    path = tmp_path / "big.yaml"
    path.write_text(yaml.safe_dump(data, default_flow_style=None))
    assert path.stat().st_size > 400_000
    used = []
    inner = yaml_io._parse_fast
    monkeypatch.setattr(yaml_io, "_parse_fast", lambda text: used.append(1) or inner(text))
    problem = load_problem(path)
    assert used == [1] and len(problem.terrain.points) == n
