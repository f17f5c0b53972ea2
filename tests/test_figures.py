"""Figures, animation and examples, checked by content: the data drawn equals the plan's numbers."""

from __future__ import annotations

import json
import runpy
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from planner.viz import figures  # noqa: E402
from planner.cli.main import build_parser, main  # noqa: E402
from planner.geometry.hermite import HermiteSegment  # noqa: E402
from planner.geometry.path import ComPath  # noqa: E402
from planner.viz.plots import plot_landscapes, plot_phase, plot_plan, stance_curves  # noqa: E402
from planner.phase.transition import step_transitions  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def _costs(values) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], float)


def _lines(fig, *, gid=None, label=None, prefix=None):
    out = []
    for ax in fig.axes:
        for line in ax.get_lines():
            lab = line.get_label() or ""
            if ((gid is not None and line.get_gid() == gid)
                    or (label is not None and lab == label)
                    or (prefix is not None and lab.startswith(prefix))):
                out.append(line)
    return out


def _one(fig, **kw):
    found = _lines(fig, **kw)
    assert len(found) == 1, f"expected one line for {kw}, found {len(found)}"
    return found[0]


@pytest.fixture(scope="module")
def data():
    return figures.PaperData()


@pytest.fixture(scope="module")
def all_figures(data):
    figs = {1: figures.figure_1(), 2: figures.figure_2(data), 3: figures.figure_3(),
            4: figures.figure_4(), 5: figures.figure_5(data), 6: figures.figure_6(data),
            7: figures.figure_7(data), 8: figures.figure_8(data)}
    yield figs
    for fig in figs.values():
        plt.close(fig)


# -- every figure ----------------------------------------------------------------------------
@pytest.mark.parametrize("number", range(1, 9))
def test_figure_axes_have_data_units_legend_and_caption(all_figures, number):
    fig = all_figures[number]
    visible = [ax for ax in fig.axes if ax.axison]
    assert visible
    for ax in visible:
        assert ax.get_lines() or ax.collections, f"fig {number}: empty axes {ax.get_title()!r}"
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert "[" in label and "]" in label, f"fig {number}: no unit in {label!r}"
        assert ax.get_legend() is not None, f"fig {number}: no legend on {ax.get_title()!r}"
    captions = [t.get_text() for t in fig.texts]
    assert any(c.startswith(f"Fig. {number}:") for c in captions)


def test_make_all_writes_every_png(tmp_path, data):
    lines = []
    written = figures.make_all(tmp_path / "figs", progress=lines.append, data=data)
    assert [p.name for p in written] == list(figures.FILES)
    for p in written:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(lines) == 8 and all("fig" in line for line in lines)
    assert not list((tmp_path / "figs").glob(".*"))       # no temporary files left


# -- plots.py: drawn data equals the plan ----------------------------------------------------
def test_plot_plan_draws_the_footholds_and_transitions(data):
    plan = data.plan("paper_fig5a")
    fig = plot_plan(plan)
    np.testing.assert_array_equal(_one(fig, label="footholds").get_xydata(), plan.footholds)
    tp = np.array([[s.transition.x, s.transition.z] for s in plan.steps])
    np.testing.assert_array_equal(_one(fig, label="transitions").get_xydata(), tp)
    plt.close(fig)


def test_plot_landscapes_draws_each_steps_costs(data):
    plan = data.plan("paper_fig5d")
    fig = plot_landscapes(plan)
    lines = _lines(fig, label="S (grid)")
    assert len(lines) == min(len(plan.steps), 12)
    for line, step in zip(lines, plan.steps):
        np.testing.assert_array_equal(line.get_xdata(), step.landscape.x)
        np.testing.assert_array_equal(line.get_ydata(), step.landscape.cost)
    plt.close(fig)


def test_plot_phase_transitions_match_the_steps(data):
    plan = data.plan("paper_fig5a")
    fig = plot_phase(plan)
    marks = [ln.get_xydata()[0] for ln in fig.axes[0].get_lines() if ln.get_marker() == "o"]
    expected = [[s.transition.x, s.transition.xdot] for s in plan.steps]
    np.testing.assert_allclose(marks, expected)
    # the back stance ends where the front stance begins: continuous x and xd at the transition
    for c1, c2 in stance_curves(plan):
        assert c1.x[0, -1] == pytest.approx(c2.x[0, -1], abs=1e-9)
        assert c1.xd[0, -1] == pytest.approx(c2.xd[0, -1], rel=1e-6)
    plt.close(fig)


# -- the paper's figures: drawn data equals independently computed numbers --------------------
def test_fig4_transition_marker_is_step_transitions_root(all_figures):
    tr = step_transitions(figures.fig3_path(), figures.FIG4_FEET[0], [figures.FIG4_FEET[1]],
                          figures.FIG4_APEX, figures.FIG4_APEX)
    assert tr.feasible[0]
    sag, vert = _lines(all_figures[4], gid="transition")
    np.testing.assert_allclose(sag.get_xydata()[0], [tr.x[0], tr.xd[0]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(vert.get_xydata()[0], [tr.z[0], tr.zd[0]], rtol=0, atol=1e-12)
    assert figures.FIG4_FEET[0][0] < tr.x[0] < figures.FIG4_FEET[1][0]


def test_fig3_apex_velocity_is_reached_over_the_cop(all_figures):
    sag = all_figures[3].axes[1]
    for v in figures.FIG3_APEX:
        line, = [ln for ln in sag.get_lines() if ln.get_label() == f"apex {v:g} m/s"]
        x, xd = line.get_xdata(), line.get_ydata()
        assert np.nanmin(xd) == pytest.approx(v, rel=1e-9)
        assert x[np.nanargmin(xd)] == pytest.approx(figures.FIG3_COP[0], abs=1e-9)
    assert sag.get_xlabel() == "x [m]"


def test_fig5_landscape_and_chosen_foothold(all_figures, data):
    fig = all_figures[5]
    lines = _lines(fig, gid="landscape")
    chosen = _lines(fig, label="chosen foothold")
    assert len(lines) == 2 and len(chosen) == 2
    for name, line, mark in zip(("paper_fig5a", "paper_fig5d"), lines, chosen):
        plan = data.plan(name)
        land = figures.wide_landscape(data.problem(name), plan.path, plan.footholds[0],
                                      plan.apex_velocity)
        np.testing.assert_array_equal(line.get_xdata(), land.feet[:, 0])
        np.testing.assert_array_equal(line.get_ydata(), land.cost)
        np.testing.assert_allclose(mark.get_xydata()[0], [plan.steps[0].front[0],
                                                           plan.steps[0].cost])


def test_fig6_step_landscapes_equal_the_plans(all_figures, data):
    fig = all_figures[6]
    for name in ("paper_fig5a", "paper_fig5d"):
        plan = data.plan(name)
        for step in plan.steps[:2]:
            found = [ln for ln in _lines(fig, gid=f"landscape-step{step.index}")
                     if np.array_equal(ln.get_xdata(), step.landscape.x)]
            assert len(found) == 1
            np.testing.assert_array_equal(found[0].get_ydata(), step.landscape.cost)
    seqs = _lines(fig, label="footholds")
    for name, line in zip(("paper_fig5a", "paper_fig5d"), seqs):
        np.testing.assert_array_equal(line.get_xydata(), data.plan(name).footholds)


@pytest.mark.parametrize("number, name, velocities", [(7, "paper_fig5a", figures.FIG7_APEX),
                                                      (8, "paper_fig5d", figures.FIG8_APEX)])
def test_fig7_8_landscapes_at_each_apex_velocity(all_figures, data, number, name, velocities):
    fig = all_figures[number]
    plan = data.plan(name)
    for v in velocities:
        land = figures.wide_landscape(data.problem(name), plan.path, plan.footholds[0], v)
        np.testing.assert_array_equal(_one(fig, gid=f"landscape-{v:g}").get_ydata(), land.cost)
        step = data.plan(name, v).steps[0]
        marks = [ln for ln in _lines(fig, prefix="chosen x=")
                 if np.allclose(ln.get_xydata()[0], [step.front[0], step.cost])]
        assert marks, f"fig {number}: chosen foothold at {v} m/s not marked"


def test_apex_statistics_paper_claim_on_fig5a(data):
    """Paper, Fig. 7: a faster apex velocity lowers the landscape (mean S over the common
    feasible candidates; the fig 5a terrain is illustrative, so this is qualitative)."""
    plan = data.plan("paper_fig5a")
    lands = {v: figures.wide_landscape(data.problem("paper_fig5a"), plan.path,
                                       plan.footholds[0], v) for v in (0.75, 1.0, 1.5)}
    stats = figures.apex_statistics(lands)
    assert stats["n_common"] > 50
    assert stats[0.75] > stats[1.0] > stats[1.5]


def test_figure_6_with_a_hand_made_path():
    """The figures accept a CoM path of your own: a straight one built by hand."""
    p0, p1 = np.array([-0.9, 0.95]), np.array([1.5, 1.05])
    path = ComPath((HermiteSegment.make(p0, p1, p1 - p0, p1 - p0),))
    data = figures.PaperData(path_plans={"paper_fig5a": path,
                                         "paper_fig5d": path})
    fig = figures.figure_6(data)
    plan = data.plan("paper_fig5a")
    assert plan.path is path and plan.steps
    line = _lines(fig, gid="landscape-step1")[0]
    np.testing.assert_array_equal(line.get_ydata(), plan.steps[0].landscape.cost)
    plt.close(fig)


# -- animation -------------------------------------------------------------------------------
def test_timeline_follows_the_phase_time_law(data):
    from planner.viz.animate import plan_timeline
    plan = data.plan("paper_fig5a")
    line = plan_timeline(plan)
    total = sum(s.transition.t_back + s.transition.t_front for s in plan.steps)
    assert line.duration == pytest.approx(total, rel=1e-9)
    assert np.all(np.diff(line.t) >= 0) and np.all(np.diff(line.x) >= -1e-12)
    assert line.x[0] == pytest.approx(plan.footholds[0, 0])
    assert line.x[-1] == pytest.approx(plan.footholds[-1, 0])
    # at each transition time the CoM is at the step's transition point
    t_tp = 0.0
    for s in plan.steps:
        t_tp += s.transition.t_back
        state = line.at([t_tp])
        assert state["x"][0] == pytest.approx(s.transition.x, abs=1e-6)
        assert state["xd"][0] == pytest.approx(s.transition.xdot, abs=1e-5)
        t_tp += s.transition.t_front
    np.testing.assert_allclose(line.z, plan.path.height(line.x), atol=1e-9)


def test_frame_times_real_time_or_capped():
    from planner.viz.animate import MAX_FRAMES, frame_times
    t, rate = frame_times(1.62, 25)
    assert len(t) == 42 and rate == 25 and t[-1] == 1.62
    t, rate = frame_times(30.0, 25)
    assert len(t) == MAX_FRAMES and rate == pytest.approx((MAX_FRAMES - 1) / 30.0)
    assert len(frame_times(0.0, 25)[0]) == 2


def test_animate_plan_writes_a_gif(tmp_path, data):
    from PIL import Image

    from planner.viz.animate import animate_plan
    out = animate_plan(data.plan("paper_fig5a"), tmp_path / "a.gif", fps=25, max_frames=8)
    assert out == tmp_path / "a.gif" and [p.name for p in tmp_path.iterdir()] == ["a.gif"]
    with Image.open(out) as im:
        assert im.n_frames == 8


# -- command line ----------------------------------------------------------------------------
def test_cli_registers_figures_and_animate():
    parser = build_parser()
    args = parser.parse_args(["figures", "--out", "x"])
    assert args.out == "x" and callable(args.func)
    args = parser.parse_args(["animate", "s.yaml", "--fps", "5", "--format", "gif"])
    assert (args.spec, args.fps, args.format) == ("s.yaml", 5, "gif")


def test_cli_animate_small_problem(tmp_path, capsys):
    spec = tmp_path / "walk.yaml"
    spec.write_text("""
terrain: {points: [[-1.0, 0.0], [0.0, 0.0], [0.2, 0.05], [1.0, 0.05]]}
robot: {com_offset: [0.85, 1.10], step_length: [0.15, 0.35]}
com_path:
  start: {x: -0.8, z: 0.95, heading: 0}
  waypoints: [{x: 0.9, z: 1.0, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 0.0}
solver: {foot_search: grid, grid_step: 0.02}
""")
    rc = main(["animate", str(spec), "--out", str(tmp_path / "o"), "--fps", "5", "--quiet"])
    assert rc == 0
    assert (tmp_path / "o" / "animation.gif").stat().st_size > 0
    assert "animation.gif" in capsys.readouterr().out
    assert main(["animate", str(spec), "--out", str(tmp_path / "o"), "--fps", "0"]) == 2


# -- examples --------------------------------------------------------------------------------
def test_examples_are_present():
    names = {p.name for p in EXAMPLES}
    assert {"build_in_code.py", "grid_vs_nlp.py", "apex_sweep.py", "custom_cost.py"} <= names


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", [str(script)])
    monkeypatch.setenv("MPLBACKEND", "Agg")
    runpy.run_path(str(script), run_name="__main__")
    assert capsys.readouterr().out.strip()
    plt.close("all")


def _notebook():
    return json.loads((ROOT / "examples" / "tour.ipynb").read_text(encoding="utf-8"))


def test_tour_notebook_is_valid_nbformat4():
    nb = _notebook()
    assert nb["nbformat"] == 4 and isinstance(nb["metadata"], dict)
    kinds = {c["cell_type"] for c in nb["cells"]}
    assert kinds == {"markdown", "code"}
    for cell in nb["cells"]:
        assert isinstance(cell["source"], list) and all(isinstance(s, str) for s in cell["source"])
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and "execution_count" in cell
            compile("".join(cell["source"]), "tour.ipynb", "exec")


@pytest.mark.slow
def test_tour_notebook_code_runs(monkeypatch):
    monkeypatch.chdir(ROOT / "examples")
    src = "\n".join("".join(c["source"]) for c in _notebook()["cells"]
                    if c["cell_type"] == "code")
    exec(compile(src, "tour.ipynb", "exec"), {"__name__": "tour"})
    plt.close("all")
