"""What keeps a study (``optimize``, ``sweep``) whole under concurrent runs, Ctrl-C and a
failing disk: the lock of its output folder, the interrupts held back while processes start
or while the study is put in order, and the one-line message of a failed write.

* :func:`folder_lock`: one run at a time writes an output folder.  A second run on the same
  folder is refused at once, in one line naming the folder and the process that holds it
  (``fcntl.flock`` on a hidden lock file in the folder, removed when the run ends); waiting
  would leave a user staring at a silent command, and its outputs would be the first run's.
* :func:`creation_lock`: a blocking lock around the creation of a SQLite study database,
  so that runs sharing one ``--storage`` create its tables and the study exactly once.
* :func:`children_ignore_interrupts`: processes (``--jobs``, the Dask cluster's) started
  inside it are born with SIGINT blocked, so that a terminal's Ctrl-C (sent to the whole
  process group) reaches only this process, which stops them in order; a Ctrl-C that
  arrives meanwhile is delivered when the block ends.
* :func:`shielded`: the clean-up after an interrupt (failing the running trials, stopping
  the workers) runs with SIGINT ignored, so a second Ctrl-C cannot leave it half done.
* :func:`deferred`: a Ctrl-C during the block is held and raised when the block ends, so that
  it never lands inside a call of the study's storage (:mod:`.storage`).
* :func:`write_failure`: an :class:`ArtifactError` ``cannot write TARGET: reason`` for an
  OSError of the file system (a full disk; HDF5 files are made in memory, so a failed write
  is always one).
"""

from __future__ import annotations

import os
import re
import signal
import threading
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Iterator

from ..atomic import WriteError, lock_file, locked
from ..errors import ArtifactError, os_reason

#: Name of the lock file in an output folder.
LOCK_NAME = ".adeptsim.lock"


def _holder(path: Path) -> str:
    try:
        text = path.read_text().strip()
    except OSError:
        return ""
    return f" (pid {text})" if text.isdigit() else ""


@contextmanager
def folder_lock(folder: Path, what: str, hint: str = "") -> Iterator[Path]:
    """Hold the exclusive lock of ``folder`` (which must exist) for the block; raise
    :class:`ArtifactError` at once if another run holds it (:func:`adeptsim.atomic.lock_file`
    on :data:`LOCK_NAME` in the folder, which records this process's id and is removed at
    the end)."""
    path = Path(folder) / LOCK_NAME
    with ExitStack() as held:
        try:
            fd = held.enter_context(lock_file(path, wait=False))
        except BlockingIOError:
            raise ArtifactError(f"{folder}: another adeptsim {what} is writing this folder{_holder(path)}; "
                                f"wait for it to finish or give another --out{hint}") from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        yield path


@contextmanager
def creation_lock(url: str) -> Iterator[None]:
    """For a SQLite file URL, the exclusive (waiting) lock of the database file for the block
    (:func:`adeptsim.atomic.locked`: ``.<db>.lock`` beside it, removed after); other URLs:
    nothing (a database server serialises the creation itself)."""
    db = sqlite_file(url)
    if db is None or not db.parent.is_dir():
        yield
        return
    with locked(db):
        yield


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` of this machine is alive (another user's counts as alive)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process
        return True
    return True


def sqlite_file(url: str) -> Path | None:
    """The database file of a ``sqlite:///PATH`` URL (None for memory or another database)."""
    m = re.match(r"^sqlite(\+\w+)?:///(.+?)(\?.*)?$", url)
    if not m or m.group(2) in (":memory:", ""):
        return None
    return Path(m.group(2))


@contextmanager
def children_ignore_interrupts() -> Iterator[None]:
    """SIGINT blocked in this thread for the block: the threads and processes started in it
    inherit the block (and never see a Ctrl-C); one that arrives meanwhile is raised here as
    :class:`KeyboardInterrupt` when the block ends.

    The resource tracker of :mod:`multiprocessing` is started first: starting it later, inside
    the block, would unblock SIGINT in the thread that starts it (its ``SIG_UNBLOCK``), and the
    processes spawned from that thread would be born with SIGINT unblocked."""
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextmanager
def shielded() -> Iterator[None]:
    """SIGINT ignored for the block (main thread only; elsewhere nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class _Held:
    """The state of :func:`deferred` (main thread only): nesting depth, a Ctrl-C held."""

    depth = 0
    pending = False


def _hold(signum, frame) -> None:  # noqa: ARG001  a signal handler's signature
    _Held.pending = True


@contextmanager
def deferred() -> Iterator[None]:
    """A Ctrl-C during the block is held, and raised as the block ends (main thread only;
    elsewhere, or with SIGINT ignored, nothing changes).  Nested blocks hold it to the end of
    the outermost.

    Python raises :class:`KeyboardInterrupt` between any two bytecodes of the main thread,
    also inside a database driver's commit: a connection can then stay inside its
    transaction, holding SQLite's lock, while the clean-up commits through another one and
    waits on it for the whole busy timeout.  Held here, the interrupt comes before or after a
    call, never within it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if _Held.depth:
        _Held.depth += 1
        try:
            yield
        finally:
            _Held.depth -= 1
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous in (signal.SIG_IGN, None):
        yield
        return
    _Held.pending = False
    signal.signal(signal.SIGINT, _hold)
    _Held.depth = 1
    try:
        yield
    finally:
        _Held.depth = 0
        signal.signal(signal.SIGINT, previous)
        if _Held.pending:
            _Held.pending = False
            signal.raise_signal(signal.SIGINT)  # again, to the handler it was meant for


class WriteFailed(WriteError):
    """A write that failed (a full disk, a file size limit): ``cannot write TARGET: reason``
    (the store's :class:`~adeptsim.atomic.WriteError` with the whole line given)."""

    def __init__(self, message: str):
        ArtifactError.__init__(self, message)
        self.path, self.reason = None, message.rpartition(": ")[2]


def write_failure(target: Path, exc: OSError) -> WriteFailed:
    """``cannot write TARGET: reason`` (the OS error's text: "File too large", "No space left
    on device") for a failed write of ``target``."""
    return WriteFailed(f"cannot write {target}: {os_reason(exc)}")


@contextmanager
def writing(target: Path) -> Iterator[None]:
    """Turn a failed write of ``target`` in the block into :func:`write_failure` (a failure
    already reported as one, of a file inside ``target``, is named by ``target`` too)."""
    try:
        yield
    except WriteError as exc:  # the store's refusal, or one already reported for a file inside target
        raise WriteFailed(f"cannot write {target}: {exc.reason}") from None
    except OSError as exc:
        raise write_failure(target, exc) from None
