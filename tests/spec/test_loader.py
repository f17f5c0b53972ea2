"""Spec loader: shipped problems load, round trips are exact, every mistake is one clear line."""

import copy
import math
import re

import pytest
import yaml

from planner.errors import SpecError
from planner.spec.loader import Problem, SolverOptions, load_problem
from planner.geometry.terrain import Terrain
from planner.problems import shipped_problems

PROBLEMS = list(shipped_problems().values())

BASE = {
    "name": "base",
    "terrain": {"points": [[-1.0, 0.0], [0.2, 0.0], [0.3, 0.15], [2.0, 0.15]]},
    "robot": {"com_offset": [0.85, 1.10], "step_length": [0.15, 0.40]},
    "com_path": {
        "start": {"x": -0.8, "z": 0.95, "heading": 0},
        "waypoints": [{"x": 0.6, "heading": 5}, {"x": 1.8, "heading": 0, "z": 1.10}],
    },
    "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": 1.5},
    "solver": {"phase": "exact", "transition": "root", "foot_search": "nlp", "grid_step": 0.005},
}


def spec_with(path: str, value, base=BASE) -> dict:
    """A copy of ``base`` with the dotted ``path`` set to ``value`` (``DELETE`` removes it)."""
    spec = copy.deepcopy(base)
    *parents, last = path.replace("[", ".").replace("]", "").split(".")
    node = spec
    for key in parents:
        node = node[int(key)] if key.isdigit() else node[key]
    key = int(last) if last.isdigit() else last
    if value is DELETE:
        del node[key]
    else:
        node[key] = value
    return spec


DELETE = object()


def test_base_spec_loads():
    p = load_problem(BASE)
    assert p.name == "base" and p.source is None
    assert p.com_path.waypoints[0].heading == pytest.approx(math.radians(5))
    assert p.com_path.waypoints[0].z is None
    assert p.solver == SolverOptions()
    assert p.gait.apex_velocity_at(5) == 1.0


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.stem for p in PROBLEMS])
def test_shipped_problem_loads_and_round_trips(path):
    p = load_problem(path)
    assert isinstance(p, Problem) and isinstance(p.terrain, Terrain)
    assert p.name == path.stem and p.source == str(path)
    again = load_problem(p.to_dict())
    assert again == p
    # The canonical mapping is plain data: it survives YAML text exactly.
    assert load_problem(yaml.safe_load(yaml.safe_dump(p.to_dict()))) == p


def test_shipped_problems_present():
    names = {p.stem for p in PROBLEMS}
    assert {"flat", "step_up", "step_down", "stairs", "gap", "slope", "rough", "paper_fig5a",
            "paper_fig5d", "infeasible_corridor"} <= names


def test_round_trip_every_field():
    spec = copy.deepcopy(BASE)
    spec["terrain"]["no_step"] = [[1.0, 1.1]]
    spec["robot"].update(leg_length=1.2, friction=0.7)
    spec["com_path"]["z_samples"] = 11
    spec["com_path"]["waypoints"][0]["heading"] = 12.345
    spec["gait"].update(apex_velocities=[1.0, 0.8], progress_weight=0.1, max_steps=30)
    spec["solver"].update(phase="perturbation", transition="polyfit", foot_search="grid",
                          perturbation_steps=500, path_search="family", ipopt_max_iter=50,
                          tie_break="nearest")
    p = load_problem(spec)
    d = p.to_dict()
    assert d["com_path"]["waypoints"][0]["heading"] == 12.345
    assert load_problem(d) == p
    assert p.gait.apex_velocity_at(0) == 1.0 and p.gait.apex_velocity_at(7) == 0.8


def test_generator_terrain_and_defaults():
    spec = spec_with("terrain", {"generator": "step", "x_range": [-1, 2], "at": 0.2,
                                 "rise": 0.15, "riser_width": 0.1})
    del spec["solver"], spec["name"]
    p = load_problem(spec)
    assert p.name == "problem" and p.terrain.height(1.0) == pytest.approx(0.15)
    assert p.solver == SolverOptions() and p.com_path.z_samples == 41


def test_yaml_exponent_floats_and_name_default(tmp_path):
    f = tmp_path / "expo.yaml"
    spec = spec_with("solver.grid_step", "GRID")
    del spec["name"]
    f.write_text(yaml.safe_dump(spec).replace("GRID", "5e-3"))
    p = load_problem(f)
    assert p.solver.grid_step == 0.005 and p.name == "expo"


# -- the mistakes table ---------------------------------------------------------------------
# (id, spec or builder, expected text in the message: the field path, or the file's role)

def _gen(**params):
    return spec_with("terrain", {"generator": "step", "x_range": [-1, 2], "at": 0.2,
                                 "rise": 0.15, **params})


MISTAKES = [
    ("missing-top-key", spec_with("gait", DELETE), "gait: missing"),
    ("unknown-top-key", spec_with("colour", "red"), "colour: unknown key"),
    ("unknown-robot-key", spec_with("robot.weight", 30), "robot.weight: unknown key"),
    ("unknown-gait-key", spec_with("gait.speed", 1.0), "gait.speed"),
    ("unknown-solver-key", spec_with("solver.method", "x"), "solver.method"),
    ("unknown-waypoint-key", spec_with("com_path.waypoints[0].y", 1.0),
     "com_path.waypoints[0].y"),
    ("missing-robot-key", spec_with("robot.step_length", DELETE), "robot.step_length"),
    ("missing-start-z", spec_with("com_path.start.z", DELETE), "com_path.start.z"),
    ("wrong-type-str", spec_with("gait.apex_velocity", "fast"), "gait.apex_velocity"),
    ("wrong-type-section", spec_with("robot", [1, 2]), "robot"),
    ("nan", spec_with("gait.goal_x", float("nan")), "gait.goal_x"),
    ("inf", spec_with("robot.leg_length", float("inf")), "robot.leg_length"),
    ("bool-as-number", spec_with("gait.apex_velocity", True), "gait.apex_velocity"),
    ("bool-as-int", spec_with("gait.max_steps", True), "gait.max_steps"),
    ("non-increasing-terrain-x", spec_with("terrain.points[2]", [0.1, 0.1]),
     "terrain.points[2]"),
    ("one-terrain-point", spec_with("terrain.points", [[0.0, 0.0]]), "terrain.points"),
    ("terrain-point-not-pair", spec_with("terrain.points[1]", [0.2]), "terrain.points[1]"),
    ("bad-no-step", spec_with("terrain.no_step", [[1.0, 0.5]]), "terrain.no_step[0]"),
    ("c-min-ge-c-max", spec_with("robot.com_offset", [1.2, 1.1]), "robot.com_offset"),
    ("negative-c-min", spec_with("robot.com_offset", [-0.1, 1.1]), "robot.com_offset"),
    ("step-min-ge-max", spec_with("robot.step_length", [0.4, 0.4]), "robot.step_length"),
    ("negative-friction", spec_with("robot.friction", -0.5), "robot.friction"),
    ("first-foot-outside-terrain", spec_with("gait.first_foot", -5.0), "gait.first_foot"),
    ("first-foot-in-no-step", spec_with("terrain.no_step", [[-0.7, -0.5]]), "gait.first_foot"),
    ("goal-le-first-foot", spec_with("gait.goal_x", -0.6), "gait.goal_x"),
    ("goal-beyond-path", spec_with("gait.goal_x", 1.9), "gait.goal_x"),
    ("start-outside-terrain", spec_with("com_path.start.x", -1.5), "com_path.start.x"),
    ("waypoint-x-not-increasing", spec_with("com_path.waypoints[1].x", 0.6),
     "com_path.waypoints[1].x"),
    ("no-waypoints", spec_with("com_path.waypoints", []), "com_path.waypoints"),
    ("waypoint-z-above-corridor", spec_with("com_path.waypoints[1].z", 1.4),
     "com_path.waypoints[1].z"),
    ("start-z-below-corridor", spec_with("com_path.start.z", 0.5), "com_path.start.z"),
    ("heading-90", spec_with("com_path.waypoints[0].heading", 90), "com_path.waypoints[0].heading"),
    ("heading-minus-95", spec_with("com_path.start.heading", -95), "com_path.start.heading"),
    ("bad-phase", spec_with("solver.phase", "rk4"), "solver.phase"),
    ("bad-transition", spec_with("solver.transition", "newton"), "solver.transition"),
    ("bad-foot-search", spec_with("solver.foot_search", "random"), "solver.foot_search"),
    ("bad-foot-solver", spec_with("solver.foot_solver", "bfgs"), "solver.foot_solver"),
    ("bad-tie-break", spec_with("solver.tie_break", "first"), "solver.tie_break"),
    ("grid-step-zero", spec_with("solver.grid_step", 0.0), "solver.grid_step"),
    ("few-perturbation-steps", spec_with("solver.perturbation_steps", 5),
     "solver.perturbation_steps"),
    ("z-samples-float", spec_with("com_path.z_samples", 4.5), "com_path.z_samples"),
    ("bad-apex-velocities", spec_with("gait.apex_velocities", [1.0, 0.0]),
     "gait.apex_velocities[1]"),
    ("negative-progress-weight", spec_with("gait.progress_weight", -1.0), "gait.progress_weight"),
    ("unknown-generator", spec_with("terrain", {"generator": "volcano", "x_range": [-1, 2]}),
     "terrain.generator"),
    ("unknown-generator-param", _gen(colour="red"), "terrain.colour"),
    ("missing-generator-param", spec_with("terrain", {"generator": "step", "x_range": [-1, 2]}),
     "terrain.at"),
    ("bad-generator-value", _gen(riser_width=-0.1), "terrain.riser_width"),
    ("empty-name", spec_with("name", ""), "name"),
]


@pytest.mark.parametrize("spec, expected", [m[1:] for m in MISTAKES],
                         ids=[m[0] for m in MISTAKES])
def test_spec_mistakes(spec, expected):
    with pytest.raises(SpecError) as info:
        load_problem(spec)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("<mapping>: ")
    assert expected in message
    assert info.value.field is not None and expected.startswith(info.value.field.split(":")[0])


def test_message_example_wording():
    with pytest.raises(SpecError) as info:
        load_problem(spec_with("robot.com_offset", [1.2, 1.1]))
    assert str(info.value) == ("<mapping>: robot.com_offset: c_min (1.2) must be < c_max (1.1); "
                               "swap or widen the corridor")


def test_corridor_miss_is_quantified():
    with pytest.raises(SpecError, match=r"above the CoM corridor .* by 0\.15 m"):
        load_problem(spec_with("com_path.waypoints[1].z", 1.40))


FILE_MISTAKES = [
    ("non-mapping", "- 1\n- 2\n", "not a mapping"),
    ("scalar", "hello\n", "not a mapping"),
    ("empty", "", "empty"),
    ("syntax-error", "robot: {com_offset: [0.85, 1.1]\ngait: [\n", "YAML syntax error at line"),
    ("tab-indent", "robot:\n\tcom_offset: 1\n", "YAML syntax error"),
    ("duplicate-key", "robot: {}\nrobot: {}\n", "duplicate key"),
    ("nan-yaml", yaml.safe_dump(spec_with("gait.goal_x", "NAN")).replace("NAN", ".nan"),
     "gait.goal_x"),
    ("inf-yaml", yaml.safe_dump(spec_with("gait.goal_x", "INF")).replace("INF", ".inf"),
     "gait.goal_x"),
    ("binary", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "not a YAML text file"),
    ("latin-1", "name: caf\xe9\n".encode("latin-1"), "not a YAML text file"),
]


@pytest.mark.parametrize("content, expected", [m[1:] for m in FILE_MISTAKES],
                         ids=[m[0] for m in FILE_MISTAKES])
def test_file_mistakes(tmp_path, content, expected):
    f = tmp_path / "bad.yaml"
    if isinstance(content, bytes):
        f.write_bytes(content)
    else:
        f.write_text(content)
    with pytest.raises(SpecError) as info:
        load_problem(str(f))
    message = str(info.value)
    assert "\n" not in message
    assert re.match(rf"{re.escape(str(f))}(:[0-9]+)?: ", message), message  # the field's line
    assert expected in message


def test_missing_file(tmp_path):
    with pytest.raises(SpecError, match="file not found") as info:
        load_problem(tmp_path / "nope.yaml")
    assert "\n" not in str(info.value) and "nope.yaml" in str(info.value)


def test_directory_and_oversized_file(tmp_path):
    with pytest.raises(SpecError, match="directory"):
        load_problem(tmp_path)
    big = tmp_path / "big.yaml"
    big.write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(SpecError, match="limit"):
        load_problem(big)


def test_not_a_path_or_mapping():
    with pytest.raises(SpecError):
        load_problem(42)


def test_foot_solver_default_choices_and_message():
    """``solver.foot_solver``: newton by default, ipopt the reference, anything else one line
    naming the field and the choices."""
    assert load_problem(spec_with("solver.grid_step", 0.005)).solver.foot_solver == "newton"
    p = load_problem(spec_with("solver.foot_solver", "ipopt"))
    assert p.solver.foot_solver == "ipopt" and load_problem(p.to_dict()) == p
    with pytest.raises(SpecError) as info:
        load_problem(spec_with("solver.foot_solver", "bfgs"))
    message = str(info.value)
    assert "\n" not in message and "solver.foot_solver" in message
    assert "unknown value 'bfgs'; choose one of: newton, ipopt" in message



def test_third_wave_keys_load_with_defaults_and_are_checked():
    plain = load_problem(BASE)
    assert plain.robot.mass == 30.0 and plain.robot.foot_radius == 0.0
    assert plain.gait.double_support == 0.1 and plain.notes == ()
    assert plain.gait.double_support_profile == "smoothstep"
    set_ = load_problem(spec_with("gait.double_support_profile", "linear",
                                  spec_with("robot.mass", 42.5)))
    assert set_.robot.mass == 42.5 and set_.gait.double_support_profile == "linear"
    for key, value, words in (("robot.mass", 0, "robot.mass"),
                              ("robot.foot_radius", -0.01, "robot.foot_radius"),
                              ("gait.double_support", -0.1, "gait.double_support"),
                              ("gait.double_support_profile", "cubic", "smoothstep")):
        with pytest.raises(SpecError, match=words):
            load_problem(spec_with(key, value))
