"""An animation of a plan in time: the CoM moving along its path over the stance feet.

    planner animate SPEC.yaml [--out DIR] [--fps N] [--format gif|mp4]

The time law comes from the phase curves (docs/math.md section 3, ``t(x) = integral dx / xd``):
step ``i`` is the back foot's forward curve from its apex to the transition (``t_back``
seconds), then the front foot's backward curve from the transition to its apex (``t_front``);
:attr:`PhaseCurves.t` is the time from the apex. Frames sample that time law uniformly; the
playback is real time unless the plan lasts longer than ``MAX_FRAMES / fps`` seconds, in which
case the frame rate is lowered to keep ``MAX_FRAMES`` frames over the whole plan.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import animation

from ..phase.curves import phase_curve
from ..results.io import atomic_target
from .plots import terrain_axes

#: Largest number of frames written [-].
MAX_FRAMES = 300
FORMATS = ("gif", "mp4")


@dataclass(frozen=True)
class Timeline:
    """The CoM's motion in time over a whole plan.

    Attributes
    ----------
    t
        Sample times [s] from the apex over F0, increasing.
    x, z
        CoM position [m] at those times.
    xd
        Sagittal velocity [m/s].
    stance
        Index of the stance foot in ``plan.footholds`` at each sample.
    """

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    xd: np.ndarray
    stance: np.ndarray

    @property
    def duration(self) -> float:
        """Total time [s]."""
        return float(self.t[-1]) if len(self.t) else 0.0

    def at(self, times) -> dict[str, np.ndarray]:
        """The state interpolated at ``times`` [s]: x, z, xd and the stance index."""
        times = np.asarray(times, float)
        k = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, len(self.t) - 1)
        return {"x": np.interp(times, self.t, self.x), "z": np.interp(times, self.t, self.z),
                "xd": np.interp(times, self.t, self.xd), "stance": self.stance[k]}


def _piece(path, foot, v_apex, x_to, phase: str, forward: bool):
    """(time from the piece's start [s], x, z, xd) along one stance piece, in time order."""
    c = phase_curve(path, foot, v_apex, x_to, method=phase)
    ok = c.valid[0]
    t, x, z, xd = c.t[0][ok], c.x[0][ok], c.z[0][ok], c.xd[0][ok]
    if forward:                    # apex -> transition: t already grows from 0
        return t, x, z, xd
    t = -t                          # transition -> apex: t <= 0 is time before the apex
    order = np.argsort(-t)          # largest time-to-apex first
    t, x, z, xd = t[order], x[order], z[order], xd[order]
    return t[0] - t, x, z, xd


def plan_timeline(plan, phase: str | None = None) -> Timeline:
    """The CoM's time law over ``plan``'s steps (see the module docstring).

    Parameters
    ----------
    plan
        A :class:`~planner.Plan` with at least one step.
    phase
        ``"exact"`` or ``"perturbation"``; the plan's solver option by default.
    """
    if not plan.steps:
        raise ValueError("the plan has no steps to animate")
    if phase is None:
        phase = plan.problem.solver.phase if plan.problem is not None else "exact"
    ts, xs, zs, vs, st = [], [], [], [], []
    t0 = 0.0
    for k, s in enumerate(plan.steps):
        x_tp = s.transition.x
        for foot, v, forward, stance in ((s.back, s.v_back, True, k), (s.front, s.v_front, False,
                                                                        k + 1)):
            t, x, z, xd = _piece(plan.path, foot, v, x_tp, phase, forward)
            ts.append(t0 + t)
            xs.append(x)
            zs.append(z)
            vs.append(xd)
            st.append(np.full(len(t), stance))
            t0 = float(t0 + t[-1])
    t = np.concatenate(ts)
    order = np.argsort(t, kind="stable")
    return Timeline(t[order], np.concatenate(xs)[order], np.concatenate(zs)[order],
                    np.concatenate(vs)[order], np.concatenate(st)[order])


def frame_times(duration: float, fps: float, max_frames: int = MAX_FRAMES):
    """Frame times [s] over ``[0, duration]`` and the playback rate [1/s].

    ``ceil(duration * fps) + 1`` frames at ``fps`` (real time), or ``max_frames`` frames at the
    rate that spreads them over ``duration`` when that is more; never fewer than 2.
    """
    n = int(min(max_frames, max(2, np.ceil(duration * fps) + 1)))
    rate = fps if n < max_frames else max((n - 1) / max(duration, 1e-9), 1.0)
    return np.linspace(0.0, duration, n), rate


def can_write(fmt: str) -> bool:
    """Whether this machine can write animations of format ``fmt`` (mp4 needs ffmpeg)."""
    if fmt not in FORMATS:
        return False
    return fmt != "mp4" or animation.writers.is_available("ffmpeg")


def _writer(fmt: str, fps: float):
    if fmt == "mp4":
        if not can_write("mp4"):
            raise RuntimeError("mp4 needs ffmpeg, which is not installed; use --format gif")
        return animation.FFMpegWriter(fps=fps)
    return animation.PillowWriter(fps=fps)


def animate_plan(plan, path, fps: int = 25, fmt: str | None = None,
                 max_frames: int = MAX_FRAMES) -> Path:
    """Write an animation of ``plan`` to ``path`` (atomically) and return the path.

    Parameters
    ----------
    plan
        The plan (its problem gives terrain and corridor when present).
    path
        Output file, ``*.gif`` (PillowWriter) or ``*.mp4`` (FFMpegWriter, needs ffmpeg).
    fps
        Frames per second [1/s] of real-time playback.
    fmt
        ``"gif"`` or ``"mp4"``; the suffix of ``path`` by default, and it must match it.
    max_frames
        Frame cap [-]; the frame rate drops to fit a long plan into it.
    """
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps!r}")
    out = Path(path)
    suffix = out.suffix.lstrip(".").lower()
    fmt = (fmt or suffix).lower()
    if fmt not in FORMATS:
        raise ValueError(f"unknown animation format {fmt!r}; use one of {FORMATS}")
    if suffix != fmt:             # the writers take the format from the file's suffix
        raise ValueError(f"the file {out.name!r} does not end in .{fmt}; name it *.{fmt}")
    line = plan_timeline(plan)
    times, rate = frame_times(line.duration, fps, max_frames)
    n = len(times)
    state = line.at(times)
    feet = plan.footholds
    pts = plan.path.sample(60)

    fig, ax = plt.subplots(figsize=(9, 4.2))
    x_range = (min(pts[0, 0], feet[:, 0].min()) - 0.05, max(pts[-1, 0], feet[:, 0].max()) + 0.05)
    if plan.problem is not None:
        terrain_axes(ax, plan.problem.terrain, plan.problem.robot.com_offset, x_range)
    ax.plot(pts[:, 0], pts[:, 1], color="tab:blue", lw=1, alpha=0.5, label="CoM path")
    ax.plot(feet[:, 0], feet[:, 1], "v", color="0.5", ms=6, label="footholds")
    trail, = ax.plot([], [], color="tab:blue", lw=2.2, label="CoM so far")
    leg, = ax.plot([], [], color="k", lw=2, label="leg")
    com, = ax.plot([], [], "o", color="tab:red", ms=10, label="CoM")
    foot, = ax.plot([], [], "v", color="tab:orange", ms=10, label="stance foot")
    text = ax.text(0.99, 0.96, "", transform=ax.transAxes, ha="right", va="top", fontsize=9)
    ax.set(xlabel="x [m]", ylabel="z [m]", title=f"{plan.name}: CoM in time")
    ax.set_aspect("equal", adjustable="datalim")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=7, loc="lower right", ncol=2)
    fig.tight_layout()

    def draw(i):
        x, z, k = state["x"][i], state["z"][i], int(state["stance"][i])
        f = feet[k]
        done = line.t <= times[i]
        trail.set_data(line.x[done], line.z[done])
        leg.set_data([f[0], x], [f[1], z])
        com.set_data([x], [z])
        foot.set_data([f[0]], [f[1]])
        text.set_text(f"t = {times[i]:.2f} s   xd = {state['xd'][i]:.2f} m/s   stance F{k}")
        return trail, leg, com, foot, text

    anim = animation.FuncAnimation(fig, draw, frames=n, blit=False)
    try:
        with atomic_target(out) as tmp:
            anim.save(tmp, writer=_writer(fmt, rate))
    finally:
        plt.close(fig)
    return out

