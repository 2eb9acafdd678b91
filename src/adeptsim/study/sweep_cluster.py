"""The Dask side of a sweep: a client on a new local cluster or an existing scheduler, the
workers made ready (imports done, Ctrl-C left to the client) and cleaned up after.  Dask is
imported inside these functions only."""

from __future__ import annotations

from ..atomic import temporaries_of

import os
from pathlib import Path

from ..errors import AdeptError, InputError
from .runguard import children_ignore_interrupts, pid_alive


def _ignore_sigint() -> None:
    """On a local worker: Ctrl-C is the client's, and the closed connections of a cluster it
    stops are not reported (:func:`_quiet_closed_comms`)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _quiet_closed_comms()


def connect(workers: int | None, scheduler: str | None, timeout: float = 10.0):
    """A Dask client on a new local cluster (``workers`` processes, 1 thread each) or on the
    scheduler at ``scheduler``.  Returns ``(client, cluster or None)``; an unreachable scheduler
    raises :class:`InputError`."""
    import logging
    import warnings

    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            reason = " ".join(str(exc).split())[:160] or exc.__class__.__name__
            raise InputError("--scheduler", f"cannot reach a Dask scheduler at {scheduler} within "
                                            f"{timeout:g} s ({reason})") from None
        return client, None
    n = workers or os.cpu_count() or 1
    logging.getLogger("distributed").setLevel(logging.ERROR)
    client = cluster = None
    try:
        # So that a case on a worker costs what it costs in-process: no statistical profiler
        # (it samples the task's stack every 10 ms), and glibc's malloc left as it is: Dask sets
        # MALLOC_TRIM_THRESHOLD_ for its workers, which switches off glibc's dynamic mmap
        # threshold, so every numpy temporary is mapped and unmapped again (1.6 x the CPU time
        # of a simulate case here).  The worker's event loop wakes less often: its health tick
        # (every 20 ms), system monitor (500 ms, with host disk counters) and memory monitor
        # (100 ms) each take the GIL from the running case; together they held it about 4 %
        # of a case's time (py-spy --gil).  One malloc arena: the case runs in the worker's
        # executor thread, which glibc would give an arena of its own, made of 64 MB heaps
        # that are unmapped whenever one empties, so the kernel zeroes their pages again and
        # again (155 k page faults over the bench's 200 cases against 134 k with the main
        # arena, as the in-process run has it); a worker here has that one thread.
        no_overhead = {"distributed.worker.profile.enabled": False,
                       "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                       "distributed.nanny.pre-spawn-environ.MALLOC_ARENA_MAX": "1",
                       "distributed.admin.tick.interval": "1s",
                       "distributed.admin.system-monitor.interval": "2s",
                       "distributed.admin.system-monitor.disk": False,
                       "distributed.worker.memory.monitor-interval": "1s"}
        with warnings.catch_warnings(), dask.config.set(no_overhead), children_ignore_interrupts():
            # "Port 8787 is already in use ... on port N instead": the link printed says where
            warnings.filterwarnings("ignore", message="Port .* is already in use", category=UserWarning)
            # the workers are born with SIGINT blocked (their start-up never sees a Ctrl-C; the
            # client stops them in order); a Ctrl-C meanwhile is raised when the block ends
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, silence_logs=logging.ERROR)
            client = Client(cluster)
            client.run(_ignore_sigint)  # Ctrl-C is handled by the client, which stops the workers in order
    except KeyboardInterrupt:
        _close_quietly(client, cluster)
        raise
    except (OSError, RuntimeError, TimeoutError) as exc:
        _close_quietly(client, cluster)
        cause = exc.__cause__ or exc
        raise AdeptError(f"cannot start a local Dask cluster of {n} workers ({type(cause).__name__}: "
                         f"{' '.join(str(cause).split())[:160]})") from None
    return client, cluster


def _close_quietly(*things) -> None:
    """Close a client and cluster stopped during their start (Ctrl-C ignored meanwhile, the
    event loop's loggers silenced: its callbacks find the workers gone)."""
    import logging

    from .runguard import shielded

    for name in ("tornado", "tornado.application", "asyncio", "distributed"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    with shielded():
        for t in things:
            if t is not None:
                try:
                    t.close()
                except Exception:  # noqa: BLE001  stopping anyway
                    pass


def remove_worker_tmp(out_root: Path, pids: list[int], since: float | None = None) -> None:
    """Remove the temporary artefact files of stopped local workers (an interrupted write).
    ``since`` (a time, for a local cluster, which has stopped): also those written since then
    by a process that is gone (a worker that died, killed or crashed, and the one Dask started
    in its place); a live process's are left alone."""
    import re

    root = Path(out_root)
    if not root.is_dir():
        return
    for pid in pids:
        for tmp in temporaries_of(root, pid):
            _unlink(tmp)
    if since is None:
        return
    for tmp in root.rglob(".*.tmp-*"):
        m = re.search(r"\.tmp-(\d+)-", tmp.name)
        try:
            recent = tmp.stat().st_mtime >= since - 1.0
        except OSError:
            continue
        if m and recent and int(m.group(1)) != os.getpid() and not pid_alive(int(m.group(1))):
            _unlink(tmp)


def _unlink(path: Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass


def _closed_comm(exc: BaseException | None) -> bool:
    """Whether ``exc`` or an exception it came from is a closed connection of Dask or tornado."""
    seen = 0
    while exc is not None and seen < 10:
        if type(exc).__name__ in ("CommClosedError", "StreamClosedError"):
            return True
        exc, seen = exc.__cause__ or exc.__context__, seen + 1
    return False


def _quiet_closed_comms() -> None:
    """On a worker: drop the log records that carry a closed connection's traceback (e.g.
    "Failed to communicate with scheduler during heartbeat" while a Ctrl-C stops the cluster
    and the worker is still in a batch).  The sweep reports what it saw in its own lines, and
    a worker that really lost its scheduler is seen by the client too."""
    import logging

    class DropClosedComm(logging.Filter):
        def filter(self, record: logging.LogRecord) -> bool:
            return not (record.exc_info and _closed_comm(record.exc_info[1]))

    for handler in logging.getLogger("distributed").handlers:
        if not any(type(f).__name__ == "DropClosedComm" for f in handler.filters):
            handler.addFilter(DropClosedComm())


def preload(stage: str) -> int:
    """Import the API and the stage's modules on a worker before the first case arrives, so
    that no case pays the start-up (its wall time is its own); returns the worker's pid."""
    from .. import pipeline
    from . import evaluate  # noqa: F401

    _quiet_closed_comms()
    for name in (stage, *pipeline.upstream_of(stage)):
        pipeline.STAGES[name]
    return os.getpid()


def dashboard_note() -> str:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return " (not served: bokeh is not installed; `pip install bokeh` enables it)"
    return ""
