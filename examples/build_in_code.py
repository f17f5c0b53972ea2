"""Build a planning problem in code, solve it and print the plan.

    python examples/build_in_code.py

The mapping below has exactly the fields of a YAML spec (docs/spec.md); ``load_problem``
validates it into frozen dataclasses, so a mistake raises ``planner.SpecError`` naming the
field. Lengths are metres, headings degrees (in the mapping), velocities m/s.
"""

from __future__ import annotations

import planner


def build_problem() -> planner.Problem:
    # -- 1. The spec as a mapping --------------------------------------------------------
    spec = {
        "name": "ramp-in-code",
        "terrain": {"points": [[-1.0, 0.0], [0.1, 0.0], [0.6, 0.08], [1.8, 0.08]]},  # (x, z) m
        "robot": {
            "com_offset": [0.85, 1.10],    # CoM corridor above the terrain [m]
            "step_length": [0.10, 0.35],   # min/max horizontal step [m]
        },
        "com_path": {
            "start": {"x": -0.8, "z": 0.95, "heading": 0},   # heading: degrees ccw from +x
            "waypoints": [{"x": 0.4, "heading": 5},           # z free: chosen in the corridor
                          {"x": 1.6, "z": 1.05, "heading": 0}],
        },
        "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.1},
        "solver": {"foot_search": "grid", "grid_step": 0.01},
    }
    # -- 2. Validate into dataclasses ----------------------------------------------------
    return planner.load_problem(spec)


def main() -> planner.Plan:
    problem = build_problem()
    print(f"problem {problem.name}: corridor {problem.robot.com_offset} m, "
          f"steps {problem.robot.step_length} m, apex {problem.gait.apex_velocity} m/s")

    # -- 3. The dataclasses are frozen: derive variants with dataclasses.replace ----------
    from dataclasses import replace
    faster = replace(problem, gait=replace(problem.gait, apex_velocity=1.2))
    print(f"variant: apex {faster.gait.apex_velocity} m/s (the original is unchanged: "
          f"{problem.gait.apex_velocity} m/s)")

    # -- 4. Solve (CoM path, then the footstep loop) -------------------------------------
    try:
        plan = planner.solve(problem)
    except planner.InfeasibleError as exc:
        print(f"infeasible: {exc}")
        plan = exc.partial
    # -- 5. The result ------------------------------------------------------------------
    print(plan.summary())
    print("footholds [m]:")
    for i, (x, z) in enumerate(plan.footholds):
        print(f"  F{i}: ({x:+.3f}, {z:+.3f})")
    d = plan.to_dict()        # the plan.json mapping; plan.save("out/plan.json") writes it
    print(f"plan.json keys: {', '.join(d)}")
    return plan


if __name__ == "__main__":
    main()
