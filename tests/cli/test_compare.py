"""``planner compare``: the planners side by side on one CoM path (table, compare.json,
compare.png), ``--steps`` for the grid search against the NLP optimum step by step, by path or
by name; infeasible rows kept with exit 3."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import planner.cli.compare as compare_cli
from planner.cli.main import main
from planner.planners.base import PLANNERS, register_planner
from planner.planners.compare import VARIANTS, Variant
from planner.planners.greedy import GreedyPlanner

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "planner" / "problems"

#: The greedy variants and one that is not registered: fast, whatever else is registered.
QUICK = (Variant("greedy-grid", "greedy", "grid"), Variant("greedy-nlp", "greedy", "nlp"),
         Variant("ghost", "no-such-planner"))


@pytest.fixture
def quick(monkeypatch):
    monkeypatch.setattr(compare_cli, "VARIANTS", QUICK)


def test_compare_writes_the_table_json_and_figure(tmp_path, small_spec, capsys, quick):
    out = tmp_path / "cmp"
    assert main(["compare", str(small_spec), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    text = captured.out
    assert "planner" in text and "total S [1/(m s^2)]" in text and "mean speed [m/s]" in text
    assert "vs best" in text and "time [s]" in text
    assert "ghost: skipped: no planner 'no-such-planner' is registered" in text
    assert "spacing to match" not in text                 # only with --steps
    progress = [line for line in captured.err.splitlines() if line.startswith("  ")]
    assert [line.split(":")[0].strip() for line in progress] == ["greedy-grid", "greedy-nlp",
                                                                 "ghost"]
    document = json.loads((out / "compare.json").read_text())
    assert document["problem"] == "spec" and document["cost_unit"] == "1/(m s^2)"
    assert document["com_path"]["length"] > 0
    rows = document["rows"]
    assert [r["label"] for r in rows] == ["greedy-grid", "greedy-nlp", "ghost"]
    assert [r["status"] for r in rows] == ["ok", "ok", "skipped"]
    for r in rows[:2]:
        assert r["steps"] == len(r["footholds"]) - 1 == len(r["step_costs"])
        assert r["mean_speed"] == pytest.approx(r["distance"] / r["duration"])
        assert r["ratio_to_best"] == 1.0                  # flat ground: every S is 0
    assert document["best"] == "greedy-grid" and "steps" not in document
    assert (out / "compare.png").stat().st_size > 0
    assert not (out / "compare_steps.png").exists()


def test_quiet_prints_no_progress(tmp_path, small_spec, capsys, quick):
    assert main(["compare", str(small_spec), "--out", str(tmp_path), "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_steps_adds_the_grid_against_nlp_comparison(tmp_path, small_spec, capsys, quick):
    out = tmp_path / "cmp"
    # the per-step comparison is with the foothold NLP, which knows the instant switch only
    assert main(["compare", str(small_spec), "--out", str(out), "--steps", "--quiet",
                 "--set", "gait.double_support=0"]) == 0
    text = capsys.readouterr().out
    assert "total S" in text and "spacing to match" in text
    document = json.loads((out / "compare.json").read_text())
    steps = document["steps"]
    greedy_nlp = document["rows"][1]
    assert len(steps) == greedy_nlp["steps"]
    assert all(r["nlp_cost"] <= r["grid_cost"] + 1e-12 for r in steps)
    assert (out / "compare_steps.png").exists()


def test_steps_without_spacing(tmp_path, small_spec, quick):
    assert main(["compare", str(small_spec), "--out", str(tmp_path), "--steps", "--no-spacing",
                 "--quiet", "--set", "gait.double_support=0"]) == 0
    steps = json.loads((tmp_path / "compare.json").read_text())["steps"]
    assert steps and all(r["matching_spacing"] is None for r in steps)


def test_an_infeasible_planner_is_a_row_and_exits_3(tmp_path, small_spec, capsys, monkeypatch):
    class GivesUp(GreedyPlanner):
        name = "gives-up"
        uses_foothold_nlp = False

        def plan(self, ctx):
            raise ctx.fail("step 1: no feasible foothold on purpose; widen nothing", step=1)

    monkeypatch.setattr(compare_cli, "VARIANTS", QUICK[:1] + (Variant("quitter", "gives-up"),))
    register_planner(GivesUp)
    try:
        status = main(["compare", str(small_spec), "--out", str(tmp_path), "--quiet"])
    finally:
        PLANNERS.pop(GivesUp.name)
    assert status == 3
    captured = capsys.readouterr()
    assert captured.err.strip() == ("infeasible: quitter: step 1: no feasible foothold on "
                                    "purpose; widen nothing")
    assert "quitter: infeasible: step 1" in captured.out
    rows = json.loads((tmp_path / "compare.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["ok", "infeasible"]
    assert rows[1]["total_cost"] is None and "on purpose" in rows[1]["message"]
    assert (tmp_path / "compare.png").exists()


def test_a_planner_bug_is_a_row_exit_1_and_the_others_are_kept(tmp_path, small_spec, capsys,
                                                               monkeypatch):
    class Buggy(GreedyPlanner):
        name = "buggy"
        uses_foothold_nlp = False

        def plan(self, ctx):
            raise AttributeError("no such thing")

    monkeypatch.setattr(compare_cli, "VARIANTS", QUICK[:1] + (Variant("buggy", "buggy"),))
    register_planner(Buggy)
    try:
        status = main(["compare", str(small_spec), "--out", str(tmp_path), "--quiet"])
        assert status == 1
        err = capsys.readouterr().err.strip()
        assert err == ("planner: buggy: internal error: AttributeError: no such thing (rerun "
                       "with --debug for the traceback)")
        rows = json.loads((tmp_path / "compare.json").read_text())["rows"]
        assert [r["status"] for r in rows] == ["ok", "error"]
        assert main(["--debug", "compare", str(small_spec), "--out", str(tmp_path),
                     "--quiet"]) == 1
        assert "Traceback" in capsys.readouterr().err
    finally:
        PLANNERS.pop(Buggy.name)


def test_the_most_serious_failure_decides_the_exit_status():
    from planner.results.records import PlannerRow
    rows = [PlannerRow("a", "a", "grid", "infeasible", message="m"),
            PlannerRow("b", "b", "grid", "refused", message="m"),
            PlannerRow("c", "c", "grid", "ok")]
    assert compare_cli._status(rows, {}) == 2
    assert compare_cli._status(rows[:1] + rows[2:], {}) == 3
    assert compare_cli._status(rows + [PlannerRow("d", "d", "grid", "error")], {}) == 1
    assert compare_cli._status(rows[2:], {}) == 0


def test_compare_of_an_infeasible_problem_exits_3(tmp_path, capsys):
    assert main(["compare", "infeasible_corridor", "--out", str(tmp_path), "--quiet"]) == 3
    assert "infeasible" in capsys.readouterr().err
    assert not (tmp_path / "compare.json").exists()


def test_a_folder_where_compare_steps_png_goes_is_bad_input(tmp_path, small_spec, capsys, quick):
    (tmp_path / "compare_steps.png").mkdir()
    assert main(["compare", str(small_spec), "--out", str(tmp_path), "--quiet"]) == 2
    assert "compare_steps.png" in capsys.readouterr().err


@pytest.mark.slow   # about 1 s: the quick selection stays under 30 s
def test_compare_takes_a_shipped_name(tmp_path, monkeypatch, capsys, quick):
    monkeypatch.chdir(tmp_path)
    # the foothold NLP refines with the instant switch only
    assert main(["compare", "step_up", "--quiet", "--set", "gait.goal_x=0.4",
                 "--set", "gait.double_support=0"]) == 0
    document = json.loads((tmp_path / "out" / "step_up" / "compare.json").read_text())
    grid, nlp = document["rows"][:2]
    assert nlp["total_cost"] < grid["total_cost"]        # the NLP beats the 5 mm grid here
    assert nlp["ratio_to_best"] == 1.0 and grid["ratio_to_best"] > 1.0
    assert "wrote" in capsys.readouterr().out


@pytest.mark.slow   # every registered planner of the default set, however long they take
def test_compare_runs_every_registered_default_planner(tmp_path, small_spec, capsys):
    status = main(["compare", str(small_spec), "--out", str(tmp_path), "--quiet"])
    rows = json.loads((tmp_path / "compare.json").read_text())["rows"]
    assert [r["label"] for r in rows] == [v.label for v in VARIANTS]
    for r in rows:
        assert (r["status"] == "skipped") == (r["planner"] not in PLANNERS)
    assert status == (0 if all(r["status"] in ("ok", "skipped") for r in rows) else 3)


def test_the_figure_draws_each_planner_with_legends_off_the_data(small_spec):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import planner
    from planner.planners.compare import compare_planners
    from planner.viz.compare import plot_planner_comparison

    problem = planner.load_problem(small_spec)
    result = compare_planners(problem, QUICK)
    fig = plot_planner_comparison(problem, result.rows, result.path)
    try:
        top, bottom = fig.axes
        fig.canvas.draw()
        labels = [t.get_text() for t in top.get_legend().get_texts()]
        assert any(lab.startswith("greedy-grid (") for lab in labels)
        assert any(lab.startswith("greedy-nlp (") for lab in labels)
        assert "ghost" in top.get_title()                  # not run: named, not drawn
        for ax in (top, bottom):                           # beside the axes, off the data
            legend = ax.get_legend().get_window_extent()
            assert legend.x0 >= ax.get_window_extent().x1
        assert bottom.get_ylabel() == "step cost S [1/(m s^2)]"
        markers = {line.get_marker() for line in top.get_lines() if line.get_linestyle() == "None"}
        assert len(markers) >= 2                           # one marker per planner
    finally:
        plt.close(fig)
