"""CLI of issue 10: JSON keys of profile/simulate, bad shaping and motor input (one line,
exit 2, no artefact), the shape command."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cli_helpers import failed_cleanly, run

SET2 = "cases/thesis/set2.yaml"


def _no_artefact(root: Path):
    return not list(Path(root).rglob("profile.h5")) and not list(Path(root).rglob("simulate.h5"))


def test_profile_json_reports_cycle_and_shaper_duration(workdir, runner):
    res = run(runner, "profile", SET2, "--json", "--set", "profile.law=bangbang",
              "--set", "profile.shaper={type: zv, modes: [1], frequency: [50.0]}")
    assert res.exit_code == 0, res.stderr
    js = json.loads(res.stdout)
    assert js["cycle_time_s"] == 0.43
    assert abs(js["shaper_duration_s"] - 0.01) < 1e-12   # half a period of 50 Hz
    plain = json.loads(run(runner, "profile", SET2, "--json").stdout)
    assert plain["shaper_duration_s"] == 0.0 and plain["cycle_time_s"] == 0.43


@pytest.mark.parametrize("sets, needles", [
    (["profile.shaper={type: zvdd}"], ["profile.shaper.type", "zv"]),
    (["profile.shaper={type: zv, modes: [1], frequency: [0]}"], ["profile.shaper.frequency", "greater than 0"]),
    (["profile.shaper={type: zv, modes: [1], frequency: [-5]}"], ["profile.shaper.frequency"]),
    (["profile.shaper={type: zv, modes: [40]}"], ["profile.shaper.modes", "does not exist"]),
    (["profile.shaper={type: 2hump_ei, modes: [1], frequency: [2.0]}"], ["profile.shaper", "longer than the cycle"]),
    (["profile.law=time_optimal", "robot.motors={max_torque: [1, 1], max_speed: [30, 30]}"],
     ["robot.motors.max_torque", "no trajectory"]),
    (["profile.law=time_optimal"], ["robot.motors"]),
    (["profile.law=bangbang", "profile.max_jerk=100"], ["profile", "max_jerk applies only to law 'jerk_limited'"]),
])
def test_bad_shaping_input(workdir, runner, sets, needles):
    args = ["profile", SET2]
    for s in sets:
        args += ["--set", s]
    res = run(runner, *args)
    assert failed_cleanly(res, *needles)
    assert _no_artefact(workdir / "outputs") if (workdir / "outputs").exists() else True


def test_shape_command_bad_shaper(workdir, runner):
    res = run(runner, "shape", SET2, "--shaper", "nope", "--ratios", "1.0")
    assert failed_cleanly(res, "--shaper", "nope")


@pytest.mark.slow
def test_shape_command_writes_the_sensitivity(workdir, runner):
    res = run(runner, "shape", SET2, "--set", "profile.law=bangbang", "--set", "sampling.rate=10000",
              "--shaper", "zv", "--mode", "1", "--ratios", "1.0", "--json")
    assert res.exit_code == 0, res.stderr
    js = json.loads(res.stdout)
    assert js["ratios"] == [1.0] and js["modes"] == [1] and js["space"] == "task"
    zv = js["shapers"]["zv"]
    # half a period of mode 1: thesis section 4.2.1 gives 58 +/- 1 Hz with 6 kg, 1 / (2 f1) = 8.5-8.8 ms
    assert abs(zv["shaper_duration_s"] - 0.0085) < 3e-4
    assert zv["modal_ratio"][0][0] < 0.2                          # mode 1 cancelled at r = 1
    assert list(Path("outputs").rglob("shape*.h5"))
