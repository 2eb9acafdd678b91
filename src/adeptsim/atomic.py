"""Atomic writes: a file appears complete under its name, or not at all.

Every artefact, table, figure and report of adeptsim is written to a temporary file in the
target's folder and renamed onto the target (``os.replace``, atomic on POSIX): an interrupted
or failed write (Ctrl-C, a full disk) leaves the previous file, or none, never half of one.
The temporary name (:func:`temporary_name`) carries the process id and a random part, so
concurrent runs never share one, and the temporaries of a process that died can be found
(:func:`temporaries_of`).

A write the file system refuses (a full disk, a file-size limit, a read-only folder) raises
:class:`WriteError` (an :class:`~adeptsim.errors.ArtifactError`: one line, ``cannot write
<target>: <reason>``).  HDF5 files are made in memory and written with one plain write
(:func:`adeptsim.artifacts.h5_image`), so such a refusal is always an ``OSError``, never a
failure inside HDF5.  :func:`atomic_path` does that for its block; a writer that renames by
other means wraps its block in :func:`write_errors`.

:func:`locked` serialises the adeptsim runs that write one target: an ``fcntl.flock`` on a
hidden lock file beside it (``.<name>.lock``, :func:`lock_file`), removed when released.
"""

from __future__ import annotations

import fcntl
import os
import uuid
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Callable, Iterator

from .errors import ArtifactError, os_reason

__all__ = ["atomic_path", "write_text", "temporary_name", "temporaries_of", "WriteError", "write_errors",
           "locked", "lock_file", "lock_name"]


class WriteError(ArtifactError):
    """The file system refused to write ``path`` (``reason``: its words, e.g. "No space left
    on device", "File too large")."""

    def __init__(self, path: Path | str, reason: str):
        self.path, self.reason = Path(path), reason
        super().__init__(f"cannot write {path}: {reason}")


@contextmanager
def write_errors(target: str | Path) -> Iterator[None]:
    """Turn a failed write inside the block into :class:`WriteError` naming ``target``."""
    try:
        yield
    except WriteError:
        raise
    except OSError as exc:
        raise WriteError(target, os_reason(exc)) from None


def temporary_name(target: Path, suffix: str = "") -> Path:
    """A fresh temporary path beside ``target``: ``.<name>.tmp-<pid>-<random><suffix>``."""
    target = Path(target)
    return target.with_name(f".{target.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}{suffix}")


def temporaries_of(root: Path, pid: int):
    """The temporary files that process ``pid`` left below ``root`` (an interrupted write)."""
    return Path(root).rglob(f".*.tmp-{pid}-*")


def _unlink_quietly(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass


@contextmanager
def atomic_path(target: str | Path, suffix: str = "") -> Iterator[Path]:
    """A temporary path beside ``target`` to write to; renamed onto ``target`` when the block
    ends without an exception, removed in every case.  ``suffix`` keeps a file type that a
    writer infers from the name (``.png`` for matplotlib).  A write the file system refuses
    raises :class:`WriteError` naming ``target``."""
    target = Path(target)
    tmp = temporary_name(target, suffix)
    try:
        with write_errors(target):
            target.parent.mkdir(parents=True, exist_ok=True)
            yield tmp
            os.replace(tmp, target)
    finally:
        _unlink_quietly(tmp)


def write_text(target: str | Path, text: str) -> Path:
    """Write ``text`` to ``target`` atomically; returns ``target``."""
    target = Path(target)
    with atomic_path(target) as tmp:
        tmp.write_text(text)
    return target


# ---- one writer at a time --------------------------------------------------------------------


def lock_name(target: str | Path) -> Path:
    """The hidden lock file of ``target``: ``.<name>.lock`` beside it."""
    target = Path(target)
    return target.with_name(f".{target.name}.lock")


@contextmanager
def lock_file(path: str | Path, *, wait: bool = True, on_wait: Callable[[], None] | None = None) -> Iterator[int]:
    """Hold an exclusive ``fcntl.flock`` on the file ``path`` (created) for the block; yields
    its descriptor.  Busy: wait for it (``on_wait`` called once) or, with ``wait`` False, raise
    ``BlockingIOError`` at once.  The file is removed on release, before the unlock; a run that
    then holds the lock of a removed file takes the new one."""
    path = Path(path)
    waited = False
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if not wait:
                    raise
                if on_wait is not None and not waited:
                    on_wait()
                waited = True
                fcntl.flock(fd, fcntl.LOCK_EX)
            try:
                same = os.fstat(fd).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
        except BaseException:
            os.close(fd)
            raise
        if same:
            break
        os.close(fd)  # the holder before us removed that file: lock the current one
    try:
        yield fd
    finally:
        try:
            path.unlink()  # before the unlock: a waiter then sees a removed file and retries
        except OSError:  # gone already, or its folder no longer writable: the unlock still frees it
            pass
        os.close(fd)


@contextmanager
def locked(target: str | Path, on_wait: Callable[[], None] | None = None) -> Iterator[None]:
    """Hold the lock of ``target`` (:func:`lock_name`) for the block: another adeptsim run that
    asks for it waits (``on_wait`` is called once, when the lock is busy)."""
    lock = lock_name(target)
    with ExitStack() as held:
        with write_errors(lock):
            lock.parent.mkdir(parents=True, exist_ok=True)
            held.enter_context(lock_file(lock, on_wait=on_wait))
        yield
