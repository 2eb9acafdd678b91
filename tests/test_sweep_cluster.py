"""A sweep through an existing Dask cluster: `dask scheduler` and two `dask worker ADDRESS`
processes on localhost (random free ports), as the README shows; stopped afterwards."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from adeptsim.study.sweep_table import read_rows

DASK = str(Path(sys.executable).with_name("dask"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def cluster(tmp_path):
    """Address of a scheduler with two single-thread workers, each a separate process."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)  # the workers import adeptsim as we do
    logs = [open(tmp_path / f"dask-{i}.log", "w") for i in range(3)]
    procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=logs[0], stderr=subprocess.STDOUT, env=env, cwd=tmp_path)]
    try:
        for i in (1, 2):
            procs.append(subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--nworkers", "1",
                                           "--host", "127.0.0.1", "--no-dashboard", "--name", f"w{i}"],
                                          stdout=logs[i], stderr=subprocess.STDOUT, env=env, cwd=tmp_path))
        from distributed import Client

        deadline = time.monotonic() + 120
        while True:
            try:
                with Client(address, timeout=5) as c:
                    c.wait_for_workers(2, timeout=max(1.0, deadline - time.monotonic()))
                break
            except (OSError, TimeoutError):
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for f in logs:
            f.close()


@pytest.mark.slow
def test_sweep_through_a_scheduler_and_two_workers(workdir, cluster):
    Path("s.yaml").write_text(yaml.safe_dump({"base": "cases/thesis/set2.yaml", "stage": "modal",
                                              "grid": {"payload": [0.0, 2.0, 4.0, 6.0]}}))
    res = subprocess.run([str(Path(sys.executable).with_name("adeptsim")), "sweep", "s.yaml", "--scheduler", cluster,
                          "--json"], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)})
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["workers"] == 2 and summary["ok"] == 4
    assert f"scheduler {cluster}" in res.stderr
    rows = read_rows(Path("outputs/s/sweep.csv"))
    f1 = [r["frequencies_hz_0_0"] for r in rows]
    assert len(rows) == 4 and all(Path(r["artifact"]).is_file() for r in rows)
    assert all(a > b for a, b in zip(f1, f1[1:]))  # a heavier tool lowers the first frequency


def test_a_workers_closed_connection_tracebacks_are_dropped_and_nothing_else():
    """After a Ctrl-C the scheduler may stop before a worker still in a batch: its heartbeat
    then logs a CommClosedError traceback, which the sweep's workers drop; other records pass."""
    import logging

    from adeptsim.study.sweep_cluster import _closed_comm, _quiet_closed_comms

    class CommClosedError(OSError):
        pass

    class StreamClosedError(OSError):
        pass

    try:
        try:
            raise StreamClosedError("Stream is closed")
        except StreamClosedError as inner:
            raise CommClosedError("in <TCP (closed)>") from inner
    except CommClosedError as exc:
        closed = exc
    assert _closed_comm(closed) and _closed_comm(closed.__cause__)
    assert not _closed_comm(ValueError("no")) and not _closed_comm(None)

    log = logging.getLogger("distributed")
    records = []

    class Keep(logging.Handler):
        def emit(self, record):
            records.append(record.getMessage())

    handler = Keep()
    log.addHandler(handler)
    try:
        _quiet_closed_comms()
        _quiet_closed_comms()  # once per handler
        assert sum(type(f).__name__ == "DropClosedComm" for f in handler.filters) == 1
        for msg, exc in (("heartbeat", closed), ("other", ValueError("a real error")), ("plain", None)):
            log.error(msg, exc_info=(type(exc), exc, exc.__traceback__) if exc else None)
    finally:
        log.removeHandler(handler)
    assert records == ["other", "plain"]


def _malloc_env():
    import os

    return {k: os.environ.get(k) for k in ("MALLOC_TRIM_THRESHOLD_", "MALLOC_ARENA_MAX")}


@pytest.mark.slow
def test_the_local_clusters_workers_run_with_glibcs_own_trimming_and_one_arena():
    """Dask's nanny would set MALLOC_TRIM_THRESHOLD_=65536 (every numpy temporary mapped and
    unmapped); the sweep's local workers have it unset and one malloc arena for their one thread."""
    from adeptsim.study.sweep_cluster import connect

    client, cluster = connect(1, None)
    try:
        assert list(client.run(_malloc_env).values()) == [{"MALLOC_TRIM_THRESHOLD_": None, "MALLOC_ARENA_MAX": "1"}]
        assert list(client.nthreads().values()) == [1]
    finally:
        client.close()
        cluster.close()
