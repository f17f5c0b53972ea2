"""The phase portrait of a pushed run (docs/figures/push.png, README): the point robot on a
held-out long walk (rough ground +-2 cm, seed 11, 13 steps at 1 m/s), pushed by -0.3 m/s 50 ms
after its apex over F1, once with the plan kept (``--no-replan``) and once replanned.

    python examples/push_figure.py [OUT.png]

Drawn from the two runs' sim.csv rows (the measured CoM x and xd): the planned phase curve,
the pushed run with the fixed plan (it keeps the wrong speed: the CoM is held on its path and
the motion along it conserves the offset), the replanned one (foot placement brings the apex
speed back), the footholds of both (the replanned ones where they differ) and where each foot
touches down (the support switch, which the new plan moves).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import yaml
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import planner
from planner.sim.push_recovery import apex_time
from planner.sim.run import simulate

LONG_WALK = """\
terrain: {generator: rough, x_range: [-1.0, 6.0], spacing: 0.10, amplitude: 0.02, seed: 11}
robot: {com_offset: [0.85, 1.10], step_length: [0.10, 0.40]}
com_path:
  start: {x: -0.8, z: 0.97, heading: 0}
  waypoints: [{x: 5.7, heading: 0}]
gait: {apex_velocity: 1.0, first_foot: -0.6, goal_x: 4.6, double_support: 0.1}
solver: {planner: greedy}
"""
DVX, AFTER, STANCE = -0.3, 0.05, 1


def main(out: Path) -> None:
    plan = planner.solve(planner.load_problem(yaml.safe_load(LONG_WALK)))
    t_push = apex_time(plan, STANCE) + AFTER
    push = [f"{t_push}:{DVX}"]
    fixed = simulate(plan, "point", pushes=push, replan=False)
    replanned = simulate(plan, "point", pushes=push)
    traj = plan.trajectory(0.002)
    fig = Figure(figsize=(10, 4.8), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(traj.x, traj.xd, color="0.25", lw=1.6, label="plan")
    for result, colour, name in ((fixed, "tab:red", "pushed, plan kept (--no-replan)"),
                                 (replanned, "tab:blue", "pushed, replanned")):
        rows = result.rows
        ax.plot(rows[:, 1], rows[:, 3], color=colour, lw=1.1, label=name)
        apexes = result.to_dict()["apexes"]
        ax.plot([a["x"] for a in apexes], [a["xd"] for a in apexes], "o", ms=3.5, color=colour)
    i = int(np.searchsorted(fixed.rows[:, 0], t_push))
    ax.annotate(f"push {DVX:+.1f} m/s", xy=(fixed.rows[i, 1], fixed.rows[i + 2, 3]),
                xytext=(fixed.rows[i, 1] + 0.5, 0.66),
                arrowprops={"arrowstyle": "->", "color": "0.3"}, fontsize=9)
    lo = 0.45
    old = np.asarray(plan.footholds)[:, 0]
    new = np.asarray(replanned.reference.footholds)[:, 0]
    ax.plot(old, np.full(len(old), lo + 0.03), "|", ms=12, mew=1.6, color="0.25",
            label="planned footholds")
    moved = [x for x in new if np.min(np.abs(old - x)) > 1e-6]
    if moved:
        ax.plot(moved, np.full(len(moved), lo + 0.03), "|", ms=12, mew=1.6, color="tab:blue",
                label="replanned footholds")
    # where each foot touches down (the support switch): the plan's and the replanned run's
    planned_td = np.asarray(fixed.reference.x_touch_plan)
    replanned_td = np.asarray(replanned.reference.x_touch_plan)
    n = min(len(planned_td), len(replanned_td))
    ax.plot(planned_td[1:], np.full(len(planned_td) - 1, lo + 0.09), "^", ms=5, color="0.25",
            label="planned touchdowns")
    differ = [x for x, y in zip(replanned_td[1:n], planned_td[1:n]) if abs(x - y) > 1e-4]
    ax.plot(differ, np.full(len(differ), lo + 0.14), "v", ms=6, color="tab:blue",
            label="replanned touchdowns")
    ax.set_ylim(lo, 1.45)
    ax.set_xlabel("CoM x [m]")
    ax.set_ylabel("CoM xd [m/s]")
    ax.set_title("Phase portrait of a pushed run (point robot in MuJoCo, held-out rough walk, "
                 "double support 0.1 s)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    print(f"wrote {out}: fixed plan {fixed.completed}, replanned {replanned.completed}, "
          f"{len(replanned.replans)} replan(s)")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else
         Path(__file__).resolve().parents[1] / "docs" / "figures" / "push.png")
