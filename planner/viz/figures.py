"""Counterparts of the paper's Figs. 1-8, regenerated from the planner's own results.

    planner figures [--out DIR] [--format png|pdf|svg]
                                     writes DIR/fig1_ogh.png ... DIR/fig8_landscapes_apex.png

One function per figure (``figure_1`` ... ``figure_8``) returns the matplotlib figure; every
figure has units on its axes, a legend, the chosen foothold (or curve) marked and a one-line
caption at the bottom. Figures 5-8 use the shipped specs ``planner/problems/paper_fig5a.yaml``
and ``paper_fig5d.yaml`` (apex 1 m/s, first foot (-0.5, 0), max step 0.35 m and 0.40 m);
:class:`PaperData` plans each CoM path once and each (problem, apex velocity) plan once, and
the figures share it. The terrains of those specs are illustrative: the paper does not tabulate
its terrains, so the figures reproduce its settings and its qualitative claims, not its pixels.

Figures 3 and 4 need no planning problem: the CoM path is the single OGH of :data:`FIG3_P0`,
:data:`FIG3_P1` with the paper's angles theta = 10 deg and phi = 340 deg.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable

import numpy as np

from ..compath.planning import plan_com_path
from ..geometry.ogh import ogh_curve
from ..geometry.terrain import Terrain
from ..phase.curves import phase_curve
from ..phase.transition import step_transitions
from ..planners.common import step_model
from ..step.landscape import cost_landscape
from .canvas import Figure, colormap, subplots
from .paper_data import PaperData, paper_rules  # noqa: F401 - paper_rules: importable here too
from .plots import figure_format, plot_plan, save_figure, terrain_axes

#: Fig. 3/4 CoM path: chord end points [m] of the OGH with theta = 10 deg, phi = 340 deg.
FIG3_P0, FIG3_P1 = (-0.6, 1.0), (0.9, 1.0)
FIG3_THETA, FIG3_PHI = math.radians(10.0), math.radians(340.0)
#: Fig. 3 CoP [m] and apex velocities [m/s].
FIG3_COP = (0.0, 0.0)
FIG3_APEX = (0.6, 0.8, 1.0, 1.2, 1.4)
#: Fig. 4 feet [m] and apex velocity [m/s]; the terrain steps up 0.25 m between them.
FIG4_FEET = ((-0.2, 0.0), (0.4, 0.25))
FIG4_APEX = 1.0
FIG4_TERRAIN = Terrain(np.array([[-0.7, 0.0], [0.2, 0.0], [0.3, 0.25], [1.0, 0.25]]))
#: Apex velocities [m/s] of Figs. 7 (fig 5a problem) and 8 (fig 5d problem).
FIG7_APEX = (0.75, 1.5)
FIG8_APEX = (0.6, 1.2)
#: Spacing [m] of the wide (whole-terrain) landscapes of Figs. 5, 7 and 8.
WIDE_SPACING = 0.01
#: Heights sampled per free waypoint in the path families of Fig. 2 [-].
FAMILY_SAMPLES = 9

FILES = ("fig1_ogh.png", "fig2_com_paths.png", "fig3_ogh_phase.png", "fig4_transition.png",
         "fig5_terrains.png", "fig6_step_landscapes.png", "fig7_landscapes_apex.png",
         "fig8_landscapes_apex.png")

#: Resolution [dots per inch] of the files written.
DPI = 100


def file_names(fmt: str = "png") -> tuple[str, ...]:
    """:data:`FILES` in format ``fmt`` (png, pdf or svg): fig1_ogh.FMT, ..."""
    fmt = figure_format(fmt)
    return tuple(name[:-len(".png")] + f".{fmt}" for name in FILES)

_CHOSEN = dict(marker="*", color="tab:red", ms=13, mec="k", mew=0.6, ls="none", zorder=6)


# -- shared data: planner.viz.paper_data --------------------------------------------------
def _data(data: PaperData | None) -> PaperData:
    return PaperData() if data is None else data


def _caption(fig, text: str) -> None:
    """One-line caption at the bottom of ``fig`` (and room for it)."""
    fig.text(0.5, 0.012, text, ha="center", va="bottom", fontsize=9, style="italic")
    fig.tight_layout(rect=(0, 0.05, 1, 1))


def _legend(ax, **kwargs) -> None:
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=7, **kwargs)


def _draw_curve(ax, curve, label: str, color, lw: float = 1.6, joints: bool = True, **kw):
    u = np.linspace(0.0, curve.n_pieces, 120 * curve.n_pieces + 1)
    pts = curve.evaluate(u)
    line, = ax.plot(pts[:, 0], pts[:, 1], color=color, lw=lw, label=label, **kw)
    if joints and curve.n_pieces > 1:
        j = np.array([seg.p1 for seg in curve.segments[:-1]])
        ax.plot(j[:, 0], j[:, 1], "o", color=color, mfc="white", ms=6, zorder=5)
    return line


# -- Fig. 1 ----------------------------------------------------------------------------------
def figure_1() -> Figure:
    """OGH curves over a range of tangent angles; COH curves of two and three pieces.

    All curves join p0 = (0, 0) to p1 = (1, 0) m; angles are measured counter-clockwise from
    the chord (the paper's convention), joints of composite curves are marked with circles.
    """
    p0, p1 = (0.0, 0.0), (1.0, 0.0)
    fig, axes = subplots(1, 3, figsize=(15, 4.6))
    panels = (
        ("(a) single OGH (C-shaped data)",
         [(d, -d) for d in (10, 25, 40, 55, 70)] + [(20, -60), (60, -20)]),
        ("(b) two-piece COH (S-shaped data)",
         [(30, 30), (50, 20), (-40, -40), (20, 60), (-60, -20)]),
        ("(c) three-piece COH (wide turns)",
         [(150, 150), (120, 170), (-150, -150), (100, 100), (170, -170)]),
    )
    for ax, (title, angles) in zip(axes, panels):
        colors = colormap("viridis")(np.linspace(0.0, 0.9, len(angles)))
        for (t, f), col in zip(angles, colors):
            c = ogh_curve(p0, p1, math.radians(t), math.radians(f % 360))
            _draw_curve(ax, c, f"θ={t}°, φ={f % 360}° ({c.kind})", col)
        ax.plot([p0[0], p1[0]], [p0[1], p1[1]], "ks", ms=6, label="P0, P1")
        ax.plot([], [], "o", color="0.3", mfc="white", label="COH joints")
        ax.set(title=title, xlabel="x [m]", ylabel="z [m]")
        ax.set_aspect("equal", adjustable="datalim")
        _legend(ax, loc="best")
    _caption(fig, "Fig. 1: OGH curves for several tangent angles (a) and COH curves built from "
                  "2 (b) and 3 (c) OGH pieces, joints marked; θ, φ measured ccw from P0→P1.")
    return fig


# -- Fig. 2 ----------------------------------------------------------------------------------
def _family_panel(ax, problem, path_plan, title: str) -> None:
    rob = problem.robot
    pts = path_plan.path.sample(60)
    terrain_axes(ax, problem.terrain, rob.com_offset, (pts[0, 0] - 0.05, pts[-1, 0] + 0.05))
    rejected = kept = 0
    for m in path_plan.family:
        u = np.linspace(0.0, m.curve.n_pieces, 40 * m.curve.n_pieces + 1)
        q = m.curve.evaluate(u)
        if m.accepted:
            kept += 1
            ax.plot(q[:, 0], q[:, 1], color="tab:cyan", lw=0.6, alpha=0.7,
                    label="kept candidates")
        else:
            rejected += 1
            ax.plot(q[:, 0], q[:, 1], color="tab:red", lw=0.5, alpha=0.35, ls="--",
                    label="rejected (corridor or fold)")
    ax.plot(pts[:, 0], pts[:, 1], color="tab:blue", lw=2.4, label="chosen: minimum length",
            zorder=4)
    wp = np.array([seg.p0 for seg in path_plan.path.segments] + [path_plan.path.segments[-1].p1])
    ax.plot(wp[:, 0], wp[:, 1], "|", color="k", ms=10, label="piece joints", zorder=5)
    ground = np.asarray(problem.terrain.height(pts[:, 0]), float)
    ax.set_ylim(ground.min() - 0.25, ground.max() + rob.com_offset[1] + 0.25)
    ax.set(title=f"{title}: corridor [{rob.com_offset[0]:.2f}, {rob.com_offset[1]:.2f}] m, "
                 f"{kept} kept / {rejected} rejected", xlabel="x [m]", ylabel="z [m]")
    ax.title.set_fontsize(9)
    _legend(ax, loc="lower right")


def figure_2(data: PaperData | None = None) -> Figure:
    """CoM path families in corridors of different sizes, and a whole piecewise path.

    (a) ``step_up`` with its corridor [0.85, 1.10] m; (b) ``stairs`` with a narrower corridor
    [0.85, 1.02] m; each samples :data:`FAMILY_SAMPLES` heights per free waypoint, rejected
    candidates dashed red, kept ones cyan, the minimum-length one bold. (c) The complete
    planned path of ``paper_fig5d`` with its piece joints.
    """
    data = _data(data)
    fig, axes = subplots(1, 3, figsize=(17, 4.8))
    cases = (("step_up", None, "(a) step up"), ("stairs", (0.85, 1.02), "(b) stairs"))
    for ax, (name, offset, title) in zip(axes, cases):
        p = data.problem(name)
        if offset is not None:
            p = replace(p, robot=replace(p.robot, com_offset=offset))
        pp = plan_com_path(p.terrain, p.robot, p.com_path, method="family",
                           z_samples=FAMILY_SAMPLES, gait=p.gait)
        _family_panel(ax, p, pp, title)
    p = data.problem("paper_fig5d")
    pp = data.path_plan("paper_fig5d")
    ax = axes[2]
    pts = pp.path.sample(60)
    terrain_axes(ax, p.terrain, p.robot.com_offset, (pts[0, 0] - 0.05, pts[-1, 0] + 0.05))
    for k, c in enumerate(pp.curves):
        _draw_curve(ax, c, f"segment {k + 1}: {c.kind}", colormap("tab10")(k), lw=2.2)
    wps = (p.com_path.start, *p.com_path.waypoints)
    wz = [p.com_path.start.z, *pp.waypoint_z]
    for w, z in zip(wps, wz):
        ax.annotate("", (w.x + 0.15 * math.cos(w.heading), z + 0.15 * math.sin(w.heading)),
                    (w.x, z), arrowprops=dict(arrowstyle="->", color="k"))
    ax.plot([w.x for w in wps], wz, "kD", ms=5, label="waypoints (heading arrows)")
    ax.plot([], [], "o", color="0.3", mfc="white", label="COH joints")
    ax.set(title=f"(c) paper_fig5d: whole path, length {pp.path.length:.3f} m",
           xlabel="x [m]", ylabel="z [m]")
    _legend(ax, loc="lower right")
    _caption(fig, "Fig. 2: families of OGH/COH CoM paths in corridors of different sizes "
                  "(rejected dashed red, kept cyan, minimum length bold) and a whole "
                  "piecewise path.")
    return fig


# -- Fig. 3 ----------------------------------------------------------------------------------
def fig3_path():
    """The OGH CoM path of Figs. 3 and 4 (theta = 10 deg, phi = 340 deg) as a ComPath."""
    return ogh_curve(FIG3_P0, FIG3_P1, FIG3_THETA, FIG3_PHI).to_path()


def _full_curve(path, foot, v):
    """A foot's backward and forward phase curves joined at its apex, ascending in x."""
    x0, x1 = path.x_range
    back = phase_curve(path, foot, v, x0, subdivide=8)
    fwd = phase_curve(path, foot, v, x1, subdivide=8)
    cat = lambda a, b: np.concatenate([a[0, ::-1], b[0]])
    return (cat(back.x, fwd.x), cat(back.z, fwd.z), cat(back.xd, fwd.xd), cat(back.zd, fwd.zd))


def figure_3(apex_velocities=FIG3_APEX) -> Figure:
    """The OGH path theta = 10 deg, phi = 340 deg; phase portraits from the CoP at (0, 0) m.

    Sagittal (x, xd) and vertical (z, zd) phase curves, each from the apex over the CoP out
    to both ends of the path, for every apex velocity in ``apex_velocities`` [m/s].
    """
    path = fig3_path()
    fig, (a0, a1, a2) = subplots(1, 3, figsize=(15, 4.4))
    pts = path.sample(200)
    a0.plot(pts[:, 0], pts[:, 1], color="tab:blue", lw=2, label="OGH CoM path")
    a0.plot(*FIG3_COP, "^", color="tab:orange", ms=11, label="CoP (foot) (0, 0)")
    a0.plot([FIG3_COP[0], FIG3_COP[0]], [FIG3_COP[1], float(path.height(FIG3_COP[0]))],
            color="tab:orange", lw=0.8, ls=":", label="apex over the CoP")
    a0.set(title="(a) CoM path θ=10°, φ=340°", xlabel="x [m]", ylabel="z [m]")
    a0.set_aspect("equal", adjustable="datalim")
    _legend(a0, loc="center right")
    colors = colormap("plasma")(np.linspace(0.05, 0.85, len(apex_velocities)))
    for v, col in zip(apex_velocities, colors):
        x, z, xd, zd = _full_curve(path, FIG3_COP, v)
        a1.plot(x, xd, color=col, lw=1.6, label=f"apex {v:g} m/s")
        a2.plot(z, zd, color=col, lw=1.6, label=f"apex {v:g} m/s")
        a1.plot(FIG3_COP[0], v, "o", color=col, ms=5)
    a1.axvline(FIG3_COP[0], color="tab:orange", lw=0.8, ls=":", label="CoP x")
    a1.set(title="(b) sagittal phase", xlabel="x [m]", ylabel="xd [m/s]")
    a2.set(title="(c) vertical phase", xlabel="z [m]", ylabel="zd [m/s]")
    _legend(a1, loc="upper center")
    _legend(a2, loc="best")
    _caption(fig, "Fig. 3: OGH CoM path (θ=10°, φ=340°) with the CoP at (0, 0); sagittal and "
                  "vertical phase portraits for several apex velocities.")
    return fig


# -- Fig. 4 ----------------------------------------------------------------------------------
def fig4_transition():
    """The step transition of Fig. 4 (:class:`~planner.phase.transition.Transitions`, one pair)."""
    return step_transitions(fig3_path(), FIG4_FEET[0], [FIG4_FEET[1]], FIG4_APEX, FIG4_APEX)


def figure_4() -> Figure:
    """Two feet at (-0.2, 0) and (0.4, 0.25) m at 1 m/s on the Fig. 3 path: sagittal and
    vertical phases of both stances and their transition point (continuous x and xd)."""
    path = fig3_path()
    tr = fig4_transition()
    x_tp, z_tp, xd_tp, zd_tp = (float(tr.x[0]), float(tr.z[0]), float(tr.xd[0]),
                                float(tr.zd[0]))
    fig, (a0, a1, a2) = subplots(1, 3, figsize=(15, 4.4))
    pts = path.sample(200)
    terrain_axes(a0, FIG4_TERRAIN, None, (pts[0, 0], pts[-1, 0]))
    a0.plot(pts[:, 0], pts[:, 1], color="tab:blue", lw=2, label="CoM path")
    feet = np.array(FIG4_FEET)
    a0.plot(feet[:, 0], feet[:, 1], "v", color="tab:orange", ms=10, label="feet")
    for f in feet:
        a0.plot([f[0], x_tp], [f[1], z_tp], color="tab:purple", lw=0.8)
    a0.plot(x_tp, z_tp, "o", mfc="white", color="tab:purple", ms=8,
            label=f"transition x={x_tp:.3f} m")
    a0.set(title="(a) feet, path and transition", xlabel="x [m]", ylabel="z [m]")
    a0.set_aspect("equal", adjustable="datalim")
    _legend(a0, loc="center left")
    for k, (foot, col) in enumerate(zip(FIG4_FEET, ("tab:green", "tab:olive"))):
        x, z, xd, zd = _full_curve(path, foot, FIG4_APEX)
        used = (x <= x_tp) if k == 0 else (x >= x_tp)
        name = "back" if k == 0 else "front"
        a1.plot(x, xd, color=col, lw=0.8, ls="--", alpha=0.7)
        a1.plot(x[used], xd[used], color=col, lw=2, label=f"{name} foot {foot}")
        a2.plot(z, zd, color=col, lw=0.8, ls="--", alpha=0.7)
        a2.plot(z[used], zd[used], color=col, lw=2, label=f"{name} foot {foot}")
        a1.axvline(foot[0], color=col, lw=0.8, ls=":")
    a1.plot(x_tp, xd_tp, "o", mfc="white", color="tab:purple", ms=8, label="transition",
            gid="transition")
    a2.plot(z_tp, zd_tp, "o", mfc="white", color="tab:purple", ms=8, label="transition",
            gid="transition")
    a1.plot([], [], color="0.5", ls="--", lw=0.8, label="unused part")
    a1.set(title="(b) sagittal phase", xlabel="x [m]", ylabel="xd [m/s]")
    a2.set(title="(c) vertical phase", xlabel="z [m]", ylabel="zd [m/s]")
    _legend(a1, loc="upper center")
    _legend(a2, loc="best")
    _caption(fig, f"Fig. 4: feet at (-0.2, 0) and (0.4, 0.25) m at 1 m/s; the transition "
                  f"(x={x_tp:.3f} m, xd={xd_tp:.3f} m/s) joins the back and front stances.")
    return fig


# -- Figs. 5-8: landscapes -------------------------------------------------------------------
def wide_landscape(problem, path, back, apex_velocity: float, spacing: float = WIDE_SPACING):
    """S for the front foot at every terrain point ahead of ``back`` along the path (the
    paper's whole-terrain landscape, no step-length window); returns the Landscape."""
    model = replace(step_model(problem), step_length=(0.0, np.inf))
    terrain = problem.terrain
    x_end = min(path.x_range[1], terrain.x_range[1]) - 1e-6
    xs = terrain.candidates(spacing, float(back[0]) + spacing, x_end)
    feet = np.column_stack([xs, np.asarray(terrain.height(xs), float)])
    return cost_landscape(path, back, feet, apex_velocity, apex_velocity, model,
                          back_slope=float(terrain.slope(back[0])),
                          front_slopes=np.asarray(terrain.slope(xs), float),
                          allowed=terrain.allowed(xs))


def _landscape_axes(ax, land, label: str, **kw):
    line, = ax.plot(land.feet[:, 0], land.cost, label=label, **kw)
    return line


def _mark_window(ax, problem, back) -> None:
    lo, hi = (back[0] + d for d in problem.robot.step_length)
    ax.axvspan(lo, hi, color="tab:green", alpha=0.10, label="step window")


def _candidate_feet(problem, plan, n: int = 4) -> np.ndarray:
    """``n`` second-foot locations spread over the first step's window, plus the chosen one."""
    back = plan.footholds[0]
    lo, hi = problem.robot.step_length
    xs = np.linspace(back[0] + max(lo, 0.12), back[0] + hi, n)
    if plan.steps:
        xs = np.append(xs, plan.steps[0].front[0])
    xs = np.unique(np.round(xs, 6))
    return np.column_stack([xs, np.asarray(problem.terrain.height(xs), float)])


def _fig5_row(axes, data: PaperData, name: str, tag: str) -> None:
    problem = data.problem(name)
    plan = data.plan(name)
    path = plan.path
    f0 = plan.footholds[0]
    v = float(plan.apex_velocity)
    a_path, a_sag, a_vert, a_land = axes
    # (a) terrain, corridor, path and the first step
    pts = path.sample(60)
    terrain_axes(a_path, problem.terrain, problem.robot.com_offset,
                 (pts[0, 0] - 0.05, pts[-1, 0] + 0.05))
    a_path.plot(pts[:, 0], pts[:, 1], color="tab:blue", lw=2, label="CoM path")
    a_path.plot(*f0, "v", color="tab:orange", ms=9, label=f"F0 ({f0[0]:.2f}, {f0[1]:.2f})")
    if plan.steps:
        a_path.plot(*plan.steps[0].front, **_CHOSEN, label="chosen 2nd foot")
    a_path.set(title=f"({tag[0]}) {name}: terrain and CoM path", xlabel="x [m]", ylabel="z [m]")
    _legend(a_path, loc="lower right")
    # (b) several second feet: both stances up to the transition
    feet = _candidate_feet(problem, plan)
    land = cost_landscape(path, f0, feet, v, v, step_model(problem))
    c1, c2 = land.back_stance, land.front_stance
    colors = colormap("viridis")(np.linspace(0.0, 0.85, len(feet)))
    chosen_x = plan.steps[0].front[0] if plan.steps else np.nan
    for i, (foot, col) in enumerate(zip(feet, colors)):
        lw = 2.4 if abs(foot[0] - chosen_x) < 1e-6 else 1.3
        ok = bool(land.feasible[i])
        lab = (f"foot x={foot[0]:.3f} m, S={land.cost[i]:.3g}" if ok
               else f"foot x={foot[0]:.3f} m (infeasible)")
        for c, part in ((c1, 0), (c2, 1)):
            kw = dict(color=col, lw=lw, label=lab if part == 0 else None)
            a_sag.plot(c.x[i], c.xd[i], **kw)
            a_vert.plot(c.x[i], c.zd[i], **kw)
        if ok:
            a_sag.plot(land.transitions.x[i], land.transitions.xd[i], "o", mfc="white",
                       color=col, ms=5)
            a_vert.plot(land.transitions.x[i], land.transitions.zd[i], "o", mfc="white",
                        color=col, ms=5)
        a_path.plot(foot[0], foot[1], "^", color=col, ms=6)
    a_sag.plot([], [], "o", mfc="white", color="0.3", label="transitions")
    a_sag.set(title=f"({tag[1]}) sagittal phase for 2nd-foot choices", xlabel="x [m]",
              ylabel="xd [m/s]")
    a_vert.set(title=f"({tag[2]}) vertical velocity h(x) (bold: chosen)", xlabel="x [m]",
               ylabel="zd [m/s]")
    _legend(a_sag, loc="best")
    a_vert.legend(fontsize=6, loc="best")
    # (c) the whole-terrain landscape from F0
    wide = wide_landscape(problem, path, f0, v)
    _landscape_axes(a_land, wide, f"S from F0 at {v:g} m/s", color="tab:blue", lw=1.4,
                    gid="landscape")
    _mark_window(a_land, problem, f0)
    if plan.steps:
        a_land.plot(plan.steps[0].front[0], plan.steps[0].cost, **_CHOSEN,
                    label="chosen foothold")
    a_land.set(title=f"({tag[3]}) minimum-energy cost landscape", xlabel="front foot x [m]",
               ylabel="strain energy S [1/(m s²)]")
    a_land.set_yscale("log")
    _legend(a_land, loc="best")


def figure_5(data: PaperData | None = None) -> Figure:
    """The Fig. 5a and 5d problems at 1 m/s, one row each: terrain and path (a, e); second-foot
    choices in the sagittal phase (b, f) and their vertical velocity (c, g); the whole-terrain
    cost landscape from F0 (d, h). Every panel has its own letter."""
    data = _data(data)
    fig, axes = subplots(2, 4, figsize=(20, 8.5))
    _fig5_row(axes[0], data, "paper_fig5a", "abcd")
    _fig5_row(axes[1], data, "paper_fig5d", "efgh")
    _caption(fig, "Fig. 5: two terrains with their CoM paths at 1 m/s; phase behaviour for "
                  "several second-foot locations; minimum-energy cost landscape from F0 "
                  "(star: chosen foothold).")
    return fig


def _step_landscape(ax, problem, step, tag: str) -> None:
    x = np.array(step.landscape.x, float)
    c = np.array(step.landscape.cost, float)
    ax.plot(x, c, ".-", ms=3, color="tab:blue", label="S over the step window",
            gid=f"landscape-step{step.index}")
    bad = ~np.isfinite(c)
    if bad.any() and np.isfinite(c).any():
        ax.plot(x[bad], np.full(bad.sum(), np.nanmin(c)), "x", color="tab:red", ms=4,
                label="infeasible")
    ax.plot(step.front[0], step.cost, **_CHOSEN, label=f"chosen x={step.front[0]:.3f} m")
    ax.set(title=f"({tag}) step {step.index} from x={step.back[0]:.3f} m "
                 f"(max step {problem.robot.step_length[1]:.2f} m)",
           xlabel="front foot x [m]", ylabel="strain energy S [1/(m s²)]")
    ax.title.set_fontsize(9)
    _legend(ax, loc="best")


def figure_6(data: PaperData | None = None) -> Figure:
    """Step-by-step landscapes (steps 1 and 2) and the full step sequences of the Fig. 5
    problems, max step 0.35 m (top) and 0.40 m (bottom)."""
    data = _data(data)
    fig, axes = subplots(2, 3, figsize=(18, 8.5), gridspec_kw={"width_ratios": [1, 1, 1.6]})
    for row, name, tags in ((0, "paper_fig5a", "abc"), (1, "paper_fig5d", "def")):
        problem, plan = data.problem(name), data.plan(name)
        for k in range(2):
            if k < len(plan.steps) and plan.steps[k].landscape is not None:
                _step_landscape(axes[row, k], problem, plan.steps[k], tags[k])
            else:
                axes[row, k].set_title(f"({tags[k]}) step {k + 1}: not planned")
                axes[row, k].axis("off")
        plot_plan(plan, ax=axes[row, 2])
        f = plan.footholds
        axes[row, 2].plot(f[1:, 0], f[1:, 1], **dict(_CHOSEN, ms=9), label="chosen footholds")
        axes[row, 2].set_title(f"({tags[2]}) {name}: full sequence, {len(plan.steps)} steps, "
                               f"total S {plan.total_cost:.3g}", fontsize=9)
        _legend(axes[row, 2], loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    _caption(fig, "Fig. 6: energy cost landscapes at steps 1 and 2 and the full step sequences "
                  "(max step 0.35 m top, 0.40 m bottom); stars mark the chosen footholds.")
    return fig


def apex_statistics(lands: dict) -> dict:
    """Mean S per apex velocity over the candidates feasible at every velocity of ``lands``
    (velocity [m/s] -> Landscape on the same feet); also ``n_common``, the number of those."""
    common = np.logical_and.reduce([land.feasible for land in lands.values()])
    out = {v: float(np.mean(land.cost[common])) if common.any() else float("nan")
           for v, land in lands.items()}
    out["n_common"] = int(common.sum())
    return out


def _apex_figure(data: PaperData, name: str, velocities, number: int) -> Figure:
    problem = data.problem(name)
    base = data.plan(name)
    f0 = base.footholds[0]
    path = base.path
    v_ref = float(base.apex_velocity)
    lands = {v_ref: wide_landscape(problem, path, f0, v_ref)}
    lands.update({float(v): wide_landscape(problem, path, f0, v) for v in velocities})
    stats = apex_statistics(lands)
    fig, axes = subplots(1, len(velocities), figsize=(7.5 * len(velocities), 4.6),
                             sharey=True)
    for ax, v, tag in zip(np.atleast_1d(axes), velocities, "abcd"):
        plan = data.plan(name, v)
        _landscape_axes(ax, lands[v_ref], f"{v_ref:g} m/s (reference)", color="0.6",
                        lw=1.0, ls="--")
        _landscape_axes(ax, lands[float(v)], f"{v:g} m/s", color="tab:blue", lw=1.6,
                        gid=f"landscape-{v:g}")
        _mark_window(ax, problem, f0)
        if plan.steps:
            ax.plot(plan.steps[0].front[0], plan.steps[0].cost, **_CHOSEN,
                    label=f"chosen x={plan.steps[0].front[0]:.3f} m")
        status = "" if plan.status == "ok" else " (then infeasible)"
        ax.set(title=f"({tag}) {name}: apex {v:g} m/s, mean S {stats[float(v)]:.3g} "
                     f"(1 m/s: {stats[v_ref]:.3g}); {len(plan.steps)} steps{status}",
               xlabel="front foot x [m]", ylabel="strain energy S [1/(m s²)]")
        ax.title.set_fontsize(10)
        ax.set_yscale("log")
        _legend(ax, loc="best")
    order = sorted(lands)
    means = [stats[v] for v in order]
    trend = ("faster lowers the mean S, as in the paper" if all(np.diff(means) < 0)
             else "the mean S is not monotone in speed on this terrain")
    listed = ", ".join(f"{v:g} m/s: {stats[v]:.3g}" for v in order)
    _caption(fig, f"Fig. {number}: cost landscape from F0, Fig. 5{'a' if number == 7 else 'd'} "
                  f"problem; mean S over {stats['n_common']} common feasible feet "
                  f"({listed}): {trend}.")
    return fig


def figure_7(data: PaperData | None = None, velocities=FIG7_APEX) -> Figure:
    """Landscapes of the Fig. 5a problem at apex velocities 0.75 and 1.5 m/s."""
    return _apex_figure(_data(data), "paper_fig5a", velocities, 7)


def figure_8(data: PaperData | None = None, velocities=FIG8_APEX) -> Figure:
    """Landscapes of the Fig. 5d problem at apex velocities 0.6 and 1.2 m/s."""
    return _apex_figure(_data(data), "paper_fig5d", velocities, 8)


# -- all of them -----------------------------------------------------------------------------
def make_all(out_dir: str | Path = "out/figures", progress: Callable[[str], None] | None = print,
             data: PaperData | None = None, fmt: str = "png") -> list[Path]:
    """Write the eight figures into ``out_dir`` (atomically, one file each, in format ``fmt``:
    png, pdf or svg).

    Parameters
    ----------
    out_dir
        Output folder, created if needed.
    progress
        Called with one line per figure written (``None``: silent).
    data
        Shared problems and plans; a fresh :class:`PaperData` by default.

    Returns
    -------
    list[Path]
        The files written, in figure order.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = _data(data)
    makers = (figure_1, lambda: figure_2(data), figure_3, figure_4, lambda: figure_5(data),
              lambda: figure_6(data), lambda: figure_7(data), lambda: figure_8(data))
    written = []
    started = time.perf_counter()
    for k, (make, name) in enumerate(zip(makers, file_names(fmt)), start=1):
        t0 = time.perf_counter()
        path = save_figure(make(), out / name, dpi=DPI, fmt=fmt)
        written.append(path)
        if progress is not None:
            progress(f"  fig {k}: {path} ({time.perf_counter() - t0:.1f} s, "
                     f"{time.perf_counter() - started:.1f} s total)")
    return written

