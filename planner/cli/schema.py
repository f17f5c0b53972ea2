"""``planner schema``: the JSON Schema (draft 2020-12) of a problem spec, as shipped in
``planner/spec.schema.json`` (generated from the spec's pydantic models). A spec whose
first line is ``# yaml-language-server: $schema=<that file>`` gets completion and checks in
editors using yaml-language-server."""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import SpecError
from ..spec.schema import schema_text
from .common import EXIT_OK, say


def run(args) -> int:
    text = schema_text()
    if args.out is None:
        sys.stdout.write(text)
        return EXIT_OK
    try:
        Path(args.out).write_text(text, encoding="utf-8")
    except OSError as exc:
        raise SpecError(f"cannot write {args.out!r} ({exc.strerror or exc}); choose a writable "
                        "file", field="--out") from exc
    say(f"wrote {args.out}")
    return EXIT_OK
