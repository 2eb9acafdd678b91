"""Run a sweep on a Dask cluster: every case through the in-process API, results as they arrive.

Each case is evaluated by :func:`evaluate_case`, which calls
:func:`adeptsim.study.evaluate.evaluate` with ``write=True`` (so the case's artefacts land in
their usual folder under ``out_root``) and returns a plain row; a case that fails (bad
combination of values, a trajectory that leaves the workspace) comes back as a ``failed`` row
with its one-line message and the sweep goes on.  One Dask task evaluates a batch of
consecutive cases (:func:`evaluate_cases`), sized as the sweep goes so that a task takes about
:data:`BATCH_SECONDS` (:class:`Batches`): a task costs its worker a few milliseconds of messages
and event-loop work (submission, the result's report and transfer, its release), which a
0.1 s simulate case feels and a 0.5 s task does not.  A worker that dies has its running
batch re-run by Dask on the other workers (``distributed.scheduler.allowed-failures`` times;
the cases it had finished are found in the store and not computed again); a batch that
still fails (a case that kills its worker every time) is split into one task per case, so
that only the case at fault is recorded as failed, with Dask's message.

The cluster is a :class:`distributed.LocalCluster` of ``workers`` processes with one thread
each by default, or an existing one at ``scheduler`` (``dask scheduler`` / ``dask worker
ADDRESS``, as Dask documents).  At most a few tasks per worker thread are in flight, so a
sweep of any size keeps a small footprint on the client.

Resuming: a case whose row in the existing ``sweep.csv`` is ``ok``, with the same
``case_id`` (hash of the base case, the overrides, the stage and its options) and whose
artefact still carries the recorded input hash, is not evaluated again; nor is a case
without such a row whose artefact in its case folder is fresh (:func:`found_row`: its row is
rebuilt from the artefact, with no wall time).  On Ctrl-C the cases
not yet started are cancelled, the finished ones are in the table, and no partial artefact is
left (artefacts are written under a temporary name and renamed; the temporary files of the
local workers are removed when they are stopped).  Dask is imported only here, inside the
functions that need it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..errors import AdeptError
from .. import pipeline
from ..stages.registry import stage_options
from ..spec.sweep import Sweep, SweepCase, load_sweep
from .sweep_cluster import connect, dashboard_note, preload, remove_worker_tmp
from .runguard import folder_lock
from .sweep_table import SweepTable, check_writable, flatten, guard_table, read_rows, remove_dirs


@dataclass
class SweepSummary:
    total: int
    done: int = 0
    failed: int = 0
    skipped: int = 0
    interrupted: bool = False
    wall_time_s: float = 0.0
    #: of ``wall_time_s``: until the first case was submitted (cluster start, workers ready) and
    #: after the last result (table finished, cluster stopped)
    startup_s: float = 0.0
    teardown_s: float = 0.0
    table: Path | None = None
    h5: Path | None = None
    dashboard: str | None = None
    workers: int = 0
    failures: list[str] = field(default_factory=list)


def evaluate_case(case_data: dict, overrides: list[str], stage: str, options: dict, out_root: str,
                  evaluator: Callable | None = None) -> dict:
    """One case on a worker: the metrics, the artefact path and its input hash, or the error.

    The case folder's files are hard links to the store: a case that shares
    an upstream artefact (or its own: an ``ik`` sweep over the payload) with another case
    copies no bytes; the table records which case each row is.  ``evaluator`` replaces :func:`adeptsim.study.evaluate.evaluate` (same signature), for tests."""
    t0 = time.perf_counter()
    try:
        if evaluator is None:
            from .evaluate import evaluate as evaluator
        res = dict(evaluator(case_data, overrides=list(overrides), stage=stage, options=options or None,
                             write=True, out_root=out_root))
        art = res.pop("artifact", None)
        ih = artifact_identity(art, stage, options) if art else None
        return {"status": "ok", "error": "", "artifact": art, "identity": ih, "metrics": res,
                "wall_time_s": time.perf_counter() - t0}
    except AdeptError as exc:
        msg = str(exc)
    except Exception as exc:  # noqa: BLE001  a numerical failure of one case must not end the sweep
        msg = write_failure_text(exc, out_root) if isinstance(exc, OSError) else f"{type(exc).__name__}: {exc}"
    return {"status": "failed", "error": " ".join(msg.split()), "artifact": None, "identity": None,
            "metrics": {}, "wall_time_s": time.perf_counter() - t0}


def write_failure_text(exc: OSError, out_root: str) -> str:
    """The row's error for a failed write of the case's artefacts (a full disk): the file if
    the error names it, and the OS's reason."""
    from .runguard import write_failure

    return str(write_failure(exc.filename or f"an artefact under {out_root}", exc))


def evaluate_cases(case_data: dict, overrides: list[list[str]], stage: str, options: dict, out_root: str,
                   evaluator: Callable | None = None) -> list[dict]:
    """A batch of cases on a worker (one Dask task): :func:`evaluate_case` for each list of
    overrides, in order."""
    return [evaluate_case(case_data, o, stage, options, out_root, evaluator) for o in overrides]


#: Wall time [s] a task of the sweep aims at (a batch of cases): long against the few
#: milliseconds a task costs its worker, short enough for a fine progress bar and little
#: work redone when a worker dies.
BATCH_SECONDS = 0.5


class Batches:
    """How many cases the next task gets, from the cases' measured wall times (the automatic
    batching of joblib's ``batch_size="auto"``): one case a task until a time is known, then
    about ``seconds`` of work a task, at most ``max_cases``, and never more than a share
    ``1 / (2 x threads)`` of the cases not yet submitted, so that the last tasks are small and
    the threads finish together.  A batch ends where a group of cases that share their
    upstream artefacts ends, if one does between half and twice that size, so that one worker
    computes a group's upstream once."""

    def __init__(self, seconds: float = BATCH_SECONDS, max_cases: int = 32):
        self.seconds, self.max_cases = seconds, max_cases
        self.per_case: float | None = None

    def observe(self, wall_times: list[float | None]) -> None:
        """Fold a task's per-case wall times into the running estimate (weight 1/2 each task)."""
        times = [t for t in wall_times if t is not None]
        if times:
            mean = sum(times) / len(times)
            self.per_case = mean if self.per_case is None else 0.5 * (self.per_case + mean)

    def size(self, remaining: int, threads: int) -> int:
        """Cases for the next task, of ``remaining`` not yet submitted, before group ends."""
        if remaining <= 0:
            return 0
        if self.per_case is None:
            return 1
        n = int(self.seconds / max(self.per_case, 1e-6))
        return max(1, min(n, self.max_cases, remaining // (2 * max(threads, 1))))

    def end(self, start: int, left: list[int], threads: int) -> int:
        """Index after the next task's last case, for cases ``start:`` of an ordered list in
        which ``left[k]`` cases from the k-th on share its upstream (:func:`group_runs`)."""
        n = self.size(len(left) - start, threads)
        if n <= 1:
            return start + n
        ends, k = [], start
        while k < len(left) and k - start < 2 * n:
            k += left[k]  # the end of the group at k
            if n / 2 <= k - start <= 2 * n:
                ends.append(k)
        if not ends:
            return min(start + n, len(left))
        return min(ends, key=lambda e: (abs(e - start - n), e))


def group_runs(groups: list) -> list[int]:
    """``left[k]``: how many of ``groups[k:]`` from the first on are equal to ``groups[k]``."""
    left = [1] * len(groups)
    for k in range(len(groups) - 2, -1, -1):
        if groups[k] == groups[k + 1]:
            left[k] = left[k + 1] + 1
    return left


def _row(case: SweepCase, case_id: str, res: dict) -> dict:
    row: dict[str, Any] = {"case": case.index}
    row.update(case.keys)
    row.update(status=res["status"], error=res["error"], artifact=res["artifact"],
               wall_time_s=res["wall_time_s"], case_id=case_id, identity=res["identity"])
    metrics: dict = {}
    flatten("", res["metrics"], metrics)
    row.update({k: v for k, v in metrics.items() if k not in row})
    return row


def artifact_identity(path: str, stage: str, options: dict) -> str | None:
    """The identity (input hash) recorded in the artefact at ``path``, None if it is missing."""
    from ..artifacts import peek_identity

    return peek_identity(Path(path), stage_options(stage, options)[0])


def identity_of(sweep: Sweep, case: SweepCase) -> str | None:
    """The identity (input hash) the artefact of ``case`` has when it is fresh; None if the
    case does not validate."""
    from .evaluate import resolve_case

    try:
        c, _ = resolve_case(sweep.base_data, list(case.overrides))
        st, opts = stage_options(sweep.stage, sweep.options)
        return pipeline.identity(st, c, opts)
    except AdeptError:
        return None


def check_case(sweep: Sweep, case: SweepCase) -> tuple[str | None, tuple, tuple | None]:
    """``(message, group, resolved)`` for ``case``, checked on the client, cheaply: the
    one-line message if it does not validate (else None); the identities of the upstream
    artefacts its stage reads (path, profile, ik for simulate), by which the sweep orders its
    cases so that a batch shares them and computes them once; and ``(case, base)`` resolved
    (None if it does not validate)."""
    from .evaluate import resolve_case

    try:
        c, base = resolve_case(sweep.base_data, list(case.overrides))
        st, opts = stage_options(sweep.stage, sweep.options)
        return None, tuple(pipeline.identity(u, c) for u in pipeline.upstream_of(st, opts)), (c, base)
    except AdeptError as exc:
        return " ".join(str(exc).split()), (), None
    except Exception as exc:  # noqa: BLE001  a validator's own failure is this case's failure
        return f"{type(exc).__name__}: {' '.join(str(exc).split())}", (), None


def by_upstream(cases: list[SweepCase], groups: dict[int, tuple]) -> list[SweepCase]:
    """``cases`` with those of equal upstream identities together (groups in the order of their
    first case, cases in the sweep's order within a group)."""
    first: dict[tuple, int] = {}
    for pos, c in enumerate(cases):
        first.setdefault(groups[c.index], pos)
    return sorted(cases, key=lambda c: first[groups[c.index]])


def fresh_rows(sweep: Sweep, out_dir: Path, ids: dict[int, str]) -> list[dict]:
    """Rows of an earlier run of this sweep that need no new evaluation: ``ok``, the same
    ``case_id``, and an artefact that still holds the identity this case has now."""
    want = {ids[c.index]: c for c in sweep.cases}
    kept = []
    for r in read_rows(Path(out_dir) / "sweep.csv"):
        case = want.get(str(r.get("case_id")))
        if case is None or r.get("status") != "ok" or not r.get("artifact"):
            continue
        found = artifact_identity(str(r["artifact"]), sweep.stage, sweep.options)
        if found is None or found != r.get("identity") or found != identity_of(sweep, case):
            continue
        r["case"] = case.index
        kept.append(r)
    return kept


def found_row(sweep: Sweep, case: SweepCase, case_id: str, out_root: Path, resolved=None) -> dict | None:
    """The row of ``case`` from its artefact in its case folder under ``out_root``, if that
    artefact is fresh (it holds the identity the case has now): a case finished in an earlier
    run but not in the table (its batch was interrupted, or the table was removed, or it was
    run on its own with ``adeptsim STAGE BASE --set ...``) is not evaluated again.  None
    otherwise (no artefact, another identity, a case that does not validate).  ``resolved``:
    ``(case, base)`` as :func:`~adeptsim.study.evaluate.resolve_case` gives them, if known."""
    from ..artifacts import peek_result
    from .evaluate import resolve_case

    try:
        c, base = resolved or resolve_case(sweep.base_data, list(case.overrides))
        st, opts = stage_options(sweep.stage, sweep.options)
        path = pipeline.case_folder(c, Path(out_root), base) / pipeline.view_name(st, c, opts)
        if not path.is_file():
            return None
        ident = pipeline.identity(st, c, opts)
    except AdeptError:
        return None
    found = peek_result(path, st)
    if found is None or found[0] != ident:
        return None
    res = {"status": "ok", "error": "", "artifact": str(path), "identity": ident, "metrics": found[1],
           "wall_time_s": None}
    return _row(case, case_id, res)


def _failed(error: str) -> dict:
    return {"status": "failed", "error": error, "artifact": None, "identity": None, "metrics": {},
            "wall_time_s": None}


def read_sweep(path: str | Path) -> Sweep:
    """The sweep file at ``path``, read and expanded (:func:`adeptsim.spec.sweep.load_sweep`),
    its stage and options checked against the stages that exist."""
    return load_sweep(path, stage_options)


def run_sweep(sweep: Sweep, out_dir: Path, *, workers: int | None = None, scheduler: str | None = None,
              out_root: Path = Path("outputs"), resume: bool = True,
              progress: Callable[[SweepSummary, float], None] | None = None,
              log: Callable[[str], None] | None = None, evaluator: Callable | None = None,
              in_flight_per_thread: int = 4, connect_timeout: float = 10.0,
              batch_seconds: float = BATCH_SECONDS) -> SweepSummary:
    """Evaluate every case of ``sweep`` on a Dask cluster and write the table to ``out_dir``.

    ``progress(summary, rate)`` is called after each batch of cases; ``log`` gets the
    start-up lines (cluster, dashboard); ``batch_seconds``: the work a task aims at
    (:class:`Batches`).  Raises :class:`InputError` for an unwritable ``out_dir`` or an
    unreachable scheduler before anything is written.  Returns with ``interrupted`` set after
    Ctrl-C (the finished batches are in the table; the cases that a stopped batch had
    finished have their artefacts, from which the next run takes their rows)."""
    t0 = time.monotonic()
    out_dir = Path(out_dir)
    guard_table(out_dir)
    created = check_writable(out_dir)
    try:
        with folder_lock(out_dir, "sweep"):
            return _locked_sweep(sweep, out_dir, workers, scheduler, out_root, resume, progress, log, evaluator,
                                 in_flight_per_thread, connect_timeout, batch_seconds, t0)
    except BaseException:
        remove_dirs(created)  # those still empty: nothing was written
        raise


def _locked_sweep(sweep, out_dir, workers, scheduler, out_root, resume, progress, log, evaluator,
                  in_flight_per_thread, connect_timeout, batch_seconds, t0) -> SweepSummary:
    """:func:`run_sweep` in the output folder this run holds locked."""
    out_root = Path(out_root).resolve()
    summary = SweepSummary(total=len(sweep.cases), table=out_dir / "sweep.csv", h5=out_dir / "sweep.h5")
    ids = {c.index: c.case_id(sweep.base_data, sweep.stage, sweep.options) for c in sweep.cases}
    kept = fresh_rows(sweep, out_dir, ids) if resume else []
    done_ids = {r["case"] for r in kept}
    todo, invalid, groups = [], [], {}
    for c in sweep.cases:
        if c.index in done_ids:
            continue
        err, groups[c.index], resolved = check_case(sweep, c)
        found = found_row(sweep, c, ids[c.index], out_root, resolved) if resume and not err else None
        if found is not None:  # not in the table, but its artefact is fresh
            kept.append(found)
            continue
        (invalid if err else todo).append((c, err))
    todo = [c for c, _ in todo]
    client = cluster = None
    started = time.time()
    if todo:
        client, cluster = connect(workers, scheduler, connect_timeout)
    table = SweepTable(out_dir, sweep.key_names, attrs={
        "sweep_file": str(sweep.source), "base": sweep.base_label, "stage": sweep.stage,
        "n_cases": summary.total})
    summary.skipped = summary.done = len(kept)
    local_pids: list[int] = []
    futures: dict = {}
    try:
        table.start(kept)
        for case, err in invalid:  # a bad combination of values: recorded without a worker
            table.add(_row(case, ids[case.index], _failed(err)))
            summary.done += 1
            summary.failed += 1
            if len(summary.failures) < 20:
                summary.failures.append(f"case {case.index}: {err}")
        if log and kept:
            log(f"resuming: {len(kept)} cases already done with fresh artefacts, {len(todo)} to run")
        if client is not None:
            if cluster is not None:
                summary.dashboard = cluster.dashboard_link
            _run(sweep, todo, groups, ids, client, cluster, scheduler, table, summary, futures, out_root,
                 evaluator, in_flight_per_thread, progress, log, t0, local_pids, batch_seconds)
    except KeyboardInterrupt:
        summary.interrupted = True
        _quiet_teardown()
        for fut, _ in futures.values():
            fut.cancel()
    finally:
        t_end = time.monotonic()
        try:
            table.close()
        finally:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
            # a local cluster's: also those of its workers that died (and their replacements)
            remove_worker_tmp(out_root, local_pids, since=started if cluster is not None else None)
            summary.wall_time_s = time.monotonic() - t0
            summary.teardown_s = summary.wall_time_s - (t_end - t0)
    return summary


def _quiet_teardown() -> None:
    """After a Ctrl-C the cluster is stopped with cases in flight; callbacks of the event loop
    that find their worker gone log a traceback (tornado's "Exception in callback ...").  The
    sweep reports the interrupt in one line of its own, so the loop's loggers are silenced."""
    import logging

    for name in ("tornado", "tornado.application", "asyncio", "distributed"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def _run(sweep, todo, groups, ids, client, cluster, scheduler, table, summary, futures, out_root, evaluator,
         in_flight_per_thread, progress, log, t0, local_pids, batch_seconds=BATCH_SECONDS) -> None:
    """Submit the cases (a bounded window in flight) and record each result as it arrives."""
    from distributed import as_completed

    nthreads = sum(client.nthreads().values()) or 1
    summary.workers = len(client.nthreads())
    if log:
        plural = "es" if summary.workers != 1 else ""
        where = f"a local cluster of {summary.workers} worker process{plural}" if cluster is not None \
            else f"scheduler {scheduler} ({summary.workers} workers, {nthreads} threads)"
        log(f"sweep {sweep.name}: {len(todo)} cases of stage '{sweep.stage}' on {where}")
        if summary.dashboard:
            log(f"Dask dashboard: {summary.dashboard}" + dashboard_note())
    ready = client.run(preload, sweep.stage)  # the workers' imports, before the first case
    if cluster is not None:
        local_pids.extend(ready.values())  # their temporary files are removed after a Ctrl-C
    summary.startup_s = time.monotonic() - t0
    if nthreads > 1:
        # cases sharing their upstream together, so that a batch computes it once for all of
        # them.  One thread computes each upstream once anyway, and keeps the sweep's order:
        # in the order by group a process took 135 k page faults over the bench's 200 cases,
        # 80-87 k in the sweep's order (likely each group's upstream, kept in the cache,
        # allocated above the freed temporaries of the cases before it, so the heap grows again)
        todo = by_upstream(todo, groups)
    left = group_runs([groups[c.index] for c in todo])  # runs of equal upstream
    batches = Batches(batch_seconds)
    ac = as_completed()
    nxt = 0
    alone: list[SweepCase] = []  # the cases of a batch that failed as a task, one a task now

    def submit_next() -> None:
        nonlocal nxt
        if alone:
            batch = [alone.pop(0)]
        elif nxt < len(todo):
            end = batches.end(nxt, left, nthreads)
            batch, nxt = todo[nxt:end], end
        else:
            return
        first, last = batch[0].index, batch[-1].index
        fut = client.submit(evaluate_cases, sweep.base_data, [list(c.overrides) for c in batch], sweep.stage,
                            sweep.options, str(out_root), evaluator, pure=False,
                            key=f"adeptsim-cases-{first}-{last}-{ids[first][:8]}")
        futures[fut.key] = (fut, batch)
        ac.add(fut)

    for _ in range(max(2, in_flight_per_thread * nthreads)):
        submit_next()
    t_run, n_run = time.monotonic(), 0
    for fut in ac:
        _, batch = futures.pop(fut.key)
        try:
            results = fut.result()
        except Exception as exc:  # noqa: BLE001  KilledWorker after repeated worker deaths, etc.
            fut.release()
            if len(batch) > 1:  # find the case at fault: each case of the batch a task of its own
                alone.extend(batch)
                for _ in range(min(len(batch), max(1, in_flight_per_thread * nthreads - len(futures)))):
                    submit_next()
                continue
            results = [_failed(f"{type(exc).__name__}: {' '.join(str(exc).split())[:300]}")]
        fut.release()
        batches.observe([res["wall_time_s"] for res in results])
        for case, res in zip(batch, results):
            row = _row(case, ids[case.index], res)
            table.add(row)
            summary.done += 1
            n_run += 1
            if row["status"] != "ok":
                summary.failed += 1
                if len(summary.failures) < 20:
                    summary.failures.append(f"case {case.index}: {row['error']}")
        submit_next()
        if progress:
            progress(summary, n_run / max(time.monotonic() - t_run, 1e-9))
