"""Files written whole or not at all: a temporary file beside the target, then a rename."""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import stat
import tempfile
from pathlib import Path
from typing import Iterator


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_target(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; renamed onto ``path`` on success.

    On any exception (also :class:`KeyboardInterrupt`, and SIGTERM where the command line
    turns it into one) the temporary file is removed and ``path`` is left as it was, so a file
    is written whole or not at all. The file gets the usual permissions (0666 less the umask).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    refuse_irregular(path)
    tmp = None
    try:
        with _signals_held():       # a Ctrl-C or SIGTERM comes once ``tmp`` is known
            try:
                fd, name = tempfile.mkstemp(prefix=f".{path.stem}.",
                                            suffix=f".tmp{path.suffix}", dir=path.parent)
            except OSError as exc:  # named by the target, not by the hidden temporary file
                raise type(exc)(exc.errno, exc.strerror, os.fspath(path)) from exc
            tmp = Path(name)
        os.close(fd)
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        refuse_irregular(path)      # (put there while the file was written)
        os.replace(tmp, path)
    finally:
        if tmp is not None:
            tmp.unlink(missing_ok=True)


class NotRegularFile(OSError):
    """An output path that exists and is not a regular file (a device, a FIFO, a socket, a
    folder): never replaced."""


def _kind(mode: int) -> str:
    return ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else
            "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else
            "a socket" if stat.S_ISSOCK(mode) else "not a regular file")


def refuse_irregular(path: str | os.PathLike) -> None:
    """Raise :class:`NotRegularFile` naming ``path`` when it exists and is neither a regular
    file nor a symbolic link (a link is replaced itself, never followed)."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
        error = NotRegularFile(errno.EEXIST, f"it exists and is {_kind(mode)}, not a regular "
                               "file, and is never replaced", os.fspath(path))
        error.kind = _kind(mode)
        raise error


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM held back (delivered on leaving) in this thread, where supported."""
    held = {signal.SIGINT, signal.SIGTERM}
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def write_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all."""
    path = Path(path)
    with atomic_target(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
    return path
