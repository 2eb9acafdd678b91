"""The study commands (``optimize``, ``sweep``) as a user meets them, in real processes:

* Ctrl-C (SIGINT to the whole process group, as a terminal sends it) at any instant of a
  ``--jobs 2`` or ``--workers 2`` run: one line on stderr, exit 130, at once (no wait on a
  locked database), no trial left RUNNING in the study, and the next run's ``optimize.h5``
  records only ended trials;
* Ctrl-C while the Dask cluster starts: the same one line, no Dask traceback;
* a full disk (a file size limit, RLIMIT_FSIZE): one line naming the file, exit 2, no
  partial or temporary file; a sweep's rows carry the OS's reason;
* concurrent runs: two ``optimize`` runs into one new folder, or on one new ``--storage``,
  never end in a traceback; a second ``sweep`` on a folder another one is writing is refused.

The trials are real but tiny (a 0.05 s hold, 5 kHz sampling: a fraction of a second each).
"""

from __future__ import annotations

import os
import re
import resource
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
import yaml

pytestmark = pytest.mark.slow

# PYTHONFAULTHANDLER: a command that hangs shows where, on the SIGABRT of finish()
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p), "PYTHONFAULTHANDLER": "1"}
ENDED = {"COMPLETE", "PRUNED", "FAIL"}


def adeptsim_cmd() -> list[str]:
    here = Path(sys.executable).with_name("adeptsim")
    if here.exists():
        return [str(here)]
    return [sys.executable, "-c", "from adeptsim.cli import main; main()"]


def start(args: list, cwd: Path, fsize: int | None = None) -> subprocess.Popen:
    """The command in its own session (process group), SIGINT at its default as from a
    terminal; ``fsize``: the largest file it may write (bytes), a write beyond fails with
    EFBIG ("File too large") instead of killing it."""
    def pre():
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        if fsize is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    return subprocess.Popen(adeptsim_cmd() + [str(a) for a in args], cwd=cwd, env=ENV, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=pre)


def finish(proc: subprocess.Popen, timeout: float = 60) -> str:
    """Wait for the command (a hang fails the test, its whole group killed); its stderr."""
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGABRT)  # the stacks of its threads on stderr
        time.sleep(2)
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
        pytest.fail(f"still running {timeout} s later; stderr:\n{err[-6000:]}")
    return err


def interrupt(proc: subprocess.Popen, timeout: float = 60) -> str:
    try:
        os.killpg(proc.pid, signal.SIGINT)
    except ProcessLookupError:
        pass
    return finish(proc, timeout)


def one_clean_line(err: str, max_lines: int = 2) -> list[str]:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert "Traceback" not in err and len(lines) <= max_lines, err[-4000:]
    return lines


def no_temporary_files(root: Path) -> bool:
    return not [p for p in Path(root).rglob("*") if ".tmp" in p.name]


@pytest.fixture
def tiny(workdir) -> Path:
    """An optimize case of real, tiny trials; many of them (a run is interrupted well before)."""
    data = yaml.safe_load(open("cases/optimize/adept_6kg.yaml"))
    data.update(name="tiny", sampling={"rate": 5000.0})
    data["simulation"]["hold_time"] = 0.05
    data["optimize"].update(space={"profile.cycle_time": {"low": 0.3, "high": 0.45},
                                   "profile.law": ["poly7", "bangbang"]}, constraints={}, trials=400)
    p = workdir / "tiny.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def n_trials(db: Path) -> int:
    """Trials in the study database (read-only; 0 while it is being created)."""
    if not db.exists():
        return 0
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1)
        try:
            return con.execute("SELECT count(*) FROM trials").fetchone()[0]
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def states(db: Path, name: str = "tiny") -> list[str]:
    return [t.state.name for t in optuna.load_study(study_name=name, storage=f"sqlite:///{db}").trials]


def h5_states(path: Path) -> list[str]:
    from adeptsim.artifacts import read_artifact

    art = read_artifact(path, "optimize")
    return [s.decode() if isinstance(s, bytes) else str(s) for s in art["trials/state"]]


# ---- Ctrl-C of a study -----------------------------------------------------------------------


@pytest.mark.parametrize("mode", [pytest.param(["--jobs", "2"], id="jobs"),
                                  pytest.param(["--workers", "2"], id="workers")])
def test_ctrl_c_of_a_parallel_study_leaves_no_running_trial(tiny, workdir, mode):
    """Ctrl-C at three instants (as soon as a trial is in the study, then a little later in
    two more runs on the same study): each time one line, exit 130 within the timeout, and
    no RUNNING trial; the next run's optimize.h5 holds ended trials only."""
    db = workdir / "o" / "study.db"
    for delay in (0.0, 0.35, 0.8):
        before = n_trials(db)
        proc = start(["optimize", tiny, "--no-figures", "--out", "o", *mode], workdir)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None and n_trials(db) <= before:
            time.sleep(0.02)
        assert proc.poll() is None, finish(proc)
        time.sleep(delay)
        err = interrupt(proc)
        assert proc.returncode == 130, (delay, proc.returncode, err[-4000:])
        lines = one_clean_line(err, 2)  # what it runs on (a cluster), then the one line
        assert "interrupted" in lines[-1] and "database is locked" not in err, err[-4000:]
        assert "RUNNING" not in states(db), (delay, states(db))
        assert no_temporary_files(workdir / "o")
    # the next run (nothing more to run: as many trials as have ended) writes the table
    done = sum(s in ENDED for s in states(db))
    res = subprocess.run(adeptsim_cmd() + ["optimize", str(tiny), "--no-figures", "--out", "o", "--set",
                                           f"optimize.trials={max(done, 1)}"],
                         cwd=workdir, env=ENV, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-3000:]
    assert set(h5_states(workdir / "o" / "optimize.h5")) <= ENDED


@pytest.mark.parametrize("command", ["sweep", "optimize"])
@pytest.mark.parametrize("delay", [0.5, 1.5])
def test_ctrl_c_while_the_cluster_starts_is_one_line(tiny, workdir, command, delay):
    """Ctrl-C in the first seconds of a --workers 2 run (the Dask cluster starting): exit
    130, no traceback of Dask or of its workers, at most a couple of lines."""
    if command == "sweep":
        Path("s.yaml").write_text(yaml.safe_dump({"base": "cases/thesis/set2.yaml", "stage": "ik",
                                                  "grid": {"payload": [0.0, 1.0, 2.0, 3.0]}}))
        args = ["sweep", "s.yaml", "--workers", "2"]
    else:
        args = ["optimize", tiny, "--no-figures", "--workers", "2"]
    proc = start(args, workdir)
    time.sleep(delay)
    assert proc.poll() is None, finish(proc)
    err = interrupt(proc)
    assert proc.returncode == 130, (proc.returncode, err[-4000:])
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert "Traceback" not in err, err[-4000:]
    # the lines the run printed before the interrupt (what it runs on), then the one line
    assert [ln for ln in lines if not ln.startswith("adeptsim: ")] == [], err[-4000:]
    assert "interrupted" in lines[-1] or "sweep stopped" in lines[-1], err[-4000:]
    assert no_temporary_files(workdir)


# ---- a full disk -----------------------------------------------------------------------------


def test_optimize_on_a_full_disk_is_one_line_and_exit_2(tiny, workdir):
    """The file size limit (1 MB, ``ulimit -f 1000``) lets the study and its table through but
    not the artefacts of the figures' designs: one line naming where, exit 2, no crash of
    HDF5 at exit, no temporary file."""
    data = yaml.safe_load(tiny.read_text())
    data["optimize"]["trials"] = 3
    tiny.write_text(yaml.safe_dump(data))
    proc = start(["optimize", tiny, "--out", "o"], workdir, fsize=1_000_000)
    err = finish(proc, 240)
    assert proc.returncode == 2, (proc.returncode, err[-4000:])
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert "Traceback" not in err and len([ln for ln in lines if "error:" in ln]) == 1, err[-4000:]
    assert re.search(r"error: cannot write o/\S+.*: File too large$", lines[-1]), lines[-1]
    assert no_temporary_files(workdir / "o")


def test_optimize_table_on_a_full_disk_leaves_no_optimize_h5(tiny, workdir):
    """The study (a shared --storage) fits, optimize.h5 does not: one line naming
    optimize.h5, exit 2, and neither optimize.h5 nor a temporary file is left."""
    data = yaml.safe_load(tiny.read_text())
    data["optimize"]["trials"] = 12
    tiny.write_text(yaml.safe_dump(data))
    url = f"sqlite:///{workdir / 'shared.db'}"
    first = subprocess.run(adeptsim_cmd() + ["optimize", str(tiny), "--no-figures", "--out", "a", "--storage", url],
                           cwd=workdir, env=ENV, capture_output=True, text=True, timeout=120)
    assert first.returncode == 0, first.stderr
    proc = start(["optimize", tiny, "--no-figures", "--out", "b", "--storage", url], workdir, fsize=16_000)
    err = finish(proc)
    assert proc.returncode == 2, (proc.returncode, err[-4000:])
    assert one_clean_line(err, 1) == ["adeptsim: error: cannot write b/optimize.h5: File too large"]
    assert not (workdir / "b" / "optimize.h5").exists() and no_temporary_files(workdir / "b")


def _sweep_file(n: int = 2) -> Path:
    p = Path("s.yaml")
    p.write_text(yaml.safe_dump({"base": "cases/thesis/set2.yaml", "stage": "ik",
                                 "grid": {"payload": [float(k) for k in range(n)]}}))
    return p


def test_sweep_rows_of_a_full_disk_carry_the_os_error(workdir):
    """1 MB per file (``ulimit -f 1000``): the cases' artefacts do not fit, the table does;
    each failed row says why in the OS's words, not HDF5's."""
    from adeptsim.study.sweep_table import read_rows

    proc = start(["sweep", _sweep_file(), "--workers", "1"], workdir, fsize=1_000_000)
    err = finish(proc, 120)
    assert proc.returncode == 1, (proc.returncode, err[-4000:])
    assert "Traceback" not in err and "ref count" not in err, err[-4000:]
    rows = read_rows(workdir / "outputs" / "s" / "sweep.csv")
    assert [r["status"] for r in rows] == ["failed", "failed"]
    assert all("File too large" in r["error"] or "file too large" in r["error"] for r in rows), rows
    assert not any("ref count" in r["error"] for r in rows), rows
    assert no_temporary_files(workdir / "outputs")


def test_sweep_table_on_a_full_disk_is_one_line_and_exit_2(workdir):
    """The cases done (their artefacts on disk, the table removed), the sweep again with 8 kB
    per file: it takes the rows from the artefacts, and sweep.h5 does not fit.  One line
    naming sweep.h5, exit 2, no sweep.h5 and no temporary file under outputs/."""
    first = subprocess.run(adeptsim_cmd() + ["sweep", str(_sweep_file()), "--workers", "1"], cwd=workdir, env=ENV,
                           capture_output=True, text=True, timeout=120)
    assert first.returncode == 0, first.stderr[-3000:]
    for name in ("sweep.csv", "sweep.h5"):
        (workdir / "outputs" / "s" / name).unlink()
    proc = start(["sweep", "s.yaml", "--workers", "1"], workdir, fsize=8_000)
    err = finish(proc, 120)
    assert proc.returncode == 2, (proc.returncode, err[-4000:])
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert "Traceback" not in err, err[-4000:]
    assert lines[-1] == "adeptsim: error: cannot write outputs/s/sweep.h5: File too large", lines[-4:]
    assert len([ln for ln in lines if "error:" in ln]) == 1, lines
    assert not (workdir / "outputs" / "s" / "sweep.h5").exists()
    assert no_temporary_files(workdir / "outputs")


# ---- concurrent runs ---------------------------------------------------------------------------


@pytest.mark.parametrize("shared", ["out", "storage"])
def test_two_runs_at_once_on_a_new_study_end_well(tiny, workdir, shared):
    """Two optimize runs started together, into one new folder or on one new --storage: no
    traceback (no IntegrityError of the tables' creation); into one folder the second is
    refused in one line (exit 2) or both end well; on one storage both end well and share the
    study (no RUNNING trial left)."""
    data = yaml.safe_load(tiny.read_text())
    data["optimize"]["trials"] = 6
    tiny.write_text(yaml.safe_dump(data))
    if shared == "out":
        runs = [["--out", "o"], ["--out", "o"]]
        db = workdir / "o" / "study.db"
    else:
        db = workdir / "shared.db"
        runs = [["--out", "a", "--storage", f"sqlite:///{db}"], ["--out", "b", "--storage", f"sqlite:///{db}"]]
    procs = [start(["optimize", tiny, "--no-figures", *r], workdir) for r in runs]
    errs = [finish(p, 120) for p in procs]
    codes = [p.returncode for p in procs]
    for e in errs:
        assert "Traceback" not in e and "IntegrityError" not in e, e[-4000:]
    if shared == "out":
        assert sorted(codes) in ([0, 0], [0, 2]), (codes, errs)
        for c, e in zip(codes, errs):
            if c == 2:
                err_lines = [ln for ln in e.strip().splitlines() if "error:" in ln]
                assert len(err_lines) == 1 and "another adeptsim optimize" in err_lines[0] and "o" in err_lines[0], e
    else:
        assert codes == [0, 0], errs
    st = states(db)
    done = sum(s in ("COMPLETE", "PRUNED") for s in st)
    # two processes on one study: the one running when the other saw the sixth end finishes it
    assert "RUNNING" not in st and 6 <= done <= 6 + (shared == "storage"), st


def test_a_second_sweep_on_a_folder_being_written_is_refused(workdir):
    """While a sweep writes outputs/s, the same sweep again is refused at once in one line
    naming the folder (exit 2), and the first one's table is left as it writes it."""
    from adeptsim.study.sweep_table import read_rows

    sweep = _sweep_file(400)  # long enough to still run under a loaded machine's start-up of the second
    first = start(["sweep", sweep, "--workers", "1"], workdir)
    table = workdir / "outputs" / "s" / "sweep.csv"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and first.poll() is None and not table.exists():
        time.sleep(0.05)
    assert first.poll() is None, finish(first)
    second = subprocess.run(adeptsim_cmd() + ["sweep", str(sweep), "--workers", "1"], cwd=workdir, env=ENV,
                            capture_output=True, text=True, timeout=60)
    still = first.poll() is None
    err = interrupt(first, 120)
    assert second.returncode == 2, (second.returncode, second.stderr[-4000:])
    lines = one_clean_line(second.stderr, 1)
    assert "outputs/s" in lines[0] and "another adeptsim sweep" in lines[0], lines
    assert still, "the first sweep ended before the second was refused: nothing was checked"
    # interrupted (130), or finished (0) in the moment between the check above and the signal
    assert first.returncode in (0, 130), err[-3000:]
    rows = read_rows(table)
    assert len({r["case"] for r in rows}) == len(rows)  # one writer: no row twice
