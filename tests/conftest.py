"""Shared fixtures: a scratch working directory with the thesis case files copied in."""

from __future__ import annotations

import fcntl
import importlib
import os
import shutil
import sys
from contextlib import contextmanager
from pathlib import Path

import pytest
from hypothesis import settings

REPO = Path(__file__).resolve().parents[1]
CASES = REPO / "cases"

settings.register_profile("adeptsim", derandomize=True, deadline=None, max_examples=60)
settings.load_profile("adeptsim")


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """cwd = a fresh folder holding a copy of cases/ (outputs/ lands there)."""
    shutil.copytree(CASES, tmp_path / "cases")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@contextmanager
def scratch_copy(tmp_path_factory, name: str):
    """A module-scoped ``workdir``: a fresh folder holding a copy of cases/, the cwd for the
    block (outputs/ lands there); yields the folder."""
    root = tmp_path_factory.mktemp(name)
    shutil.copytree(CASES, root / "cases")
    cwd = os.getcwd()
    os.chdir(root)
    try:
        yield root
    finally:
        os.chdir(cwd)


def small_sweep_table(folder: Path, metric: str, value) -> Path:
    """A sweep table (sweep.h5 in ``folder``) of payload x cycle time x law, every row ``ok``
    with ``metric = value(payload, t_f, law)``: 2 laws x 3 payloads x 2 cycle times."""
    from adeptsim.study.sweep_table import SweepTable

    t = SweepTable(folder, ["payload", "profile.cycle_time", "profile.law"])
    t.start()
    i = 0
    for law in ("poly7", "bangbang"):
        for p in (0.5, 1.0, 2.0):
            for tf in (0.3, 0.4):
                t.add({"case": i, "payload": p, "profile.cycle_time": tf, "profile.law": law, "status": "ok",
                       "error": "", "artifact": "a.h5", "wall_time_s": 0.1, "case_id": "x", "identity": "y",
                       metric: value(p, tf, law)})
                i += 1
    t.close()
    return folder / "sweep.h5"


def modules_loaded(code: str, prefixes: tuple[str, ...]) -> list[str]:
    """The modules named ``prefixes*`` that a fresh interpreter has loaded after running
    ``code`` (a layer that must not load another: the report and the dynamics)."""
    import json
    import subprocess

    probe = f"{code}\nimport json as _j, sys as _s; print(_j.dumps(sorted(m for m in _s.modules if m.startswith({prefixes!r}))))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


@pytest.fixture
def runner():
    from typer.testing import CliRunner

    return CliRunner()


@pytest.fixture
def counts(monkeypatch):
    """How many times each stage function runs: the registered functions wrapped (and the
    in-process API's memory cache emptied before and after, so that every run is counted)."""
    import functools
    from collections import Counter
    from dataclasses import replace

    from adeptsim import pipeline
    from adeptsim.study import evaluate as ev

    ev.clear_cache()
    n: Counter = Counter()
    for name in ("path", "profile", "ik", "modal", "simulate", "workspace"):
        st = pipeline.STAGES[name]

        @functools.wraps(st.run)  # the stage's options are its run's keyword-only parameters
        def counted(*a, _fn=st.run, _name=name, **k):
            n[_name] += 1
            return _fn(*a, **k)

        monkeypatch.setitem(pipeline.STAGES, name, replace(st, run=counted))
    yield n
    ev.clear_cache()


# ----------------------------------------------------------------------------- compiled engine
#: ``ADEPTSIM_REQUIRE_ENGINE=1`` (set by ``make test``/``make test-slow`` and so by CI): the
#: compiled engine must be built (setup.py then fails the install without it) and the tests
#: that need it fail instead of skipping.  Without it, an install without a C compiler runs the
#: numpy recurrence and those tests skip.
REQUIRE_ENGINE = os.environ.get("ADEPTSIM_REQUIRE_ENGINE", "") == "1"


def engine_built() -> bool:
    """Whether the compiled engine ``adeptsim.dynamics._engine`` imports."""
    try:
        importlib.import_module("adeptsim.dynamics._engine")
    except ImportError:
        return False
    return True


@pytest.fixture
def compiled_engine():
    """For a test that needs the compiled engine: a failure when ``ADEPTSIM_REQUIRE_ENGINE=1``
    and it is not built, a skip otherwise (an install without a C compiler)."""
    if not engine_built():
        msg = "the compiled engine adeptsim.dynamics._engine is not built (no C compiler at install?)"
        if REQUIRE_ENGINE:
            pytest.fail(msg + "; ADEPTSIM_REQUIRE_ENGINE=1 requires it", pytrace=False)
        pytest.skip(msg)


# ----------------------------------------------------------------------------- thesis reproduction
# One `adeptsim reproduce` per test session, shared by every test that reads it, also across
# the xdist workers of `make test`: each part is computed once, by the first worker that needs
# it, under a file lock in the session's common temporary folder; a worker that asks while
# another computes it waits, then reads it.  The readers of the reproduction are one xdist
# group ("thesis_reproduction": test_thesis_reproduction.py, test_engine_regression.py), so
# that one worker runs them and the other never waits for it.


def _session_dir(tmp_path_factory) -> Path:
    """A folder common to every worker of this test session (the base temporary folder of the
    session under xdist, of the process otherwise)."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@contextmanager
def _locked(path: Path):
    with open(path, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _once(tmp_path_factory, name: str, make) -> None:
    """``make()`` once per test session for ``name`` (whichever worker asks first; the others
    wait for it); a failure is recorded and raised again in every worker, not recomputed."""
    root = _session_dir(tmp_path_factory)
    done, failed = root / f"{name}.done", root / f"{name}.failed"
    with _locked(root / f"{name}.lock"):
        if failed.exists():
            pytest.fail(f"{name} failed in another worker of this session:\n{failed.read_text()}", pytrace=False)
        if not done.exists():
            try:
                make()
            except BaseException as exc:
                failed.write_text(f"{type(exc).__name__}: {exc}")
                raise
            done.touch()


def _thesis_out(tmp_path_factory) -> Path:
    return _session_dir(tmp_path_factory) / "thesis"


def elastic_robot_runs() -> list[int]:
    """Indexes in :func:`adeptsim.study.reproduce.thesis_runs` of the runs of the report section
    on the elastic robot (sets 1-3 under motor limits: time_optimal, shaped, jerk-limited,
    elastic_optimal), most of the reproduction's cost."""
    from adeptsim.study.reproduce import ELASTIC_FOLDER, thesis_runs

    return [i for i, r in enumerate(thesis_runs()) if r.folder == ELASTIC_FOLDER]


def thesis_run(tmp_path_factory, index: int) -> Path:
    """Run ``thesis_runs()[index]`` of the session's reproduction into its store (once per
    session, whichever worker asks first: tests/test_thesis_elastic_runs.py on one worker and
    the fixture ``thesis`` on the other share the elastic-robot runs between them); return the
    reproduction's ``OUT`` (the store root is ``OUT/artefacts``)."""
    from adeptsim.study.reproduce import execute, thesis_runs

    run = thesis_runs()[index]
    out = _thesis_out(tmp_path_factory)
    _once(tmp_path_factory, f"thesis-run-{index}", lambda: execute(run, CASES / "thesis", out / "artefacts"))
    return out


@pytest.fixture(scope="session")
def thesis_simulations(tmp_path_factory) -> Path:
    """``OUT``, whose ``artefacts/`` (a store root) holds the 44 chapter-4 simulations of the
    reproduction (sets 1-4, the simulate runs of :func:`adeptsim.study.reproduce.thesis_runs`
    into the root's case folders), executed as ``adeptsim reproduce`` executes them; the
    fixture ``thesis`` runs the command over the same ``OUT``, which finds them stored."""
    out = _thesis_out(tmp_path_factory)

    def make() -> None:
        from adeptsim.study.reproduce import execute, thesis_runs

        for run in thesis_runs():
            if run.stage == "simulate" and not run.folder:
                execute(run, CASES / "thesis", out / "artefacts")

    _once(tmp_path_factory, "thesis-simulations", make)
    return out


@pytest.fixture(scope="session")
def thesis(tmp_path_factory, thesis_simulations) -> Path:
    """``OUT`` of ``adeptsim reproduce --no-figures --no-shaping --no-tracking --no-elastic
    --no-fecheck --out OUT`` (every case of chapters 2-4), run once per test session;
    ``OUT/stdout.txt`` holds what the command printed (one line per table with its verdict)."""
    out = thesis_simulations

    def make() -> None:
        from typer.testing import CliRunner

        from adeptsim.cli import app

        # the thesis's chapters only: the elastic-robot section (its 12 runs: test-slow,
        # test_thesis_elastic_runs.py), the shaping chapter, the closed-loop section and the FE
        # section have tests of their own (test_report_elastic.py, test_shaping_report.py,
        # test_report_tracking.py, test_report_fecheck.py)
        res = CliRunner().invoke(app, ["reproduce", "--out", str(out), "--cases", str(CASES / "thesis"),
                                       "--no-figures", "--no-shaping", "--no-tracking", "--no-elastic", "--no-fecheck"])
        assert res.exit_code == 0, res.stderr
        tmp = out / "stdout.txt.tmp"
        tmp.write_text(res.stdout)
        tmp.replace(out / "stdout.txt")

    _once(tmp_path_factory, "thesis-reproduce", make)
    return out


# ----------------------------------------------------------------------------- the clone stays clean
# A test writes into tmp_path (or the session's folder), never into the clone it runs in (a
# stage's default ``outputs/`` under the working folder, which is the clone under `make test`):
# the files git sees (untracked and ignored ones included) are listed when the session starts
# and again when it ends, and a file that appeared fails the session.  Only in the process that
# runs the session (the xdist controller, or plain pytest), and only in a git clone.
_CACHES = ("__pycache__/", ".pytest_cache/", ".hypothesis/", ".egg-info/", "build/")


def repo_files() -> set[str] | None:
    """What ``git status`` lists in the clone (untracked and ignored files too, caches of the
    test run and of Python left out), or None outside a git clone."""
    import subprocess

    try:
        res = subprocess.run(["git", "status", "--porcelain", "--ignored", "--untracked-files=all", "--", "."],
                             cwd=REPO, capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if res.returncode != 0:
        return None
    return {ln for ln in res.stdout.splitlines() if not any(c in ln for c in _CACHES) and not ln.endswith(".so")}


def pytest_sessionstart(session):
    if not hasattr(session.config, "workerinput"):
        session.config._adeptsim_repo_files = repo_files()


def pytest_sessionfinish(session, exitstatus):
    before = getattr(session.config, "_adeptsim_repo_files", None)
    if before is None or hasattr(session.config, "workerinput"):
        return
    new = sorted((repo_files() or set()) - before)
    if new:
        tr = session.config.pluginmanager.get_plugin("terminalreporter")
        msg = (f"the test session wrote into the clone {REPO} (write into tmp_path instead):\n  "
               + "\n  ".join(new[:20]))
        if tr is not None:
            tr.write_line(msg, red=True)
        else:
            sys.stderr.write(msg + "\n")
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
