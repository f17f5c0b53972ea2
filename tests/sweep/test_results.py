"""results.csv as a journal: whole rows appended, a torn last row cut off, another sweep's file
refused, and results.parquet typed from the same rows."""

from __future__ import annotations

import pyarrow.parquet as pq
import pytest

from planner.errors import SpecError
from planner.sweep.results import FIELDS, ResultStore, decode_value, encode_value

COLUMNS = ("gait.apex_velocity", "solver.planner")


def row(i: int, status: str = "ok", **kw) -> dict:
    out = {"gait.apex_velocity": [0.7, 1.3] if i == 0 else 0.5 + i / 10,
           "solver.planner": "greedy", "status": status, "message": "", "steps": 3 + i,
           "total_cost": 1.0 / (i + 1), "length": 2.5, "mean_speed": 0.9, "seconds": 0.25,
           "verified": status == "ok", "plan": f"plans/{i}.json", "spec_hash": f"h{i}",
           "run_id": f"r{i}"}
    out.update(kw)
    return out


def test_rows_round_trip(tmp_path):
    store = ResultStore(tmp_path, COLUMNS)
    assert store.open() == {}
    rows = [row(0), row(1, "infeasible", message='a, "quoted"\nmessage', steps=None),
            row(2, "bad_input", total_cost=None, verified=None)]
    for r in rows:
        store.append(r)
    again = ResultStore(tmp_path, COLUMNS)
    found = again.open()
    assert list(found) == ["r0", "r1", "r2"]
    assert found["r0"]["gait.apex_velocity"] == [0.7, 1.3]
    assert found["r1"]["message"] == 'a, "quoted" message'       # kept to one line
    assert found["r1"]["steps"] is None and found["r2"]["total_cost"] is None
    assert found["r0"]["total_cost"] == 1.0 and found["r0"]["verified"] is True
    assert (tmp_path / "results.csv").read_text().splitlines()[0].split(",") == \
        list(COLUMNS + FIELDS)


def test_every_row_is_one_line(tmp_path):
    store = ResultStore(tmp_path, COLUMNS)
    store.open()
    store.append(row(0, "error", message="two\nlines", **{"solver.planner": "a\nb"}))
    text = (tmp_path / "results.csv").read_text()
    assert text.count("\n") == 2
    assert ResultStore(tmp_path, COLUMNS).open()["r0"]["solver.planner"] == "a\nb"


def test_torn_last_row_is_cut_off(tmp_path):
    store = ResultStore(tmp_path, COLUMNS)
    store.open()
    store.append(row(0))
    store.append(row(1))
    path = tmp_path / "results.csv"
    data = path.read_bytes()
    path.write_bytes(data[:-7])                     # killed in the middle of the last row
    again = ResultStore(tmp_path, COLUMNS)
    assert list(again.open()) == ["r0"]
    assert again.repaired > 0
    assert path.read_bytes().endswith(b"\n")
    again.append(row(1))
    assert list(ResultStore(tmp_path, COLUMNS).open()) == ["r0", "r1"]


def test_another_sweeps_results_refused(tmp_path):
    ResultStore(tmp_path, COLUMNS).open()
    with pytest.raises(SpecError, match="another sweep"):
        ResultStore(tmp_path, ("terrain.seed",)).open()


def test_malformed_middle_row_refused(tmp_path):
    store = ResultStore(tmp_path, COLUMNS)
    store.open()
    store.append(row(0))
    with open(tmp_path / "results.csv", "a") as fh:
        fh.write("1,2,3\n")
    with pytest.raises(SpecError, match="line 3 has 3 cells"):
        ResultStore(tmp_path, COLUMNS).open()


def test_drop_rewrites_without_the_rows(tmp_path):
    store = ResultStore(tmp_path, COLUMNS)
    store.open()
    for i in range(3):
        store.append(row(i, "error" if i == 1 else "ok"))
    store.drop({"r1"})
    assert list(ResultStore(tmp_path, COLUMNS).open()) == ["r0", "r2"]


def test_parquet_columns_are_typed(tmp_path):
    store = ResultStore(tmp_path, ("terrain.seed", "gait.apex_velocity", "solver.planner"))
    store.open()
    for i in range(3):
        r = row(i)
        r["terrain.seed"] = i
        r["gait.apex_velocity"] = [0.7, 1.3] if i == 2 else 1.0
        store.append(r)
    table = pq.read_table(store.write_parquet())
    schema = {f.name: str(f.type) for f in table.schema}
    assert schema["terrain.seed"] == "int64"
    assert schema["gait.apex_velocity"] == "string"       # numbers and a list: JSON texts
    assert schema["solver.planner"] == "string"
    assert schema["steps"] == "int64" and schema["total_cost"] == "double"
    assert schema["verified"] == "bool"
    assert table.column("gait.apex_velocity").to_pylist() == ["1.0", "1.0", "[0.7, 1.3]"]
    assert table.num_rows == 3


@pytest.mark.parametrize("value", [1.0, 3, True, None, [0.7, 1.3], {"a": 1}, "greedy", "x\ny"])
def test_value_cells_round_trip(value):
    assert decode_value(encode_value(value)) == value


def test_a_second_sweep_into_the_same_folder_is_refused(sweep_dir, tmp_path):
    from planner.sweep import run_sweep
    from planner.sweep.execute import _locked
    from planner.sweep.spec import load_sweep
    out = tmp_path / "out"
    out.mkdir()
    with _locked(out):
        with pytest.raises(SpecError, match="another planner sweep is writing"):
            run_sweep(load_sweep(sweep_dir / "sweep.yaml"), out, workers=1)
    assert not (out / "results.csv").exists()


def _finished(sweep, status="ok", digest=None):
    """A results folder's rows as if the sweep's first run had finished."""
    from planner.sweep.spec import run_spec, spec_hash
    run = next(iter(sweep.runs()))
    mapping, _ = run_spec(sweep, run)
    return {run.run_id: {**run.values, "status": status, "run_id": run.run_id,
                         "spec_hash": digest or spec_hash(mapping)}}


def test_pending_runs_skip_finished_and_redo_errors_on_request(sweep_dir):
    from planner.sweep.execute import pending_runs
    from planner.sweep.spec import load_sweep
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    assert pending_runs(sweep, {}).count == 4
    assert pending_runs(sweep, _finished(sweep)).count == 3
    errors = _finished(sweep, "error")
    assert pending_runs(sweep, errors).count == 3 and not pending_runs(sweep, errors).redo
    todo = pending_runs(sweep, errors, retry_errors=True)
    assert todo.count == 4 and todo.redo == set(errors)
    assert [r.run_id for r in todo.runs()] == [r.run_id for r in sweep.runs()]


def test_an_edited_base_is_refused_on_resume(sweep_dir):
    from planner.sweep.execute import pending_runs
    from planner.sweep.spec import load_sweep
    sweep = load_sweep(sweep_dir / "sweep.yaml")
    with pytest.raises(SpecError, match="another spec than the sweep file now gives"):
        pending_runs(sweep, _finished(sweep, digest="0123456789abcdef"))


def test_a_header_without_its_line_end_starts_afresh(tmp_path):
    (tmp_path / "results.csv").write_text("gait.apex_velocity,solver.pla")
    store = ResultStore(tmp_path, COLUMNS)
    assert store.open() == {} and store.repaired > 0
    assert (tmp_path / "results.csv").read_text().splitlines()[0].startswith(
        "gait.apex_velocity,solver.planner,status")


def test_a_byte_order_mark_is_read_past(tmp_path):
    store = ResultStore(tmp_path, COLUMNS)
    store.open()
    store.append(row(0))
    path = tmp_path / "results.csv"
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    assert list(ResultStore(tmp_path, COLUMNS).open()) == ["r0"]
