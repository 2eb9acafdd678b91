"""The study commands (``optimize``, ``sweep``) and the readers of artefact folders
(``report``, ``collect``), fast checks:

* a searched range or a swept value outside the bounds the case schema gives its key is
  refused when the file is read (one line naming the file, the key and the allowed range,
  exit 2, nothing written);
* ``report`` and ``collect`` skip what is not a stage artefact (a sweep's ``sweep.h5``, a
  study's ``optimize.h5``, another program's HDF5 file) with one note naming it;
* a trial an interrupted run left RUNNING is failed by the next run on the study, and
  ``optimize.h5`` records only ended trials (COMPLETE, PRUNED, FAIL).

The trials here use a closed-form stand-in for the simulation (the physics of a trial is the
``simulate`` stage's, tested there).  The process-level checks (Ctrl-C, a full disk,
concurrent runs) are in ``tests/test_i22_studies_slow.py``.
"""

from __future__ import annotations

import os
import socket
from pathlib import Path

import h5py
import numpy as np
import optuna
import pytest
import yaml

from adeptsim.study import optimize_problem as problem
from cli_helpers import failed_cleanly
from cli_helpers import run as cli

ENDED = {"COMPLETE", "PRUNED", "FAIL"}


def _fake(data: dict) -> dict:
    """Closed-form stand-in for the simulation of a design."""
    t_f = data["profile"]["cycle_time"]
    tau = 40.0 * (0.43 / t_f) ** 2
    return {"total_time": t_f, "cycle_time": t_f, "settling_time": 0.0, "settled": 1.0, "max_torque": tau,
            "max_torque_left": tau, "max_torque_right": tau * 0.9, "residual_vibration": 1e-6,
            "rms_accel_error": 1.0, "max_deflection": 1e-5, "max_joint_rate": 8.0, "min_transmission": 0.6}


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setattr(problem, "design_metrics", _fake)


def _optimize_case(space: dict, trials: int = 3, name: str = "small.yaml") -> Path:
    data = yaml.safe_load(open("cases/optimize/adept_6kg.yaml"))
    data["optimize"].update(space=space, trials=trials, constraints={})
    p = Path(name)
    p.write_text(yaml.safe_dump(data))
    return p


def _yaml(data: dict, name: str) -> Path:
    p = Path(name)
    p.write_text(yaml.safe_dump(data))
    return p


# ---- values outside the schema's bounds, refused at load ------------------------------------


@pytest.mark.parametrize("space, needles", [
    ({"profile.cycle_time": {"low": -1, "high": 0.45}},
     ["space.profile.cycle_time", "low -1", "allowed: > 0"]),
    ({"profile.cycle_time": {"low": 0.3, "high": 0.45}, "simulation.damping_ratio": [0.01, 1.2]},
     ["space.simulation.damping_ratio", "1.2", "allowed: >= 0 and < 1"]),
])
def test_optimize_space_outside_the_schema_bounds_is_refused_at_load(workdir, runner, space, needles):
    p = _optimize_case(space, name="bad.yaml")
    res = cli(runner, "optimize", p, "--no-figures")
    failed_cleanly(res, "bad.yaml", *needles)
    assert not (workdir / "outputs").exists()


BASE = "cases/thesis/set2.yaml"


@pytest.mark.parametrize("data, needles", [
    ({"grid": {"profile.cycle_time": [0.4, -0.3]}},
     ["grid.profile.cycle_time", "-0.3", "allowed: > 0"]),
    ({"zip": {"simulation.damping_ratio": [0.01, 1.5], "payload": [1.0, 2.0]}},
     ["zip.simulation.damping_ratio", "1.5", "allowed: >= 0 and < 1"]),
    ({"random": {"n": 3, "seed": 0, "space": {"profile.cycle_time": {"low": -0.5, "high": 0.4}}}},
     ["random.space.profile.cycle_time", "-0.5", "allowed: > 0"]),
    ({"random": {"n": 3, "seed": 0, "space": {"simulation.damping_ratio": {"choices": [0.01, 2.0]}}}},
     ["random.space.simulation.damping_ratio", "2", "allowed: >= 0 and < 1"]),
    ({"overrides_csv": "rows.csv"},
     ["overrides_csv", "rows.csv", "profile.cycle_time", "value 0", "allowed: > 0"]),
])
def test_sweep_values_outside_the_schema_bounds_are_refused_at_load(workdir, runner, data, needles):
    Path("rows.csv").write_text("payload,profile.cycle_time\n1.0,0.4\n2.0,0\n")
    p = _yaml({"base": BASE, "stage": "ik", **data}, "s.yaml")
    res = cli(runner, "sweep", p, "--workers", "1")
    failed_cleanly(res, "s.yaml", *needles)
    assert not (workdir / "outputs").exists()


def test_values_inside_the_bounds_are_still_accepted(workdir):
    """The check refuses only what the schema refuses (an upper bound at the limit included)."""
    from adeptsim.spec.sweep import load_sweep

    p = _yaml({"base": BASE, "stage": "ik", "grid": {"simulation.damping_ratio": [0.0, 0.5],
                                                     "profile.cycle_time": [0.43, 3600.0]}}, "ok.yaml")
    assert len(load_sweep(p).cases) == 4


# ---- report and collect among a sweep's and a study's tables ---------------------------------


def test_report_and_collect_skip_what_is_not_a_stage_artefact(workdir, runner):
    from adeptsim.study.sweep_table import SweepTable

    res = cli(runner, "ik", BASE)
    assert res.exit_code == 0, res.stderr
    # a sweep's table among the case folders, as `adeptsim sweep` leaves it
    Path("outputs/s").mkdir()
    t = SweepTable(Path("outputs/s"), ["payload"], attrs={"stage": "ik", "n_cases": 1})
    t.start()
    t.add({"case": 0, "payload": 1.0, "status": "ok"})
    t.close()
    assert Path("outputs/s/sweep.h5").is_file()
    with h5py.File("outputs/other.h5", "w") as f:  # another program's file
        f["x"] = np.arange(3.0)
        f.attrs["stage"] = "ik"
    rep = cli(runner, "report", "outputs", "--no-figures", "--out", "rep")
    assert rep.exit_code == 0, rep.stderr
    assert "Traceback" not in rep.stderr
    notes = [ln for ln in rep.stderr.splitlines() if "skipped" in ln]
    assert len(notes) == 1 and "outputs/s/sweep.h5" in notes[0] and "outputs/other.h5" in notes[0], rep.stderr
    assert Path("rep/REPORT.md").is_file()
    col = cli(runner, "collect", "outputs", "--stage", "ik", "--csv", "all.csv")
    assert col.exit_code == 0, col.stderr
    notes = [ln for ln in col.stderr.splitlines() if "skipped" in ln]
    assert len(notes) == 1 and "outputs/s/sweep.h5" in notes[0] and "outputs/other.h5" in notes[0], col.stderr
    lines = Path("all.csv").read_text().splitlines()
    assert len(lines) == 2  # the header and the one ik artefact


def test_collect_of_only_a_sweep_table_is_one_clear_line(workdir, runner):
    from adeptsim.study.sweep_table import SweepTable

    Path("only").mkdir()
    t = SweepTable(Path("only"), ["payload"])
    t.start()
    t.close()
    res = cli(runner, "collect", "only")
    failed_cleanly(res, "only", "no artefacts", "not stage artefacts")


# ---- trials left RUNNING -----------------------------------------------------------------------


def _study(db: Path, name: str = "adept_6kg"):
    return optuna.load_study(study_name=name, storage=f"sqlite:///{db}")


def _h5_states(path: Path) -> list[str]:
    from adeptsim.artifacts import read_artifact

    art = read_artifact(path, "optimize")
    return [s.decode() if isinstance(s, bytes) else str(s) for s in art["trials/state"]]


def test_the_next_run_fails_a_trial_an_interrupted_run_left_running(workdir, runner, fake):
    """A trial left RUNNING (a run killed mid-trial) in the default study of an output folder
    is failed by the next run there, which has the folder to itself; optimize.h5 then records
    ended trials only."""
    p = _optimize_case({"profile.cycle_time": {"low": 0.3, "high": 0.45}})
    assert cli(runner, "optimize", p, "--no-figures").exit_code == 0
    db = workdir / "outputs" / "adept_6kg" / "study.db"
    _study(db).ask()  # RUNNING, and nobody runs it any more
    res = cli(runner, "optimize", p, "--no-figures", "--set", "optimize.trials=4")
    assert res.exit_code == 0, res.stderr
    states = [t.state.name for t in _study(db).trials]
    assert "RUNNING" not in states and states.count("FAIL") == 1, states
    h5 = _h5_states(workdir / "outputs" / "adept_6kg" / "optimize.h5")
    assert set(h5) <= ENDED and len(h5) == len(states), h5


def test_a_trial_another_live_run_is_running_is_kept_but_not_recorded(workdir, runner, fake):
    """On a shared --storage a RUNNING trial of a live run (this process) is not failed by
    another run, and is not one of optimize.h5's results."""
    p = _optimize_case({"profile.cycle_time": {"low": 0.3, "high": 0.45}})
    url = f"sqlite:///{workdir / 'shared.db'}"
    assert cli(runner, "optimize", p, "--no-figures", "--storage", url).exit_code == 0
    st = _study(workdir / "shared.db")
    t = st.ask()
    t.set_user_attr("run", f"{socket.gethostname()}:{os.getpid()}")
    res = cli(runner, "optimize", p, "--no-figures", "--storage", url, "--out", "o2")
    assert res.exit_code == 0, res.stderr
    assert [x.state.name for x in _study(workdir / "shared.db").trials].count("RUNNING") == 1
    h5 = _h5_states(workdir / "o2" / "optimize.h5")
    assert set(h5) <= ENDED and len(h5) == 3, h5


def test_temporaries_of_dead_processes_are_removed_after_a_sweep(tmp_path):
    """A worker that died mid-write (and the one Dask started in its place) leaves its
    temporary file; the clean-up after a local cluster removes those that processes now gone
    wrote during the sweep, and only those (a live process, here this one, may still be
    writing its own; an older one is not the sweep's)."""
    import subprocess

    from adeptsim.study.sweep_cluster import remove_worker_tmp

    gone = subprocess.Popen(["true"])
    gone.wait()
    store = tmp_path / ".store" / "path"
    store.mkdir(parents=True)
    dead = store / f"..abc.h5.tmp-{gone.pid}-0123abcd.tmp-{gone.pid}-4567ef01"
    live = store / f".abc.h5.tmp-{os.getpid()}-89abcdef"
    for p in (dead, live):
        p.write_bytes(b"partial")
    old = store / f".old.h5.tmp-{gone.pid}-76543210"  # from before this sweep: not its own
    old.write_bytes(b"partial")
    os.utime(old, (1e9, 1e9))
    remove_worker_tmp(tmp_path, [], since=1e9 + 3600)
    assert not dead.exists() and live.exists() and old.exists()


def test_a_heartbeat_thread_left_by_an_interrupt_is_stopped():
    """Optuna's heartbeat thread of a trial whose start a Ctrl-C cut short (its stop never
    called) would keep the interpreter from exiting; the clean-up after an interrupt stops it."""
    from optuna.storages._heartbeat import HeartbeatThread

    from adeptsim.study.optimize import stop_heartbeats

    class Beat:
        beats = 0

        def get_heartbeat_interval(self):
            return 30

        def record_heartbeat(self, trial_id):
            Beat.beats += 1

    hb = HeartbeatThread(0, Beat())
    hb.start()  # and never joined, as when the interrupt lands right after the start
    stop_heartbeats()
    hb._thread.join(5)
    assert not hb._thread.is_alive() and Beat.beats == 1


@pytest.mark.filterwarnings("ignore:Heartbeat of storage:UserWarning")  # ask() outside optimize()
def test_a_ctrl_c_inside_a_storage_call_comes_after_the_call(tmp_path):
    """A Ctrl-C that arrives while the study's storage commits (here: at the commit of a
    trial's attribute) is raised when the call returns, not inside SQLAlchemy: the write is
    committed and no connection is left holding SQLite's lock, so another writer gets in at
    once.  Raised inside the commit (Optuna's storage as it is), the write is lost: in a run,
    such a cut-short transaction is what left Optuna's clean-up of the interrupted trial
    waiting for the busy timeout."""
    import signal
    import sqlite3

    from sqlalchemy import event

    from adeptsim.study.optimize import open_storage

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    db = tmp_path / "s.db"
    storage = open_storage(f"sqlite:///{db}")
    trial = optuna.create_study(storage=storage, study_name="s").ask()
    kicks = []

    def kick(session):
        if not kicks:
            kicks.append(session)
            signal.raise_signal(signal.SIGINT)  # as a terminal's Ctrl-C, at this instant

    event.listen(storage.scoped_session, "before_commit", kick)
    with pytest.raises(KeyboardInterrupt):
        trial.set_user_attr("k", 1)
    assert kicks and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    other = sqlite3.connect(db, timeout=0.5)
    other.execute("insert into studies (study_name) values ('another')")  # "database is locked" if held
    other.commit()
    assert other.execute("select count(*) from trial_user_attributes").fetchone()[0] == 1
    other.close()
    storage.engine.dispose()


def test_a_held_ctrl_c_is_raised_at_the_end_of_the_outermost_block():
    """:func:`deferred` holds a Ctrl-C to the end of the outermost of nested blocks, raises
    it there once, and leaves an ignored SIGINT ignored."""
    import signal

    from adeptsim.study.runguard import deferred, shielded

    reached = []
    with pytest.raises(KeyboardInterrupt):
        with deferred():
            with deferred():
                signal.raise_signal(signal.SIGINT)
                reached.append("inner")
            reached.append("outer")
    assert reached == ["inner", "outer"]
    with deferred():  # nothing held from before
        reached.append("clean")
    with shielded(), deferred():
        signal.raise_signal(signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
