"""``--format png|pdf|svg`` on the commands that draw: solve and compare (figures: in
test_figures.py); png by default."""

from __future__ import annotations

import pytest

from planner.cli import compare as compare_cli
from planner.cli.main import build_parser, main
from planner.planners.compare import VARIANTS


@pytest.mark.parametrize("command", ["solve", "compare", "figures"])
def test_format_defaults_to_png_and_knows_pdf_and_svg(command):
    extra = [] if command == "figures" else ["step_up"]
    parser = build_parser()
    assert parser.parse_args([command, *extra]).figure_format == "png"
    for fmt in ("pdf", "svg"):
        assert parser.parse_args([command, *extra, "--format", fmt]).figure_format == fmt


def test_solve_writes_its_figures_in_the_format(tmp_path, small_spec):
    out = tmp_path / "o"
    assert main(["solve", str(small_spec), "--out", str(out), "--quiet", "--format", "svg"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["landscapes.svg", "phase.svg", "plan.json", "plan.svg", "timeline.svg"]
    assert (out / "plan.svg").read_text().lstrip().startswith("<?xml")


def test_compare_writes_its_figure_in_the_format(tmp_path, small_spec, monkeypatch):
    monkeypatch.setattr(compare_cli, "VARIANTS", VARIANTS[:1])
    out = tmp_path / "o"
    assert main(["compare", str(small_spec), "--out", str(out), "--quiet",
                 "--format", "pdf"]) == 0
    assert (out / "compare.pdf").read_bytes()[:4] == b"%PDF"
    assert not (out / "compare.png").exists()
