"""The body of ``adeptsim optimize``: open (or resume) the study, run its trials (``--jobs``
processes on one storage), then write what it found: ``optimize.h5`` (every trial), the
Pareto front ``pareto.csv``, the best design ``best.yaml`` and the figures.  Every file is
written under a temporary name and renamed into place."""

from __future__ import annotations

from ..atomic import write_text

import csv
import io
import math
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import ArtifactError, InputError
from .optimize import (START_ATTR, check_study, ensure_start, fail_running, fail_stale, finished, open_storage,
                       open_study, run_tag, run_trials, start_workers, stop_heartbeats,
                       wait_ready)
from .optimize_problem import METRICS, check_problem, problem_identity
from .optimize_results import Results, best_case_yaml, collect, dominated_by_front, evaluate_references, row_json
from .runguard import WriteFailed, folder_lock, shielded, writing
from .sweep_table import remove_dirs

BEST_MARK = "# written by adeptsim optimize"


def default_storage(out_dir: Path) -> str:
    return f"sqlite:///{Path(out_dir) / 'study.db'}"


def write_text_atomic(target: Path, text: str) -> Path:
    """Write ``text`` to ``target`` atomically (:func:`adeptsim.atomic.write_text`)."""
    return write_text(target, text)


def _stage_of(path: Path) -> str | None:
    import h5py

    try:
        with h5py.File(path, "r") as f:
            return str(f.attrs.get("stage"))
    except (OSError, KeyError, ValueError, TypeError):
        return None


def guard_outputs(out_dir: Path) -> None:
    """Refuse to overwrite a ``best.yaml``/``pareto.csv``/``optimize.h5`` that this command did
    not write (a user's file would be lost)."""
    out_dir = Path(out_dir)
    best = out_dir / "best.yaml"
    if best.exists() and not best.read_text(errors="replace").startswith(BEST_MARK):
        raise ArtifactError(f"{best}: exists and was not written by adeptsim optimize; refusing to overwrite it")
    h5 = out_dir / "optimize.h5"
    if h5.exists() and _stage_of(h5) != "optimize":
        raise ArtifactError(f"{h5}: exists and is not an optimize artefact; refusing to overwrite it")
    if (out_dir / "pareto.csv").is_dir() or (out_dir / "figures").is_file():
        raise ArtifactError(f"{out_dir}: pareto.csv or figures is in the way; give another --out")


def prepare(case, out_dir: Path, storage_url: str | None, study_name: str | None):
    """Check everything a run needs before anything is written: the outputs, the storage and
    the study's problem identity.  Returns (storage, url, name)."""
    guard_outputs(out_dir)
    name = study_name or case.name
    if storage_url is None:
        url = default_storage(out_dir)
        db = Path(out_dir) / "study.db"
        if db.exists() and db.is_dir():
            raise ArtifactError(f"{db}: is a directory; give --storage")
        Path(out_dir).mkdir(parents=True, exist_ok=True)
    else:
        url = storage_url
    storage = open_storage(url)
    check_study(storage, name, problem_identity(case), url)
    return storage, url, name


def run(case, out_dir: Path, *, storage_url: str | None = None, study_name: str | None = None, jobs: int = 1,
        figures: bool = True, progress: Callable[[int, int, float | None], None] | None = None,
        log: Callable[[str], None] | None = None, workers: int | None = None, scheduler: str | None = None,
        connect_timeout: float = 10.0, draw: Callable | None = None) -> dict:
    """Run (or resume) the study of ``case`` and write its outputs in ``out_dir``; return the
    JSON summary (``best``, ``n_trials``, ``n_feasible``, ``pareto``, ...).

    ``figures``: also simulate what the figures compare (the thesis's trajectories of this
    case, the designs of the residual figure); ``draw(case, results, references, out_dir,
    designs) -> [paths]`` then draws them (the command line passes
    :func:`adeptsim.plot.optimize_figures.draw_all`: the study itself draws nothing).

    ``workers`` (a local Dask cluster of that many processes) or ``scheduler`` (an existing
    one) evaluate the trials on a cluster (:mod:`.optimize_cluster`); without them the trials
    run in this process (and ``jobs - 1`` more processes sharing the storage).

    One run at a time writes ``out_dir`` (:func:`~.runguard.folder_lock`: a second one is
    refused at once); a failed write names the file (:func:`~.runguard.writing`)."""
    if case.optimize is None:
        raise InputError("optimize", "this case has no optimize section (space, objectives, constraints, trials)")
    check_problem(case)
    if jobs < 1:
        raise InputError("--jobs", f"must be >= 1, got {jobs}")
    on_cluster = workers is not None or bool(scheduler)
    if on_cluster and jobs > 1:
        raise InputError("--jobs", "runs trials in processes of this machine; with --workers or --scheduler "
                                   "the cluster's workers evaluate them (leave --jobs at 1)")
    if workers is not None and scheduler:
        raise InputError("--workers", "applies to the local cluster; the workers of --scheduler are its own")
    out_dir = Path(out_dir)
    guard_outputs(out_dir)
    client = cluster = None
    if on_cluster:  # an unreachable scheduler ends here, before anything is written
        from .sweep_cluster import connect

        client, cluster = connect(workers, scheduler, connect_timeout)
        if log:
            n = len(client.nthreads())
            where = f"a local cluster of {n} workers" if cluster is not None else f"scheduler {scheduler} ({n} workers)"
            log(f"optimize: trials evaluated on {where}")
    created = [p for p in (out_dir, *out_dir.parents) if not p.exists()]  # innermost first
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        lock = folder_lock(out_dir, "optimize", " (or --jobs N to run trials in parallel)")
    except BaseException:
        with shielded():
            _close(client, cluster)
        raise
    try:
        with lock:
            storage, url, name = _run_trials(case, out_dir, storage_url, study_name, jobs, progress, log,
                                             client, cluster)
            return _write_all(case, out_dir, storage, url, name, figures, log, draw)
    except BaseException:
        remove_dirs(created)  # those still empty: a run refused before it wrote anything
        raise


def _run_trials(case, out_dir: Path, storage_url, study_name, jobs, progress, log, client, cluster):
    """The trials of :func:`run`, in the output folder this run holds locked, on the Dask
    ``client`` if one is given (closed, with its ``cluster``, at the end).  On Ctrl-C (or any
    failure) the workers are stopped and this run's RUNNING trials failed, with further
    Ctrl-C ignored meanwhile (:func:`~.runguard.shielded`), before the exception goes on."""
    storage = None
    name = study_name or case.name
    tag = run_tag()
    try:
        storage, url, name = prepare(case, out_dir, storage_url, study_name)
        create(case, storage, name, log, exclusive=storage_url is None)  # before the --jobs processes or the cluster start
        if client is not None:
            from .optimize_cluster import run_trials_on_cluster

            run_trials_on_cluster(case, storage, name, client, progress=progress, tag=tag)
        else:
            _run_local(case, storage, url, name, jobs, progress, tag)
    except BaseException:
        with shielded():
            if client is not None:
                from .sweep import _quiet_teardown

                _quiet_teardown()  # the cluster stops with trials in flight
            _close(client, cluster)
            client = cluster = None
            stop_heartbeats()  # one a Ctrl-C left would keep this process from ending
            if storage is not None:
                _fail_this_run(storage, name, tag, exclusive=storage_url is None)
        raise
    finally:
        _close(client, cluster)
    return storage, url, name


def _close(client, cluster) -> None:
    if client is not None:
        client.close()
    if cluster is not None:
        cluster.close()


def _fail_this_run(storage, name: str, tag: str, exclusive: bool) -> None:
    """Fail the RUNNING trials this run leaves (:func:`~.optimize.fail_running`); a storage that
    refuses now is left to the next run, which fails them as stale.

    The storage holds a Ctrl-C until its call returns (:mod:`.storage`), so no connection
    should be left inside a transaction; Optuna rolls back on an Exception, not on
    KeyboardInterrupt, and one left there (an interrupt in code around the storage, such as
    Optuna's cache) would hold SQLite's lock, a commit through the run's own storage then
    waiting on it for the whole busy timeout.  So, as a second line, every SQLite connection
    of this process is rolled back and the trials are failed through a fresh engine with a
    short busy timeout: this never waits long."""
    import gc
    import sqlite3
    import warnings

    import optuna

    try:
        storage.scoped_session.remove()
    except Exception:  # noqa: BLE001  a connection broken by the interrupt
        pass
    gc.collect()
    for obj in gc.get_objects():
        if isinstance(obj, sqlite3.Connection):
            try:
                obj.rollback()
            except Exception:  # noqa: BLE001  closed already
                pass
    url = str(getattr(storage, "url", ""))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            other = optuna.storages.RDBStorage(url, engine_kwargs={"connect_args": {"timeout": 5}}
                                               if url.startswith("sqlite") else {},
                                               skip_table_creation=True, skip_compatibility_check=True)
        try:
            fail_running(optuna.load_study(study_name=name, storage=other), tag, exclusive)
        finally:
            other.engine.dispose()
    except Exception:  # noqa: BLE001  the next run's fail_stale does it
        pass


def _write_all(case, out_dir: Path, storage, url: str, name: str, figures: bool, log, draw) -> dict:
    """The outputs of :func:`run` from the study's trials."""
    import optuna

    study = optuna.load_study(study_name=name, storage=storage)
    res = collect(study, case)
    refs = []
    if figures:
        if log:
            log("simulating the twelve thesis trajectories of this case for comparison")
        refs = evaluate_references(case)
    summary = summarise(case, res, refs, url, name)
    write_outputs(case, res, refs, summary, out_dir, url, name)
    if figures:
        designs = residual_designs(case, res, out_dir, log)
        if draw is not None:
            summary["figures"] = [str(p) for p in draw(case, res, refs, out_dir, designs)]
    return summary


#: Folder (in the study's out dir) of the artefact store of the designs its figures show.
DESIGNS = "designs"


def shaper_counterpart(case, params: dict) -> tuple[dict | None, str]:
    """The best design's counterpart for the residual figure: without its shaper when it has
    one, else with the first shaper the schema offers; (None, why) if the schema has none."""
    from ..spec import Case
    from ..spec.space import _leaf_kind, resolve_key

    try:
        field = resolve_key("profile.shaper.type", Case)
    except ValueError:
        return None, "this schema has no profile.shaper"
    kinds = [v for v in _leaf_kind(field.annotation)[1] if v not in (None, "none")]
    current = params.get("profile.shaper.type")
    if current not in (None, "none"):
        return {**params, "profile.shaper.type": "none"}, "unshaped"
    if not kinds:
        return None, "no shaper type in the schema"
    return {**params, "profile.shaper.type": kinds[0]}, f"with a {kinds[0]} shaper"


def residual_designs(case, res: Results, out_dir: Path, log: Callable[[str], None] | None = None) -> list[tuple]:
    """The ``simulate`` artefacts of the best design and of its shaper counterpart
    (:func:`shaper_counterpart`), written through the pipeline into ``out_dir/designs`` (case
    folders and their store; a design already there is not simulated again), for the residual
    figure: ``[(label, path or None, why)]`` (path None: the design cannot be simulated, why;
    label None: no counterpart, why)."""
    from ..errors import AdeptError
    from .evaluate import evaluate
    from .optimize_results import design_data

    if res.best is None:
        return []
    params = res.best.params
    shaped = params.get("profile.shaper.type") not in (None, "none")
    todo = [("best design" + (f" ({params['profile.shaper.type']} shaper)" if shaped else " (unshaped)"), params,
             "best")]
    other, why = shaper_counterpart(case, params)
    if other is not None:
        todo.append((f"same design, {why}", other, f"best-{other.get('profile.shaper.type') or 'none'}"))
    out = []
    for label, p, suffix in todo:
        data = design_data(case, p)
        data["name"] = f"{case.name}-{suffix}"   # one case folder per design
        try:
            with writing(Path(out_dir) / DESIGNS):  # a full disk ends the command, named in one line
                art = evaluate(data, stage="simulate", write=True, out_root=Path(out_dir) / DESIGNS)
            out.append((label, Path(art["artifact"]), ""))
        except WriteFailed:
            raise
        except AdeptError as exc:
            out.append((label, None, str(exc)))
    if other is None:
        out.append((None, None, why))
    if log:
        log(f"optimize: residual figure from {', '.join(str(o[1]) for o in out if o[1] is not None)}")
    return out


def create(case, storage, name: str, log: Callable[[str], None] | None = None, exclusive: bool = False):
    """Create study ``name`` (or open it) in this process, the only one that may enqueue its
    start trial: when new (:func:`~adeptsim.study.optimize.enqueue_start`), or again when the
    start trial of an earlier run was interrupted (:func:`~adeptsim.study.optimize.ensure_start`).
    The trials an earlier run left RUNNING are failed first (:func:`~.optimize.fail_stale`;
    ``exclusive``: this run has the study to itself)."""
    study, created = open_study(case, storage, name)
    stale = 0 if created else fail_stale(study, exclusive)
    if log and stale:
        log(f"optimize: {stale} trial{'s' if stale != 1 else ''} left running by an interrupted run "
            "recorded as failed")
    again = not created and ensure_start(study, case)
    if log and (created or again):
        notes = study.user_attrs.get("start_notes", [])
        starts = any(START_ATTR in t.user_attrs for t in study.get_trials(deepcopy=False))
        if starts:
            log("optimize: the first trial is elastic_optimal on the base case's path"
                + (" (again: the last one was interrupted)" if again else "")
                + (f"; {'; '.join(notes)}" if notes else ""))
        elif notes and created and not notes[0].startswith("no start trial: profile.law"):
            log(f"optimize: {notes[0]}")
    return study


def _run_local(case, storage, url: str, name: str, jobs: int, progress, tag: str) -> None:
    """The trials in this process and ``jobs - 1`` more on the same storage.  The extra
    processes never see a Ctrl-C; on one (or a failure) here they are stopped (SIGTERM ends
    them at once; SQLite rolls back what one of them had not committed), and :func:`run`
    fails their running trials."""
    procs: list = []
    try:
        procs = start_workers(case, url, name, jobs, tag) if jobs > 1 else []
        wait_ready(procs)  # no first reads of the database under this process's commits
        run_trials(case, storage, name, worker=0, progress=progress, tag=tag)
        for p in procs:
            p.join()
    finally:
        with shielded():
            for p in procs:
                if p.is_alive():
                    p.terminate()
            for p in procs:
                p.join(5)
                if p.is_alive():
                    p.kill()
                    p.join(5)


def summarise(case, res: Results, refs: list[dict], url: str, name: str) -> dict:
    from ..canonical import jsonable

    obj = res.objectives
    out: dict[str, Any] = {
        "study": name, "storage": url, "objectives": obj, "constraints": res.constraint_names,
        "n_trials": sum(r.state in ("COMPLETE", "PRUNED") for r in res.rows),
        "n_complete": sum(r.state == "COMPLETE" for r in res.rows),
        "n_pruned": sum(r.state == "PRUNED" for r in res.rows),
        "n_feasible": res.n_feasible,
        "best": row_json(res.best, obj) if res.best else None,
        "pareto": [row_json(r, obj) for r in res.pareto],
    }
    if res.start is not None:  # the study's start trial: elastic_optimal on the base case's path
        out["start"] = {**row_json(res.start, obj), "state": res.start.state, "feasible": res.start.feasible,
                        "reason": res.start.reason}
    if refs:
        dom = dominated_by_front(res, refs)
        out["references"] = [{"label": r["label"], "total_time_s": r["total_time"],
                              "max_torque_nm": r["max_torque"], "dominated": d} for r, d in zip(refs, dom)]
    return jsonable(out)


def pareto_csv(res: Results) -> str:
    keys = sorted({k for r in res.pareto for k in r.params})
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["trial"] + keys + [f"{m} [{u}]" for m, u in METRICS.items()])
    for r in res.pareto:
        w.writerow([r.number] + [r.params.get(k, "") for k in keys]
                   + [repr(r.metrics.get(m, math.nan)) for m in METRICS])
    return buf.getvalue()


def _column(values: list) -> np.ndarray:
    import h5py

    if all(v is None or isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.array([math.nan if v is None else float(v) for v in values])
    return np.array(["" if v is None else str(v) for v in values], dtype=h5py.string_dtype())


def write_outputs(case, res: Results, refs: list[dict], summary: dict, out_dir: Path, url: str, name: str) -> None:
    import h5py

    from ..artifacts import Quantity, StageResult, write_artifact

    rows = res.rows
    ds: dict[str, Quantity] = {
        "trials/number": Quantity(np.array([r.number for r in rows], dtype=int), "1"),
        "trials/state": Quantity(np.array([r.state for r in rows], dtype=h5py.string_dtype()), "1",
                                 "COMPLETE, PRUNED (cannot be evaluated: see reason), FAIL (interrupted)"),
        "trials/feasible": Quantity(np.array([r.feasible for r in rows], dtype=np.uint8), "1"),
        "trials/reason": Quantity(np.array([r.reason for r in rows], dtype=h5py.string_dtype()), "1"),
        "trials/constraints": Quantity(
            np.array([r.constraints if len(r.constraints) == len(res.constraint_names) else
                      [math.nan] * len(res.constraint_names) for r in rows], dtype=float).reshape(len(rows), -1),
            "1", "normalised violations (<= 0 feasible), columns: " + ", ".join(res.constraint_names)),
    }
    for key in sorted({k for r in rows for k in r.params}):
        ds[f"trials/params/{key}"] = Quantity(_column([r.params.get(key) for r in rows]), "SI",
                                              "sampled case key (NaN or empty: not set by this trial)")
    for m, unit in METRICS.items():
        ds[f"trials/metrics/{m}"] = Quantity(np.array([r.metrics.get(m, math.nan) for r in rows], dtype=float), unit)
    ds["pareto/trial"] = Quantity(np.array([r.number for r in res.pareto], dtype=int), "1")
    if refs:
        ds["reference/label"] = Quantity(np.array([r["label"] for r in refs], dtype=h5py.string_dtype()), "1",
                                         "the thesis's twelve trajectories of this case at its t_f")
        for m, unit in METRICS.items():
            ds[f"reference/{m}"] = Quantity(np.array([r[m] for r in refs], dtype=float), unit)
    summ = {"n_trials": Quantity(summary["n_trials"], "1"), "n_feasible": Quantity(summary["n_feasible"], "1")}
    if res.best is not None:
        for o in res.objectives:
            summ[f"best_{o}"] = Quantity(res.best.metrics[o], METRICS[o])
    result = StageResult(datasets=ds, summary=summ, json=summary,
                         attrs={"study": name, "storage": url, "objectives": list(res.objectives),
                                "constraint_names": list(res.constraint_names), "identity": problem_identity(case)})
    out_dir = Path(out_dir)  # each write atomic, a refused one "cannot write FILE: reason" (WriteError)
    write_artifact(out_dir / "optimize.h5", stage="optimize", case_yaml=case.to_yaml(),
                   case_hash=case.full_hash(), identity=problem_identity(case), upstream={}, result=result)
    write_text_atomic(out_dir / "pareto.csv", pareto_csv(res))
    if res.best is not None:
        write_text_atomic(out_dir / "best.yaml", best_case_yaml(case, res.best))
    elif (out_dir / "best.yaml").exists():  # ours (guard_outputs): no feasible design any more
        (out_dir / "best.yaml").unlink()


__all__ = ["run", "prepare", "default_storage", "finished"]
