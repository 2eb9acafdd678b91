"""The store under concurrent runs, a file-size limit and Ctrl-C, in real processes (issue 22);
and a test session leaves the clone as it was.

Each run is the console script with one stage slowed down (``SLOW="stage=seconds"``), so that
two runs overlap the way two long runs do: both past their checks before either writes."""

from __future__ import annotations

import json
import os
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest

from adeptsim import pipeline
from adeptsim.spec import load_case
from conftest import CASES, REPO, repo_files

pytestmark = pytest.mark.slow

DRIVER = r"""
import functools, os, sys, time
from dataclasses import replace
from adeptsim import pipeline
for item in filter(None, os.environ.get("SLOW", "").split(",")):
    name, seconds = item.split("=")
    st = pipeline.STAGES[name]
    @functools.wraps(st.run)
    def slow(*a, _f=st.run, _s=float(seconds), **k):
        sys.stderr.write("slow stage started\n"); sys.stderr.flush()
        time.sleep(_s)
        return _f(*a, **k)
    pipeline.STAGES[name] = replace(st, run=slow)
from adeptsim.cli import main
sys.argv = ["adeptsim", *sys.argv[1:]]
main()
"""


@pytest.fixture
def here(tmp_path):
    shutil.copytree(CASES, tmp_path / "cases")
    return tmp_path


def _start(cwd: Path, args: list[str], slow: str = "", **kw) -> subprocess.Popen:
    env = {**os.environ, "SLOW": slow}
    return subprocess.Popen([sys.executable, "-c", DRIVER, *args], cwd=cwd, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


def _wait_for(proc: subprocess.Popen, line: str, timeout: float = 30) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        got = proc.stderr.readline()
        if line in got:
            return
        if not got and proc.poll() is not None:
            break
    raise AssertionError(f"never printed {line!r}")


def _identity(path: Path) -> str:
    with h5py.File(path) as f:
        return str(f.attrs["identity"])


SET1 = "cases/thesis/set1.yaml"
OTHER = ["--set", "path.lift=0.03"]


@pytest.mark.parametrize("same_inputs", [False, True])
def test_two_runs_writing_one_output_file(here, same_inputs):
    """``adeptsim path set1.yaml -o same.h5`` twice at once (the second with other inputs, or the
    same): the check that same.h5 holds nothing of other inputs and the rename are one step
    under same.h5's lock, so the second refuses in one line (exit 2), or finds it up to date;
    same.h5 is the artefact of the run that says it wrote it, and no lock file is left."""
    a = _start(here, ["path", SET1, "-o", "same.h5", "--json"], slow="path=1.5")
    _wait_for(a, "slow stage started")  # a is past its check
    b = _start(here, ["path", SET1, *([] if same_inputs else OTHER), "-o", "same.h5", "--json"], slow="path=0")
    out_b, err_b = b.communicate(timeout=60)
    out_a, err_a = a.communicate(timeout=60)
    assert a.returncode == 0, err_a
    case_a = load_case(here / SET1)
    assert _identity(here / "same.h5") == pipeline.identity("path", case_a)
    if same_inputs:
        assert b.returncode == 0 and "up to date: same.h5" in err_b, err_b
        assert json.loads(out_b) == json.loads(out_a)
    else:
        assert b.returncode == 2, err_b
        assert err_b.strip().splitlines()[-1].startswith("adeptsim: error: same.h5: holds a 'path' artefact "
                                                         "of other inputs") and "Traceback" not in err_b
    assert "waiting for another adeptsim run writing same.h5" in err_b
    assert sorted(p.name for p in here.iterdir()) == ["cases", "same.h5"]  # path has no upstream; no lock left


def test_two_cases_with_one_name_at_once_leave_one_case_in_the_folder(here):
    """Two case files named set1 (another lift) at once: ``ik`` of one, ``path`` of the other,
    which ends last.  The folder shows one case whole (the last, with its case.yaml), never
    the path of one beside the profile and ik of the other; both cases' artefacts are stored."""
    (here / "other").mkdir()
    other = here / "other" / "set1.yaml"
    other.write_text((here / SET1).read_text().replace("lift: 0.025", "lift: 0.03"))
    a = _start(here, ["ik", SET1], slow="ik=0.5")
    _wait_for(a, "slow stage started")
    b = _start(here, ["path", str(other)], slow="path=2.5")
    _, err_a = a.communicate(timeout=60)
    _, err_b = b.communicate(timeout=60)
    assert a.returncode == 0 and b.returncode == 0, (err_a, err_b)
    case_a, case_b = load_case(here / SET1), load_case(other)
    folder = here / "outputs" / "set1"
    shown = {p.stem: _identity(p) for p in folder.glob("*.h5")}
    assert shown == {"path": pipeline.identity("path", case_b)}, shown
    assert load_case(folder / "case.yaml").full_hash() == case_b.full_hash()
    for c, stages in ((case_a, ("path", "profile", "ik")), (case_b, ("path",))):
        for s in stages:
            assert (here / "outputs" / ".store" / s / f"{pipeline.identity(s, c)}.h5").is_file()
    assert not list(here.rglob(".*.lock"))


def test_ctrl_c_leaves_the_case_folder_as_it_was(here):
    """The case edited, ``adeptsim profile`` interrupted while the profile runs: exit 130 with the
    interrupt line, the folder still shows the earlier case whole (not the new path beside the
    old profile), nothing half-written."""
    assert subprocess.run([sys.executable, "-c", DRIVER, "profile", SET1], cwd=here, capture_output=True).returncode == 0
    folder = here / "outputs" / "set1"
    before = {p.name: _identity(p) for p in folder.glob("*.h5")}
    case = here / SET1
    case.write_text(case.read_text().replace("lift: 0.025", "lift: 0.03"))
    proc = _start(here, ["profile", SET1], slow="profile=20")
    _wait_for(proc, "slow stage started")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().splitlines()[-1] == "adeptsim: interrupted; no artefact written", err
    assert {p.name: _identity(p) for p in folder.glob("*.h5")} == before
    assert not [p for p in here.rglob(".*") if p.is_file()]  # no temporary, no lock


def test_a_file_size_limit_in_the_console_script_is_one_line(here):
    """``ulimit -f 1000`` then ``adeptsim simulate``: one error line naming the stored file being
    written and the reason, exit 2, no traceback and none of h5py's finalizer noise, no
    temporary; the store holds whole files only."""
    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (1_024_000, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))

    res = subprocess.run([sys.executable, "-c", DRIVER, "simulate", SET1], cwd=here, capture_output=True,
                         text=True, preexec_fn=limit, timeout=120)
    ident = pipeline.identity("ik", load_case(here / SET1))
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and lines[-1] == f"adeptsim: error: cannot write outputs/.store/ik/{ident}.h5: File too large", res.stderr
    assert all(ln.startswith("adeptsim: running upstream stage") for ln in lines[:-1]), lines
    files = sorted(p.relative_to(here / "outputs").parts[1] for p in (here / "outputs").rglob("*") if p.is_file())
    assert files == ["path", "profile"]


def test_the_fecheck_tests_leave_the_clone_as_it_was():
    """tests/test_fecheck.py run from the clone, as `make test` runs it (a command there writes
    upstream artefacts under the working folder's outputs/): nothing new in the clone."""
    before = repo_files()
    if before is None:
        pytest.skip("not a git clone")
    res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "not slow",
                          "tests/test_fecheck.py", "-k", "short_cycle"], cwd=REPO, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stdout[-2000:]
    assert repo_files() == before
