"""``adeptsim optimize``: the durable Optuna study of the design problem
(:mod:`.optimize_problem`), its storage, its trials and the processes that run them.

The study lives in an Optuna storage (SQLite by default).  It is named after the case and
stamped with the identity of the problem (base case, space, objectives, constraints); a
storage whose study of that name has another identity is refused before anything is written.
Running the same command again resumes: only the trials still missing to reach
``optimize.trials`` finished (complete or pruned) trials are run.

The process that creates the study enqueues the start trial (:func:`enqueue_start`; the
creation in the storage is atomic), so a resumed study, the other ``--jobs`` processes and a
cluster client never add it again; a start trial interrupted before it finished is enqueued
once more by the next run (:func:`ensure_start`).

Creating a SQLite storage and its study happens under a file lock beside the database
(:func:`~.runguard.creation_lock`), so that concurrent runs on one new database create its
tables and the study exactly once.  Every trial records the run that started it
(:data:`RUN_ATTR`, ``host:pid`` of the command's process); a trial left RUNNING by a run that
ended (Ctrl-C, a killed process) is failed by :func:`fail_running` (on interrupt) and
:func:`fail_stale` (when the next run opens the study), so that a study never keeps a
RUNNING trial nobody runs.
"""

from __future__ import annotations

import copy
import os
import socket
from typing import Callable

from ..errors import InputError
from ..spec import Case
from .optimize_problem import START_LAW, Problem, constraint_names, problem_identity, start_params
from .runguard import children_ignore_interrupts, creation_lock, pid_alive

#: User attribute of a trial: the run (``host:pid`` of the command's process) that started it.
RUN_ATTR = "run"


def run_tag() -> str:
    """This process's :data:`RUN_ATTR` value."""
    return f"{socket.gethostname()}:{os.getpid()}"

def make_sampler(case, worker: int = 0):
    """TPE for one objective, NSGA-II for several (``optimize.sampler``), seeded; worker ``i``
    of a ``--jobs`` run gets seed + i so that the processes do not draw the same designs."""
    import warnings

    import optuna

    opt = case.optimize
    kind = opt.sampler
    if kind == "auto":
        kind = "tpe" if len(opt.objectives) == 1 else "nsga2"
    seed = opt.seed + worker
    if kind == "tpe":
        # multivariate + group: the conditional space (keys that apply to some choices only)
        # is modelled per group of co-occurring keys instead of key by key
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(10, max(5, opt.trials // 10)),
                                              multivariate=True, group=True)
    if kind == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed,
                                             population_size=min(40, max(8, opt.trials // 8)))
    return optuna.samplers.RandomSampler(seed=seed)


def open_storage(url: str, create: bool = True):
    """An Optuna RDB storage for ``url``; :class:`InputError` (``--storage``) if it cannot be opened.

    ``create`` False: the tables exist and were checked (a ``--jobs`` process, started after
    the command's process opened the storage).  Such a process then reads no schema while
    the command's process writes its first trials: on SQLite, that reading and a commit could
    wait for each other for the whole busy timeout."""
    import warnings

    import optuna

    from .storage import InterruptSafeRDBStorage

    sqlite = url.startswith("sqlite")
    kwargs = {"connect_args": {"timeout": 120}} if sqlite else {}
    try:
        with warnings.catch_warnings(), creation_lock(url if create else ""):  # concurrent runs create the tables once
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            storage = InterruptSafeRDBStorage(url, engine_kwargs=kwargs, heartbeat_interval=30, grace_period=120,
                                              skip_table_creation=not create,
                                              skip_compatibility_check=not create)
    except Exception as exc:  # sqlalchemy/driver errors of every kind: a user's URL
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        raise InputError("--storage", f"cannot open storage '{url}' ({exc.__class__.__name__}: {first[:160]})") from None
    if sqlite:
        _sqlite_pragmas(storage.engine)
    return storage


def _sqlite_pragmas(engine) -> None:
    """Commits without a full fsync each (``synchronous=NORMAL``): a trial writes a dozen small
    rows, and on a busy disk a synced commit costs tens of ms.  The journal mode is left as it
    is (a rollback journal), so that a database this command only reads stays byte for byte
    the same."""
    from sqlalchemy import event

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_conn, _record):  # every new connection of the pool
        cur = dbapi_conn.cursor()
        cur.execute("PRAGMA synchronous=NORMAL")
        cur.close()

    engine.dispose()  # the connections opened while creating the tables get the pragma too


def check_study(storage, name: str, fp: str, url: str) -> bool:
    """True if study ``name`` exists in ``storage`` with the problem identity ``fp``, False if absent;
    :class:`InputError` if it exists with another problem (nothing is written)."""
    with creation_lock(getattr(storage, "url", "")):  # a study being created has its identity
        try:
            sid = storage.get_study_id_from_name(name)
        except KeyError:
            return False
        attrs = storage.get_study_user_attrs(sid)
    found = attrs.get("identity", attrs.get("fingerprint"))  # "fingerprint": a study of an older adeptsim
    if found != fp:
        raise InputError("--storage", f"{url}: study '{name}' was created with another problem "
                                      f"(identity {found}, this case {fp}: the space, "
                                      f"objectives, constraints or base case differ); give another --storage or --study")
    return True


#: User attribute of the start trial (its value says what it is).
START_ATTR = "start"


def open_study(case, storage, name: str, worker: int = 0):
    """Study ``name`` of ``case`` in ``storage``, created if absent; returns (study, created).
    The creator (creation is atomic in the storage: of several processes exactly one creates)
    stamps the problem identity and enqueues the start trial (:func:`enqueue_start`)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    opt = case.optimize
    sampler = make_sampler(case, worker)
    with creation_lock(getattr(storage, "url", "")):  # the study, its identity and start trial at once
        try:
            study = optuna.create_study(study_name=name, storage=storage, sampler=sampler,
                                        directions=["minimize"] * len(opt.objectives))
            created = True
        except optuna.exceptions.DuplicatedStudyError:
            study = optuna.load_study(study_name=name, storage=storage, sampler=sampler)
            created = False
        if "identity" not in study.user_attrs and "fingerprint" not in study.user_attrs:
            study.set_user_attr("identity", problem_identity(case))
            study.set_user_attr("objectives", list(opt.objectives))
            study.set_user_attr("constraints", constraint_names(opt.constraints))
        if created:
            enqueue_start(study, case)
    return study, created


def load_or_create(case, storage, name: str, worker: int = 0):
    return open_study(case, storage, name, worker)[0]


def enqueue_start(study, case) -> list[str]:
    """Enqueue the start trial (:func:`start_params`) on ``study``; returns the notes (what was
    clipped, or why no trial was enqueued), also kept in the study's ``start_notes``."""
    params, notes = start_params(case)
    if params is not None:
        study.enqueue_trial(params, user_attrs={START_ATTR: f"{START_LAW} on the base case's path"})
    study.set_user_attr("start_notes", notes if params is not None else ["no start trial: " + n for n in notes])
    return notes


def ensure_start(study, case) -> bool:
    """On a study that exists: enqueue the start trial again if it was made and every copy of it
    ended FAIL (interrupted); True if it did.  Call it from one process only (the command's)."""
    from optuna.trial import TrialState

    starts = [t for t in study.get_trials(deepcopy=False) if START_ATTR in t.user_attrs]
    if starts and all(t.state == TrialState.FAIL for t in starts):
        params, _ = start_params(case)
        if params is not None:
            study.enqueue_trial(params, user_attrs={START_ATTR: starts[0].user_attrs[START_ATTR]})
            return True
    return False


def _fail(study, trials) -> int:
    from optuna.trial import TrialState

    n = 0
    for t in trials:
        study.tell(t.number, state=TrialState.FAIL, skip_if_finished=True)
        n += 1
    return n


def _running(study) -> list:
    from optuna.trial import TrialState

    return study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))


def fail_stale(study, exclusive: bool) -> int:
    """Fail the RUNNING trials of runs that ended (interrupted or killed): all of them when
    this run has the study to itself (``exclusive``: the default storage in the output folder
    this run holds locked), else those started on this machine by a process that is gone and
    those whose storage heartbeat stopped.  Returns how many were failed."""
    import optuna

    here = socket.gethostname()

    def stale(t) -> bool:
        if exclusive:
            return True
        host, _, pid = str(t.user_attrs.get(RUN_ATTR, "")).rpartition(":")
        return host == here and pid.isdigit() and not pid_alive(int(pid))

    import warnings

    n = _fail(study, [t for t in _running(study) if stale(t)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)  # those of a run elsewhere whose heartbeat stopped
    return n


def fail_running(study, tag: str, exclusive: bool) -> int:
    """After an interrupt: fail the RUNNING trials of this run (``tag``; every RUNNING trial
    when ``exclusive``, see :func:`fail_stale`).  Returns how many were failed."""
    return _fail(study, [t for t in _running(study) if exclusive or t.user_attrs.get(RUN_ATTR) == tag])


def finished(study) -> int:
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)))


def best_feasible(study) -> float | None:
    """Smallest first objective over the feasible complete trials (None if none)."""
    from optuna.trial import TrialState

    vals = [t.values[0] for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
            if all(c <= 0 for c in t.user_attrs.get("constraints", []))]
    return min(vals) if vals else None


def run_trials(case, storage, name: str, *, worker: int = 0,
               progress: Callable[[int, int, float | None], None] | None = None, tag: str | None = None) -> None:
    """Run trials on study ``name`` until ``optimize.trials`` are finished (complete or pruned),
    counting those of earlier runs and of other processes on the same storage; each trial
    records ``tag`` (:data:`RUN_ATTR`, default :func:`run_tag`)."""
    import optuna
    from optuna.study import MaxTrialsCallback
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.ERROR)  # a trial failed by Ctrl-C is reported by the CLI
    total = case.optimize.trials
    study = load_or_create(case, storage, name, worker)
    remaining = total - finished(study)
    if remaining <= 0:
        return
    problem = Problem.of(case)
    tag = tag or run_tag()

    def objective(trial):
        trial.set_user_attr(RUN_ATTR, tag)
        return problem.objective(trial)

    callbacks = [MaxTrialsCallback(total, states=(TrialState.COMPLETE, TrialState.PRUNED))]
    if progress is not None:
        def cb(st, ft):
            progress(finished(st), total, best_feasible(st))
        callbacks.append(cb)
        progress(total - remaining, total, best_feasible(study))
    try:
        study.optimize(objective, n_trials=remaining, callbacks=callbacks, catch=())
    except BaseException as exc:
        stop_heartbeats()
        if not isinstance(exc, KeyboardInterrupt) and _after_interrupt(exc):
            # a Ctrl-C while Optuna records a trial ends there in an error of its clean-up
            # (an UnboundLocalError of its ``finally``): it is the interrupt
            raise KeyboardInterrupt from None
        raise


def _after_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` was raised while a KeyboardInterrupt was being handled."""
    seen = 0
    while exc is not None and seen < 20:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc, seen = exc.__context__, seen + 1
    return False


def stop_heartbeats() -> None:
    """Stop the storage heartbeat threads Optuna left running.  A Ctrl-C that lands while
    Optuna starts a trial's heartbeat thread, before the block that stops it is entered,
    leaves the thread beating (every ``heartbeat_interval``) for ever; it is not a daemon,
    so the interpreter would wait for it at exit and the command would hang after its
    interrupt line."""
    import threading

    for t in threading.enumerate():
        target = getattr(t, "_target", None)
        if getattr(target, "__qualname__", "") != "HeartbeatThread._record_heartbeat":
            continue
        stop = next((a for a in getattr(t, "_args", ()) if isinstance(a, threading.Event)), None)
        if stop is not None:
            stop.set()


def _worker(data: dict, url: str, name: str, worker: int, tag: str, ready=None) -> None:  # pragma: no cover - other process
    """Entry point of a ``--jobs`` process: the same case, storage and study.  It never sees
    a Ctrl-C (born with SIGINT blocked, :func:`start_workers`): the command's process stops
    it and fails its running trial.  Whatever ends it early ends it quietly (the command's
    process reports).  ``ready`` is set once the storage is open (:func:`wait_ready`)."""
    try:
        case = Case.model_validate(data)
        storage = open_storage(url, create=False)
        storage.get_study_id_from_name(name)
        if ready is not None:
            ready.set()
        run_trials(case, storage, name, worker=worker, tag=tag)
    except BaseException:  # noqa: BLE001  no traceback of a helper process on the user's terminal
        os._exit(1)


def start_workers(case, url: str, name: str, jobs: int, tag: str | None = None) -> list:
    """Start ``jobs - 1`` extra processes on the storage (the caller is the first), with
    SIGINT blocked (:func:`~.runguard.children_ignore_interrupts`); their trials record ``tag``.
    Each process has an ``adeptsim_ready`` event, set when it has opened the storage."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    procs = []
    data = copy.deepcopy(case.model_dump(mode="json"))
    with children_ignore_interrupts():
        for i in range(1, jobs):
            ready = ctx.Event()
            p = ctx.Process(target=_worker, args=(data, url, name, i, tag or run_tag(), ready), daemon=True)
            p.start()
            p.adeptsim_ready = ready
            procs.append(p)
    return procs


def wait_ready(procs: list, timeout: float = 120.0) -> None:
    """Wait until the ``--jobs`` processes have opened the storage (or ended), before this
    process writes trials.  On SQLite, a process reading the database for the first time
    while another commits could wait on it (and it on the first) for the whole busy timeout,
    a Ctrl-C unanswered meanwhile.  Short waits: a Ctrl-C is answered at once."""
    import time

    deadline = time.monotonic() + timeout
    for p in procs:
        ready = getattr(p, "adeptsim_ready", None)
        while ready is not None and p.is_alive() and time.monotonic() < deadline:
            if ready.wait(0.1):
                break
