"""One self-contained HTML page of a plan (or a simulation of it): terrain, CoM path, footholds,
a time slider that moves the CoM and the feet, and the ground reaction forces (plotly).

The page carries plotly.js inline (no CDN, no network): it opens from a file anywhere, and can
be zoomed, panned and scrubbed. :func:`view_figure` builds the figure, :func:`view_page` the
HTML text; ``planner view`` (:mod:`planner.cli.view`) writes it.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

__all__ = ["view_figure", "view_page", "MAX_FRAMES", "FOOTHOLDS_NAME"]

#: Largest number of slider positions (frames): the samples are thinned to at most this many.
MAX_FRAMES = 240
#: The name of the footholds' trace (the legend entry).
FOOTHOLDS_NAME = "footholds"
#: Sampling step of the plan's trajectory on the page [s].
DT = 0.01


def _floats(values) -> list[float | None]:
    """Plain floats (never a typed-array blob, so the page's numbers are readable text)."""
    return [float(v) if np.isfinite(v) else None for v in np.asarray(values, float).ravel()]


def _terrain_xy(terrain, x_lo: float, x_hi: float) -> tuple[np.ndarray, np.ndarray]:
    """The terrain's profile over [x_lo, x_hi]: its vertices (risers included) where it has
    them, else a dense sampling of its height."""
    points = getattr(terrain, "points", None)
    if points is not None:
        pts = np.asarray(points, float)
        return pts[:, 0], pts[:, 1]
    xs = np.linspace(x_lo, x_hi, 600)
    return xs, np.asarray(terrain.height(xs), float)


def _frames(n: int) -> np.ndarray:
    """The sample indices the slider steps through (at most :data:`MAX_FRAMES`, both ends)."""
    return np.unique(np.linspace(0, n - 1, min(n, MAX_FRAMES)).round().astype(int))


def view_figure(plan, samples: Mapping[str, np.ndarray] | None = None,
                title: str | None = None, reference: Mapping[str, np.ndarray] | None = None,
                force_label: str = "ground reaction force per unit mass [m/s^2]"):
    """The figure: the plan's terrain, CoM path and footholds above, the ground reaction force
    per unit mass below, a slider over time moving the CoM, the stance leg, the swing foot and a
    marker on the forces.

    ``samples`` are the arrays in time to animate (``t, x, z, foot_x, foot_z, fx, fz`` and
    optionally ``swing_x, swing_z``): by default the plan's own trajectory
    (:meth:`planner.Plan.trajectory`); a simulation passes its rows, and the plan's CoM as
    ``reference`` and its forces in newtons (``force_label``).
    """
    if samples is None and plan.steps:
        traj = plan.trajectory(DT)
        samples = {k: np.asarray(getattr(traj, k), float)
                   for k in ("t", "x", "z", "foot_x", "foot_z", "fx", "fz", "swing_x", "swing_z")}
    feet = np.asarray(plan.footholds, float).reshape(-1, 2)
    fig = make_subplots(rows=2, cols=1, row_heights=[0.68, 0.32], vertical_spacing=0.1,
                        subplot_titles=("terrain, CoM and footholds [m]",
                                        force_label))
    xs = [feet[:, 0]] + ([samples["x"]] if samples else [])
    x_lo = min(float(np.nanmin(a)) for a in xs) - 0.3
    x_hi = max(float(np.nanmax(a)) for a in xs) + 0.3
    tx, tz = _terrain_xy(plan.problem.terrain, x_lo, x_hi)
    fig.add_trace(go.Scatter(x=_floats(tx), y=_floats(tz), mode="lines", name="terrain",
                             line=dict(color="#555555", width=2), fill="tozeroy",
                             fillcolor="rgba(150,150,150,0.25)"), row=1, col=1)
    for k, (a, b) in enumerate(getattr(plan.problem.terrain, "no_step", ()) or ()):
        fig.add_vrect(x0=float(a), x1=float(b), fillcolor="rgba(220,60,60,0.12)", line_width=0,
                      row=1, col=1, annotation_text="no step" if k == 0 else None)
    path = np.asarray(plan.path.sample(), float)
    fig.add_trace(go.Scatter(x=_floats(path[:, 0]), y=_floats(path[:, 1]), mode="lines",
                             name="CoM path", line=dict(color="#1f77b4", dash="dot")),
                  row=1, col=1)
    if reference is not None:
        fig.add_trace(go.Scatter(x=_floats(reference["x"]), y=_floats(reference["z"]),
                                 mode="lines", name="plan's CoM",
                                 line=dict(color="#1f77b4", dash="dot")), row=1, col=1)
    if samples:
        fig.add_trace(go.Scatter(x=_floats(samples["x"]), y=_floats(samples["z"]), mode="lines",
                                 name="CoM" if reference is None else "simulated CoM",
                                 line=dict(color="#ff7f0e", width=2)), row=1, col=1)
    fig.add_trace(go.Scatter(x=_floats(feet[:, 0]), y=_floats(feet[:, 1]), mode="markers+text",
                             name=FOOTHOLDS_NAME, text=[f"F{i}" for i in range(len(feet))],
                             textposition="bottom center",
                             marker=dict(symbol="triangle-up", size=11, color="#2ca02c")),
                  row=1, col=1)
    if plan.status != "ok":
        x_end = float(feet[-1, 0])
        fig.add_vline(x=x_end, line=dict(color="red", dash="dash"), row=1, col=1)
        fig.add_annotation(x=x_end, y=float(np.max(tz)) + 0.2, text=f"{plan.status}: "
                           f"{plan.message[:90]}", showarrow=False, font=dict(color="red"),
                           row=1, col=1)
    title = title or f"{plan.name}: {plan.status}, {len(plan.steps)} steps"
    fig.update_layout(title=title, height=760, hovermode="closest",
                      legend=dict(orientation="h", y=-0.08))
    fig.update_yaxes(scaleanchor="x", scaleratio=1, row=1, col=1)
    fig.update_xaxes(title_text="x [m]", row=1, col=1)
    fig.update_xaxes(title_text="t [s]", row=2, col=1)
    if not samples:
        return fig
    t = samples["t"]
    fig.add_trace(go.Scatter(x=_floats(t), y=_floats(samples["fx"]), mode="lines", name="f_x",
                             line=dict(color="#9467bd")), row=2, col=1)
    fig.add_trace(go.Scatter(x=_floats(t), y=_floats(samples["fz"]), mode="lines", name="f_z",
                             line=dict(color="#8c564b")), row=2, col=1)
    moving = len(fig.data)
    idx = _frames(len(t))

    def state(i: int) -> list[go.Scatter]:
        leg_x = [float(samples["foot_x"][i]), float(samples["x"][i])]
        leg_z = [float(samples["foot_z"][i]), float(samples["z"][i])]
        swing = ([float(samples["swing_x"][i])], [float(samples["swing_z"][i])]) \
            if "swing_x" in samples else ([None], [None])
        return [go.Scatter(x=leg_x, y=leg_z, mode="lines+markers", name="stance leg",
                           line=dict(color="black", width=3), marker=dict(size=[6, 16])),
                go.Scatter(x=swing[0], y=swing[1], mode="markers", name="swing foot",
                           marker=dict(color="#d62728", size=9, symbol="x")),
                go.Scatter(x=[float(t[i])] * 2, y=[float(samples["fx"][i]),
                                                   float(samples["fz"][i])],
                           mode="markers", name="now", marker=dict(color="black", size=8))]

    first = state(int(idx[0]))
    for trace, row in zip(first, (1, 1, 2)):
        fig.add_trace(trace, row=row, col=1)
    targets = list(range(moving, moving + 3))
    fig.frames = [go.Frame(data=state(int(i)), traces=targets, name=f"{t[i]:.4f}")
                  for i in idx]
    steps = [dict(method="animate", label=f"{t[i]:.2f}",
                  args=[[f"{t[i]:.4f}"], dict(mode="immediate", frame=dict(duration=0,
                                                                            redraw=False),
                                              transition=dict(duration=0))]) for i in idx]
    fig.update_layout(
        sliders=[dict(active=0, steps=steps, currentvalue=dict(prefix="t = ", suffix=" s"),
                      pad=dict(t=40))],
        updatemenus=[dict(type="buttons", showactive=False, x=0, y=1.08, xanchor="left",
                          buttons=[dict(label="play", method="animate",
                                        args=[None, dict(frame=dict(duration=40, redraw=False),
                                                         fromcurrent=True,
                                                         transition=dict(duration=0))]),
                                   dict(label="pause", method="animate",
                                        args=[[None], dict(mode="immediate",
                                                           frame=dict(duration=0))])])])
    return fig


def view_page(plan, samples=None, title: str | None = None, reference=None, **options) -> str:
    """The HTML text of :func:`view_figure`, plotly.js inline (self-contained: no script is
    fetched from the network)."""
    fig = view_figure(plan, samples, title, reference, **options)
    return fig.to_html(include_plotlyjs=True, full_html=True, include_mathjax=False,
                       auto_play=False, config=dict(scrollZoom=True, displaylogo=False))
