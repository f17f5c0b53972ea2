"""Defects of planner sweep found in review: each test states what a sweep must do and fails
while the defect is there."""

from __future__ import annotations

import json
import os
import signal
import time

import pyarrow.parquet as pq
import pytest

from planner.cli.main import main
from planner.errors import SpecError
from planner.sweep.execute import pending_runs
from planner.sweep.results import FIELDS, ResultStore, decode_value, encode_value
from planner.sweep.spec import load_sweep, run_spec, spec_hash


def _finished(sweep) -> dict:
    """A finished ok row for every run of ``sweep``, with the spec hash it is solved from."""
    rows = {}
    for run in sweep.runs():
        mapping, _ = run_spec(sweep, run)
        rows[run.run_id] = {**run.values, "status": "ok", "spec_hash": spec_hash(mapping),
                            "run_id": run.run_id}
    return rows


def test_an_edited_base_is_refused_whatever_case_its_first_row_is(sweep_dir):
    # The two cases override different keys: the first case's row does not see the edit of
    # gait.apex_velocity, the second's was solved at the old value and is stale.
    (sweep_dir / "cases.yaml").write_text("base: base.yaml\ncases:\n"
                                          "  - {gait.apex_velocity: 0.8}\n"
                                          "  - {solver.planner: dp}\n")
    finished = _finished(load_sweep(sweep_dir / "cases.yaml"))
    base = sweep_dir / "base.yaml"
    base.write_text(base.read_text().replace("apex_velocity: 1.0", "apex_velocity: 1.3"))
    with pytest.raises(SpecError, match="another spec"):
        pending_runs(load_sweep(sweep_dir / "cases.yaml"), finished)


def test_a_huge_integer_value_does_not_break_the_parquet_file(tmp_path):
    # gait.apex_velocity: [1, 99999999999999999999999] gives an ok row and a bad_input row;
    # results.parquet must still be written (the column as texts, say), not an OverflowError
    # at the end of this and every later invocation.
    columns = ("gait.apex_velocity",)
    store = ResultStore(tmp_path, columns)
    store.open()
    for i, value in enumerate([1, 10 ** 23]):
        store.append({"gait.apex_velocity": value, "status": "ok", "message": "",
                      "run_id": f"r{i}", "spec_hash": f"h{i}"})
    path = store.write_parquet()
    assert path is not None and pq.read_table(path).num_rows == 2


@pytest.mark.parametrize("text", ["1", "1.0", "true", "null", "[1, 2]", "NaN"])
def test_a_text_value_keeps_its_type_through_results_csv(text):
    # solver.planner: ["1"] and gait.apex_velocity: [1] are different runs; their cells must
    # not read alike, and a resumed sweep must see the text it wrote (not a number).
    assert encode_value(text) != encode_value(json.loads(text))
    assert decode_value(encode_value(text)) == text


def test_resumed_parquet_keeps_a_text_column_a_text_column(sweep_dir):
    (sweep_dir / "texts.yaml").write_text("base: base.yaml\n"
                                          "vary: {solver.planner: ['1', '2']}\n")
    out = sweep_dir / "o"
    args = ["sweep", str(sweep_dir / "texts.yaml"), "--out", str(out), "--workers", "1",
            "--quiet", "--no-figures"]
    assert main(args) == 0
    first = pq.read_table(out / "results.parquet").schema.field("solver.planner").type
    assert main(args) == 0                        # nothing to run: rows read back from the csv
    again = pq.read_table(out / "results.parquet").schema.field("solver.planner").type
    assert str(first) == str(again) == "string"


@pytest.mark.parametrize("column, bad", [("steps", "twelve"), ("total_cost", "abc")])
def test_a_malformed_number_in_results_csv_is_bad_input(tmp_path, column, bad):
    columns = ("gait.apex_velocity",)
    store = ResultStore(tmp_path, columns)
    store.open()
    store.append({"gait.apex_velocity": 1.0, "status": "ok", "message": "", "steps": 4,
                  "total_cost": 0.5, "run_id": "r0", "spec_hash": "h0"})
    path = tmp_path / "results.csv"
    head, line = path.read_text().splitlines()
    cells = line.split(",")
    cells[1 + FIELDS.index(column)] = bad
    path.write_text(head + "\n" + ",".join(cells) + "\n")
    with pytest.raises(SpecError, match="line 2"):
        ResultStore(tmp_path, columns).open()


@pytest.mark.parametrize("address", ["foo", "http://127.0.0.1:8786", "tcp://127.0.0.1:x"])
def test_a_malformed_scheduler_address_is_bad_input(sweep_dir, capsys, address):
    status = main(["sweep", str(sweep_dir / "sweep.yaml"), "--out", str(sweep_dir / "o"),
                   "--scheduler", address, "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and "--scheduler" in err[-1] and "internal error" not in err[-1]


def test_ctrl_c_while_the_cluster_starts_interrupts(sweep_dir, capsys, monkeypatch):
    # A Ctrl-C that comes while the embedded cluster starts must end the sweep (interrupted,
    # exit 130), not be dropped so that the whole sweep runs.
    import distributed

    class StartingCluster:
        def __init__(self, *args, **kwargs):
            os.kill(os.getpid(), signal.SIGINT)   # the user presses Ctrl-C during the start
            time.sleep(0.2)

        def close(self):
            pass

    def started_anyway(*args, **kwargs):
        raise RuntimeError("the sweep went on after Ctrl-C")

    # the state a fresh process starts in, whatever tests ran before in this one
    from planner.cli import signals
    monkeypatch.setattr(signals, "_closing", type(signals._closing)())
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    monkeypatch.setattr(distributed, "LocalCluster", StartingCluster)
    monkeypatch.setattr(distributed, "Client", started_anyway)
    status = main(["sweep", str(sweep_dir / "sweep.yaml"), "--out", str(sweep_dir / "o"),
                   "--workers", "1", "--quiet", "--no-figures"])
    signal.signal(signal.SIGINT, previous)
    assert status == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "interrupted"
