"""``planner figures [--out DIR] [--format png|pdf|svg]``: the counterparts of the paper's Figs. 1-8, regenerated from
the shipped problems into DIR/fig1_ogh.png ... DIR/fig8_landscapes_apex.png."""

from __future__ import annotations

from pathlib import Path

from .common import EXIT_OK, report_written, say, writable


def run(args) -> int:
    from ..viz.background import command_line_style   # the drawing settings: loaded only to draw
    out = writable(Path(args.out))
    say(f"regenerating the paper's figures into {out}")
    with command_line_style():              # files only (Agg, chosen before pyplot): no window
        from ..viz.figures import make_all  # matplotlib: loaded only to draw
        report_written(make_all(out, progress=say, fmt=args.figure_format))
    return EXIT_OK
