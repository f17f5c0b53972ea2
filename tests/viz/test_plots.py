"""The plan figures (planner/viz/plots.py), checked by content: the data drawn equals the
plan's numbers; and figure files written whole or not at all."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.figure  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from dataclasses import replace  # noqa: E402

from planner.geometry.terrain import Terrain  # noqa: E402
from planner.results.records import PathReport  # noqa: E402
from planner.viz.layout import renderer  # noqa: E402
from planner.viz.plots import (broken_at_gaps, denoise, landscape_figures,  # noqa: E402
                               landscape_names, plot_landscapes, plot_phase, plot_plan,
                               save_figure, save_plan_figures, stance_curves)


# -- drawn data equals the plan ----------------------------------------------------------------
def test_plot_plan_draws_the_footholds_and_transitions(shipped_plan, find_one):
    plan = shipped_plan("paper_fig5a")
    fig = plot_plan(plan)
    np.testing.assert_array_equal(find_one(fig, label="footholds").get_xydata(), plan.footholds)
    tp = np.array([[s.transition.x, s.transition.z] for s in plan.steps])
    np.testing.assert_array_equal(find_one(fig, label="transitions").get_xydata(), tp)
    plt.close(fig)


def test_plot_landscapes_draws_each_steps_costs(shipped_plan, find_lines):
    plan = shipped_plan("paper_fig5d")
    fig = plot_landscapes(plan)
    lines = find_lines(fig, label="S [1/(m s^2)]")
    assert len(lines) == len(plan.steps)          # every step, none cut
    for line, step in zip(lines, plan.steps):
        x, y = line.get_xdata(), line.get_ydata()
        keep = np.isfinite(x)
        np.testing.assert_array_equal(x[keep], step.landscape.x)
        np.testing.assert_array_equal(y[keep], denoise(step.landscape.cost))
    # the panels share their axes' quantities: y labelled on the left of each row, x under
    # the lowest panel of each column
    shown = [ax for ax in fig.axes if ax.axison]
    cols = 3
    for k, ax in enumerate(shown):
        assert ("[1/(m s^2)]" in ax.get_ylabel()) == (k % cols == 0)
        assert ("[m]" in ax.get_xlabel()) == (k + cols >= len(shown))
    plt.close(fig)


def test_landscapes_are_paged_never_cut(shipped_plan):
    plan = shipped_plan("paper_fig5d")
    figs = landscape_figures(plan, per_page=5)
    n = len(plan.steps)
    assert len(figs) == -(-n // 5)
    titles = [ax.get_title() for fig in figs for ax in fig.axes if ax.axison]
    assert titles == [f"step {s.index} from x = {s.back[0]:.3f} m" for s in plan.steps]
    for fig in figs:
        plt.close(fig)


@pytest.mark.slow   # about 2.5 s: five figures rendered
def test_save_plan_figures_pages_landscapes_and_writes_the_timeline(tmp_path, shipped_plan,
                                                                     monkeypatch):
    import planner.viz.plots as plots
    plan = shipped_plan("paper_fig5d")
    monkeypatch.setattr(plots, "LANDSCAPES_PER_PAGE", 6)
    written = [p.name for p in save_plan_figures(plan, tmp_path, fmt="svg")]
    pages = -(-len(plan.steps) // 6)
    assert written == (["plan.svg", "phase.svg"] + landscape_names(pages, "svg")
                       + ["timeline.svg"])
    assert landscape_names(3) == ["landscapes.png", "landscapes_2.png", "landscapes_3.png"]
    assert (tmp_path / "plan.svg").read_text().lstrip().startswith("<?xml")


def test_progress_weight_draws_the_score_that_chose(shipped_plan):
    plan = shipped_plan("paper_fig5a")
    w = 2.0
    problem = replace(plan.problem, gait=replace(plan.problem.gait, progress_weight=w))
    fig = plot_landscapes(replace(plan, problem=problem), plan.steps[:2])
    for s in plan.steps[:2]:
        line = [ln for ln in fig.axes[s.index - 1].get_lines()
                if ln.get_gid() == f"score-step{s.index}"][0]
        x, y = line.get_xdata(), line.get_ydata()
        keep = np.isfinite(x)
        expected = denoise(denoise(s.landscape.cost) - w * (s.landscape.x - s.back[0]))
        np.testing.assert_allclose(y[keep], expected)
    assert "S - w L" in fig.axes[0].get_ylabel()       # the row's label
    assert any("1/(m^2 s^2)" in t.get_text() for t in fig.legends[0].get_texts())
    plt.close(fig)


def test_whole_sequence_plans_say_who_chose(shipped_plan):
    plan = shipped_plan("paper_fig5a")
    fig = plot_landscapes(replace(plan, planner="dp"), plan.steps[:1])
    notes = [t for t in fig.axes[0].texts if t.get_gid() == "sequence-note"]
    assert notes and "chosen by the whole sequence (dp)" in notes[0].get_text()
    # the note lies above every point drawn in the panel
    ax = fig.axes[0]
    note_bottom = notes[0].get_window_extent(renderer(fig)).y0
    ys = np.concatenate([ax.transData.transform(np.column_stack(ln.get_data()))[:, 1]
                         for ln in ax.get_lines()])
    assert np.nanmax(ys) < note_bottom
    plt.close(fig)
    fig = plot_landscapes(plan, plan.steps[:1])
    assert not [t for t in fig.axes[0].texts if t.get_gid() == "sequence-note"]
    plt.close(fig)


def test_rounding_noise_is_drawn_as_zero_and_no_step_zones_break_the_curve():
    assert denoise([1e-31, -2e-17, 0.5, np.nan])[:3].tolist() == [0.0, 0.0, 0.5]
    terrain = Terrain(np.array([[0.0, 0.0], [1.0, 0.0]]), no_step=[(0.3, 0.5)])
    x = np.array([0.1, 0.2, 0.3, 0.5, 0.6, 0.7])
    bx, by = broken_at_gaps(x, np.arange(6.0), terrain)
    assert np.isnan(bx[3]) and np.isnan(by[3]) and len(bx) == 7     # cut between 0.3 and 0.5
    gx, _ = broken_at_gaps(np.array([0.0, 0.1, 0.2, 0.6, 0.7]), np.zeros(5))
    assert np.isnan(gx[3])                                            # a gap in the candidates


def test_foothold_labels_never_overlap(shipped_plan):
    plan = shipped_plan("paper_fig5d")
    fig = plot_plan(plan)
    renderer = fig.canvas.get_renderer()
    labels = [t for t in fig.axes[0].texts if t.get_gid() == "foothold-label"]
    assert {"F0", f"F{len(plan.steps)}"} <= {t.get_text() for t in labels}
    boxes = [t.get_window_extent(renderer) for t in labels]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert not a.overlaps(b)
    # the legend sits beside the axes, off the data
    legend = fig.axes[0].get_legend().get_window_extent(renderer)
    assert legend.x0 >= fig.axes[0].get_window_extent(renderer).x1
    plt.close(fig)


def test_straight_chords_are_labelled(shipped_plan, find_one):
    plan = shipped_plan("paper_fig5a")
    fig = plot_plan(replace(plan, path_report=PathReport("none")))
    assert find_one(fig, gid="chords").get_label() == "straight chords (no CoM path planned)"
    assert "not planned" in fig.axes[0].get_title()
    plt.close(fig)


def test_phase_has_a_step_colourbar(shipped_plan):
    plan = shipped_plan("paper_fig5a")
    fig = plot_phase(plan)
    bars = [ax for ax in fig.axes if ax.get_ylabel() == "step [-]"]
    assert len(bars) == 1
    plt.close(fig)


def test_plot_phase_transitions_match_the_steps(shipped_plan):
    plan = shipped_plan("paper_fig5a")
    fig = plot_phase(plan)
    marks = [c for c in fig.axes[0].collections if c.get_gid() == "transitions"]
    expected = [[s.transition.x, s.transition.xdot] for s in plan.steps]
    np.testing.assert_allclose(marks[0].get_offsets(), expected)
    curves = [c for c in fig.axes[0].collections if c.get_gid() == "stance-curves"][0]
    assert len(curves.get_segments()) == 2 * len(plan.steps)    # back and front stance
    # the back stance ends where the front stance begins: continuous x and xd at the transition
    for c1, c2 in stance_curves(plan):
        assert c1.x[0, -1] == pytest.approx(c2.x[0, -1], abs=1e-9)
        assert c1.xd[0, -1] == pytest.approx(c2.xd[0, -1], rel=1e-6)
    plt.close(fig)


# -- files written whole or not at all ----------------------------------------------------------
def test_failed_figure_leaves_nothing_behind(tmp_path, monkeypatch, shipped_plan):
    plan = shipped_plan("flat")

    def broken(self, fname, *args, **kwargs):
        Path(fname).write_bytes(b"\x89PNG half")
        raise OSError("disk full")

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", broken)
    with pytest.raises(OSError):
        save_plan_figures(plan, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_save_figure_writes_a_png_and_closes_the_figure(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = save_figure(fig, tmp_path / "line.png")
    assert path == tmp_path / "line.png" and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.fignum_exists(fig.number)
    assert [p.name for p in tmp_path.iterdir()] == ["line.png"]


@pytest.mark.parametrize("fmt, magic", [("pdf", b"%PDF"), ("svg", b"<?xml")])
def test_save_figure_writes_pdf_and_svg(tmp_path, fmt, magic):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    assert save_figure(fig, tmp_path / f"line.{fmt}").read_bytes()[:len(magic)] == magic
    with pytest.raises(ValueError):
        save_figure(plt.figure(), tmp_path / "line.bmp")


# -- two processes draw the same files ----------------------------------------------------------
@pytest.mark.forks
def test_two_processes_write_the_same_figures(tmp_path, monkeypatch, shipped_plan):
    """The forked child draws every other figure: the files are those of one process, byte for
    byte (and PNGs laid out once are those of savefig's own layout, pixel for pixel)."""
    from planner.viz import plots
    if not plots.can_fork():
        pytest.skip("figures are drawn by forked processes only on Linux, with one thread")
    plan = shipped_plan("flat")
    written = {}
    for processes in (1, 3):
        monkeypatch.setattr(plots, "FIGURE_PROCESSES", processes)
        written[processes] = save_plan_figures(plan, tmp_path / str(processes))
    assert [p.name for p in written[1]] == [p.name for p in written[3]]
    for one, two in zip(written[1], written[3]):
        assert one.read_bytes() == two.read_bytes(), one.name
    fig = plot_phase(plan)
    fig.savefig(tmp_path / "savefig.png", dpi=plots.DPI)
    plt.close(fig)
    np.testing.assert_array_equal(plt.imread(tmp_path / "savefig.png"),
                                  plt.imread(tmp_path / "1" / "phase.png"))


@pytest.mark.forks
def test_a_figure_the_child_did_not_write_is_drawn_here(tmp_path, monkeypatch):
    """A child that fails leaves its figures to this process, which draws them (and would
    raise their error itself)."""
    from planner.viz import plots
    parent = os.getpid()

    def figure(label):
        if os.getpid() != parent:
            raise RuntimeError("the child fails")
        fig, ax = plt.subplots(layout="constrained")
        ax.set_title(label)
        return fig

    monkeypatch.setattr(plots, "FIGURE_PROCESSES", 3)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(8)), raising=False)
    jobs = [(lambda k=k: figure(str(k)), tmp_path / f"f{k}.png") for k in range(5)]
    assert plots.save_figures(jobs) == [path for _, path in jobs]
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"f{k}.png" for k in range(5)]


def test_figure_processes_one_per_cpu_and_figure(monkeypatch):
    from planner.viz import plots
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2}, raising=False)
    monkeypatch.setattr(plots, "can_fork", lambda: True)
    assert [plots.figure_processes(n) for n in (1, 2, 6)] == [1, 2, 3]
    monkeypatch.setattr(plots, "FIGURE_PROCESSES", 1)
    assert plots.figure_processes(6) == 1


def test_only_the_ticks_in_view_are_made(shipped_plan):
    """The plan figures' axes make only the ticks they draw: matplotlib's own (for the axis'
    number of intervals), in the view."""
    from matplotlib.ticker import AutoLocator

    plan = shipped_plan("paper_fig5d")
    for fig in (plot_landscapes(plan), plot_phase(plan), plot_plan(plan)):
        fig.canvas.draw()
        for ax in fig.axes:
            if not ax.axison or ax.get_ylabel() == "step [-]":     # the colour bar's own
                continue
            for axis in (ax.xaxis, ax.yaxis):
                lo, hi = sorted(axis.get_view_interval())
                auto = AutoLocator()
                auto.set_params(nbins=axis.get_major_locator().base._nbins)  # (landscapes y: 5)
                auto.set_axis(axis)
                expected = [v for v in auto() if lo - 1e-9 * (hi - lo) <= v <= hi + 1e-9 * (hi - lo)]
                np.testing.assert_allclose(axis.get_majorticklocs(), expected)
                assert len(axis.majorTicks) <= len(expected) + 1
        plt.close(fig)


def _text_boxes(fig):
    """(axes, role, box) of every text drawn around the axes of ``fig``, and its legends."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    out = []
    for ax in fig.axes:
        if not ax.axison:
            continue
        items = [("title", ax.title), ("xlabel", ax.xaxis.label), ("ylabel", ax.yaxis.label),
                 ("xoffset", ax.xaxis.offsetText), ("yoffset", ax.yaxis.offsetText)]
        items += [("ticks", t) for t in ax.get_xticklabels() + ax.get_yticklabels()]
        if ax.get_legend() is not None:
            items.append(("legend", ax.get_legend()))
        out += [(ax, role, a.get_window_extent(r)) for role, a in items
                if a.get_visible() and (role == "legend" or a.get_text())]
    out += [(None, "legend", leg.get_window_extent(r)) for leg in fig.legends]
    return out


@pytest.mark.slow   # about 3 s: every figure of two plans drawn
def test_no_text_is_clipped_or_overlaps_another(shipped_plan):
    """The fixed layouts leave room for every text: none reaches past the figure's edge, none
    overlaps a text of another kind or another axes (flat: offset texts on the timeline; a
    progress weight: the long legend of a one-panel page)."""
    from planner.viz.plots import plan_figure_jobs

    plans = [shipped_plan("flat"), shipped_plan("paper_fig5d")]
    weighted = plans[1].problem
    plans.append(replace(plans[1], problem=replace(weighted, gait=replace(
        weighted.gait, progress_weight=2.0))))
    for plan in plans:
        for job in plan_figure_jobs(plan, "unused"):
            fig = job.draw(plan)
            w, h = fig.canvas.get_width_height()
            boxes = _text_boxes(fig)
            for ax, role, box in boxes:
                assert box.x0 >= -0.5 and box.y0 >= -0.5 and box.x1 <= w + 0.5 \
                    and box.y1 <= h + 0.5, (job.path.name, role, "clipped")
                for other in fig.axes:
                    if other is not ax and other.axison and ax is not None:
                        over = box.intersection(box, other.get_window_extent())
                        assert over is None or min(over.width, over.height) <= 0.5, \
                            (job.path.name, role, "over another axes")
            for i, (ax1, role1, box1) in enumerate(boxes):
                for ax2, role2, box2 in boxes[i + 1:]:
                    if ax1 is ax2 and role1 == role2 == "ticks":
                        continue
                    over = box1.intersection(box1, box2)
                    assert over is None or min(over.width, over.height) <= 0.5, \
                        (job.path.name, role1, role2)
            plt.close(fig)
