"""The processes that draw figures, and the files they draw into; nothing here loads matplotlib.

Figures are drawn into temporary files beside their targets (:class:`Temporaries`, made before
any drawing process starts, so that whoever made them removes them all however the drawing
ends) and renamed onto the targets only once every one is drawn (:meth:`Temporaries.publish`).
The drawing processes are forked (:func:`fork`): Linux only, from a process whose only thread
runs Python code (:func:`can_fork`); a child leaves with ``os._exit``, never running the
parent's clean-up, and is stopped with SIGTERM (:func:`stop`), on which it undoes at once what
it registered (:func:`undo_on_stop`: its own children stopped, its temporary files removed).
"""

from __future__ import annotations

import contextlib
import gc
import os
import pickle
import signal
import struct
import sys
import tempfile
import threading
import time
import warnings
from functools import partial
from pathlib import Path

from ..results.io import _signals_held

#: Where a pickled object lies in a :class:`Channel`'s shared file: offset and length [bytes].
_PLACE = struct.Struct("=QQ")
#: One job index on a queue pipe (:func:`put_indices`, :func:`take_index`).
_INDEX = struct.Struct("=I")
#: Most job indices a queue pipe holds unread (its 64 KiB buffer: writing more would wait).
MAX_QUEUED = 65536 // _INDEX.size


def can_fork() -> bool:
    """Child processes can draw figures here: on Linux (os.fork is safe for matplotlib's Agg,
    which is not so on macOS), with only the main thread running Python code."""
    return (sys.platform.startswith("linux") and hasattr(os, "fork")
            and threading.active_count() == 1)


def cpus() -> int:
    """The CPUs this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


#: True in a drawing process (:func:`fork`): automatic garbage collection is off there, what it
#: inherited is frozen (never traversed: neither time nor copy-on-write copies for it), and the
#: garbage of each figure is collected once it is written (:func:`collect`). The collector's
#: passes over the whole heap were an eighth of drawing the plan figures.
_DRAWING = False
#: What this drawing process undoes when it is stopped, the latest first (its children stopped,
#: its temporary files removed): see :func:`fork`. Empty in a new child.
_UNDO: list = []
#: How long :func:`stop` waits for a stopped child before killing it [s].
STOP_WAIT = 10.0


def fork(body) -> int:
    """Fork a child that runs ``body()`` and exits with status 0 (1 if it raised); returns the
    child's process id.

    In the child SIGINT is ignored (a Ctrl-C reaches the parent, which stops its children) and
    SIGTERM stops it at once: what it registered with :func:`undo_on_stop` is undone, then it
    exits with status 1 (no exception is relied on, which a finaliser running at that moment
    would swallow). The two signals are held back across the fork, so that one sent to the
    child at once finds its handler in place."""
    for stream in (sys.stdout, sys.stderr):       # nothing buffered is written twice
        stream.flush()
    with warnings.catch_warnings(), _signals_held():
        # Python 3.12 warns of fork in a process with threads (numpy's BLAS pool): the child
        # only draws with matplotlib and leaves with os._exit, touching no other thread's state.
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
        if not pid:
            global _DRAWING
            _DRAWING = True
            gc.disable()
            gc.freeze()
            _UNDO.clear()
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, _stopped)
    if pid:
        return pid
    try:
        body()
        os._exit(0)
    finally:
        os._exit(1)      # failed: the parent draws its figures again, or fails too


def freeze() -> None:
    """In a drawing process, every object made by now is left to its end, never collected
    (the modules it loaded, the plan it was sent)."""
    if _DRAWING:
        gc.freeze()


def collect() -> None:
    """A figure is written: in a drawing process, its garbage is collected now."""
    if _DRAWING:
        gc.collect()


def _stopped(signum, frame):
    for undo in reversed(_UNDO):
        with contextlib.suppress(BaseException):
            undo()
    os._exit(1)


@contextlib.contextmanager
def undo_on_stop(undo):
    """Within the block, ``undo()`` runs if this drawing process is stopped (SIGTERM)."""
    _UNDO.append(undo)
    try:
        yield
    finally:
        with contextlib.suppress(ValueError):
            _UNDO.remove(undo)


def exit_status(pid: int) -> int:
    """Wait for the child ``pid``; its exit status."""
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])


def stop(pid: int) -> None:
    """Stop the child ``pid`` (SIGTERM: it removes its temporary files) and wait for it; one
    still running after :data:`STOP_WAIT` seconds is killed."""
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGTERM)
    deadline = time.monotonic() + STOP_WAIT
    with contextlib.suppress(ChildProcessError):
        while os.waitpid(pid, os.WNOHANG) == (0, 0):
            if time.monotonic() > deadline:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
                exit_status(pid)
                break
            time.sleep(0.002)


class Channel:
    """A forked child fed pickled objects through an unnamed temporary file (a pipe holds only
    64 KiB unread: the parent never waits for the child), told where each lies on a command pipe,
    and answering on a report pipe. The child runs ``serve(*args, store, commands, report,
    parents)``; ``parents``, the parent's pipe ends and ``others`` (other children's), it closes
    at once, so that each end is held by one process. A failed start leaves nothing open and
    raises."""

    def __init__(self, serve, *args, others=()) -> None:
        self.pid: int | None = None
        self._commands = self._results = None
        self._store = tempfile.TemporaryFile()
        self._offset = 0
        theirs = report = None
        try:
            theirs, self._commands = os.pipe()
            self._results, report = os.pipe()
            self.pid = fork(partial(serve, *args, self._store.fileno(), theirs, report,
                                    (self._commands, self._results, *others)))
        except BaseException:   # nothing left open: no pipe, no file, no process
            self.close()
            raise
        finally:
            for fd in (theirs, report):
                if fd is not None:
                    os.close(fd)

    def ends(self) -> tuple[int, ...]:
        """The pipe ends this process holds to the child: a process forked from this one later
        closes them (the child then sees the end of its commands once this one is gone)."""
        return tuple(fd for fd in (self._commands, self._results) if fd is not None)

    def send(self, obj) -> None:
        """``obj`` pickled to the child (:func:`receive` there)."""
        data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
        os.pwrite(self._store.fileno(), data, self._offset)
        os.write(self._commands, _PLACE.pack(self._offset, len(data)))
        self._offset += len(data)

    def answer(self) -> bytes | None:
        """The child's whole report once it ended, None unless it exited with status 0."""
        chunks = []
        while chunk := os.read(self._results, 65536):
            chunks.append(chunk)
        status, self.pid = exit_status(self.pid), None
        return b"".join(chunks) if status == 0 else None

    def close(self) -> None:
        """Stop the child, if it still runs, and close this side's pipes and file."""
        if self.pid is not None:
            stop(self.pid)
            self.pid = None
        for fd in (self._commands, self._results):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._commands = self._results = None
        self._store.close()


def receive(commands: int, store: int):
    """In a :class:`Channel`'s child: the next object sent; EOFError once the parent closed its
    end without sending one (it failed or stopped)."""
    header = b""
    while len(header) < _PLACE.size:
        chunk = os.read(commands, _PLACE.size - len(header))
        if not chunk:
            raise EOFError("nothing sent")
        header += chunk
    offset, length = _PLACE.unpack(header)
    data = b""
    while len(data) < length:
        chunk = os.pread(store, length - len(data), offset + len(data))
        if not chunk:
            raise EOFError("cut short")
        data += chunk
    return pickle.loads(data)


def put_indices(fd: int, indices) -> None:
    """Write the job ``indices`` (at most :data:`MAX_QUEUED`) to the pipe ``fd``."""
    os.write(fd, b"".join(_INDEX.pack(i) for i in indices))


def take_index(fd: int) -> int | None:
    """The next job index from the pipe ``fd`` (shared by processes that each take whole
    indices), or None once it is empty and closed."""
    data = os.read(fd, _INDEX.size)
    return _INDEX.unpack(data)[0] if data else None


def read_indices(fd: int) -> list[int]:
    """Every job index written to the pipe ``fd`` by now (its writers have exited)."""
    os.set_blocking(fd, False)
    data = b""
    with contextlib.suppress(BlockingIOError):
        while chunk := os.read(fd, 65536):
            data += chunk
    return [i for (i,) in _INDEX.iter_unpack(data[:len(data) - len(data) % _INDEX.size])]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class Temporaries:
    """A temporary file beside each of ``paths`` (``.NAME.XXXX.tmp.SUFFIX``, created now), to
    be drawn into by any process and renamed onto ``paths`` by :meth:`publish`.

    As a context manager: on leaving, every temporary file not published is removed (unless
    :meth:`release` handed them over to another process)."""

    def __init__(self, paths):
        self.paths = [Path(p) for p in paths]
        self.files: list[Path] = []
        _UNDO.append(self.remove)      # a drawing process stopped: removed (fork)
        try:
            for path in self.paths:
                path.parent.mkdir(parents=True, exist_ok=True)
                with _signals_held():   # a Ctrl-C or SIGTERM comes once the name is known
                    fd, name = tempfile.mkstemp(prefix=f".{path.stem}.",
                                                suffix=f".tmp{path.suffix}", dir=path.parent)
                    self.files.append(Path(name))
                os.close(fd)
        except BaseException:
            self.remove()
            raise

    @classmethod
    def adopt(cls, paths, files) -> "Temporaries":
        """The temporary files ``files`` another process made (and drew) for ``paths``."""
        temps = cls([])
        temps.paths, temps.files = [Path(p) for p in paths], [Path(f) for f in files]
        return temps

    def __enter__(self) -> "Temporaries":
        return self

    def __exit__(self, *exc) -> None:
        self.remove()

    def publish(self) -> list[Path]:
        """Rename every temporary file onto its path (with the usual permissions, 0666 less
        the umask), in order; returns the paths."""
        mode = 0o666 & ~_umask()
        for tmp, path in zip(self.files, self.paths):
            os.chmod(tmp, mode)
            os.replace(tmp, path)
        self.files = []
        self._forget()
        return self.paths

    def release(self) -> None:
        """Leave the temporary files to whoever publishes or removes them now."""
        self.files = []
        self._forget()

    def remove(self) -> None:
        """Remove the temporary files not published."""
        for tmp in self.files:
            tmp.unlink(missing_ok=True)
        self.files = []
        self._forget()

    def _forget(self) -> None:
        with contextlib.suppress(ValueError):
            _UNDO.remove(self.remove)
