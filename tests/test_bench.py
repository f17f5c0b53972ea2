"""``planner bench --quick`` runs and writes its report (a smoke test: no timing is asserted)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planner import bench, load_problem
from planner.bench import analytic_energy, analytic_transition, ivp_candidate, straight_case
from planner.cli.main import main
from planner import problems as shipped


@pytest.mark.slow
def test_bench_quick_writes_report(tmp_path, capsys):
    target = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--json", str(target)]) == 0
    report = json.loads(target.read_text())
    assert {"machine", "rows", "accuracy", "scaling", "plan", "nlp"} <= set(report)
    assert {"platform", "cpu_count", "python", "numpy", "casadi"} <= set(report["machine"])
    for row in report["rows"]:
        assert {"name", "median", "minimum", "repeats", "target", "ratio", "verdict"} <= set(row)
        assert row["median"] > 0 and row["minimum"] <= row["median"]
    assert {"landscape_candidates", "landscape_nodes", "plan_steps"} <= set(report["scaling"])
    out = capsys.readouterr().out
    assert "median" in out and "Performance II" in out
    perf = report["performance_ii"]
    assert perf["baseline"]["commit"] == bench.BASELINE_COMMIT
    names = [row["name"] for row in perf["rows"]]
    assert any(n.startswith("import planner") for n in names) and len(names) == 9
    assert "planner --help (whole process)" in names
    for row in perf["rows"]:
        assert row["name"] in out
        # a number, or a note saying why not; the baseline's median, or why not
        assert (row["median"] is not None and row["median"] > 0) or row["note"]
        assert row["baseline_median"] is not None or row["baseline_note"]
        assert row["verdict"] in ("pass", "miss", "")
    measured = [row for row in perf["rows"] if row["median"] is not None]
    assert len(measured) >= 3 and all(r["verdict"] for r in measured)


def test_baseline_agrees_with_closed_form():
    """The solve_ivp + brentq baseline computes the same transition and energy as the closed
    form of the straight case (rtol 1e-10 in the integrator; 1e-8 asserted on both)."""
    feet = np.array([[0.3, 0.01], [0.7, -0.03]])
    x_ref = analytic_transition(feet)
    S_ref = analytic_energy(feet, x_ref)
    for foot, x, S in zip(feet, x_ref, S_ref):
        x_ivp, S_ivp = ivp_candidate(straight_case(), foot)
        assert abs(x_ivp - x) < 1e-8
        assert abs(S_ivp / S - 1.0) < 1e-8


def test_bench_plans_the_shipped_problems():
    """The rough-terrain plans come from the shipped spec, wherever the package is installed."""
    assert bench.PROBLEMS_DIR == shipped.PROBLEMS_DIR
    problem = bench.rough_problem(goal_x=0.0)
    shipped_rough = load_problem(shipped.shipped_problem("rough"))
    assert problem.gait.goal_x == 0.0 and problem.robot == shipped_rough.robot
    np.testing.assert_array_equal(problem.terrain.vertices_x, shipped_rough.terrain.vertices_x)


def test_probe_says_what_a_baseline_lacks(tmp_path):
    """A baseline without the API a row needs gives that row's reason, not a failure."""
    (tmp_path / "planner").mkdir()
    (tmp_path / "planner" / "__init__.py").write_text("")
    out = bench.probe(tmp_path, [{"kind": "greedy", "spec": bench.greedy_spec(), "repeats": 1}])
    assert set(out) == {"greedy"}
    assert "ImportError" in out["greedy"]["unavailable"]
    row = bench.target_row("greedy plan", 0.3, {"times": [0.2, 0.1, 0.4]}, out["greedy"])
    assert row["median"] == 0.2 and row["verdict"] == "pass" and row["ratio"] is None
    assert "ImportError" in row["baseline_note"]


def test_probes_take_turns_and_join_their_timings(monkeypatch):
    """Each round probes every root in turn with its share of the repeats; the timings of the
    rounds are joined, the other values are the first round's, and a root that cannot measure a
    kind says so."""
    calls = []

    def fake_probe(root, runs):
        calls.append((root, [run["repeats"] for run in runs]))
        k = len(calls)
        if root == "old":
            return {"greedy": {"unavailable": "ImportError: no solve"}}
        return {"greedy": {"first": float(k), "steps": 35, "times": [k / 10], "refine": [k, k]}}

    monkeypatch.setattr(bench.baseline, "probe", fake_probe)
    out = bench.probe_in_turns({"now": "new", "base": "old"},
                               [{"kind": "greedy", "spec": {}, "repeats": 5}], rounds=3)
    assert [root for root, _ in calls] == ["new", "old"] * 3
    assert all(reps == [2] for _, reps in calls)        # ceil(5 / 3) repeats per round
    assert out["now"]["greedy"] == {"first": 1.0, "steps": 35, "times": [0.1, 0.3, 0.5],
                                    "refine": [1, 1, 3, 3, 5, 5]}
    assert out["base"]["greedy"] == {"unavailable": "ImportError: no solve"}


def test_target_row_ratio_and_verdict():
    row = bench.target_row("plan", 0.3, {"times": [0.5, 0.4, 0.6]}, {"times": [2.0, 1.0, 3.0]})
    assert row["median"] == 0.5 and row["minimum"] == 0.4 and row["repeats"] == 3
    assert row["verdict"] == "miss" and row["ratio"] == 4.0
    lines = bench.format_performance_ii(
        {"baseline": {"commit": "abc", "source": "test"}, "rows": [row], "plan_steps": []},
        {"landscape_candidates": [], "dp_candidates": []})
    assert any(line.startswith("plan ") and "miss" in line and "4.00x" in line for line in lines)


def test_a_baseline_path_without_the_package_is_explained(tmp_path):
    with bench.baseline_checkout(tmp_path) as (root, why):
        assert root is None and str(tmp_path) in why


@pytest.mark.slow   # whole processes: about 6 s
def test_performance_iii_quick_runs_alone_and_writes_its_table(tmp_path, capsys):
    target, md = tmp_path / "bench.json", tmp_path / "performance.md"
    md.write_text("# Performance\n\nkept text\n")
    assert main(["bench", "--quick", "--only", "performance_iii", "--json", str(target),
                 "--markdown", str(md)]) == 0
    report = json.loads(target.read_text())
    assert "rows" not in report and list(report["families"]) == ["performance_iii"]
    rows = report["families"]["performance_iii"]["rows"]
    names = [r["name"] for r in rows]
    for what in ("nlp) vs dp", "dp in process", "velocity range", "planner --help",
                 "planner simulate --help", "--no-figures", "with figures", "naive reference",
                 "paper's methods", "real-time factor", "replan"):
        assert any(what in n for n in names), what
    for r in rows:    # a number, or a note saying why not
        assert r["value"] is not None or r["note"]
        assert r["verdict"] in ("pass", "miss", "")
    text = md.read_text()
    assert text.startswith("# Performance\n\nkept text\n") and text.count("| what |") == 1
    assert all(n in text for n in names)
    # written again: the table replaced, the rest kept
    assert main(["bench", "--quick", "--only", "performance_iii", "--json", str(target),
                 "--markdown", str(md)]) == 0
    again = md.read_text()
    assert again.count("| what |") == 1 and again.startswith("# Performance\n\nkept text\n")
    capsys.readouterr()


def test_bench_only_names_a_family(tmp_path, capsys):
    assert main(["bench", "--only", "nonesuch", "--json", str(tmp_path / "b.json")]) == 2
    err = capsys.readouterr().err
    assert "--only" in err and "performance_iii" in err and len(err.strip().splitlines()) == 1
