"""`adeptsim track` from the CLI on a case of its own (thesis set 2, 6 kg, at 5 kHz sampling
with a 0.1 s hold for speed; 2 % modal damping; a stiff drive of 1 kg m^2 per rotor):

* elastic feedforward (not held) + a stable PD at the servo rate = the sampling rate reproduce
  the simulate artefact (end effector within 1 um, joint error < 1e-6 rad);
* where ``loop`` predicts negative margins (long delay, high bandwidth), track reports
  ``stable: false`` with exit 0 and no NaN in the JSON; where it predicts margins > 6 dB and
  30 deg, the run is bounded;
* motor limits below what the cycle needs: completes, saturates, tracks worse;
* bad inputs: one line naming the key, exit 2, no artefact.

The perfect-controller run is computed once (the control section is not an input of simulate)
and shared by the tests through one outputs folder.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from cli_helpers import failed_cleanly, run

pytestmark = pytest.mark.xdist_group("track_stage")

CASE = {
    "name": "trk",
    "robot": {"base_offset": 0.1, "proximal": {"length": 0.24, "diameter": 0.035, "n_modes": 3},
              "distal": {"length": 0.38079, "diameter": 0.035, "n_modes": 3}, "density": 2710.0,
              "youngs_modulus": 70.0e9, "working_mode": [1, -1]},
    "payload": 6.0,
    "profile": {"law": "poly7", "cycle_time": 0.43},
    "sampling": {"rate": 5000.0},
    "simulation": {"hold_time": 0.1, "damping_ratio": 0.02},
    "control": {"type": "pd", "bandwidth_hz": 30.0, "rotor_inertia": [1.0, 1.0], "feedforward": "elastic",
                "hold_feedforward": False},
}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("track")
    (d / "trk.yaml").write_text(yaml.safe_dump(CASE))
    return d


@pytest.fixture
def here(folder, monkeypatch):
    monkeypatch.chdir(folder)
    return folder


def _no_nan(obj):
    if isinstance(obj, dict):
        return all(_no_nan(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_no_nan(v) for v in obj)
    return not (isinstance(obj, float) and not math.isfinite(obj))


def _track(runner, *sets, out=None):
    args = ["track", "trk.yaml", "--json"] + [a for s in sets for a in ("--set", s)]
    if out:
        args += ["-o", out]
    res = run(runner, *args)
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout), res


def test_elastic_feedforward_and_a_stable_pd_reproduce_the_simulate_artefact(here, runner):
    m, res = _track(runner)
    assert m["stable"] is True and m["predicted_stable"] is True and m["status"] == "complete"
    with h5py.File("outputs/trk/simulate.h5") as s, h5py.File("outputs/trk/track.h5") as t:
        X_sim, q_sim = s["sim/X_actual"][:], s["sim/q_a"][:]
        X_trk, q_trk = t["track/X"][:], t["track/q_a"][:]
        assert t["track/t"].shape == s["sim/t"].shape
        for name in ("t", "q_a", "q_e", "tau_cmd", "tau", "tracking_error", "X", "position_error"):
            assert t[f"track/{name}"].shape[0] == X_sim.shape[0], name
    assert np.max(np.linalg.norm(X_trk - X_sim, axis=1)) < 1e-6            # end effector within 1 um
    assert np.max(np.abs(q_trk - q_sim)) < 1e-6                              # joints within 1e-6 rad
    assert max(m["max_tracking_error_rad"]) < 1e-6 and len(m["rms_tracking_error_rad"]) == 2
    sim = json.loads(run(runner, "simulate", "trk.yaml", "--json").stdout)
    # simulate's definitions, on (nearly) the same motion
    assert m["residual_vibration_m"] == pytest.approx(sim["residual_vibration_m"], rel=1e-3)
    assert m["settling_time_s"] == pytest.approx(sim["settling_time_s"], abs=1e-3)
    assert m["perfect_residual_vibration_m"] == sim["residual_vibration_m"]
    # the movement is real: the end effector travelled the 0.35 m traverse
    assert np.ptp(X_sim[:, 0]) > 0.3
    assert m["saturated_fraction"] == [0.0, 0.0] and m["torque_limit_nm"] is None
    for key in ("max_torque_nm", "end_effector_error_m", "settling_time_s"):
        assert key in m, key
    res = run(runner, "plot", "outputs/trk/track.h5", "-o", "track.png")
    assert res.exit_code == 0 and Path("track.png").stat().st_size > 10_000


def test_negative_margins_diverge_and_are_reported_with_exit_zero(here, runner):
    sets = ("control.rotor_inertia=[0.1,0.1]", "control.bandwidth_hz=100", "control.delay_samples=5")
    lo = json.loads(run(runner, "loop", "trk.yaml", "--json", *[a for s in sets for a in ("--set", s)]).stdout)
    assert lo["closed_loop_stable"] is False
    assert min(lo["pose_0"]["phase_margin_deg"]) < 0                         # the analysis predicts it
    m, res = _track(runner, *sets, out="diverged.h5")
    assert m["stable"] is False and m["predicted_stable"] is False
    assert m["residual_vibration_m"] is None and m["settling_time_s"] is None   # null, not NaN
    assert _no_nan(m)
    assert "UNSTABLE" in res.stderr and "DIVERGED" in res.stderr
    assert res.stderr.index("UNSTABLE") < res.stderr.index("DIVERGED")       # said before it simulates
    assert m["diverged_at_s"] < 0.43
    with h5py.File("diverged.h5") as h:                     # the arrays stop where it diverged
        n = h["track/t"].shape[0]
        assert h["track/t"][-1] == pytest.approx(m["diverged_at_s"]) and h["track/X"].shape == (n, 2)
        assert np.all(np.isfinite(h["track/q_a"][:]))
    res = run(runner, "plot", "diverged.h5", "-o", "diverged.png")
    assert res.exit_code == 0 and Path("diverged.png").is_file()


def test_margins_above_6_db_and_30_degrees_give_a_bounded_run(here, runner):
    sets = ("control.feedforward=rigid",)
    lo = json.loads(run(runner, "loop", "trk.yaml", "--json", *[a for s in sets for a in ("--set", s)]).stdout)
    p = lo["pose_0"]
    assert lo["closed_loop_stable"] and min(p["gain_margin_db"]) > 6 and min(p["phase_margin_deg"]) > 30
    m, _ = _track(runner, *sets)
    assert m["stable"] is True
    # the rigid feedforward leaves the loop real work (far above the elastic feedforward's 1e-6 rad),
    # and a 30 Hz loop keeps it bounded: well under a milliradian
    assert 1e-5 < max(m["max_tracking_error_rad"]) < 1e-3
    assert m["end_effector_error_m"] < 1e-3
    assert m["settling_time_s"] is not None


def test_motor_limits_below_the_need_saturate_and_track_worse(here, runner):
    free, _ = _track(runner, "control.feedforward=rigid")
    peak = max(free["max_torque_nm"])
    lim = round(0.85 * peak, 1)
    m, _ = _track(runner, "control.feedforward=rigid", f"robot.motors={{max_torque: [{lim}, {lim}], "
                  "max_speed: [100, 100]}")
    assert m["status"] == "complete"
    assert max(m["saturated_fraction"]) > 0
    assert max(m["max_torque_nm"]) <= lim * (1 + 1e-12)                      # the motors never exceed it
    assert m["torque_limit_nm"] == [lim, lim]
    assert max(m["max_tracking_error_rad"]) > 2 * max(free["max_tracking_error_rad"])


def test_the_schema_offers_the_registries_choices():
    from adeptsim.control import CONTROLLERS, FEEDFORWARD
    from adeptsim.spec.control import _CONTROLLER_NAMES, _FEEDFORWARD_NAMES

    assert _CONTROLLER_NAMES == tuple(CONTROLLERS) and _FEEDFORWARD_NAMES == tuple(FEEDFORWARD)


@pytest.mark.parametrize(("sets", "needles"), [
    (("control=null",), ("control",)),
    (("control.servo_rate_hz=3000",), ("control.servo_rate_hz", "divided by")),
    (("control.servo_rate_hz=0",), ("control.servo_rate_hz",)),
    (("control.delay_samples=5000",), ("control.delay_samples", "cycle")),
    (("control.type=lqr",), ("control.type", "pd")),
    (("control.bandwidth_hz=-5",), ("control.bandwidth_hz",)),
    (("control.bandwidth_hz=null", "control.kp=[0,10]", "control.kd=[1,1]"), ("control.kp",)),
    (("control.kp=[10,10]",), ("control", "not both")),
    (("control.rotor_inertia=[-1,0]",), ("control.rotor_inertia",)),
    (("control.encoder_counts=0",), ("control.encoder_counts",)),
])
def test_bad_control_inputs_fail_in_one_line_without_an_artefact(sets, needles, tmp_path, monkeypatch, runner):
    monkeypatch.chdir(tmp_path)
    Path("trk.yaml").write_text(yaml.safe_dump(CASE))
    res = run(runner, "track", "trk.yaml", "-o", "t.h5", *[a for s in sets for a in ("--set", s)])
    assert failed_cleanly(res, *needles)
    assert not Path("t.h5").exists() and not Path("outputs").exists()       # nothing ran, nothing written
