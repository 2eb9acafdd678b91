"""`adeptsim loop` from the CLI: the linear analysis of the sampled joint loop at poses.

* at the pick pose the closed-loop poles hold the design pair of the rigid joint loop (30 Hz,
  damping 0.7, placed on the rigid inertia plus the rotor's), computed here from the poles z;
* the verdict follows the poles: a long delay at a high bandwidth is unstable (max |z| > 1);
* ``--point`` and ``--along N`` (which reads ik) give one entry per pose; the artefact holds
  margins, poles, Bode diagram and step response; ``adeptsim plot`` draws it;
* the thesis model (no rotor inertia) at 30 Hz: the analysis says unstable, and says why;
* bad options: one line, exit 2, no artefact.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from cli_helpers import failed_cleanly, run
from test_track_stage import CASE, folder, here  # noqa: F401  (the case folder fixtures, shared)

pytestmark = pytest.mark.xdist_group("loop_stage")


def _loop(runner, *args):
    res = run(runner, "loop", "trk.yaml", "--json", *args)
    assert res.exit_code == 0, res.stderr
    return json.loads(res.stdout), res


def test_the_pick_pose_holds_the_design_poles_of_the_rigid_joint_loop(here, runner):
    m, _ = _loop(runner)
    p = m["pose_0"]
    assert m["poses"] == "pick" and m["n_poses"] == 1
    assert p["X_m"] == pytest.approx([-0.175, 0.325])        # the default path's pick point
    assert p["closed_loop_stable"] is True and m["closed_loop_stable"] is True
    z = np.array([complex(*zz) for zz in p["closed_loop_poles"]])
    assert np.max(np.abs(z)) == pytest.approx(p["spectral_radius"]) and p["spectral_radius"] < 1
    s = np.log(z) * CASE["sampling"]["rate"]                 # continuous equivalents, servo = sampling rate
    f, zeta = np.abs(s) / (2 * np.pi), -s.real / np.abs(s)
    near = (np.abs(f - 30.0) < 6.0) & (np.abs(zeta - 0.7) < 0.15) & (s.imag > 0)
    assert near.sum() >= 2                                   # one design pair per motor (upper halves)
    assert min(p["gain_margin_db"]) > 6 and min(p["phase_margin_deg"]) > 30
    # the gain crossover of the PD on the rigid joint (a double integrator, m s^2): |L(jw)| =
    # w0^2 sqrt(1 + (2 zeta w / w0)^2) / w^2 = 1, so x = w / w0 solves x^4 = 1 + 4 zeta^2 x^2
    w = np.sqrt(2 * 0.7 ** 2 + np.sqrt(4 * 0.7 ** 4 + 1))
    assert p["gain_crossover_hz"] == pytest.approx([30.0 * w] * 2, rel=0.15)
    with h5py.File("outputs/trk/loop.h5") as h:
        assert h["margins/gain_margin_db"].shape == (1, 2)
        assert h["bode/magnitude_db"].shape == (1, 2, h["bode/f"].shape[0])
        assert h["bode/f"][-1] == pytest.approx(0.5 * CASE["sampling"]["rate"])
        q = h["step/q_a"][0]                                  # (motor stepped, t, joint)
        amp = h.attrs["step_amplitude_rad"]
    # the stepped joint reaches the step (PD on a stable plant: no steady error but gravity's, held
    # by the feedforward in the linearisation), the other barely moves
    assert q[0, -1, 0] == pytest.approx(amp, rel=0.02) and q[1, -1, 1] == pytest.approx(amp, rel=0.02)
    assert abs(q[0, -1, 1]) < 0.05 * amp
    res = run(runner, "plot", "outputs/trk/loop.h5", "-o", "loop.png")
    assert res.exit_code == 0 and Path("loop.png").stat().st_size > 10_000


def test_the_verdict_is_the_poles_and_follows_delay_and_bandwidth(here, runner):
    m, res = _loop(runner, "--set", "control.rotor_inertia=[0.1,0.1]", "--set", "control.bandwidth_hz=100",
                   "--set", "control.delay_samples=5")
    p = m["pose_0"]
    assert m["closed_loop_stable"] is False and p["spectral_radius"] > 1.05
    assert max(np.abs(complex(*z)) for z in p["closed_loop_poles"]) == pytest.approx(p["spectral_radius"])
    assert "UNSTABLE" in res.stderr


def test_the_thesis_model_without_rotor_inertia_is_predicted_unstable_and_the_log_says_why(here, runner):
    m, res = _loop(runner, "--set", "control.rotor_inertia=[0,0]")
    assert m["closed_loop_stable"] is False
    assert "rotor_inertia" in res.stderr and "thesis model" in res.stderr


def test_points_and_along_give_one_entry_per_pose(here, runner):
    m, _ = _loop(runner, "--point", "-0.1,0.35", "--point", "0.1,0.35")
    assert m["n_poses"] == 2 and m["pose_1"]["X_m"] == pytest.approx([0.1, 0.35])
    m, _ = _loop(runner, "--along", "3")
    assert m["n_poses"] == 3 and m["poses"] == "along"
    t = [m[f"pose_{k}"]["t_s"] for k in range(3)]
    assert t[0] == 0 and t[1] < t[2] and t[2] == pytest.approx(CASE["profile"]["cycle_time"])
    assert m["pose_0"]["X_m"] == pytest.approx([-0.175, 0.325], abs=1e-9)        # the pick point
    assert m["pose_2"]["X_m"] == pytest.approx([0.175, 0.325], abs=1e-9)         # the place point
    assert Path("outputs/trk/ik.h5").is_file()


@pytest.mark.parametrize(("args", "needles"), [
    (("--point", "5,5"), ("--point", "workspace")),
    (("--point", "1,x"), ("--point",)),
    (("--along", "0"), ("--along",)),
    (("--along", "2", "--point", "0,0.3"), ("--point/--along",)),
    (("--set", "control=null"), ("control",)),
])
def test_bad_loop_options_fail_in_one_line_without_an_artefact(args, needles, tmp_path, monkeypatch, runner):
    monkeypatch.chdir(tmp_path)
    Path("trk.yaml").write_text(yaml.safe_dump(CASE))
    res = run(runner, "loop", "trk.yaml", "-o", "l.h5", *args)
    assert failed_cleanly(res, *needles)
    assert not Path("l.h5").exists()


def test_undamped_modes_sit_on_the_unit_circle_and_the_log_names_the_damping(here, runner):
    """Without modal damping (the thesis default) the modes the stiff-rotor loop barely moves keep
    |z| = 1 within the discretisation: not asymptotically stable, whatever the margins say."""
    m, res = _loop(runner, "--set", "simulation.damping_ratio=0")
    p = m["pose_0"]
    assert m["closed_loop_stable"] is False and 1.0 <= p["spectral_radius"] < 1.001
    assert min(p["gain_margin_db"]) > 6 and min(p["phase_margin_deg"]) > 30      # margins disagree
    assert "simulation.damping_ratio" in res.stderr
