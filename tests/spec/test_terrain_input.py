"""Terrain as users have it: a CSV height profile, vertical risers in points, generated features
combined, a gap with depth; each mistake one line naming the field (and the CSV line)."""

import copy

import numpy as np
import pytest
import yaml

from planner import solve
from planner.cli.main import main
from planner.errors import SpecError
from planner.results.plan import Plan
from planner.geometry.generators import VERTICAL_RISER, combine, flat, gap, step
from planner.spec.loader import load_problem

POINTS = [[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]]
BASE = {
    "terrain": {"points": POINTS},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.10, 0.40]},
    "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                 "waypoints": [{"x": 0.6, "heading": 0}, {"x": 1.8, "z": 1.10, "heading": 0}]},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.4},
    "solver": {"planner": "greedy"},
}


def with_terrain(terrain, **sections) -> dict:
    out = copy.deepcopy(BASE)
    out["terrain"] = terrain
    out.update(sections)
    return out


def write_spec(folder, raw, name="spec.yaml"):
    path = folder / name
    path.write_text(yaml.safe_dump(raw), encoding="utf-8")
    return path


def assert_feet_on_terrain(plan, terrain):
    """Every foothold on the ground (z = terrain height), on allowed ground, never inside a
    riser's or a gap's no-step interval."""
    feet = plan.footholds
    assert len(feet) >= 2
    np.testing.assert_allclose(feet[:, 1], terrain.height(feet[:, 0]), atol=1e-9)
    for x in feet[:, 0]:
        assert terrain.allowed(x), x
        assert all(not a < x < b for a, b in terrain.no_step), (x, terrain.no_step)


# --- CSV -----------------------------------------------------------------------------------

def test_csv_profile_is_the_same_terrain_and_plan_as_the_points(tmp_path):
    (tmp_path / "data").mkdir()
    rows = "\n".join(f"{x},{z}" for x, z in POINTS)
    (tmp_path / "data" / "heights.csv").write_text(f"# surveyed\nx,z\n{rows}\n\n")
    spec = write_spec(tmp_path, with_terrain({"csv": "data/heights.csv"}))
    from_csv = load_problem(spec)
    inline = load_problem(with_terrain({"points": POINTS}))
    assert from_csv.terrain == inline.terrain
    a, b = solve(from_csv), solve(inline)
    assert a.ok and b.ok
    np.testing.assert_allclose(a.footholds, b.footholds, atol=1e-9)
    assert_feet_on_terrain(a, from_csv.terrain)


def test_a_profile_in_centimetres_is_named_when_the_path_misses_its_corridor(tmp_path):
    """A CSV in cm under a path in m: the corridor miss says the terrain spans far more than
    the path and that values are metres; the same profile in metres plans."""
    (tmp_path / "cm.csv").write_text("x,z\n-100,0\n0,0\n30,5\n250,6\n")
    with pytest.raises(SpecError) as info:
        load_problem(write_spec(tmp_path, with_terrain({"csv": "cm.csv"})))
    message = str(info.value)
    assert "CoM corridor" in message and "values are metres (a profile in centimetres?)" in message
    (tmp_path / "m.csv").write_text("x,z\n-1,0\n0,0\n0.3,0.05\n2.5,0.06\n")
    assert "centimetres" not in str(load_problem(write_spec(tmp_path, with_terrain(
        {"csv": "m.csv"}))).notes)


def test_csv_columns_may_come_in_any_order_and_the_path_is_relative_to_the_spec(tmp_path,
                                                                               monkeypatch):
    rows = "\n".join(f"{z},{x},extra" for x, z in POINTS)
    (tmp_path / "h.csv").write_text(f"Z,X,note\n{rows}\n")
    spec = write_spec(tmp_path, with_terrain({"csv": "h.csv"}))
    monkeypatch.chdir("/")
    np.testing.assert_array_equal(load_problem(spec).terrain.points, np.array(POINTS))


@pytest.mark.parametrize("text, line, words", [
    ("x,z\n-1,0\n0.5,0\n0.4,0.1\n2,0.1\n", 4, "below the previous point's x"),
    ("x,z\n-1,0\n0.5,nan\n2,0.1\n", 3, "give a finite number"),
    ("x,z\n-1,0\n0.5,abc\n2,0.1\n", 3, "not a number"),
    ("x,z\n-1,0\n0.5\n2,0.1\n", 3, "give x and z on every line"),
    ("height\n-1,0\n2,0\n", 1, "header must name the columns x and z"),
    ("x,z\n-1,0\n-1,0\n2,0\n", 3, "repeats the previous point"),
])
def test_csv_mistakes_name_the_line(tmp_path, text, line, words):
    (tmp_path / "h.csv").write_text(text)
    with pytest.raises(SpecError) as info:
        load_problem(write_spec(tmp_path, with_terrain({"csv": "h.csv"})))
    message = str(info.value)
    assert ": terrain.csv: " in message and f"h.csv line {line}: " in message, message
    assert words in message and "\n" not in message


def test_missing_csv_file_exits_2_naming_where_it_looked(tmp_path, capsys):
    spec = write_spec(tmp_path, with_terrain({"csv": "nowhere.csv"}))
    assert main(["solve", str(spec), "--no-figures", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "terrain.csv" in err and "nowhere.csv" in err and "relative to the spec file" in err
    assert len(err.splitlines()) == 1


def test_csv_and_points_together_are_refused(tmp_path):
    with pytest.raises(SpecError, match="terrain: gives both points and csv"):
        load_problem(with_terrain({"points": POINTS, "csv": "h.csv"}))


# --- vertical risers -------------------------------------------------------------------------

def test_two_points_at_one_x_are_a_vertical_riser_the_plan_steps_over():
    pts = [[-1.0, 0.0], [0.25, 0.0], [0.25, 0.15], [2.0, 0.15]]
    problem = load_problem(with_terrain({"points": pts}))
    t = problem.terrain
    assert t.height(0.25) == pytest.approx(0.0) and t.height(0.25 + VERTICAL_RISER) == 0.15
    assert (0.25, 0.25 + VERTICAL_RISER) in t.no_step
    plan = solve(problem)
    assert plan.ok, plan.message
    assert_feet_on_terrain(plan, t)
    assert plan.verify().verification["ok"]
    below = plan.footholds[:, 0] < 0.25
    assert below.any() and (~below).any()      # it climbed the riser


def test_a_riser_down_is_accepted_too():
    pts = [[-1.0, 0.15], [0.25, 0.15], [0.25, 0.0], [2.0, 0.0]]
    t = load_problem(with_terrain(
        {"points": pts}, com_path={"start": {"x": -0.8, "z": 1.10, "heading": 0},
                                   "waypoints": [{"x": 1.8, "z": 0.95, "heading": 0}]})).terrain
    assert t.height(0.25) == pytest.approx(0.15) and t.height(0.26) == pytest.approx(0.0)


@pytest.mark.parametrize("pts, words", [
    ([[-1, 0], [0.3, 0], [0.2, 0.1], [2, 0.1]], "below the previous point's x"),
    ([[-1, 0], [0.3, 0], [0.3, 0.1], [0.3, 0.2], [2, 0.2]], "a third point at x = 0.3"),
    ([[-1, 0], [2, 0], [2, 0.1]], "ends the terrain"),
    ([[-1, 0], [0.3, 0], [0.3, 0.1], [0.3005, 0.1], [2, 0.1]], "needs the next point"),
])
def test_riser_mistakes(pts, words):
    with pytest.raises(SpecError) as info:
        load_problem(with_terrain({"points": pts}))
    assert ": terrain.points[" in str(info.value) and words in str(info.value), str(info.value)


# --- features and holes ----------------------------------------------------------------------

def test_combine_adds_heights_holding_each_end_height():
    a = step((-1.0, 2.5), at=0.2, rise=0.1)
    b = gap((0.5, 2.5), start=0.8, width=0.2, depth=0.05)
    both = combine([a, b])
    assert both.x_range == (-1.0, 2.5)
    xs = np.linspace(-1.0, 2.5, 701)
    expect = a.height(xs) + b.height(np.clip(xs, 0.5, 2.5))
    np.testing.assert_allclose(both.height(xs), expect, atol=1e-12)
    assert both.no_step == b.no_step
    np.testing.assert_allclose(combine([flat((0, 1), 0.2)]).height([0, 0.5, 1]), 0.2)


def test_gap_with_depth_is_a_hole():
    g = gap((-1.0, 2.5), start=0.8, width=0.2, height=0.1, depth=0.3)
    assert g.height(0.9) == pytest.approx(-0.2)
    assert g.height(0.79) == pytest.approx(0.1) and g.height(1.01) == pytest.approx(0.1)
    assert g.no_step == ((0.8, 1.0),)
    np.testing.assert_array_equal(gap((-1, 2.5), 0.8, 0.2).points,
                                  [[-1, 0], [0.8, 0], [1.0, 0], [2.5, 0]])
    with pytest.raises(ValueError, match="depth must be >= 0"):
        gap((-1, 2.5), 0.8, 0.2, depth=-0.1)
    with pytest.raises(ValueError, match="widen the gap"):
        gap((-1, 2.5), 0.8, 0.0015, depth=0.1)


def test_features_step_then_hole_plan_is_feasible_with_feet_on_the_ground(tmp_path, capsys):
    raw = with_terrain(
        {"features": [{"generator": "step", "x_range": [-1.0, 2.5], "at": 0.2, "rise": 0.1},
                      {"generator": "gap", "x_range": [-1.0, 2.5], "start": 0.8,
                       "width": 0.2, "depth": 0.1}]},
        com_path={"start": {"x": -0.8, "z": 0.95, "heading": 0},
                  "waypoints": [{"x": 2.2, "z": 1.05, "heading": 0}]},
        gait={"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.5})
    spec = write_spec(tmp_path, raw)
    problem = load_problem(spec)
    t = problem.terrain
    assert t.height(0.9) == pytest.approx(0.0) and t.height(1.5) == pytest.approx(0.1)
    assert t.no_step == ((0.8, 1.0),)
    assert main(["solve", str(spec), "--no-figures", "--quiet", "--out",
                 str(tmp_path / "out")]) == 0
    plan = Plan.load(tmp_path / "out" / "plan.json")
    assert plan.ok
    assert_feet_on_terrain(plan, t)
    x = plan.footholds[:, 0]
    assert ((x[:-1] < 0.8) & (x[1:] > 1.0)).any()      # one step crosses the hole


@pytest.mark.parametrize("features, field, words", [
    ([], "terrain.features", "is empty"),
    ([{"x_range": [0, 1]}], "terrain.features[0]", "must be a mapping {generator: NAME"),
    ([{"generator": "stepp", "x_range": [0, 1], "at": 0.5, "rise": 0.1}],
     "terrain.features[0].generator", "did you mean 'step'?"),
    ([{"generator": "step", "x_range": [-1, 2.5], "at": 0.5, "rize": 0.1}],
     "terrain.features[0].rize", "did you mean 'rise'?"),
    ([{"generator": "gap", "x_range": [-1, 2.5], "start": 0.5, "width": 0.2, "depth": -1}],
     "terrain.features[0].depth", "depth must be >= 0"),
])
def test_feature_mistakes(features, field, words):
    with pytest.raises(SpecError) as info:
        load_problem(with_terrain({"features": features}))
    message = str(info.value)
    assert f": {field}: " in message and words in message, message
    assert "\n" not in message


@pytest.mark.parametrize("terrain", [
    {"points": [[-1.0, 0.0], [0.25, 0.0], [0.25, 0.15], [2.0, 0.15]]},
    {"features": [{"generator": "step", "x_range": [-1.0, 2.0], "at": 0.2, "rise": 0.15},
                  {"generator": "gap", "x_range": [-1.0, 2.0], "start": 1.0, "width": 0.2,
                   "depth": 0.05}], "no_step": [[0.5, 0.55]]},
], ids=["riser", "features"])
def test_a_problem_on_such_terrain_round_trips(terrain):
    problem = load_problem(with_terrain(terrain))
    again = load_problem(problem.to_dict())
    assert again == problem and again.terrain.no_step == problem.terrain.no_step


@pytest.mark.slow
@pytest.mark.parametrize("terrain", [
    {"points": [[-1.0, 0.0], [0.25, 0.0], [0.25, 0.15], [2.0, 0.15]]},
    {"features": [{"generator": "step", "x_range": [-1.0, 2.0], "at": 0.2, "rise": 0.1},
                  {"generator": "gap", "x_range": [-1.0, 2.0], "start": 0.8, "width": 0.2,
                   "depth": 0.1}]},
], ids=["riser", "step-then-hole"])
def test_the_default_planner_on_such_terrain(terrain):
    raw = with_terrain(terrain)
    del raw["solver"]
    problem = load_problem(raw)
    plan = solve(problem)
    assert plan.ok, plan.message
    assert_feet_on_terrain(plan, problem.terrain)
    assert plan.verify().verification["ok"]


@pytest.mark.parametrize("text", [
    "\ufeffx,z\n{rows}\n",                                   # a spreadsheet's BOM
    "x [m];z [m]\n{semicolon}\n",                           # semicolons, decimal commas
    "x (m)\tz (m)\n{tabs}\n",
])
def test_csv_as_spreadsheets_write_it(tmp_path, text):
    rows = "\n".join(f"{x},{z}" for x, z in POINTS)
    semicolon = "\n".join(f"{x};{z}".replace(".", ",") for x, z in POINTS)
    tabs = "\n".join(f"{x}\t{z}" for x, z in POINTS)
    (tmp_path / "h.csv").write_text(text.format(rows=rows, semicolon=semicolon, tabs=tabs),
                                    encoding="utf-8")
    terrain = load_problem(write_spec(tmp_path, with_terrain({"csv": "h.csv"}))).terrain
    np.testing.assert_array_equal(terrain.points, np.array(POINTS))
