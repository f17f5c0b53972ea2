"""``planner bench``'s double-support rows (docs/double_support.md): dp on a held-out 36-step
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

import numpy as np
import yaml

from .planners import solve
from .spec.loader import load_problem

ROOT = Path(__file__).resolve().parents[1]
#: The held-out case: seeded rough ground no shipped problem uses (seed 23), 36 steps of dp.
ROUGH_36 = {
    "name": "rough_36_held_out",
    "terrain": {"generator": "rough", "x_range": [-1.0, 9.5], "spacing": 0.10,
                "amplitude": 0.03, "seed": 23},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.25]},
    "com_path": {"start": {"x": -0.8, "z": 0.97, "heading": 0},
                 "waypoints": [{"x": 3.0, "heading": 0}, {"x": 9.1, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 8.25},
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
    spec = yaml.safe_load((ROOT / "problems" / "step_up.yaml").read_text())
    for label, duration in (("instant_switch", 0.0), ("double_support", DURATION)):
        spec["gait"]["double_support"] = duration
        traj = solve(load_problem(spec)).trajectory(dt=dt)
        jumps = np.hypot(np.diff(traj.fx), np.diff(traj.fz))
        out[label] = {"max": float(jumps.max()), "median": float(np.median(jumps))}
    out["ratio"] = out["double_support"]["max"] / out["instant_switch"]["max"]
    return out


def format_double_support(section: dict) -> list[str]:
    c, f = section["cost"], section["force"]
    return ["", "Double support",
            f"  dp on {c['case']} ({c['steps']} steps), whole process: single support "
            f"{c['single_s']:.2f} s, double support {c['double_s']:.2f} s ({c['ratio']:.2f}x; "
            f"bound {c['bound_s']:.2f} s: {c['verdict']})",
            f"  step_up largest force jump per 5 ms: {f['instant_switch']['max']:.2f} m/s^2 "
            f"(instant switch) -> {f['double_support']['max']:.2f} m/s^2 (double support, "
            f"{f['ratio']:.2f}x)"]
