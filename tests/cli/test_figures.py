"""``planner figures``: the output folder checked first, then every figure written into it
(the figures themselves are tested in tests/viz/test_figures.py)."""

from __future__ import annotations

from planner.cli.main import build_parser, main
from planner.viz import figures


def test_figures_writes_into_out(tmp_path, monkeypatch, capsys):
    calls, formats = [], []

    def make_all(out, progress=None, fmt="png"):
        calls.append(out)
        formats.append(fmt)
        progress("  fig 1: ...")
        return [out / name for name in figures.file_names(fmt)]

    monkeypatch.setattr(figures, "make_all", make_all)
    assert main(["figures", "--out", str(tmp_path / "figs")]) == 0
    assert calls == [tmp_path / "figs"] and calls[0].is_dir()
    captured = capsys.readouterr()
    assert captured.out.startswith("wrote ")
    assert str(tmp_path / "figs" / figures.FILES[-1]) in captured.out
    assert "fig 1" in captured.err and formats == ["png"]
    assert main(["figures", "--out", str(tmp_path / "figs"), "--format", "pdf"]) == 0
    assert formats == ["png", "pdf"] and "fig8_landscapes_apex.pdf" in capsys.readouterr().out


def test_figure_file_names_follow_the_format():
    assert figures.file_names() == figures.FILES
    assert figures.file_names("svg")[0] == "fig1_ogh.svg"


def test_figures_default_out_is_out_figures():
    assert build_parser().parse_args(["figures"]).out == "out/figures"


def test_unwritable_figures_out_is_bad_input(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    assert main(["figures", "--out", str(blocker)]) == 2
    err = capsys.readouterr().err.strip()
    assert "--out" in err and "\n" not in err
