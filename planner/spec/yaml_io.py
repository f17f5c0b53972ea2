"""Reading a spec file: safe YAML with limits on size, nesting and alias expansion, duplicate
keys refused, every failure a one-line :class:`~planner.errors.SpecError`."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from ..errors import SpecError
from .bounds import MAX_FILE_BYTES, MAX_YAML_DEPTH, MAX_YAML_NODES


class _DuplicateKeyError(yaml.constructor.ConstructorError):
    """A mapping repeats a key (plain YAML would silently keep the last value)."""


class _LimitError(yaml.constructor.ConstructorError):
    """A YAML document nests too deep or expands to too many values."""


def _expanded_size(root: yaml.Node, limit: int) -> int:
    """Number of nodes of ``root`` with every alias expanded, capped at ``limit + 1``.

    Shared nodes are counted once per use but measured once (memoised), so a document whose
    aliases multiply its size is measured in linear time. A node that contains itself counts
    as ``limit + 1``.
    """
    size: dict[int, int] = {}
    busy: set[int] = set()

    def measure(node: yaml.Node) -> int:
        key = id(node)
        if key in size:
            return size[key]
        if key in busy:                  # a recursive alias: infinite when expanded
            return limit + 1
        busy.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            children = []
        for child in children:
            total = min(total + measure(child), limit + 1)
            if total > limit:
                break
        busy.discard(key)
        size[key] = total
        return total

    return measure(root)


class _Loader(yaml.SafeLoader):
    """Safe YAML loader that also reads ``1e-3`` as a float, refuses duplicate keys and
    refuses documents nested deeper than :data:`MAX_YAML_DEPTH` or expanding (through
    aliases) to more than :data:`MAX_YAML_NODES` values."""

    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise _LimitError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels",
                                  self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None and _expanded_size(node, MAX_YAML_NODES) > MAX_YAML_NODES:
            raise _LimitError(None, None, f"expands to more than {MAX_YAML_NODES} values "
                              "(aliases of aliases, or a recursive alias)", node.start_mark)
        return node

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:  # unhashable: the base class reports it
                continue
            if duplicate:
                raise _DuplicateKeyError(None, None, f"duplicate key {key!r}",
                                         key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                  |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                  |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                  |[-+]?\.(?:inf|Inf|INF)
                  |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def one_line(text: str) -> str:
    return " ".join(str(text).split())


def read_yaml(path: Path, label: str) -> Any:
    """Parse the YAML file at ``path``; every failure is a one-line :class:`SpecError`."""
    def fail(message: str, cause: BaseException | None = None):
        raise SpecError(message, source=label) from cause

    if not path.exists():
        fail("file not found; check the path")
    if path.is_dir():
        fail("is a directory, not a file; give the path of a YAML spec")
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            fail(f"file is {size} bytes, over the {MAX_FILE_BYTES} byte limit; "
                 "a spec is a small text file")
        with open(path, "rb") as fh:       # bounded: a device or pipe reports size 0
            raw = fh.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            fail(f"file is over the {MAX_FILE_BYTES} byte limit; a spec is a small text file")
    except OSError as exc:
        fail(f"cannot read the file ({one_line(exc.strerror or exc)}); check its permissions", exc)
    try:
        if b"\x00" in raw:
            raise UnicodeDecodeError("utf-8", raw, 0, 1, "NUL byte")
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        fail("not a YAML text file (binary, or not UTF-8); give a UTF-8 YAML spec", exc)
    try:
        return yaml.load(text, Loader=_Loader)  # a SafeLoader: no arbitrary objects
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = one_line(exc.problem or exc.context or "invalid YAML")
        if isinstance(exc, _DuplicateKeyError):
            fail(f"{what}{where}; keep only one", exc)
        if isinstance(exc, _LimitError):
            fail(f"YAML document {what}{where}; a spec is a small, flat mapping: write the "
                 "values out", exc)
        fail(f"YAML syntax error{where}: {what}; fix the YAML syntax", exc)
    except (yaml.YAMLError, RecursionError) as exc:
        fail(f"not valid YAML ({one_line(exc)}); fix the file", exc)
