"""Reading a YAML file (a spec, a sweep, a plan.json): safe YAML with limits on size, nesting and alias expansion, duplicate
keys refused, every failure a one-line :class:`~planner.errors.SpecError`.

Refused as well, because YAML 1.1 (PyYAML) would read them silently and surprisingly: integers
with a leading zero (``010`` is octal 8), base-60 numbers (``1:30`` is 90), merge keys
(``<<: *base``), strings holding UTF-16 surrogates (``"\\ud800"``) and a ``name`` holding
control characters. ``0x10`` and ``0b10`` read as the integers 16 and 2 (explicit prefixes);
``0o10`` is not a YAML 1.1 number and stays a string (the field's check then refuses it)."""

from __future__ import annotations

import os
import re
import stat
import unicodedata
from pathlib import Path
from typing import Any

import yaml

from .errors import SpecError

#: Largest spec (or sweep) file accepted [bytes].
MAX_FILE_BYTES = 1 << 20
#: Largest magnitude of any number in a spec [m, m/s, deg, -]; far beyond any robot, and small
#: enough that squares and products stay finite.
MAX_MAGNITUDE = 1e6
#: Deepest nesting of YAML collections accepted [-] (a spec needs 5).
MAX_YAML_DEPTH = 32
#: Most values the aliases of a YAML document may add when expanded, each use of an alias
#: counting its collection's values again [-] (refuses "billion laughs" documents before they
#: are built). The values written out are bounded by MAX_FILE_BYTES alone.
MAX_YAML_NODES = 200_000


class _DuplicateKeyError(yaml.constructor.ConstructorError):
    """A mapping repeats a key (plain YAML would silently keep the last value)."""


class _LimitError(yaml.constructor.ConstructorError):
    """A YAML document nests too deep or expands to too many values."""


class _Refused(yaml.constructor.ConstructorError):
    """A YAML construct a spec does not accept; ``fix`` says what to write instead."""

    def __init__(self, problem: str, mark, fix: str):
        super().__init__(None, None, problem, mark)
        self.fix = fix


def _distinct_nodes(root: yaml.Node) -> int:
    """Number of distinct nodes of ``root`` (each written once in the file; aliases not
    expanded)."""
    seen: set[int] = set()
    stack = [root]
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)
        elif isinstance(node, yaml.MappingNode):
            stack.extend(n for pair in node.value for n in pair)
    return len(seen)


def _expanded_size(root: yaml.Node, limit: int) -> int:
    """Number of nodes of ``root`` with every alias expanded, capped at ``limit + 1``.

    Shared nodes are counted once per use but measured once (memoised), so a document whose
    aliases multiply its size is measured in linear time. A node that contains itself counts
    as ``limit + 1`` (see :func:`_is_recursive`).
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


def _is_recursive(root: yaml.Node) -> bool:
    """Whether a collection of ``root`` contains itself (through an alias)."""
    done: set[int] = set()
    busy: set[int] = set()

    def visit(node: yaml.Node) -> bool:
        key = id(node)
        if key in busy:
            return True
        if key in done or not isinstance(node, (yaml.SequenceNode, yaml.MappingNode)):
            return False
        busy.add(key)
        children = (node.value if isinstance(node, yaml.SequenceNode)
                    else [n for pair in node.value for n in pair])
        found = any(visit(child) for child in children)
        busy.discard(key)
        done.add(key)
        return found

    return visit(root)


#: A plain scalar YAML 1.1 reads as an integer with a leading zero (octal), e.g. ``010``, ``-0_7``.
_OCTAL = re.compile(r"^[-+]?0[0-9_]*[0-9][0-9_]*$")
#: Characters refused in ``name`` (and escaped by :func:`printable` wherever text is shown):
#: controls, surrogates, line and paragraph separators.
_REFUSED_IN_NAME = ("Cc", "Cs", "Zl", "Zp")
_SURROGATE = re.compile("[\ud800-\udfff]")


def refused_in_name(text: str) -> str | None:
    """The first character of ``text`` that a problem's ``name`` may not hold (a control, a
    surrogate, a line or paragraph separator), or None."""
    return next((ch for ch in text if unicodedata.category(ch) in _REFUSED_IN_NAME), None)


def parse_text(text: str, fast: bool = False) -> Any:
    """YAML ``text`` read with the spec loader's rules (safe, duplicate keys, depth, alias
    expansion, YAML 1.1 octal and base-60, merge keys, surrogates); its errors are
    ``yaml.YAMLError``, described in one line by :func:`yaml_error_message`.

    ``fast``: a text over :data:`FAST_BYTES` is parsed by libyaml (the C parser, where PyYAML
    has it) with the same constructor and checks, several times faster; should it fail, the
    Python parser reads the text again and says what is wrong, as it always has."""
    if fast and _CLoader is not None and len(text) > FAST_BYTES:
        try:
            return _parse_fast(text)
        except (yaml.YAMLError, UnicodeError, ValueError):
            pass                             # the Python parser's own message follows
    return yaml.load(text, Loader=_Loader)   # a SafeLoader: no arbitrary objects


#: Texts longer than this [characters] are parsed by libyaml (:func:`parse_text`).
FAST_BYTES = 64 * 1024


def _parse_fast(text: str) -> Any:
    """:func:`parse_text` through libyaml: the nesting checked on its events first (its
    composer recurses in C, unguarded), then composed, checked and constructed as always."""
    events = CParser(text)
    try:
        depth = 0
        while events.check_event():
            event = events.get_event()
            if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                depth += 1
                if depth > MAX_YAML_DEPTH:
                    raise _LimitError(None, None, f"nested deeper than {MAX_YAML_DEPTH} levels",
                                      event.start_mark)
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                depth -= 1
    finally:
        events.dispose()
    loader = _CLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def yaml_error_message(exc: yaml.MarkedYAMLError, where: str, what_is_it: str,
                       limit_fix: str, syntax_fix: str) -> str:
    """One line for an error of :func:`parse_text`: ``where`` (e.g. " at line 3, column 5")
    follows the problem; ``what_is_it`` ("document", "value") and the two fixes fit the text
    read."""
    what = one_line(exc.problem or exc.context or "invalid YAML")
    if isinstance(exc, _DuplicateKeyError):
        return f"{what}{where}; keep only one"
    if isinstance(exc, _Refused):
        return f"{what}{where}; {exc.fix}"
    if isinstance(exc, _LimitError):
        return f"YAML {what_is_it} {what}{where}; {limit_fix}"
    return f"YAML syntax error{where}: {what}; {syntax_fix}"


def printable(text: object) -> str:
    """``text`` with every non-printable character (controls such as ESC, tabs and newlines,
    surrogates, bidirectional overrides, line separators) escaped as Python writes it
    (``\\x1b``, ``\\t``, ``\\ud800``, ``\\u202e``); printable text is returned unchanged.
    Whatever the command line shows of a spec (its name, its messages) goes through it."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii")
                   for ch in text)


def _check_aliases(node):
    """``node``, or a :class:`_LimitError` when its aliases add more than
    :data:`MAX_YAML_NODES` values (or one contains itself)."""
    if node is None:
        return node
    # Only what aliases add is limited: the values written out are bounded by the file
    # size (MAX_FILE_BYTES), and a terrain of 100,000 points is 300,000 nodes.
    written = _distinct_nodes(node)
    if _expanded_size(node, written + MAX_YAML_NODES) > written + MAX_YAML_NODES:
        if _is_recursive(node):
            raise _LimitError(None, None, "holds a recursive alias (a collection that "
                              "contains itself)", node.start_mark)
        raise _LimitError(None, None, f"has aliases that add more than {MAX_YAML_NODES} "
                          "values when expanded (aliases of aliases)", node.start_mark)
    return node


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
        return _check_aliases(super().get_single_node())

    def construct_scalar(self, node):
        value = super().construct_scalar(node)
        if isinstance(value, str):
            bad = _SURROGATE.search(value)
            if bad:
                raise _Refused(f"a string holds the unpaired UTF-16 surrogate "
                               f"{printable(bad.group())}", node.start_mark,
                               "write the character itself (the file is UTF-8) or as "
                               "\\UXXXXXXXX in a double-quoted string")
        return value

    def construct_yaml_int(self, node):
        text = str(node.value)
        try:
            value = super().construct_yaml_int(node)
        except ValueError as exc:           # more digits than Python converts (4300), !!int x
            if len(text) > 100:
                raise _Refused(f"{text[:12]}... is an integer of {len(text)} digits",
                               node.start_mark, f"a spec's numbers are within "
                               f"+-{MAX_MAGNITUDE:g}: check it") from exc
            raise _Refused(f"{text} is not a valid integer", node.start_mark,
                           "write a decimal integer") from exc
        if ":" in text:
            raise _Refused(f"{text} is a base-60 number in YAML 1.1 (read as {value})",
                           node.start_mark, "write the number out, or quote it if it is text")
        if _OCTAL.match(text):
            decimal = int(text.replace("_", ""), 10)
            raise _Refused(f"{text} has a leading zero, which YAML 1.1 reads as octal "
                           f"({value}, YAML 1.2 as {decimal})", node.start_mark,
                           f"write {decimal} or {value} explicitly, or quote it if it is text")
        return value

    def construct_yaml_float(self, node):
        if ":" in str(node.value):
            raise _Refused(f"{node.value} is a base-60 number in YAML 1.1", node.start_mark,
                           "write the number out, or quote it if it is text")
        return super().construct_yaml_float(node)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise _Refused("merge keys (<<) are not supported", key_node.start_mark,
                               "write the keys out")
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
                  |\.(?:nan|NaN|NAN))$""", re.VERBOSE),
    list("-+0123456789."))
_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)
_Loader.add_constructor("tag:yaml.org,2002:float", _Loader.construct_yaml_float)

if getattr(yaml, "__with_libyaml__", False):
    from yaml.cyaml import CParser

    class _CLoader(CParser, _Loader):
        """:class:`_Loader` with libyaml's parser and composer (:func:`_parse_fast`)."""

        def __init__(self, stream):
            CParser.__init__(self, stream)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)

        def get_single_node(self):
            return _check_aliases(CParser.get_single_node(self))
else:                                        # pragma: no cover - PyYAML without libyaml
    _CLoader = None


_STEP = re.compile(r"([^.\[\]]+)|\[([0-9]+)\]")


def line_of(path: Path, field: str) -> int | None:
    """The line (1-based) where the YAML file ``path`` gives ``field`` (a dotted key with list
    indices, ``com_path.waypoints[1].z``; its nearest given parent when it is missing), or None
    when the file gives none of it."""
    try:
        node = yaml.compose(path.read_text(encoding="utf-8"), Loader=_Loader)
    except (OSError, UnicodeError, ValueError, RecursionError, yaml.YAMLError):
        return None
    line = None
    for key, index in _STEP.findall(field):
        if key and isinstance(node, yaml.MappingNode):
            found = [(k, v) for k, v in node.value if getattr(k, "value", None) == key]
            if not found:
                break
            line, node = found[0][0].start_mark.line + 1, found[0][1]
        elif index and isinstance(node, yaml.SequenceNode) and int(index) < len(node.value):
            node = node.value[int(index)]
            line = node.start_mark.line + 1
        else:
            break
    return line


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
        if not stat.S_ISREG(path.stat().st_mode):
            fail("is not a regular file (a FIFO, device or socket); give the path of a YAML "
                 "spec file")
        # Non-blocking: a file swapped for a FIFO after the check cannot hang the open.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with open(fd, "rb") as fh:
            info = os.fstat(fh.fileno())
            if not stat.S_ISREG(info.st_mode):
                fail("is not a regular file (a FIFO, device or socket); give the path of a "
                     "YAML spec file")
            if info.st_size > MAX_FILE_BYTES:
                fail(f"file is {info.st_size} bytes, over the {MAX_FILE_BYTES} byte limit; "
                     "a spec is a small text file")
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
        return parse_text(text, fast=True)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        fail(yaml_error_message(exc, where, "document", "a spec is a small, flat mapping: "
                                "write the values out", "fix the YAML syntax"), exc)
    except (yaml.YAMLError, RecursionError) as exc:
        fail(f"not valid YAML ({one_line(exc)}); fix the file", exc)
