"""``planner verify PLAN.json``: 0 when the certificate holds, 3 when not (one line per broken
field), 2 for no plan (missing, not a regular file, too large, not JSON, not a plan object)."""

from __future__ import annotations

import copy
import dataclasses as dc
import json
import os
import threading
import time

import pytest

import planner
from planner.cli.main import main
from planner.cli.verify import MAX_PLAN_BYTES
from planner.problems import resolve_spec


def test_verify_exit_codes(shipped_plan, tmp_path, capsys):
    path = tmp_path / "plan.json"
    shipped_plan("flat").save(path)
    assert main(["verify", str(path)]) == 0
    capsys.readouterr()

    data = json.loads(path.read_text())
    data["footholds"][2][0] += 0.01
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    assert main(["verify", str(bad)]) == 3
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if "footholds[2]" in x)
    assert "must be <=" in line and str(bad) in line

    for target, content in (("missing.json", None), ("text.json", "not json {"),
                            ("array.json", "[1, 2]"), ("other.json", '{"a": 1}')):
        p = tmp_path / target
        if content is not None:
            p.write_text(content)
        assert main(["verify", str(p)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(p) in err and "Traceback" not in err


# -- hostile files and hostile plans ---------------------------------------------------------------


@pytest.fixture(scope="module")
def flat_doc() -> dict:
    """A greedy plan.json of a problem whose spec says greedy (solved in a fraction of a second)."""
    problem = planner.load_problem(resolve_spec("flat"))
    problem = dc.replace(problem, solver=dc.replace(problem.solver, planner="greedy",
                                                    foot_search="grid"))
    return json.loads(json.dumps(planner.solve(problem).to_dict()))


def _run(tmp_path, capsys, data, name="plan.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data))
    code = main(["verify", str(path)])
    return code, capsys.readouterr().err


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_verify_refuses_a_fifo(tmp_path, capsys):
    fifo = tmp_path / "plan.json"
    os.mkfifo(fifo)
    result = {}
    thread = threading.Thread(target=lambda: result.setdefault("code", main(["verify", str(fifo)])),
                              daemon=True)
    thread.start()
    thread.join(10.0)
    if thread.is_alive():          # unblock the reader before failing
        with open(fifo, "w"):
            pass
        thread.join(5.0)
        pytest.fail("planner verify blocked on a FIFO")
    assert result["code"] == 2
    err = capsys.readouterr().err
    assert "FIFO" in err and "Traceback" not in err


def test_verify_refuses_devices_and_huge_files(tmp_path, capsys):
    if os.path.exists("/dev/zero"):
        t = time.perf_counter()
        assert main(["verify", "/dev/zero"]) == 2
        assert time.perf_counter() - t < 5.0
        assert "not a regular file" in capsys.readouterr().err
    big = tmp_path / "big.json"
    with open(big, "wb") as fh:          # sparse: 300 MB on paper, nothing on the disk
        fh.truncate(300 * 1024 * 1024)
    assert os.path.getsize(big) > MAX_PLAN_BYTES
    t = time.perf_counter()
    assert main(["verify", str(big)]) == 2
    assert time.perf_counter() - t < 5.0
    err = capsys.readouterr().err
    assert "byte limit" in err and len(err.strip().splitlines()) == 1


def test_verify_huge_tangents_end_in_seconds(flat_doc, tmp_path, capsys):
    data = copy.deepcopy(flat_doc)
    data["com_path"]["segments"][0]["m0"] = [1e308, 1e308]
    t = time.perf_counter()
    code, err = _run(tmp_path, capsys, data)
    assert code == 3 and time.perf_counter() - t < 30.0
    assert "com_path.segments[0].m0" in err and "Traceback" not in err


def _set(path, value):
    def edit(d):
        *head, last = path
        for k in head:
            d = d[k]
        if value is KeyError:
            del d[last]
        else:
            d[last] = value
    return edit


# (edit, the fields the failure lines must name)
BROKEN = [
    (_set(["apex_velocity"], KeyError), ["apex_velocity"]),
    (_set(["steps", 1, "contact", "min_leg_clearance"], KeyError),
     ["steps[1].contact.min_leg_clearance"]),
    (_set(["com_path", "segments", 0], {}),
     [f"com_path.segments[0].{k}" for k in ("p0", "p1", "m0", "m1")]),
    (_set(["steps", 0, "landscape", "reason", 3], "bogus"), ["steps[0].landscape.reason[3]"]),
    (_set(["steps", 0, "landscape", "reason", 3], 1e30), ["steps[0].landscape.reason[3]"]),
    (_set(["steps", 3, "to"], [0.1, 0.2, 0.3]), ["steps[3].to"]),
    (_set(["steps", 2, "grid", "seconds"], "fast"), ["steps[2].grid.seconds"]),
    (_set(["steps", 2, "grid", "seconds"], KeyError), ["steps[2].grid.seconds"]),
    (_set(["com_path", "seconds"], "x"), ["com_path.seconds"]),
    (_set(["problem"], KeyError), ["problem"]),
    (_set(["steps", 2, "transition"], 5), ["steps[2].transition"]),
]


@pytest.mark.parametrize("edit, fields", BROKEN, ids=[", ".join(f) for _, f in BROKEN])
def test_verify_broken_fields_fail_the_certificate(flat_doc, tmp_path, capsys, edit, fields):
    data = copy.deepcopy(flat_doc)
    edit(data)
    code, err = _run(tmp_path, capsys, data)
    assert code == 3, err
    assert "Traceback" not in err and "Error" not in err
    lines = err.strip().splitlines()
    for f in fields:
        assert any(f"at {f}:" in line for line in lines), (f, lines)


def test_a_value_of_the_wrong_type_is_not_called_missing(flat_doc, tmp_path, capsys):
    """total_cost given as a string: the checks that read it say they could not compute, and
    the document check names it; an invalid spec's check says what is wrong with it."""
    data = copy.deepcopy(flat_doc)
    data["total_cost"] = str(data["total_cost"])
    code, err = _run(tmp_path, capsys, data)
    assert code == 3 and "missing (must" not in err
    assert any(line.endswith("not computed: a field it reads is missing or not of its type")
               for line in err.splitlines()), err
    data = copy.deepcopy(flat_doc)
    data["spec"]["gait"]["apex_velocity"] = -1
    code, err = _run(tmp_path, capsys, data)
    assert code == 3 and "spec at spec: not a valid problem" in err and "(must be" not in err


def test_verify_ignores_the_solve_budget(flat_doc, tmp_path, capsys):
    data = copy.deepcopy(flat_doc)
    data["spec"]["solver"]["work_budget"] = 0.01
    code, err = _run(tmp_path, capsys, data)
    assert code == 0, err
