"""The sweep's summary figure: texts are not math, and a sweep with no ok run still draws."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from planner.sweep.summary import summary_panels  # noqa: E402
from planner.viz.sweep import save_sweep_summary  # noqa: E402


def rows(status="ok"):
    return [{"solver.planner": p, "gait.apex_velocity": v, "status": status,
             "total_cost": v * (2 if p == "dp" else 1)}
            for p in ("$\\frac$", "dp") for v in (0.8, 1.2)]


def test_dollar_signs_and_no_ok_runs_draw(tmp_path, recwarn):
    for status in ("ok", "infeasible"):
        data = rows(status)
        panels = summary_panels(data, ("gait.apex_velocity", "solver.planner"), "total_cost",
                                ("solver.planner",))
        target = tmp_path / f"summary_{status}.png"
        save_sweep_summary(panels, "total_cost", target, title="cost $\\alpha^$")
        assert target.stat().st_size > 1000
    assert not [w for w in recwarn if "legend" in str(w.message)]


def test_panels_average_the_ok_runs_per_line():
    panels = summary_panels(rows(), ("gait.apex_velocity", "solver.planner"), "total_cost",
                            ("solver.planner",))
    first = panels[0]
    assert first["key"] == "gait.apex_velocity" and first["x"] == [0.8, 1.2]
    assert first["line_key"] == "solver.planner"
    assert first["lines"]["dp"] == [1.6, 2.4] and first["lines"]["$\\frac$"] == [0.8, 1.2]


def test_runs_without_a_key_are_not_on_its_axis():
    data = rows() + [{"solver.planner": "dp", "status": "ok", "total_cost": 9.0}]
    panels = summary_panels(data, ("gait.apex_velocity", "solver.planner"), "total_cost",
                            ("solver.planner",))
    assert panels[0]["x"] == [0.8, 1.2] and panels[0]["numeric"]
