"""``planner figures``: the output folder checked first, then every figure written into it
(the figures themselves are tested in tests/viz/test_figures.py)."""

from __future__ import annotations

from planner.cli.main import build_parser, main
from planner.viz import figures


def test_figures_writes_into_out(tmp_path, monkeypatch, capsys):
    calls = []

    def make_all(out, progress=None):
        calls.append(out)
        progress("  fig 1: ...")
        return [out / name for name in figures.FILES]

    monkeypatch.setattr(figures, "make_all", make_all)
    assert main(["figures", "--out", str(tmp_path / "figs")]) == 0
    assert calls == [tmp_path / "figs"] and calls[0].is_dir()
    captured = capsys.readouterr()
    assert captured.out.startswith("wrote ")
    assert str(tmp_path / "figs" / figures.FILES[-1]) in captured.out
    assert "fig 1" in captured.err


def test_figures_default_out_is_out_figures():
    assert build_parser().parse_args(["figures"]).out == "out/figures"


def test_unwritable_figures_out_is_bad_input(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    assert main(["figures", "--out", str(blocker)]) == 2
    err = capsys.readouterr().err.strip()
    assert "--out" in err and "\n" not in err
