"""``planner bench``'s double-support family (registered in :data:`planner.bench.FAMILIES`) (docs/double_support.md): dp on a held-out 36-step
rough case with and without double support, each a whole ``planner solve`` process, side by
side in one run (interleaved), and the total force's largest jump between two 5 ms samples on
``step_up`` with the instant switch and with the default double support.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from ..planners import solve
from ..spec.loader import load_problem
from ..problems import PROBLEMS_DIR
from .timing import ROOT

#: The held-out case: seeded rough ground no shipped problem uses (seed 23), 36 steps of dp
#: (steps up to 0.40 m: shorter ones leave no 0.2 s swing, gait.min_swing_time, beside a 0.1 s
#: double support at 1 m/s).
ROUGH_36 = {
    "name": "rough_36_held_out",
    "terrain": {"generator": "rough", "x_range": [-1.0, 15.0], "spacing": 0.10,
                "amplitude": 0.03, "seed": 23},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
    "com_path": {"start": {"x": -0.8, "z": 0.97, "heading": 0},
                 "waypoints": [{"x": 3.0, "heading": 0}, {"x": 14.6, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 13.2},
    "solver": {"planner": "dp"},
}
#: The issue's bound on the cost of double support: at most this times the single-support
#: plan plus :data:`SLACK` seconds, whole process.
RATIO_BOUND, SLACK = 2.5, 0.5
DURATION = 0.1


def _solve_process(spec_path: Path, duration: float, out: str) -> tuple[float, int]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in [env.get("PYTHONPATH")] if p])
    args = [sys.executable, "-m", "planner", "solve", str(spec_path), "--quiet", "--no-figures",
            "--out", out, "--set", f"gait.double_support={duration}"]
    started = time.perf_counter()
    done = subprocess.run(args, env=env, capture_output=True, check=False)
    return time.perf_counter() - started, done.returncode


def double_support_cost(repeats: int = 3) -> dict:
    """Seconds of the whole ``planner solve`` process on :data:`ROUGH_36` with dp, without and
    with a double support of :data:`DURATION` s, interleaved ``repeats`` times."""
    single, double, codes = [], [], set()
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "rough_36.yaml"
        spec.write_text(yaml.safe_dump(ROUGH_36))
        for _ in range(repeats):
            for times, duration in ((single, 0.0), (double, DURATION)):
                t, code = _solve_process(spec, duration, str(Path(tmp) / f"out_{duration}"))
                times.append(t)
                codes.add(code)
        steps = len(json.loads((Path(tmp) / "out_0.0" / "plan.json").read_text())["steps"])
    s, d = float(np.median(single)), float(np.median(double))
    return {"case": ROUGH_36["name"], "steps": steps, "single_s": s, "double_s": d,
            "ratio": d / s, "bound_s": RATIO_BOUND * s + SLACK,
            "verdict": "pass" if d <= RATIO_BOUND * s + SLACK and codes == {0} else "miss",
            "exit_codes": sorted(codes), "repeats": repeats}


def force_jumps(dt: float = 0.005) -> dict:
    """The total force's largest change between two samples [m/s^2] on ``step_up`` (greedy),
    with the instant switch and with :data:`DURATION` s of double support."""
    out = {}
    spec = yaml.safe_load((PROBLEMS_DIR / "step_up.yaml").read_text())
    for label, duration in (("instant_switch", 0.0), ("double_support", DURATION)):
        spec["gait"]["double_support"] = duration
        traj = solve(load_problem(spec)).trajectory(dt=dt)
        jumps = np.hypot(np.diff(traj.fx), np.diff(traj.fz))
        out[label] = {"max": float(jumps.max()), "median": float(np.median(jumps))}
    out["ratio"] = out["double_support"]["max"] / out["instant_switch"]["max"]
    return out


def double_support_rows(quick: bool, say: Callable[[str], None]) -> dict:
    """The family's rows: the whole-process cost of double support on :data:`ROUGH_36` (value:
    the ratio double / single, target: the issue's bound over the single-support time) and the
    force's largest jump on ``step_up`` with and without double support."""
    say("  dp on the held-out 36-step case with and without double support ...")
    c = double_support_cost(1 if quick else 3)
    say("  the force's largest jump on step_up ...")
    f = force_jumps()
    rows = [
        {"name": f"dp {c['case']} ({c['steps']} steps), single support", "median": c["single_s"],
         "repeats": c["repeats"], "verdict": "", "note": "whole planner solve process"},
        {"name": f"dp {c['case']}, double support {DURATION} s", "median": c["double_s"],
         "repeats": c["repeats"], "value": c["ratio"], "unit": "x",
         "target_value": c["bound_s"] / c["single_s"], "verdict": c["verdict"],
         "note": f"bound {RATIO_BOUND}x + {SLACK} s = {c['bound_s']:.2f} s; exit codes "
                 f"{c['exit_codes']}"},
        {"name": "step_up force jump per 5 ms, instant switch", "median": None,
         "value": f["instant_switch"]["max"], "unit": "m/s^2", "verdict": "",
         "note": f"median {f['instant_switch']['median']:.3f} m/s^2"},
        {"name": f"step_up force jump per 5 ms, double support {DURATION} s", "median": None,
         "value": f["double_support"]["max"], "unit": "m/s^2",
         "target_value": 0.25 * f["instant_switch"]["max"],
         "verdict": "pass" if f["ratio"] <= 0.25 else "miss",
         "note": f"{f['ratio']:.2f}x the instant switch's"},
    ]
    return {"title": "Double support", "rows": rows}
