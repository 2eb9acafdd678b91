"""`adeptsim simulate` from the shell: upstream stages, JSON keys, --direct, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from cli_helpers import failed_cleanly, run

CASE = "cases/thesis/set1.yaml"
KEYS = ("max_torque_nm", "rms_accel_error_m_s2", "max_deflection_m", "terminal_position_error_m",
        "residual_position_m", "settling_time_s", "max_speed_m_s", "max_accel_m_s2", "psd_peaks_hz")


def test_simulate_on_a_fresh_tree_runs_its_upstream_stages_and_prints_the_metrics(workdir, runner):
    res = run(runner, "simulate", CASE, "--json")
    assert res.exit_code == 0, res.stderr
    m = json.loads(res.stdout)
    for k in KEYS:
        assert k in m, k
    assert len(m["max_torque_nm"]) == 2 and len(m["terminal_position_error_m"]) == 2
    assert m["settling_time_s"] is None                    # undamped: does not settle in 0.2 s
    for stage in ("path", "profile", "ik", "simulate"):
        assert Path(f"outputs/set1/{stage}.h5").is_file(), stage
    assert "running upstream stage" in res.stderr
    with h5py.File("outputs/set1/simulate.h5") as f:
        assert f.attrs["stage"] == "simulate"
        assert f["sim/tau"].shape == (f["sim/t"].shape[0], 2)
        assert f["sim/tau"].attrs["units"] == "N m"
    # the same case gives the same numbers; a fresh artefact is not recomputed upstream
    again = run(runner, "simulate", CASE, "--json")
    assert again.exit_code == 0 and json.loads(again.stdout) == m
    assert "running upstream stage" not in again.stderr


def test_damping_lets_the_vibration_settle(workdir, runner):
    res = run(runner, "simulate", CASE, "--set", "simulation.damping_ratio=0.05", "--json")
    assert res.exit_code == 0, res.stderr
    m = json.loads(res.stdout)
    assert m["settling_time_s"] is not None and 0.0 <= m["settling_time_s"] < 0.2


def test_direct_round_trip_from_the_cli_and_with_a_torque_file(workdir, runner):
    res = run(runner, "simulate", CASE, "--direct", "--json")
    assert res.exit_code == 0, res.stderr
    m = json.loads(res.stdout)
    assert m["direct_max_q_a_deviation_rad"] < 1e-5
    assert m["direct_max_position_deviation_m"] < 1e-6
    with h5py.File("outputs/set1/simulate-direct.h5") as f:  # --direct is in the artefact's name
        t, tau = f["sim/t"][:], f["sim/tau"][:]
    np.savetxt("tau.csv", np.column_stack([t, tau]), delimiter=",")
    res = run(runner, "simulate", CASE, "--direct", "--torques", "tau.csv", "-o", "own.h5", "--json")
    assert res.exit_code == 0, res.stderr
    assert json.loads(res.stdout)["direct_max_q_a_deviation_rad"] < 1e-5
    np.savetxt("short.csv", np.column_stack([t, tau])[:-3], delimiter=",")
    res = run(runner, "simulate", CASE, "--direct", "--torques", "short.csv", "-o", "short.h5")
    failed_cleanly(res, "--torques", "short.csv", "time nodes")
    assert not Path("short.h5").exists()


@pytest.mark.parametrize("override, needles", [
    ("payload=-0.5", ("set1.yaml", "payload")),
    ("simulation.settle_band=0", ("set1.yaml", "simulation.settle_band")),
    ("simulation.settle_band=-1e-5", ("set1.yaml", "simulation.settle_band")),
    ("simulation.damping_ratio=1.5", ("set1.yaml", "simulation.damping_ratio")),
])
def test_bad_simulation_input_is_refused_with_one_line_and_no_artefact(workdir, runner, override, needles):
    res = run(runner, "simulate", CASE, "--set", override, "-o", "bad.h5")
    failed_cleanly(res, *needles)
    assert not Path("bad.h5").exists()


def test_a_trajectory_through_a_singularity_is_refused(workdir, runner):
    # the pick point 0.03 mm inside the reach of the right leg: that leg is stretched out (type I)
    res = run(runner, "simulate", CASE, "--set", "path.pick=[-0.05, 0.60236]", "--set", "path.traverse=0.05",
              "-o", "sing.h5")
    failed_cleanly(res, "singularity", "right leg")
    assert not Path("sing.h5").exists()
    assert not list(Path("outputs").glob("*/simulate.h5"))
