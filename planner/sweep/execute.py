"""Running a sweep on Dask: an embedded ``LocalCluster`` (worker processes of one thread each)
by default, or an existing cluster by its scheduler's address.

CasADi solvers must not be shared across threads, so every worker is a process with one
thread; the planner's solver caches are per thread, so each worker builds an NLP once and
reuses it for every run it is given. The sweep's own process submits a bounded window of runs
(a few per worker, so that a million-run sweep does not flood the scheduler and a kill loses
only the runs in flight), writes each plan and row as its run finishes, and rewrites the
parquet file now and then and at the end.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import signal
import stat
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import SpecError
from ..results.io import write_atomic
from .progress import Progress
from .results import ResultStore, Row
from .run import Outcome, Task, execute, row_fields
from .spec import Run, Sweep, run_spec, spec_hash

try:
    import fcntl
except ImportError:                                  # pragma: no cover - not on POSIX
    fcntl = None

__all__ = ["SweepReport", "run_sweep", "pending_runs", "plan_file_problem", "Pending",
           "default_workers", "cluster_client"]

#: Runs submitted ahead per worker (enough to keep each busy while the client writes results).
AHEAD_PER_WORKER = 2
#: [s] between rewrites of results.parquet while the sweep runs (at least; and at least 20
#: times as long as the last rewrite took, so that a huge table does not slow the sweep).
PARQUET_EVERY = 30.0
#: [s] to wait for the first worker of an existing cluster.
WORKER_WAIT = 60.0


def default_workers() -> int:
    """One worker process per core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                      # not on Linux
        return max(1, os.cpu_count() or 1)


@dataclass
class SweepReport:
    """What a sweep invocation did."""

    sweep: Sweep
    out: Path
    rows: list[Row]                      # the rows of this sweep's runs in results.csv
    skipped: int                         # runs found finished and not run again
    ran: int                             # runs finished by this invocation
    workers: int                         # worker threads used (the most seen at once)
    wall: float = 0.0                    # [s] from the first submission to the last result
    startup: float = 0.0                 # [s] starting (or connecting to) the cluster
    run_seconds: float = 0.0             # [s] the runs' own times, summed (this invocation)
    repaired: int = 0                    # bytes of a torn last row cut off at the start
    torn_header: bool = False            # they were a torn header (no row was whole)
    other_rows: int = 0                  # rows in results.csv of runs no longer in the sweep
    interrupted: bool = False
    written: list[Path] = field(default_factory=list)

    @property
    def rate(self) -> float:
        """Runs per second of this invocation."""
        return self.ran / self.wall if self.wall > 0 else 0.0

    @property
    def utilisation(self) -> float:
        """Fraction of the workers' time spent inside runs (1 = no scheduling overhead)."""
        return self.run_seconds / (self.wall * self.workers) if self.wall > 0 else 0.0

    @property
    def overhead_per_run(self) -> float:
        """[s] of worker time per run outside the run itself (scheduling, transfer, the
        client's writing, idle workers at the end)."""
        if not self.ran:
            return 0.0
        return max(0.0, self.wall * self.workers - self.run_seconds) / self.ran


@dataclass(frozen=True)
class Pending:
    """The runs of a sweep still to do: ``count`` of them, :meth:`runs` yields them (lazily,
    in the sweep's order: a sweep may hold millions), ``redo`` the run ids whose ``error`` rows
    are to be dropped first (``--retry-errors``)."""

    sweep: Sweep
    finished: dict[str, Row]
    retry_errors: bool
    count: int
    redo: frozenset[str]

    def pending(self, run: Run) -> bool:
        row = self.finished.get(run.run_id)
        return row is None or run.run_id in self.redo or (
            self.retry_errors and row.get("status") == "error")

    def runs(self) -> Iterator[Run]:
        return (run for run in self.sweep.runs() if self.pending(run))


def plan_file_problem(out: Path, row: Row) -> str | None:
    """Why a finished row's plan file is not the one its run wrote (missing, not a regular
    file, empty, not JSON, or not the SHA-256 recorded in the row), or None when it is (or the
    row has no plan file: a run refused before planning)."""
    name = row.get("plan") or ""
    if not name:
        return None
    path = out / name
    try:
        if not stat.S_ISREG(os.lstat(path).st_mode):
            return f"{name} is not a regular file"
        data = path.read_bytes()
    except OSError as exc:
        return f"{name}: {exc.strerror or exc}"
    digest = row.get("plan_sha256") or ""
    if digest and hashlib.sha256(data).hexdigest() != digest:
        return f"{name} is not the file its run wrote (its SHA-256 differs)"
    try:
        json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return f"{name} is not JSON"
    return None


def pending_runs(sweep: Sweep, finished: dict[str, Row], retry_errors: bool = False,
                 out: Path | None = None) -> Pending:
    """The runs still to do. A finished row solved from another spec than the sweep now gives
    (its base file was edited) is refused: its results would no longer match the file. One
    row is compared per base and set of overridden keys (runs alike in both see an edit of the
    base alike). With ``out`` (the sweep's folder), a finished row whose plan file is missing,
    emptied, not JSON or not its recorded SHA-256 is done again (:func:`plan_file_problem`)."""
    count, redo, checked = 0, set(), set()
    for run in sweep.runs():
        row = finished.get(run.run_id)
        if row is None:
            count += 1
            continue
        if out is not None and plan_file_problem(out, row) is not None:
            count += 1
            redo.add(run.run_id)
            continue
        kind = (run.base, frozenset(run.overrides))
        if row.get("spec_hash") and kind not in checked:
            checked.add(kind)
            try:
                mapping, _ = run_spec(sweep, run)
            except SpecError:
                mapping = None
            if mapping is not None and spec_hash(mapping) != row["spec_hash"]:
                raise SpecError(f"run {run.run_id} ({_shown(run.values)}) was solved from "
                                "another spec than the sweep file now gives (was the base "
                                "spec edited?); give a new --out folder, or delete this one",
                                source=os.fspath(Path(sweep.source)))
        if retry_errors and row.get("status") == "error":
            count += 1
            redo.add(run.run_id)
    return Pending(sweep, finished, retry_errors, count, frozenset(redo))


def _shown(values: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in values.items())


@contextmanager
def cluster_client(workers: int | None = None, scheduler: str | None = None
                   ) -> Iterator[tuple[Any, int]]:
    """A Dask client and its number of workers: connected to ``scheduler`` (an address such
    as tcp://HOST:PORT), or to a new embedded LocalCluster of ``workers`` processes with one
    thread each (closed at the end)."""
    try:
        import dask  # noqa: PLC0415 - heavy; sweeps only
        from distributed import Client, LocalCluster  # noqa: PLC0415
    except ImportError as exc:                          # pragma: no cover - a dependency
        raise SpecError("Dask (distributed) is not installed; pip install "
                        "'dask[distributed]'", field="planner sweep") from exc
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=WORKER_WAIT)
        except (OSError, ValueError, TypeError) as exc:   # unreachable, or not an address
            raise SpecError(f"cannot reach a Dask scheduler at {scheduler!r} ({exc}); start "
                            "one with dask scheduler, or leave --scheduler out for a local "
                            "cluster", field="--scheduler") from exc
        try:
            try:
                client.wait_for_workers(1, timeout=WORKER_WAIT)
            except TimeoutError as exc:
                raise SpecError(f"no worker joined the scheduler at {scheduler!r} within "
                                f"{WORKER_WAIT:.0f} s; start some with dask worker "
                                f"{scheduler}", field="--scheduler") from exc
            yield client, max(1, sum(w.get("nthreads", 1) for w in
                                     client.scheduler_info()["workers"].values()))
        finally:
            client.close()
        return
    n = default_workers() if workers is None else workers
    # The HTTP server listens on any free port (two sweeps may run side by side).
    # Workers take their next runs ahead (no scheduler-side queue): no round trip per run.
    with _sigint_held(), dask.config.set({"distributed.scheduler.worker-saturation": "inf"}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL,
                               preload=["planner.sweep.worker_init"])
    try:
        client = Client(cluster)
        try:
            yield client, n
        finally:
            client.close()
    finally:
        cluster.close()


@contextmanager
def _sigint_held() -> Iterator[None]:
    """SIGINT held back while the embedded cluster starts (a Ctrl-C in the meantime is
    delivered as soon as the cluster is up, which is then closed at once); the workers ignore
    it (:mod:`planner.sweep.worker_init`): the sweep's own process handles it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _failed_outcome(status: str, message: str) -> Outcome:
    """A run that ended without running its task: an override that does not fit its base
    (bad_input), or a worker that failed it from outside (error: the worker process died, the
    task was lost)."""
    return Outcome(row_fields(status, message, None, ""), None)


def run_sweep(sweep: Sweep, out: str | os.PathLike, *, workers: int | None = None,
              scheduler: str | None = None, client: Any = None, retry_errors: bool = False,
              progress: Callable[[int, int], Progress | None] | None = None) -> SweepReport:
    """Run every run of ``sweep`` not yet in ``out``/results.csv; write rows, plans and
    results.parquet into ``out``.

    Parameters
    ----------
    workers, scheduler
        The embedded LocalCluster's worker processes (default: one per core), or the address
        of an existing Dask scheduler; ignored when ``client`` is given.
    client
        A ``distributed.Client`` of your own (its workers should have one thread each).
    retry_errors
        Run again the runs whose rows say ``error`` (their rows are replaced).
    progress
        ``progress(total, skipped)`` -> a :class:`~planner.sweep.progress.Progress` (or None)
        updated after each run.
    """
    out = Path(out)
    (out / "plans").mkdir(parents=True, exist_ok=True)
    with _locked(out):
        return _run_locked(sweep, out, workers, scheduler, client, retry_errors, progress)


@contextmanager
def _locked(out: Path) -> Iterator[None]:
    """Hold ``out/.lock`` (an advisory lock the system drops when the process ends, however):
    a second sweep writing into the same folder would duplicate rows, so it is refused."""
    if fcntl is None:                                # pragma: no cover - not on POSIX
        yield
        return
    with open(out / ".lock", "a+") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            raise SpecError("another planner sweep is writing into this folder; wait for it "
                            "or give another --out", source=os.fspath(out)) from exc
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _run_locked(sweep: Sweep, out: Path, workers, scheduler, client, retry_errors,
                progress) -> SweepReport:
    store = ResultStore(out, sweep.columns)
    finished = store.open()
    todo = pending_runs(sweep, finished, retry_errors, out)
    if todo.redo:
        store.drop(set(todo.redo))
    skipped = len(sweep) - todo.count
    report = SweepReport(sweep, out, store.rows, skipped, 0, 0, repaired=store.repaired,
                         torn_header=store.torn_header)
    bar = progress(len(sweep), skipped) if progress is not None else None
    try:
        if todo.count:
            started = time.perf_counter()
            if client is not None:
                report.workers = max(1, sum(client.nthreads().values()))
                _drive(sweep, todo, client, store, report, bar, started)
            else:
                with cluster_client(workers, scheduler) as (own, n):
                    report.workers = n
                    _drive(sweep, todo, own, store, report, bar, started)
    finally:                                # interrupted too: the parquet file holds every row
        ids = {run.run_id for run in sweep.runs()}
        report.rows = [r for r in store.rows if r["run_id"] in ids]
        report.other_rows = len(store.rows) - len(report.rows)
        parquet = store.write_parquet()
        report.written = [store.csv_path] + ([parquet] if parquet else [])
    return report


def _drive(sweep: Sweep, todo: Pending, client: Any, store: ResultStore,
           report: SweepReport, bar: Progress | None, started: float) -> None:
    from distributed import as_completed  # noqa: PLC0415 - heavy; sweeps only

    report.startup = time.perf_counter() - started
    queue = todo.runs()
    running: dict[str, tuple[Any, Run]] = {}
    done = as_completed()
    window = AHEAD_PER_WORKER * report.workers + 1
    last_parquet, parquet_wait = time.perf_counter(), PARQUET_EVERY
    last_count = time.perf_counter()

    def submit() -> bool:
        run = next(queue, None)
        if run is None:
            return False
        try:
            mapping, label = run_spec(sweep, run)
        except SpecError as exc:            # an override that does not fit this base
            record(run, _failed_outcome("bad_input", str(exc)))
            return True
        task = Task(run.run_id, mapping, label, run.values)
        future = client.submit(execute, task, key=f"planner-run-{run.run_id}", pure=False)
        running[future.key] = (future, run)
        done.add(future)
        return True

    def record(run: Run, outcome: Outcome) -> None:
        plan, digest = "", ""
        if outcome.plan_json is not None:
            plan = f"plans/{run.run_id}.json"
            write_atomic(store.out / plan, outcome.plan_json)
            digest = hashlib.sha256(outcome.plan_json.encode("utf-8")).hexdigest()
        row = {**run.values, **outcome.fields, "plan": plan, "plan_sha256": digest,
               "run_id": run.run_id}
        store.append(row)
        report.ran += 1
        report.run_seconds += outcome.fields.get("seconds") or 0.0
        if bar is not None:
            bar.update(row["status"])

    loop_started = time.perf_counter()
    if bar is not None:
        bar.restart()
    try:
        while len(running) < window and submit():
            pass
        for future in done:
            _, run = running.pop(future.key)
            try:
                outcome = future.result()
            except Exception as exc:        # noqa: BLE001 - a lost run is a row, not a crash
                outcome = _failed_outcome("error", f"{type(exc).__name__}: {exc}")
            record(run, outcome)
            if time.perf_counter() - last_count > 2.0:    # workers may join a cluster later
                last_count = time.perf_counter()
                report.workers = max(report.workers, sum(client.nthreads().values()))
                window = AHEAD_PER_WORKER * report.workers + 1
            while len(running) < window and submit():
                pass
            if time.perf_counter() - last_parquet > parquet_wait:
                began = time.perf_counter()
                store.write_parquet()
                last_parquet = time.perf_counter()
                parquet_wait = max(PARQUET_EVERY, 20.0 * (last_parquet - began))
    except BaseException:
        report.interrupted = True
        client.cancel([f for f, _ in running.values()])
        raise
    finally:
        report.wall = time.perf_counter() - loop_started
        if bar is not None:
            bar.show(final=True)
