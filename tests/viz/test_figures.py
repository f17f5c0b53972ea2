"""The counterparts of the paper's figures (planner/viz/figures.py), checked by content: the
data drawn equals independently computed numbers, and every figure has units, a legend and a
caption."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from planner.geometry.hermite import HermiteSegment  # noqa: E402
from planner.geometry.path import ComPath  # noqa: E402
from planner.phase.transition import step_transitions  # noqa: E402
from planner.viz import figures  # noqa: E402


@pytest.fixture(scope="module")
def data(shipped_plan):
    """The figures' shared data, starting from the session's plans of the two paper problems."""
    return figures.PaperData(plans={name: shipped_plan(name)
                                    for name in ("paper_fig5a", "paper_fig5d")})


#: The figures drawn from planned problems (the shared data); the others need no planning.
PLANNED = (2, 5, 6, 7, 8)


class _Figures(dict):
    """Figure number -> figure, each drawn on first use (so that a test of Fig. 3 or 4 does not
    wait for the plans behind Figs. 5-8)."""

    def __init__(self, request):
        super().__init__()
        self._request = request

    def __missing__(self, number: int):
        make = getattr(figures, f"figure_{number}")
        fig = make(self._request.getfixturevalue("data")) if number in PLANNED else make()
        self[number] = fig
        return fig


@pytest.fixture(scope="module")
def all_figures(request):
    figs = _Figures(request)
    yield figs
    for fig in figs.values():
        plt.close(fig)


# -- every figure ----------------------------------------------------------------------------
@pytest.mark.parametrize("number", [pytest.param(n, marks=pytest.mark.slow) if n in PLANNED
                                    else n for n in range(1, 9)])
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


@pytest.mark.slow
def test_make_all_writes_every_png(tmp_path, data):
    lines = []
    written = figures.make_all(tmp_path / "figs", progress=lines.append, data=data)
    assert [p.name for p in written] == list(figures.FILES)
    for p in written:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(lines) == 8 and all("fig" in line for line in lines)
    assert not list((tmp_path / "figs").glob(".*"))       # no temporary files left


# -- the paper's figures: drawn data equals independently computed numbers --------------------
def test_fig4_transition_marker_is_step_transitions_root(all_figures, find_lines):
    tr = step_transitions(figures.fig3_path(), figures.FIG4_FEET[0], [figures.FIG4_FEET[1]],
                          figures.FIG4_APEX, figures.FIG4_APEX)
    assert tr.feasible[0]
    sag, vert = find_lines(all_figures[4], gid="transition")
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


@pytest.mark.slow
def test_fig5_landscape_and_chosen_foothold(all_figures, data, find_lines):
    fig = all_figures[5]
    lines = find_lines(fig, gid="landscape")
    chosen = find_lines(fig, label="chosen foothold")
    assert len(lines) == 2 and len(chosen) == 2
    for name, line, mark in zip(("paper_fig5a", "paper_fig5d"), lines, chosen):
        plan = data.plan(name)
        land = figures.wide_landscape(data.problem(name), plan.path, plan.footholds[0],
                                      plan.apex_velocity)
        np.testing.assert_array_equal(line.get_xdata(), land.feet[:, 0])
        np.testing.assert_array_equal(line.get_ydata(), land.cost)
        np.testing.assert_allclose(mark.get_xydata()[0], [plan.steps[0].front[0],
                                                           plan.steps[0].cost])


@pytest.mark.slow
def test_fig6_step_landscapes_equal_the_plans(all_figures, data, find_lines):
    fig = all_figures[6]
    for name in ("paper_fig5a", "paper_fig5d"):
        plan = data.plan(name)
        for step in plan.steps[:2]:
            found = [ln for ln in find_lines(fig, gid=f"landscape-step{step.index}")
                     if np.array_equal(ln.get_xdata(), step.landscape.x)]
            assert len(found) == 1
            np.testing.assert_array_equal(found[0].get_ydata(), step.landscape.cost)
    seqs = find_lines(fig, label="footholds")
    for name, line in zip(("paper_fig5a", "paper_fig5d"), seqs):
        np.testing.assert_array_equal(line.get_xydata(), data.plan(name).footholds)


@pytest.mark.slow
@pytest.mark.parametrize("number, name, velocities", [(7, "paper_fig5a", figures.FIG7_APEX),
                                                      (8, "paper_fig5d", figures.FIG8_APEX)])
def test_fig7_8_landscapes_at_each_apex_velocity(all_figures, data, number, name, velocities, find_lines, find_one):
    fig = all_figures[number]
    plan = data.plan(name)
    for v in velocities:
        land = figures.wide_landscape(data.problem(name), plan.path, plan.footholds[0], v)
        np.testing.assert_array_equal(find_one(fig, gid=f"landscape-{v:g}").get_ydata(), land.cost)
        step = data.plan(name, v).steps[0]
        marks = [ln for ln in find_lines(fig, prefix="chosen x=")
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


@pytest.mark.slow
def test_figure_6_with_a_hand_made_path(find_lines):
    """The figures accept a CoM path of your own: a straight one built by hand."""
    p0, p1 = np.array([-0.9, 0.95]), np.array([1.5, 1.05])
    path = ComPath((HermiteSegment.make(p0, p1, p1 - p0, p1 - p0),))
    data = figures.PaperData(path_plans={"paper_fig5a": path,
                                         "paper_fig5d": path})
    fig = figures.figure_6(data)
    plan = data.plan("paper_fig5a")
    assert plan.path is path and plan.steps
    line = find_lines(fig, gid="landscape-step1")[0]
    np.testing.assert_array_equal(line.get_ydata(), plan.steps[0].landscape.cost)
    plt.close(fig)


@pytest.mark.slow
def test_figure_5_panel_letters_are_distinct(all_figures):
    import re
    tags = [re.match(r"\((\w)\)", ax.get_title()).group(1) for ax in all_figures[5].axes
            if ax.axison and ax.get_title()]
    assert sorted(tags) == list("abcdefgh")
