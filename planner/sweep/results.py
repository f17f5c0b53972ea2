"""A sweep's results on disk: ``results.csv``, a journal appended one row per finished run, and
``results.parquet``, rewritten from it (atomically) as the sweep goes and at its end.

Columns: the varied keys (named by their dotted paths), then :data:`FIELDS`. Each row is one
line (messages are kept to one line) written by a single ``write`` to a file opened for
appending, so a sweep killed at any moment leaves whole rows, and at most a torn last line:
:meth:`ResultStore.open` cuts that line off and reports it. A run's identity is its ``run_id``
(a hash of its varied values): a re-run with the same folder skips the runs it finds.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import SpecError
from ..results.io import write_atomic

__all__ = ["FIELDS", "ResultStore", "Row", "encode_value", "decode_value"]

#: The columns after the varied keys, in order (``run_id`` last: the run's identity).
FIELDS = ("status", "message", "steps", "total_cost", "length", "mean_speed", "seconds",
          "verified", "plan", "plan_sha256", "spec_hash", "run_id")
#: The columns of an earlier release (no ``plan_sha256``): read, and rewritten with it empty.
OLD_FIELDS = tuple(f for f in FIELDS if f != "plan_sha256")
_INTS = ("steps",)
_FLOATS = ("total_cost", "length", "mean_speed", "seconds")
_BOOLS = ("verified",)

Row = dict[str, Any]


def _reads_as_json(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return False
    return True


def encode_value(value: Any) -> str:
    """A varied value as a CSV cell: a text as it is, anything else as JSON; and a text that
    would read as JSON (``"1"``, ``"true"``) or holds line breaks or other control characters
    as its JSON string, so that every cell reads back as what was written and every row stays
    one line."""
    if (isinstance(value, str) and not _reads_as_json(value)
            and not any(ord(ch) < 32 or ch in "\x85\u2028\u2029" for ch in value)):
        return value
    return json.dumps(value, sort_keys=True)


def decode_value(text: str) -> Any:
    """The inverse of :func:`encode_value` (a text that reads as JSON reads as that value)."""
    try:
        return json.loads(text)
    except ValueError:
        return text


def _cell(name: str, value: Any) -> str:
    if value is None:
        return ""
    if name in _BOOLS:
        return "true" if value else "false"
    if name in _FLOATS:
        return repr(float(value)) if math.isfinite(value) else ""
    return " ".join(str(value).split())      # texts (messages) kept to one line


def _parse(name: str, text: str) -> Any:
    if text == "":
        return None if name in _INTS + _FLOATS + _BOOLS else ""
    try:
        if name in _INTS:
            return int(text)
        if name in _FLOATS:
            return float(text)
    except ValueError:
        raise ValueError(f"{name} {text!r} is not a number") from None
    if name in _BOOLS:
        if text not in ("true", "false"):
            raise ValueError(f"{name} {text!r} is not true or false")
        return text == "true"
    return text


@dataclass
class ResultStore:
    """The results of one sweep in ``out``: open it, append rows, write the parquet file."""

    out: Path
    columns: tuple[str, ...]                      # the varied keys
    rows: list[Row] = field(default_factory=list)
    repaired: int = 0                             # torn bytes cut off at open
    torn_header: bool = False                     # ... and they were the header's

    @property
    def header(self) -> tuple[str, ...]:
        return tuple(self.columns) + FIELDS

    @property
    def csv_path(self) -> Path:
        return self.out / "results.csv"

    @property
    def parquet_path(self) -> Path:
        return self.out / "results.parquet"

    # -- reading -----------------------------------------------------------------------------
    def open(self) -> dict[str, Row]:
        """Read the rows already in ``results.csv`` (creating it, with its header, if new),
        after cutting off a torn last line; returns them by run_id.

        Raises SpecError (exit 2) when the file holds the results of another sweep (other
        columns) or a malformed row before its end."""
        path = self.csv_path
        if not path.exists() or path.stat().st_size == 0:
            write_atomic(path, self._line(self.header))
            self.rows = []
            return {}
        data = path.read_bytes()
        if data.startswith(b"\xef\xbb\xbf"):       # a byte-order mark (a spreadsheet saved it)
            data = data[3:]
        end = data.rfind(b"\n") + 1
        if end == 0:                               # not even the header whole: a new file
            write_atomic(path, self._line(self.header))
            self.rows, self.repaired, self.torn_header = [], len(data), True
            return {}
        if end < len(data):                       # a torn last row: cut it off
            self.repaired = len(data) - end
            with open(path, "r+b") as fh:
                fh.truncate(end)
            data = data[:end]
        lines = data.decode("utf-8", "replace").split("\n")[:-1]
        header = tuple(next(csv.reader([lines[0]]))) if lines else ()
        old = header == tuple(self.columns) + OLD_FIELDS
        if old:                                   # an earlier release's: no plan hashes
            header = self.header
        if header != self.header:
            raise SpecError("holds the results of another sweep (its columns are "
                            f"{', '.join(header) or 'none'}); give a new --out folder, or "
                            "delete this one", source=os.fspath(path))
        rows, by_id = [], {}
        for number, line in enumerate(lines[1:], start=2):
            cells = next(csv.reader([line]))
            if old and len(cells) == len(self.header) - 1:
                at = len(self.columns) + FIELDS.index("plan_sha256")
                cells.insert(at, "")
            if len(cells) != len(self.header):
                raise SpecError(f"line {number} has {len(cells)} cells, not "
                                f"{len(self.header)}; delete the line (its run is done again) "
                                "or give a new --out folder", source=os.fspath(path))
            try:
                row = self._row(cells)
            except ValueError as exc:
                raise SpecError(f"line {number}: {exc}; fix or delete the line (its run is done "
                                "again) or give a new --out folder",
                                source=os.fspath(path)) from exc
            if row["run_id"] in by_id:            # only a hand-edited file has duplicates
                continue
            rows.append(row)
            by_id[row["run_id"]] = row
        self.rows = rows
        if old:
            self.drop(set())                      # rewritten with the new header
        return by_id

    def _row(self, cells: list[str]) -> Row:
        row: Row = {k: decode_value(t) if t != "" else None
                    for k, t in zip(self.columns, cells)}
        row.update({k: _parse(k, t) for k, t in zip(FIELDS, cells[len(self.columns):])})
        return row

    # -- writing -----------------------------------------------------------------------------
    @staticmethod
    def _line(cells: Iterable[str]) -> str:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(list(cells))
        return buf.getvalue()

    def _encode(self, row: Mapping[str, Any]) -> str:
        cells = ["" if row.get(k) is None else encode_value(row[k]) for k in self.columns]
        cells += [_cell(k, row.get(k)) for k in FIELDS]
        return self._line(cells)

    def append(self, row: Row) -> None:
        """Append one row: a single write of one whole line (O_APPEND), so a kill leaves the
        row whole or absent."""
        data = self._encode(row).encode("utf-8")
        fd = os.open(self.csv_path, os.O_WRONLY | os.O_APPEND)
        try:
            written = os.write(fd, data)
            while written < len(data):            # a short write (a full disk, a signal)
                written += os.write(fd, data[written:])
        finally:
            os.close(fd)
        self.rows.append(dict(row))

    def drop(self, run_ids: set[str]) -> None:
        """Rewrite ``results.csv`` without the rows of ``run_ids`` (atomically): their runs are
        to be done again (``--retry-errors``)."""
        self.rows = [r for r in self.rows if r["run_id"] not in run_ids]
        text = self._line(self.header) + "".join(self._encode(r) for r in self.rows)
        write_atomic(self.csv_path, text)

    def write_parquet(self) -> Path | None:
        """``results.parquet`` from the rows (atomically: a reader never sees half a file);
        None when pyarrow is missing (results.csv holds everything)."""
        try:
            import pyarrow as pa          # noqa: PLC0415 - heavy; only sweeps need it
            import pyarrow.parquet as pq  # noqa: PLC0415
        except ImportError:
            return None
        table = pa.table({name: _arrow_column(name, [r.get(name) for r in self.rows],
                                              varied=name in self.columns)
                          for name in self.header})
        target = self.parquet_path
        temp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        try:
            pq.write_table(table, temp)
            os.replace(temp, target)
        finally:
            if temp.exists():
                temp.unlink()
        return target


def _arrow_column(name: str, values: list[Any], varied: bool):
    """A typed pyarrow column: the fixed fields by their types; a varied key as numbers,
    booleans or texts when all its values are, else as their JSON texts."""
    import pyarrow as pa                  # noqa: PLC0415 - heavy; only sweeps need it

    if not varied:
        kind = (pa.int64() if name in _INTS else pa.float64() if name in _FLOATS
                else pa.bool_() if name in _BOOLS else pa.string())
        return pa.array(values, type=kind)
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.bool_())
    if present and all(isinstance(v, int) and not isinstance(v, bool)
                       and -2 ** 63 <= v < 2 ** 63 for v in present):
        return pa.array(values, type=pa.int64())
    if present and all(isinstance(v, float) or (isinstance(v, int) and not isinstance(v, bool)
                                                and abs(v) < 2 ** 63) for v in present):
        return pa.array([None if v is None else float(v) for v in values], type=pa.float64())
    return pa.array([None if v is None else encode_value(v) for v in values], type=pa.string())
