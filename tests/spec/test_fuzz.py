"""Property: whatever the spec, the outcome is a certified plan or a clear, typed refusal.

Random terrains (explicit points and every generator, rough ones with their seeds), robots
(corridors, step windows, leg length, friction), waypoints (free or fixed heights, headings),
apex velocities (one, or one per foothold) and solver options go through
``load_problem -> solve -> Plan.verify``. Allowed outcomes:

* a plan whose certificate says ``ok`` and whose plan.json has no NaN or infinity;
* a :class:`~planner.SpecError` with a one-line message;
* an :class:`~planner.InfeasibleError` with a non-empty reason (its partial plan, when there is
  one, still serialises).

Anything else (another exception, a NaN in plan.json, an "ok" plan its certificate rejects) is a
bug. The "ci" profile (default) runs a few examples per property; ``HYPOTHESIS_PROFILE=long``
runs many more::

    HYPOTHESIS_PROFILE=long pytest tests/spec/test_fuzz.py
"""

from __future__ import annotations

import copy
import json
import math
import os
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, example, given, settings
from hypothesis import strategies as st

from planner import InfeasibleError, SpecError, load_problem, solve

settings.register_profile("ci", max_examples=40, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.filter_too_much])
settings.register_profile("long", max_examples=3000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.filter_too_much])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

X_LO, X_HI = -1.3, 2.2        # terrain extent [m] used by the strategies


def _r(x: float) -> float:
    """Round to 4 decimals: readable shrunk examples, and YAML-like numbers."""
    return round(float(x), 4)


# -- terrains --------------------------------------------------------------------------------
@st.composite
def point_terrains(draw):
    n = draw(st.integers(2, 14))
    xs = np.linspace(X_LO, X_HI, n)
    jitter = draw(st.lists(st.floats(-0.4, 0.4), min_size=n, max_size=n))
    span = (X_HI - X_LO) / max(n - 1, 1)
    xs = [_r(x + (j * span if 0 < i < n - 1 else 0.0)) for i, (x, j) in enumerate(zip(xs, jitter))]
    zs = draw(st.lists(st.floats(-0.25, 0.25), min_size=n, max_size=n))
    out = {"points": [[x, _r(z)] for x, z in zip(xs, zs)]}
    if draw(st.booleans()) and n > 2:
        a = draw(st.floats(-0.5, 1.5))
        out["no_step"] = [[_r(a), _r(a + draw(st.floats(0.02, 0.3)))]]
    return out


def generated_terrains():
    rng = [X_LO, X_HI]
    return st.one_of(
        st.builds(lambda h: {"generator": "flat", "x_range": rng, "height": _r(h)},
                  st.floats(-0.5, 0.5)),
        st.builds(lambda at, rise, w: {"generator": "step", "x_range": rng, "at": _r(at),
                                       "rise": _r(rise), "riser_width": _r(w)},
                  st.floats(-0.6, 1.8), st.floats(-0.3, 0.3), st.sampled_from([0.0, 0.01, 0.1])),
        st.builds(lambda s, w, h: {"generator": "block", "x_range": rng, "start": _r(s),
                                   "width": _r(w), "height": _r(h)},
                  st.floats(-0.6, 1.2), st.floats(0.05, 0.8), st.floats(-0.2, 0.2)),
        st.builds(lambda s, rise, run, n: {"generator": "stairs", "x_range": rng, "start": _r(s),
                                           "rise": _r(rise), "run": _r(run), "count": n},
                  st.floats(-0.5, 1.0), st.floats(-0.15, 0.15), st.floats(0.1, 0.5),
                  st.integers(1, 4)),
        st.builds(lambda s, w: {"generator": "gap", "x_range": rng, "start": _r(s),
                                "width": _r(w)},
                  st.floats(-0.5, 1.5), st.floats(0.02, 0.4)),
        st.builds(lambda s, ln, a: {"generator": "slope", "x_range": rng, "start": _r(s),
                                    "end": _r(s + ln), "angle_deg": _r(a)},
                  st.floats(-0.6, 1.0), st.floats(0.1, 1.0), st.floats(-25, 25)),
        st.builds(lambda sp, amp, seed: {"generator": "rough", "x_range": rng,
                                         "spacing": _r(sp), "amplitude": _r(amp), "seed": seed},
                  st.floats(0.03, 0.4), st.floats(0.0, 0.08), st.integers(0, 2**31)),
    )


terrains = st.one_of(point_terrains(), generated_terrains())


# -- the rest of the spec ----------------------------------------------------------------------
@st.composite
def specs(draw):
    """A spec mapping; mostly valid and small, sometimes with values just outside the limits."""
    terrain = draw(terrains)
    c_min = draw(st.floats(0.3, 1.0))
    c_max = c_min + draw(st.floats(0.02, 0.5))
    s_min = draw(st.floats(0.0, 0.2))
    s_max = s_min + draw(st.floats(0.05, 0.4))
    robot = {"com_offset": [_r(c_min), _r(c_max)], "step_length": [_r(s_min), _r(s_max)]}
    if draw(st.booleans()):
        robot["leg_length"] = _r(c_max + draw(st.floats(-0.1, 0.6)))
    if draw(st.booleans()):
        robot["friction"] = _r(draw(st.floats(0.1, 1.5)))

    heading = st.one_of(st.floats(-45, 45), st.floats(-89.9, 89.9))
    start_x = draw(st.floats(-1.0, -0.6))
    n_wp = draw(st.integers(1, 3))
    end_x = start_x + draw(st.floats(0.5, 2.6))
    xs = sorted(draw(st.lists(st.floats(start_x + 0.05, end_x), min_size=n_wp - 1,
                              max_size=n_wp - 1)) + [end_x])
    # the start height: a fraction of the corridor (outside [0, 1]: outside it)
    frac = draw(st.one_of(st.floats(0.0, 1.0), st.floats(-0.3, 1.3)))
    start = {"x": _r(start_x), "z": frac, "heading": _r(draw(heading))}
    waypoints = []
    for x in xs:
        w = {"x": _r(x), "heading": _r(draw(heading))}
        if draw(st.booleans()):
            w["z"] = draw(st.floats(0.0, 1.0))       # a corridor fraction, resolved below
        waypoints.append(w)
    first_foot = start_x + draw(st.floats(0.0, 0.3))
    goal = first_foot + draw(st.floats(0.05, 0.9))
    gait = {"apex_velocity": _r(draw(st.floats(0.05, 5.0))), "first_foot": _r(first_foot),
            "goal_x": _r(min(goal, xs[-1])), "max_steps": draw(st.integers(1, 6))}
    if draw(st.booleans()):
        gait["apex_velocities"] = [_r(v) for v in draw(
            st.lists(st.floats(0.05, 5.0), min_size=1, max_size=4))]
    if draw(st.booleans()):
        gait["progress_weight"] = _r(draw(st.floats(0.0, 2.0)))
    solver = {"phase": draw(st.sampled_from(["exact", "perturbation"])),
              "transition": draw(st.sampled_from(["root", "polyfit"])),
              "foot_search": draw(st.sampled_from(["grid", "nlp"])),
              "grid_step": _r(draw(st.floats(0.005, 0.05))),
              "path_search": draw(st.sampled_from(["family", "nlp"])),
              "ipopt_max_iter": draw(st.integers(5, 100))}
    if solver["phase"] == "perturbation":
        solver["perturbation_steps"] = draw(st.integers(10, 400))
    spec = {"name": "fuzz", "terrain": terrain, "robot": robot,
            "com_path": {"start": start, "waypoints": waypoints,
                         "z_samples": draw(st.integers(3, 9))},
            "gait": gait, "solver": solver}
    return _resolve_heights(spec)


def _resolve_heights(spec: dict) -> dict:
    """Turn the corridor fractions drawn for z into heights [m] over the spec's terrain."""
    try:
        terrain = load_problem(_placeholder(spec)).terrain
    except SpecError:
        terrain = None
    c_min, c_max = spec["robot"]["com_offset"]
    for w in [spec["com_path"]["start"], *spec["com_path"]["waypoints"]]:
        if "z" in w:
            h = float(terrain.height(w["x"])) if terrain is not None else 0.0
            w["z"] = _r(h + c_min + w["z"] * (c_max - c_min))
    return spec


def _placeholder(spec: dict) -> dict:
    """The spec's terrain with a trivially valid robot, path and gait, to build the terrain."""
    x0, x1 = X_LO + 0.1, X_LO + 0.2
    return {"terrain": spec["terrain"],
            "robot": {"com_offset": [1e-3, 100.0], "step_length": [0.0, 1.0]},
            "com_path": {"start": {"x": x0, "z": 10.0, "heading": 0},
                         "waypoints": [{"x": x1, "heading": 0}]},
            "gait": {"apex_velocity": 1.0, "first_foot": x0, "goal_x": x1}}


# -- the property ------------------------------------------------------------------------------
def _finite_json(plan) -> dict:
    text = plan.to_json()                        # allow_nan=False: raises on NaN or infinity
    data = json.loads(text)
    assert plan.to_json(reproducible=True)       # the reproducible form serialises as well
    return data


def check_outcome(spec) -> str:
    """Run one spec through the pipeline; return 'ok', 'spec' or 'infeasible', or fail."""
    try:
        problem = load_problem(spec)
    except SpecError as exc:
        text = str(exc)
        assert text.strip() and "\n" not in text, repr(text)
        return "spec"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            plan = solve(problem)
        except SpecError as exc:
            # a spec the chosen planner cannot take (apex_velocities per foothold under dp or
            # nlp: a replanned plan's spec holds them, so the loader accepts them): one line
            # naming the field, as at load
            text = str(exc)
            assert text.strip() and "\n" not in text and exc.field, repr(text)
            assert exc.field.split(".")[0] in spec and exc.field in text, repr(text)
            return "spec"
        except InfeasibleError as exc:
            assert str(exc).strip(), "InfeasibleError without a reason"
            if exc.partial is not None:
                partial = exc.partial.verify()
                assert partial.status == "infeasible" and partial.message.strip()
                data = _finite_json(partial)
                assert data["status"] == "infeasible" and data["message"]
            return "infeasible"
    plan = plan.verify()
    failed = {k: c for k, c in plan.verification["checks"].items()
              if c["enforced"] and not c["ok"]}
    assert plan.status == "ok"
    assert plan.verification["ok"], f"'ok' plan fails its certificate: {failed}"
    data = _finite_json(plan)
    assert data["verification"]["ok"] is True
    return "ok"


def _flat_slow_walk(waypoint_x: float) -> dict:
    """Found by this test: at 0.0625 m/s the recorded transition times were 6e-6 s off."""
    return {"name": "fuzz",
            "terrain": {"generator": "flat", "x_range": [X_LO, X_HI], "height": 0.0},
            "robot": {"com_offset": [1.0, 1.5], "step_length": [0.0, 0.25]},
            "com_path": {"start": {"x": -1.0, "z": 1.0, "heading": 0.0},
                         "waypoints": [{"x": waypoint_x, "heading": 0.0}], "z_samples": 3},
            "gait": {"apex_velocity": 0.0625, "first_foot": -1.0, "goal_x": -0.75,
                     "max_steps": 1},
            "solver": {"phase": "exact", "transition": "root", "foot_search": "grid",
                       "grid_step": 0.0312, "path_search": "family", "ipopt_max_iter": 5}}


#: Found by this test: Ipopt's relaxed bound put the NLP foothold 1e-8 m inside a gap.
_NLP_IN_GAP = {
    "name": "fuzz", "terrain": {"generator": "gap", "x_range": [X_LO, X_HI], "start": 0.0,
                                "width": 0.25},
    "robot": {"com_offset": [1.0, 1.5], "step_length": [0.125, 0.375]},
    "com_path": {"start": {"x": -0.625, "z": 1.0, "heading": 0.0},
                 "waypoints": [{"x": 0.0, "heading": 0.0}, {"x": 1.0, "heading": 0.0},
                               {"x": 1.375, "heading": 1.0}], "z_samples": 3},
    "gait": {"apex_velocity": 1.0, "first_foot": -0.625, "goal_x": 0.125, "max_steps": 3},
    "solver": {"phase": "exact", "transition": "root", "foot_search": "nlp", "grid_step": 0.0312,
               "path_search": "family", "ipopt_max_iter": 5}}


#: Found by this test: apex velocities per foothold under the default (nlp) planner.
_PER_FOOTHOLD_UNDER_NLP = _flat_slow_walk(0.0) | {"gait": {
    "apex_velocity": 1.0, "first_foot": -1.0, "goal_x": -0.75, "max_steps": 1,
    "apex_velocities": [1.0, 2.0]}}


@pytest.mark.slow
@given(specs())
@example(_PER_FOOTHOLD_UNDER_NLP)
@example(_NLP_IN_GAP)
@example(_flat_slow_walk(0.0))
@example(_flat_slow_walk(1.0))
def test_any_spec_gives_a_certified_plan_or_a_clear_error(spec):
    event(check_outcome(spec))


@given(specs(), st.sampled_from(["terrain", "robot", "com_path", "gait", "solver"]),
       st.sampled_from([None, math.nan, math.inf, -1.0, 0, "x", [], {}, True, 1e300, 10**30]))
@example(_flat_slow_walk(0.0) | {"robot": {"com_offset": [1.0, 1.5], "step_length": [0.0, 0.25],
                                          "leg_length": 1.5, "friction": 1.0}},
         "robot", 1e300)      # found by this test: leg_length**2 overflowed (OverflowError)
def test_corrupted_spec_is_refused_or_planned(spec, section, junk):
    """One value of one section replaced by junk: refused with a SpecError, or still planned."""
    node = spec[section]
    keys = [k for k in node if k != "generator"]
    assume(keys)
    node[sorted(keys)[len(repr(junk)) % len(keys)]] = junk
    event(check_outcome(spec))


#: The specs these properties found bugs with (their explicit examples), run on their own so that
#: the quick test selection keeps them.
FOUND = {
    "nlp_foothold_in_gap": lambda: _NLP_IN_GAP,
    "slow_walk_waypoint_0": lambda: _flat_slow_walk(0.0),
    "slow_walk_waypoint_1": lambda: _flat_slow_walk(1.0),
    "leg_length_overflow": lambda: _flat_slow_walk(0.0) | {
        "robot": {"com_offset": [1.0, 1.5], "step_length": [0.0, 0.25], "leg_length": 1e300,
                  "friction": 1.0}},
}


@pytest.mark.parametrize("name", list(FOUND))
def test_specs_found_by_the_properties(name):
    assert check_outcome(copy.deepcopy(FOUND[name]())) in ("ok", "spec", "infeasible")


@pytest.mark.parametrize("spec", [
    # the minimal hand-written cases the strategies grow from: a flat walk, each solver option
    {"terrain": {"points": [[-1.0, 0.0], [2.0, 0.0]]},
     "robot": {"com_offset": [0.8, 1.1], "step_length": [0.1, 0.4]},
     "com_path": {"start": {"x": -0.8, "z": 0.95, "heading": 0},
                  "waypoints": [{"x": 0.5, "heading": 0}]},
     "gait": {"apex_velocity": 1.0, "first_foot": -0.6, "goal_x": -0.1, "max_steps": 4},
     "solver": {"phase": phase, "transition": tr, "foot_search": fs, "grid_step": 0.01}}
    for phase in ("exact", "perturbation") for tr in ("root", "polyfit")
    for fs in ("grid", "nlp")])
def test_seed_specs_are_certified(spec):
    assert check_outcome(spec) == "ok"
