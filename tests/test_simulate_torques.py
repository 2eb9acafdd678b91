"""``simulate --direct --torques FILE``: torque files with a header line or on another time grid,
which run each metric belongs to, and loop-closure failures named in the user's terms."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from adeptsim import binding
from adeptsim.errors import ClosureError, InputError
from adeptsim.stages import simulate_stage
from adeptsim.stages.torques import on_case_grid, read_torques
from cli_helpers import failed_cleanly, run

SET1 = "cases/thesis/set1.yaml"
FAST = ["--set", "sampling.rate=2000", "--set", "simulation.hold_time=0.02"]


def test_a_csv_header_line_is_accepted(tmp_path):
    p = tmp_path / "tau.csv"
    p.write_text("t,tau_l,tau_r\n0,1,2\n0.5,3,4\n1,5,6\n")
    t, tau = read_torques(p)
    assert t.tolist() == [0.0, 0.5, 1.0] and tau.tolist() == [[1, 2], [3, 4], [5, 6]]
    q = tmp_path / "tau.txt"
    q.write_text("# torques [N m]\n1 2\n3 4\n")
    t, tau = read_torques(q)
    assert t is None and tau.shape == (2, 2)


def test_torques_on_another_grid_are_interpolated_and_say_so(tmp_path):
    # torques linear in time are reproduced exactly by linear interpolation on any grid
    t_file = np.linspace(0.0, 0.5, 51)
    np.savetxt(tmp_path / "lin.csv", np.column_stack([t_file, 2.0 * t_file, 1.0 - t_file]), delimiter=",",
               header="t,tau_l,tau_r", comments="")
    t_case = np.concatenate([np.linspace(0.0, 0.3, 301), [0.3], np.linspace(0.3005, 0.5, 400)])  # a repeated node
    said = []
    tau = on_case_grid(tmp_path / "lin.csv", t_case, said.append)
    assert np.allclose(tau[:, 0], 2.0 * t_case, atol=1e-12) and np.allclose(tau[:, 1], 1.0 - t_case, atol=1e-12)
    assert len(said) == 1 and "interpolated" in said[0] and "702 time nodes" in said[0]
    # the same nodes: taken as they are, nothing said
    np.savetxt(tmp_path / "same.csv", np.column_stack([t_case, t_case, t_case]), delimiter=",")
    said.clear()
    assert np.array_equal(on_case_grid(tmp_path / "same.csv", t_case, said.append)[:, 0], t_case) and not said


@pytest.mark.parametrize("rows,needles", [
    ("0,1,2\n0.2,3,4\n", ["covers 0 .. 0.2 s", "t = 0 .. 0.5 s", "702 time nodes"]),   # too short
    ("1,2\n3,4\n", ["2 rows without a time column", "702 time nodes"]),
    ("0,1,2\n0.6,3,4\n0.5,3,4\n", ["decreases"]),
    ("0,1,nan\n0.5,1,2\n", ["non-finite"]),
    ("0,1,2,3\n0.5,1,2,3\n", ["expected columns"]),
])
def test_torques_that_do_not_fit_are_refused_with_the_expected_grid(tmp_path, rows, needles):
    p = tmp_path / "bad.csv"
    p.write_text(rows)
    t_case = np.concatenate([np.linspace(0.0, 0.3, 301), [0.3], np.linspace(0.3005, 0.5, 400)])
    with pytest.raises(InputError) as info:
        on_case_grid(p, t_case)
    assert str(info.value).startswith(f"--torques {p}: ")
    for n in needles:
        assert n in str(info.value), (n, str(info.value))


def _raise_closure(*a, **k):
    raise ClosureError("configuration 87: loop closure did not converge", t=0.213)


def test_loop_closure_lost_under_the_torques_names_the_file_and_the_time(workdir, runner, monkeypatch):
    np.savetxt("tau.csv", np.zeros((3, 3)))  # read before the direct model (which is replaced here)
    monkeypatch.setattr(simulate_stage, "on_case_grid", lambda path, t, log=None: np.zeros((t.size, 2)))
    monkeypatch.setattr(binding, "direct_dynamics", _raise_closure)
    res = run(runner, "simulate", SET1, *FAST, "--direct", "--torques", "tau.csv", "-o", "d.h5")
    failed_cleanly(res, "--torques tau.csv: the mechanism cannot follow these torques (loop closure lost at t = 0.213 s)")
    assert "configuration" not in res.stderr and not Path("d.h5").exists()


def test_loop_closure_lost_in_the_inverse_model_names_the_cycle_time(workdir, runner, monkeypatch):
    monkeypatch.setattr(binding, "simulate_cycle", _raise_closure)
    res = run(runner, "simulate", SET1, *FAST, "-o", "s.h5")
    failed_cleanly(res, "set1.yaml", "profile.cycle_time", "t = 0.213 s", "0.3 s cycle")
    assert not Path("s.h5").exists() and not list(Path("outputs").rglob("simulate*.h5"))


@pytest.mark.slow
def test_the_driven_run_gives_the_main_metrics(workdir, runner):
    # the case's 20 kHz (the step is 1 / sampling.rate): the file's torques on every other node,
    # 100 us apart, interpolate to the IDM's peak within the tolerance below; at FAST's 2 kHz
    # (1 ms apart) the interpolation alone moves the peak by 1.5 %
    fine = ["--set", "simulation.hold_time=0.02"]
    res = run(runner, "simulate", SET1, *fine, "--json")
    assert res.exit_code == 0, res.stderr
    idm = json.loads(res.stdout)
    assert idm["metrics_run"] == "inverse" and idm["direct"] is False
    folder = next(Path("outputs").glob("set1-*"))
    with h5py.File(folder / "simulate.h5") as f:
        t, tau = f["sim/t"][:], f["sim/tau"][:]
    # the IDM torques plus 1 %, on a grid of every other node, with a header line
    keep = np.unique(np.r_[np.arange(0, t.size, 2), t.size - 1])
    np.savetxt("tau.csv", np.column_stack([t[keep], 1.01 * tau[keep]]), delimiter=",", header="t,tau_l,tau_r",
               comments="")
    res = run(runner, "simulate", SET1, *fine, "--direct", "--torques", "tau.csv", "--json")
    assert res.exit_code == 0, res.stderr
    assert "interpolated" in res.stderr
    m = json.loads(res.stdout)
    assert m["metrics_run"] == "direct" and m["direct"] is True and len(m["torques_sha256"]) == 16
    # the main torque metric is the file's (1.01 times the IDM's); the IDM run's keep the prefix idm_
    assert m["idm_max_torque_nm"] == idm["max_torque_nm"]
    assert m["max_torque_nm"] == pytest.approx([1.01 * v for v in idm["max_torque_nm"]], rel=2e-3)
    # open loop, 1 % more torque than the desired motion needs: the driven run leaves it behind
    assert m["max_position_error_m"] > 10 * m["idm_max_position_error_m"]
    assert [p.name for p in folder.glob("simulate-direct*.h5")] == [f"simulate-direct-torques{m['torques_sha256'][:8]}.h5"]


@pytest.mark.slow
def test_a_motion_the_elastic_robot_cannot_follow_names_the_cycle_time_and_the_time(workdir, runner):
    # 1000 kg at the tool over a 50 ms cycle: the deflection grows until the loops cannot close
    res = run(runner, "simulate", SET1, "--set", "sampling.rate=2000", "--set", "payload=1000",
              "--set", "profile.cycle_time=0.05", "-o", "s.h5")  # lost in the hold, at about 0.16 s
    failed_cleanly(res, "profile.cycle_time", "loop closure lost at t = ", "lengthen profile.cycle_time")
    assert "configuration" not in res.stderr and not Path("s.h5").exists()
