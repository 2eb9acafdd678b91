"""``adeptsim optimize --workers N`` / ``--scheduler ADDRESS``: the trials of a study evaluated
as Dask futures, on the cluster a sweep uses (:func:`adeptsim.study.sweep_cluster.connect`).

Optuna's ask-and-tell interface: this process (the client) asks the study for a trial, samples
and validates its design (:meth:`Problem.suggest`, which prunes a design the case rejects),
submits :func:`trial_metrics` of the design's case data to the cluster, and tells the study
the objective values when the future has finished (:meth:`Problem.record`: the same user
attributes and constraint violations as a sequential run).  At most one trial per worker
thread is running at a time, so the sampler has seen every finished trial but those still
running when it draws the next design.

The study stays in its storage (SQLite by default), written by the client only.  Resuming is
unchanged: a run makes up the finished (complete or pruned) trials still missing to reach
``optimize.trials``; a trial interrupted by Ctrl-C (or by a failure other than a design that
cannot be evaluated) is marked FAIL and made up by the next run.  Like ``--jobs``, a parallel
study does not draw the same sequence of designs as the sequential default (which trial
finishes first decides what the sampler knows); each trial's values are those of an
in-process evaluation of its parameters (a test checks it).  Dask is imported only here.
"""

from __future__ import annotations

import uuid
import warnings
from typing import Callable

from ..errors import AdeptError
from .optimize import RUN_ATTR, best_feasible, finished, load_or_create, run_tag
from .runguard import shielded
from .optimize_problem import Problem


def trial_metrics(data: dict) -> dict:
    """On a worker: ``{"metrics": ...}`` of the design with case data ``data``
    (:func:`adeptsim.study.optimize_problem.design_metrics`, through the worker's in-process API
    and its cache), or ``{"error": message}`` for a design that cannot be evaluated (pruned)."""
    from . import optimize_problem  # looked up at call time: a test may replace design_metrics

    try:
        return {"metrics": optimize_problem.design_metrics(data)}
    except AdeptError as exc:
        return {"error": str(exc)}


def run_trials_on_cluster(case, storage, name: str, client, *,
                          progress: Callable[[int, int, float | None], None] | None = None,
                          tag: str | None = None) -> None:
    """Run trials of study ``name`` on the Dask ``client``'s cluster until ``optimize.trials``
    are finished (complete or pruned), counting those of earlier runs; each trial records
    ``tag`` (:data:`~.optimize.RUN_ATTR`)."""
    import optuna
    from distributed import as_completed
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    total = case.optimize.trials
    study = load_or_create(case, storage, name)
    remaining = total - finished(study)
    if remaining <= 0:
        return
    problem = Problem.of(case)
    window = max(1, sum(client.nthreads().values()))
    running: dict[str, tuple] = {}
    pending = as_completed()
    launched = 0
    run_id = uuid.uuid4().hex[:8]
    tag = tag or run_tag()

    def report() -> None:
        if progress is not None:
            progress(finished(study), total, best_feasible(study))

    def launch() -> None:
        nonlocal launched
        launched += 1
        with warnings.catch_warnings():  # the storage's heartbeat serves --jobs; ask/tell runs one client
            warnings.filterwarnings("ignore", message="Heartbeat of storage", category=UserWarning)
            trial = study.ask()
        trial.set_user_attr(RUN_ATTR, tag)
        try:
            data = problem.suggest(trial)
        except optuna.TrialPruned:
            study.tell(trial, state=TrialState.PRUNED)
            report()
            return
        fut = client.submit(trial_metrics, data, pure=False, key=f"adeptsim-trial-{trial.number}-{run_id}")
        running[fut.key] = (fut, trial)
        pending.add(fut)

    def fill() -> None:
        while launched < remaining and len(running) < window:
            launch()

    if progress is not None:
        progress(total - remaining, total, best_feasible(study))
    try:
        fill()
        for fut in pending:
            _, trial = running.pop(fut.key)
            try:
                res = fut.result()
            except Exception as exc:  # a numerical failure, or a worker that died every retry
                study.tell(trial, state=TrialState.FAIL)
                if isinstance(exc, AdeptError):
                    raise
                raise AdeptError(f"trial {trial.number} failed on the cluster ({type(exc).__name__}: "
                                 f"{' '.join(str(exc).split())[:200]}); run the same command to resume") from None
            finally:
                fut.release()
            if "error" in res:
                try:
                    problem.prune(trial, res["error"])
                except optuna.TrialPruned:
                    study.tell(trial, state=TrialState.PRUNED)
            else:
                study.tell(trial, problem.record(trial, res["metrics"]))
            report()
            fill()
    finally:  # Ctrl-C or a failure: the running trials are FAIL (made up by the next run); one
        # asked but not yet submitted is failed by the caller (optimize_run._fail_this_run)
        with shielded():
            for fut, trial in running.values():
                fut.cancel()
                study.tell(trial, state=TrialState.FAIL, skip_if_finished=True)
