"""``planner solve --show``: the figures in windows where a display exists, a one-line note and
nothing else where none does."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from planner.cli.main import main
from planner.viz import show

ROOT = Path(__file__).resolve().parents[2]


def test_display_detection():
    assert show.display_reason({}, "linux") is not None
    assert show.display_reason({"DISPLAY": ":0"}, "linux") is None
    assert show.display_reason({"WAYLAND_DISPLAY": "wayland-0"}, "linux") is None
    assert show.display_reason({}, "darwin") is None and show.display_reason({}, "win32") is None


def test_show_without_a_display_is_a_note(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(show.sys, "platform", "linux")
    shown = []
    monkeypatch.setattr(plt, "show", lambda *a, **k: shown.append(1))
    assert main(["solve", str(ROOT / "planner" / "problems" / "flat.yaml"), "--out",
                 str(tmp_path), "--no-figures", "--show"]) == 0
    err = capsys.readouterr().err
    assert "--show: no display" in err and not shown


def test_show_opens_every_figure_solve_writes(shipped_plan, monkeypatch):
    """With a backend (Agg here, standing in for a window toolkit): the figures solve writes
    are drawn and plt.show is called once."""
    calls = []
    monkeypatch.setattr(plt, "show", lambda *a, **k: calls.append(len(plt.get_fignums())))
    plt.close("all")
    plan = shipped_plan("step_up")
    from planner.viz.plots import plan_figure_jobs
    note = show.show_plan_figures(plan, backend="Agg")
    assert calls == [len(plan_figure_jobs(plan, "."))] and "shown (Agg)" in note
    plt.close("all")
