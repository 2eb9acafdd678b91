"""adeptsim sweep: bad input ends in one line and exit 2 with nothing written; a small sweep
on a local Dask cluster equals the same cases run one by one with `adeptsim simulate --json`;
a failed case is recorded and the sweep goes on; resume; a dead worker's case is re-run."""

from __future__ import annotations

import json
import os
import socket
from pathlib import Path

import h5py
import pytest
import yaml

from cli_helpers import failed_cleanly, run

from adeptsim.study.sweep_table import read_h5, read_rows


def sweep_file(data: dict, name: str = "s.yaml") -> Path:
    p = Path(name)
    p.write_text(yaml.safe_dump(data))
    return p


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def nothing_written(root: Path) -> bool:
    return not (root / "outputs").exists()


BAD = [
    ({"base": "cases/thesis/set2.yaml", "grid": {"payload": [1.0], "profile.lawz": ["poly7"]}}, [],
     ["s.yaml", "grid.profile.lawz", "unknown key 'lawz'"]),
    ({"base": "cases/thesis/set2.yaml", "zip": {"payload": [1.0, 2.0], "profile.cycle_time": [0.3]}}, [],
     ["s.yaml", "zip", "equal lengths", "payload: 2", "profile.cycle_time: 1"]),
    ({"base": "cases/thesis/set2.yaml", "stage": "ik", "grid": {"payload": [1.0]}},
     ["--scheduler", "tcp://127.0.0.1:{port}", "--timeout", "1"], ["--scheduler", "cannot reach", "127.0.0.1"]),
    ({"base": "cases/thesis/set2.yaml", "stage": "ik", "grid": {"payload": [1.0]}},
     ["--out", "/proc/adeptsim-sweep"], ["--out", "/proc/adeptsim-sweep", "not writable"]),
    ({"base": "cases/thesis/set2.yaml", "stage": "ik", "grid": {"payload": [1.0]}},
     ["--out", "cases/thesis/set2.yaml/sub"], ["--out", "not writable"]),
    ({"base": "cases/thesis/set2.yaml", "stage": "ik", "grid": {"payload": [1.0]}},
     ["--plot", "payload", "profile.law", "max_torque_nm_0"], ["--plot KEY_Y", "'profile.law' is not a swept key"]),
]


@pytest.mark.parametrize("data, args, needles", BAD)
def test_bad_input_one_line_exit_2_nothing_written(workdir, runner, data, args, needles):
    port = free_port()
    p = sweep_file(data)
    args = [a.format(port=port) for a in args]
    res = run(runner, "sweep", p, *args)
    failed_cleanly(res, *[n.format(port=port) for n in needles])
    assert nothing_written(workdir)
    assert not Path("/proc/adeptsim-sweep").exists()


def test_a_users_table_is_not_overwritten(workdir, runner):
    p = sweep_file({"base": "cases/thesis/set2.yaml", "stage": "ik", "grid": {"payload": [1.0]}})
    Path("mine").mkdir()
    Path("mine/sweep.csv").write_text("a,b\n1,2\n")
    failed_cleanly(run(runner, "sweep", p, "--out", "mine"), "mine/sweep.csv", "not a sweep table")
    assert Path("mine/sweep.csv").read_text() == "a,b\n1,2\n"


@pytest.mark.slow
def test_sweep_equals_one_by_one_records_failures_and_resumes(workdir, runner):
    """Three simulate cases (one a bad combination of values) on 2 local workers, then each
    case with `adeptsim simulate --set ... --json`: the same numbers; the failed case is a row
    with its message; exit 1; a second run evaluates nothing again."""
    short = {"simulation.hold_time": 0.02}
    base = yaml.safe_load(Path("cases/thesis/set1.yaml").read_text())
    base.update(name="sw")
    base.setdefault("simulation", {})["hold_time"] = short["simulation.hold_time"]
    Path("base.yaml").write_text(yaml.safe_dump(base))
    p = sweep_file({"base": "base.yaml", "stage": "simulate",
                    "zip": {"payload": [0.1, 3.0, 0.1], "profile.accel_fraction": [None, None, 0.2]}})
    res = run(runner, "sweep", p, "--workers", "2", "--json")
    assert res.exit_code == 1, res.stderr
    summary = json.loads(res.stdout)
    assert summary["cases"] == 3 and summary["ok"] == 2 and summary["failed"] == 1
    rows = read_rows(Path("outputs/s/sweep.csv"))
    assert [r["case"] for r in rows] == [0, 1, 2]
    assert [r["status"] for r in rows] == ["ok", "ok", "failed"]
    assert "accel_fraction" in rows[2]["error"] and "trapezoid" in rows[2]["error"]
    cols, h5 = read_h5(Path("outputs/s/sweep.h5"))
    assert list(h5["status"]) == ["ok", "ok", "failed"]
    # the two payloads share path, profile and ik (no law here reads the payload): each case
    # folder shows the stored file itself, a hard link, not a stamped copy (when both workers
    # computed it at once, the first file stored is the one both link)
    for stage in ("path", "profile", "ik"):
        views = [Path(r["artifact"]).parent / f"{stage}.h5" for r in rows[:2]]
        with h5py.File(views[0]) as f0:
            stored = Path("outputs/.store") / stage / f"{f0.attrs['identity']}.h5"
        assert all(os.path.samefile(v, stored) for v in views), stage
        assert stored.stat().st_nlink == 3, stage  # the store and two views
    for r in rows[:2]:
        assert Path(r["artifact"]).is_file()
        one = run(runner, "simulate", "base.yaml", "--set", f"payload={r['payload']}", "--json")
        assert one.exit_code == 0, one.stderr
        ref = json.loads(one.stdout)
        for key in ("rms_accel_error_m_s2", "max_deflection_m", "residual_vibration_m", "n_steps"):
            assert r[key] == pytest.approx(ref[key], rel=1e-12), key
        assert [r["max_torque_nm_0"], r["max_torque_nm_1"]] == pytest.approx(ref["max_torque_nm"], rel=1e-12)
        assert h5["max_deflection_m"][r["case"]] == pytest.approx(ref["max_deflection_m"], rel=1e-12)
    # a heavier payload deflects more (a physical check that the keys reached the cases)
    assert rows[1]["max_deflection_m"] > rows[0]["max_deflection_m"]
    again = run(runner, "sweep", p, "--workers", "1", "--json")  # nothing to run: no cluster
    assert again.exit_code == 1
    s2 = json.loads(again.stdout)
    assert s2["reused"] == 2 and s2["failed"] == 1
    assert [r["max_deflection_m"] for r in read_rows(Path("outputs/s/sweep.csv"))][:2] == \
        [r["max_deflection_m"] for r in rows[:2]]


@pytest.mark.slow
def test_a_dead_workers_case_is_run_again(workdir):
    """The evaluator kills its worker at its first call; Dask re-runs that case on a live
    worker and the row is ok.  A case that leaves the workspace fails on its worker and
    is recorded with its message."""
    from adeptsim.study.sweep import run_sweep
    from adeptsim.study.sweep import read_sweep as load_sweep

    import test_sweep_helpers

    p = sweep_file({"base": "cases/thesis/set2.yaml", "stage": "modal",
                    "zip": {"payload": [1.0, 1.0], "path.pick": [[-0.175, 0.325], [0.0, 0.9]]}})
    s = run_sweep(load_sweep(p), Path("outputs/s"), workers=2, evaluator=test_sweep_helpers.die_once,
                  out_root=Path("outputs"))
    rows = read_rows(Path("outputs/s/sweep.csv"))
    assert s.failed == 1 and [r["status"] for r in rows] == ["ok", "failed"], rows
    assert Path("outputs/died-once").is_file()                   # a worker did die
    assert rows[0]["frequencies_hz_0_0"] > 0 and Path(rows[0]["artifact"]).is_file()
    assert "0.9" in rows[1]["error"] or "reach" in rows[1]["error"].lower(), rows[1]["error"]


@pytest.mark.slow
def test_a_case_that_always_kills_its_worker_fails_alone_not_its_batch(workdir):
    """Cheap modal cases in batches of several; the case with payload 3.0 kills its worker
    every time.  Dask re-runs its batch (allowed-failures 1 here: two deaths), the sweep then
    runs that batch's cases one a task, and only the case at fault fails (two more deaths)."""
    import dask
    import distributed  # noqa: F401  its config defaults loaded before the override (which
    # would otherwise take the whole 'distributed' section with it when it ends)

    from adeptsim.study.sweep import run_sweep
    from adeptsim.study.sweep import read_sweep as load_sweep

    import test_sweep_helpers

    payloads = [round(0.5 * k, 1) for k in range(1, 21)]          # 0.5 ... 10.0; 3.0 is case 5
    p = sweep_file({"base": "cases/thesis/set2.yaml", "stage": "modal", "grid": {"payload": payloads}})
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        s = run_sweep(load_sweep(p), Path("outputs/s"), workers=2, evaluator=test_sweep_helpers.die_at_payload_3,
                      out_root=Path("outputs"), in_flight_per_thread=1, batch_seconds=100.0)
    rows = {r["case"]: r for r in read_rows(Path("outputs/s/sweep.csv"))}
    assert sorted(rows) == list(range(20)) and s.failed == 1
    assert rows[5]["status"] == "failed" and "KilledWorker" in rows[5]["error"], rows[5]
    assert all(r["status"] == "ok" and r["frequencies_hz_0_0"] > 0 for i, r in rows.items() if i != 5)
    # four deaths: two of the batch that held case 5 (so it was not alone), two of it alone
    assert len(list(Path("outputs").glob("died-*"))) == 4


@pytest.mark.slow
def test_ctrl_c_leaves_no_partial_artefact_and_the_next_run_finishes(workdir):
    """SIGINT to the whole process group (what a terminal's Ctrl-C does) once a few cases are
    in the table: exit 130, the finished rows kept, no temporary file anywhere under outputs/;
    the same command again runs only the rest."""
    import os
    import signal
    import subprocess
    import sys
    import time

    exe = str(Path(sys.executable).with_name("adeptsim"))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    sweep_file({"base": "cases/thesis/set2.yaml", "stage": "modal",
                "grid": {"payload": [0.0, 0.75, 1.5, 2.25, 3.0, 3.75, 4.5, 5.25, 6.0, 6.75],
                         "robot.proximal.diameter": [round(0.03 + 0.0005 * k, 4) for k in range(20)]}}, "ms.yaml")
    n = 200  # enough cases that the signal lands while some are still to run, on a fast machine too
    # (40 modal cases could all be done between two polls once the case folders became links)
    args = [exe, "sweep", "ms.yaml", "--workers", "2"]
    # the child starts with SIGINT at its default, as from a terminal: an ignored SIGINT (a
    # disposition the test runner's process may have been left with) would be inherited
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    table = Path("outputs/ms/sweep.csv")
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if table.exists() and len(table.read_text().splitlines()) >= 3:  # header + 2 rows
            break
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    # the sweep's own hint, or the generic interrupt line when the signal lands outside its loop
    assert "run the same command again" in err or "adeptsim: interrupted; no artefact written" in err, err
    done = read_rows(table)
    assert 2 <= len(done) < n
    assert not [p for p in Path("outputs").rglob("*") if ".tmp" in p.name]
    # the cases with an artefact: those in the table, and those a stopped batch had finished
    finished = len(list(Path("outputs").glob("*/modal.h5")))
    assert len(done) <= finished < n
    again = subprocess.run(args + ["--json"], capture_output=True, text=True, env=env, timeout=300)
    assert again.returncode == 0, again.stderr
    s = json.loads(again.stdout)
    assert s["ok"] == n and s["reused"] == finished   # none of them evaluated again
    assert sorted(r["case"] for r in read_rows(table)) == list(range(n))
