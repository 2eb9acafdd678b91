"""What a new user tripped over in the core and its inputs: each test reproduces one report
(the command in its docstring) and fails on the code before the fix."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cli_helpers import failed_cleanly, run


def _json(res):
    assert res.exit_code == 0, (res.exit_code, res.stderr)
    return json.loads(res.stdout)


# ---- sampling.rate is the time step of simulate ----------------------------------------------------------


def test_sampling_rate_is_the_simulate_time_step(workdir, runner):
    """``adeptsim simulate cases/thesis/set1.yaml --set sampling.rate=R --json`` for R = 5, 20
    and 100 kHz gave ``n_steps`` 10 000 and ``dt_s`` 5e-5 at every rate: the documented time
    step was ignored, so a convergence study through the rate proved nothing.  Now ``dt_s`` is
    ``1 / rate`` and the number of steps scales with the rate (cycle 0.3 s + hold 0.2 s)."""
    steps = {}
    peak = {}
    for rate in (5000.0, 20000.0, 100000.0):
        m = _json(run(runner, "simulate", "cases/thesis/set1.yaml", "--set", f"sampling.rate={rate:g}",
                      "-o", f"s{rate:g}.h5", "--json"))
        assert m["dt_s"] == pytest.approx(1.0 / rate, rel=1e-9)
        steps[rate] = m["n_steps"]
        peak[rate] = np.max(m["max_torque_nm"])
    for rate, n in steps.items():
        assert n == pytest.approx(0.5 * rate, abs=3)  # 0.5 s on a grid of 1/rate (+ jump nodes)
    # a convergence study through the rate now converges: Newmark's error falls as h^2
    assert abs(peak[20000.0] - peak[100000.0]) < abs(peak[5000.0] - peak[100000.0])
    assert peak[20000.0] == pytest.approx(peak[100000.0], rel=1e-3)


# ---- options that were ignored, values that were accepted ----------------------------------------------


def test_modal_ik_without_along_is_refused(workdir, runner):
    """``adeptsim modal cases/thesis/set1.yaml --ik outputs/set1/ik.h5`` ran the pick-point
    analysis and ignored the file (exit 0).  ``--ik`` names the ik artefact of ``--along``."""
    res = run(runner, "modal", "cases/thesis/set1.yaml", "--ik", "some_ik.h5")
    assert failed_cleanly(res, "--ik", "--along")


def test_trapezoid_phase_shorter_than_a_sample_is_refused(workdir, runner):
    """``adeptsim profile cases/thesis/set1.yaml --set profile.law=trapezoid --set
    profile.accel_fraction=1e-300`` exited 0 with a finite peak acceleration (131 m/s^2 would
    be 1e300 times larger): the acceleration phase fell between two samples.  The bound is
    four samples per phase: tau >= 4 / (t_f rate) = 6.67e-4 for 0.3 s at 20 kHz."""
    res = run(runner, "profile", "cases/thesis/set1.yaml", "--set", "profile.law=trapezoid",
              "--set", "profile.accel_fraction=1e-300")
    assert failed_cleanly(res, "set1.yaml", "profile.accel_fraction", "0.000667 <= accel_fraction <= 0.5")
    # the smallest allowed fraction runs, and its sampled peak acceleration is the law's own
    # closed form 1 / (tau (1 - tau)) x L / t_f^2 (a constant acceleration along the path)
    tau = 7e-4
    m = _json(run(runner, "profile", "cases/thesis/set1.yaml", "--set", "profile.law=trapezoid",
                  "--set", f"profile.accel_fraction={tau}", "--json"))
    closed_form = m["total_length_m"] / (tau * (1 - tau)) / m["cycle_time_s"] ** 2
    assert m["max_accel_m_s2"] == pytest.approx(closed_form, rel=1e-6)


@pytest.mark.parametrize("mode", ["0", "-1", "99"])
def test_shape_mode_out_of_range_is_one_line(workdir, runner, mode):
    """``adeptsim shape cases/thesis/set1.yaml --mode 0`` (or -1, 99) printed a 68-line pydantic
    traceback.  The modes of the set-1 robot are 1..12."""
    res = run(runner, "shape", "cases/thesis/set1.yaml", "--mode", mode)
    assert failed_cleanly(res, "--mode", f"mode {mode} does not exist", "1 (the lowest) to 12")


# ---- the linearised model outside its validity ----------------------------------------------------------


@pytest.mark.parametrize("override", ["profile.cycle_time=0.02", "payload=1000"])
def test_linearised_model_warns_outside_its_validity(workdir, runner, override):
    """``adeptsim simulate cases/thesis/set1.yaml --set profile.cycle_time=0.02`` (or ``payload
    1000``) gave 16-20 mm deflections and half the peak torque of ``--nonlinear`` (8945 vs
    15304 N m) without a word.  Now a one-line warning names ``--nonlinear``, every time the
    artefact is shown (computed or reused)."""
    from adeptsim.dynamics.validity import LINEAR_DEFLECTION_LIMIT

    for _ in range(2):
        res = run(runner, "simulate", "cases/thesis/set1.yaml", "--set", override, "--json")
        m = _json(res)
        warnings = [ln for ln in res.stderr.splitlines() if "warning:" in ln]
        assert len(warnings) == 1 and "--nonlinear" in warnings[0] and "outside its validity" in warnings[0]
        assert m["deflection_ratio"] > LINEAR_DEFLECTION_LIMIT
        assert m["deflection_ratio"] == pytest.approx(m["max_deflection_m"] / 0.24)  # shortest link: proximal


def test_linearised_model_in_its_validity_is_silent_and_agrees_with_nonlinear(workdir, runner):
    """Below the limit (set 1 as in the thesis: 47 um) there is no warning, and the statement of
    the limit holds there: the linearised peak torques are within 1 % of ``--nonlinear``'s."""
    res = run(runner, "simulate", "cases/thesis/set1.yaml", "--json")
    lin = _json(res)
    assert "warning" not in res.stderr and "warning" not in lin
    nl = _json(run(runner, "simulate", "cases/thesis/set1.yaml", "--nonlinear", "--json"))
    assert np.allclose(lin["max_torque_nm"], nl["max_torque_nm"], rtol=0.01)


# ---- errors that named neither the file nor the key -----------------------------------------------------


@pytest.mark.parametrize("override, key", [
    ("path.pick=[-2.0,0.325]", "path.pick: the pick point"),        # beyond l1 + l2
    ("path.pick=[0.0,0.05]", "path.pick: the pick point"),          # inside |l1 - l2|
    ("path.traverse=10.0", "path.traverse: the place point"),       # a 10 m traverse
    ("path.pick=[-0.175,0.15]", "path: the path"),                  # a serial singularity on the way
])
def test_out_of_reach_names_the_file_and_the_key(workdir, runner, override, key):
    """A pick outside the workspace, a near-singular path or a 10 m traverse gave
    ``adeptsim: error: t = 0.0000 s, X = (...) m: outside the workspace of the left leg``: no
    file, no key, nothing on what is allowed."""
    res = run(runner, "ik", "cases/thesis/set1.yaml", "--set", override)
    assert failed_cleanly(res, f"set1.yaml (--set {override})", key, "allowed:", "ik.singularity_margin")


@pytest.mark.parametrize("text", ["t,tau_l,tau_r\n", "a,b\n1,x\n"])
def test_torque_file_without_numbers_says_so(workdir, runner, text):
    """``adeptsim simulate CASE --direct --torques bad.csv`` with a header and no rows said
    ``cannot reshape array of size 0 into shape (0,newaxis)``."""
    (workdir / "bad.csv").write_text(text)
    res = run(runner, "simulate", "cases/thesis/set1.yaml", "--direct", "--torques", "bad.csv")
    assert failed_cleanly(res, "--torques bad.csv", "cannot read torques")
    assert "reshape" not in res.stderr


def test_soft_robot_is_told_to_stiffen_not_to_slow_down(workdir, runner):
    """``--set robot.youngs_modulus=1e6`` advised "lengthen profile.cycle_time or lower the
    payload" even at a 5 s cycle with 0 kg: the robot cannot hold its own weight, and no cycle
    time helps.  The test gives the 5 s cycle and the empty tool, and expects the advice to be
    about the stiffness."""
    res = run(runner, "simulate", "cases/thesis/set1.yaml", "--set", "robot.youngs_modulus=1e6",
              "--set", "profile.cycle_time=5", "--set", "payload=0")
    assert failed_cleanly(res, "robot.youngs_modulus: the elastic robot cannot hold its own weight",
                          "a longer profile.cycle_time does not help")
    # a fast cycle on the real robot still gets the advice about the cycle time
    res = run(runner, "simulate", "cases/thesis/set1.yaml", "--set", "profile.cycle_time=0.005")
    assert failed_cleanly(res, "profile.cycle_time: the elastic robot cannot follow this motion")
