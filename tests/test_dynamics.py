"""Physical checks of the elastodynamic simulation (issue 5): each against an independent value.

* convergence in the time step on the four thesis simulation sets;
* free vibration: frequency against the modal analysis, energy conservation;
* quasi-static limit: a slow cycle follows the static deflection under the same loads;
* rigid limit: a 1e4 times stiffer robot gives the torques of an independent rigid-body
  inverse dynamic model (:mod:`adeptsim.dynamics.rigid`, virtual power);
* IDM / DDM round trip: the direct model driven by the inverse model's torques;
* linearisation: the default linearised model against the full nonlinear terms;
* step response: after a jump of the desired acceleration the elastic coordinates oscillate
  about their quasi-static path with the amplitude of the jump of the static deflection
  (the closed form of a suddenly applied load).
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from adeptsim.dynamics import closed_loop, idm
from adeptsim.dynamics.ddm import direct_dynamics
from adeptsim.dynamics.rigid import rigid_inverse_dynamics
from adeptsim.dynamics.simulate import desired_motion, rigid_motion, simulate_cycle
from adeptsim.errors import InputError, ReachError
from adeptsim.model import mechanism as mm
from adeptsim.model import modal
from adeptsim.spec import load_case
from adeptsim.binding import build_law, build_path
from adeptsim.trajectory import sample_trajectory

CASES = Path(__file__).resolve().parents[1] / "cases" / "thesis"
SETS = ("set1", "set2", "set3", "set4")


@lru_cache(maxsize=None)
def _case(name: str, overrides: tuple[str, ...] = ()):
    case = load_case(CASES / f"{name}.yaml", list(overrides))
    traj = sample_trajectory(build_path(case.path), build_law(case), case.profile.cycle_time, case.sampling.rate)
    return case, traj


def _run(name, overrides=(), robot=None, **kw):
    case, traj = _case(name, tuple(overrides))
    kw.setdefault("payload", case.payload)
    kw.setdefault("gravity", case.gravity)
    return simulate_cycle(robot or case.robot.to_core(), traj, **kw)


def _rel(a, b):
    return abs(a - b) / abs(b)


@dataclasses.dataclass
class _Rest:
    """A trajectory at rest at one point for ``duration`` (actuators held still)."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @classmethod
    def at(cls, X, duration, rate):
        t = np.arange(int(round(duration * rate)) + 1) / rate
        P = np.repeat(np.asarray(X, dtype=float)[None, :], t.size, axis=0)
        return cls(t, P, np.zeros_like(P), np.zeros_like(P))


# ----------------------------------------------------------------------------- convergence
@pytest.mark.parametrize("name", SETS)
def test_halving_the_step_changes_the_results_within_the_issue_bounds(name):
    coarse = _run(name).metrics
    fine = _run(name, dt=coarse["dt_s"] / 2).metrics
    assert fine["n_steps"] >= 2 * coarse["n_steps"] - 2
    assert _rel(max(coarse["max_torque_nm"]), max(fine["max_torque_nm"])) < 1e-3
    assert _rel(coarse["max_deflection_m"], fine["max_deflection_m"]) < 5e-3
    assert _rel(coarse["residual_vibration_m"], fine["residual_vibration_m"]) < 1e-2


# ----------------------------------------------------------------------------- free vibration
def test_free_vibration_rings_at_the_modal_first_frequency_and_conserves_energy():
    case, _ = _case("set1")
    robot, m = case.robot.to_core(), case.payload
    X0 = np.array(case.path.pick)
    mech = mm.build_mechanism(robot)
    rate, duration = 10_000.0, 2.0
    rest = _Rest.at(X0, duration, rate)
    rig = rigid_motion(robot, rest.t[:1], rest.position[:1], rest.velocity[:1], rest.acceleration[:1])
    # released from the static deflection under gravity, then vibrating without gravity
    qe0, _ = idm.static_equilibrium(mech, rig["q_a"], rig["q_p"], payload=m, gravity=np.array(case.gravity))
    res = simulate_cycle(robot, rest, payload=m, gravity=(0.0, 0.0), hold_time=0.0, dt=1.0 / rate,
                         initial_q_e=qe0[0])
    assert np.max(np.abs(res.q_a - res.q_a[0])) == 0.0
    # frequency: periodogram peak of q_e (zero-padded to 0.01 Hz) against modal f1 at that point
    f1 = float(modal.frequencies(robot, X0, payload=m)[0])
    from scipy import signal  # here, not at the top: its import costs every collecting worker seconds

    f, P = signal.periodogram(res.q_e, fs=rate, nfft=2**20, axis=0, window="hann")
    f_peak = float(f[np.argmax(P.sum(axis=1))])
    assert abs(f_peak - f1) < 0.01 * f1, (f_peak, f1)
    # energy: 1/2 qd^T M*_ee qd + 1/2 q^T K q, M*_ee of the held configuration
    red = closed_loop.reduced_dynamics(mech, rig["q_a"], None, rig["q_p"], np.zeros((1, 2)), payload=m)
    M, K = red.M[0, 2:, 2:], np.asarray(mech.stiffness)
    E = 0.5 * np.einsum("ni,ij,nj->n", res.qd_e, M, res.qd_e) + 0.5 * np.einsum("ni,ij,nj->n", res.q_e, K, res.q_e)
    assert E[0] > 0
    assert np.max(np.abs(E / E[0] - 1.0)) < 1e-3
    # it does vibrate: the kinetic energy takes a large share at some instant
    kin = 0.5 * np.einsum("ni,ij,nj->n", res.qd_e, M, res.qd_e)
    assert kin.max() > 0.5 * E[0]


# ----------------------------------------------------------------------------- quasi-static limit
def test_slow_cycle_follows_the_static_deflection_under_the_same_loads():
    case, traj = _case("set1", ("profile.cycle_time=20.0", "sampling.rate=1000.0"))
    robot, m, g = case.robot.to_core(), case.payload, np.array(case.gravity)
    res = simulate_cycle(robot, traj, payload=m, gravity=g, hold_time=0.0, dt=1e-3)
    mech = mm.build_mechanism(robot)
    des = desired_motion(traj, hold_time=0.0, dt=1e-3)
    rig = rigid_motion(robot, des["t"], des["X"], des["V"], des["A"])
    red = closed_loop.reduced_dynamics(mech, rig["q_a"], None, rig["q_p"], rig["qd_a"], payload=m, gravity=g)
    load = -(np.einsum("nij,nj->ni", red.M[:, 2:, :2], rig["qdd_a"]) + red.H[:, 2:])
    q_static = scipy.linalg.solve(np.asarray(mech.stiffness), load.T, assume_a="pos").T
    scale = np.max(np.abs(q_static), axis=0)
    big = scale > 1e-3 * scale.max()       # coordinates that carry the deflection
    err = np.max(np.abs(res.q_e - q_static), axis=0)
    assert np.all(err[big] < 0.01 * scale[big]), err[big] / scale[big]


# ----------------------------------------------------------------------------- rigid limit
def test_a_stiff_robot_needs_the_torques_of_the_independent_rigid_model():
    case, traj = _case("set1")
    stiff = dataclasses.replace(case.robot.to_core(), youngs_modulus=case.robot.youngs_modulus * 1e4)
    res = _run("set1", robot=stiff)
    cyc = slice(0, res.i_f + 1)
    tau_rigid = rigid_inverse_dynamics(stiff, res.X_desired[cyc], res.V_desired[cyc], res.A_desired[cyc],
                                       payload=case.payload, gravity=case.gravity)
    peak = np.max(np.abs(tau_rigid), axis=0)
    err = np.max(np.abs(res.tau[cyc] - tau_rigid), axis=0)
    assert np.all(err < 5e-3 * peak), err / peak
    # and the flexible robot's torques are not the rigid ones (the check can fail)
    soft = _run("set1")
    assert np.max(np.abs(soft.tau[cyc] - tau_rigid)) > 0.05 * peak.max()


# ----------------------------------------------------------------------------- IDM/DDM round trip
@pytest.mark.parametrize("name", ["set1", "set2"])
def test_direct_model_driven_by_the_inverse_torques_retraces_the_motion(name):
    case, _ = _case(name)
    res = _run(name)
    d = direct_dynamics(case.robot.to_core(), res.t, res.tau, res.initial_state(), payload=case.payload,
                        gravity=case.gravity)
    cyc = slice(0, res.i_f + 1)
    assert np.max(np.abs(d.q_a[cyc] - res.q_a[cyc])) < 1e-5
    assert np.max(np.linalg.norm(d.X[cyc] - res.X_actual[cyc], axis=1)) < 1e-6
    # the end effector did move along the path (not a trivially small comparison)
    assert np.max(np.linalg.norm(res.X_actual - res.X_actual[0], axis=1)) > 0.3


# ----------------------------------------------------------------------------- linearisation
@pytest.mark.parametrize("name", ["set1", "set2"])
def test_linearised_model_agrees_with_the_full_nonlinear_terms(name):
    lin = _run(name).metrics
    full = _run(name, nonlinear=True).metrics
    assert _rel(max(lin["max_torque_nm"]), max(full["max_torque_nm"])) < 5e-3
    assert _rel(lin["max_deflection_m"], full["max_deflection_m"]) < 5e-3
    assert _rel(lin["residual_vibration_m"], full["residual_vibration_m"]) < 5e-2
    assert _rel(lin["rms_accel_error_m_s2"], full["rms_accel_error_m_s2"]) < 2e-2


# ----------------------------------------------------------------------------- step response
def _bang(X0, a, half, rate):
    """Rest-to-rest along ``a`` (m/s^2, 2-vector): +a for ``half`` s, then -a for ``half`` s."""
    t = np.arange(int(round(2 * half * rate)) + 1) / rate
    s = np.where(t <= half, 0.5 * t**2, -0.5 * (2 * half - t) ** 2 + half**2)
    v = np.where(t <= half, t, 2 * half - t)
    acc = np.where(t <= half, 1.0, -1.0)      # a breakpoint sampled with the piece before it
    acc[-1] = -1.0
    a = np.asarray(a, dtype=float)
    return _Rest(t, np.asarray(X0) + s[:, None] * a, v[:, None] * a, acc[:, None] * a)


def test_an_acceleration_jump_sets_off_the_amplitude_of_a_suddenly_applied_load():
    """A load applied suddenly to an undamped structure at rest makes it swing about the new
    static position with the size of the jump of that position (the closed form of a
    step-loaded oscillator, x(t) = dx (1 - cos w t)).  Start at static equilibrium, then a
    sudden end-effector acceleration of 20 m/s^2: the quasi-static path q_s = K^-1 f(t) jumps
    by dq_s at t = 0, and in the 30 ms before the next jump the deviation q_e - q_s swings
    between 0 and 2 dq_s in the coordinate that carries the jump."""
    case, _ = _case("set1")
    robot, m, g = case.robot.to_core(), case.payload, np.array(case.gravity)
    traj = _bang(case.path.pick, (20.0, 0.0), 0.03, 20_000.0)
    res = simulate_cycle(robot, traj, payload=m, gravity=g, hold_time=0.0)
    mech = mm.build_mechanism(robot)
    rig = rigid_motion(robot, res.t, res.X_desired, res.V_desired, res.A_desired)
    red = closed_loop.reduced_dynamics(mech, rig["q_a"], None, rig["q_p"], rig["qd_a"], payload=m, gravity=g)
    load = -(np.einsum("nij,nj->ni", red.M[:, 2:, :2], rig["qdd_a"]) + red.H[:, 2:])
    q_s = scipy.linalg.solve(np.asarray(mech.stiffness), load.T, assume_a="pos").T
    q_rest, _ = idm.static_equilibrium(mech, rig["q_a"][:1], rig["q_p"][:1], payload=m, gravity=g)
    jump = q_s[0] - q_rest[0]                     # t = 0 carries the right limit (accelerating)
    assert np.allclose(res.q_e[0], q_rest[0])
    c = int(np.argmax(np.abs(jump)))
    first = (res.t > 0) & (res.t < 0.03)
    dev = (res.q_e[:, c] - q_s[:, c]) / jump[c]    # starts at -1, swings about 0
    assert dev[0] == pytest.approx(-1.0, abs=1e-9)
    assert dev[first].min() == pytest.approx(-1.0, abs=0.1)
    assert dev[first].max() == pytest.approx(1.0, abs=0.1)
    # and it rings at the first natural frequency (about 8 ms period): zero crossings
    crossings = np.flatnonzero(np.diff(np.sign(dev[first])) != 0).size
    f1 = float(modal.frequencies(robot, np.array(case.path.pick), payload=m)[0])
    assert abs(crossings / 2 / 0.03 - f1) < 0.2 * f1


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw, field", [
    ({"payload": -0.1}, "payload"),
    ({"settle_band": 0.0}, "settle_band"),
    ({"damping_ratio": 1.0}, "damping_ratio"),
    ({"dt": -1e-5}, "dt"),
    ({"gravity": (float("nan"), 9.81)}, "gravity"),
])
def test_bad_simulation_input_names_the_parameter(kw, field):
    """The core names its own parameters (the stage layer maps them to case keys)."""
    with pytest.raises(InputError) as exc:
        _run("set1", **kw)
    assert exc.value.field == field


def test_torques_of_the_wrong_length_are_refused_by_the_direct_model():
    case, _ = _case("set1")
    res = _run("set1")
    with pytest.raises(InputError):
        direct_dynamics(case.robot.to_core(), res.t, res.tau[:-5], res.initial_state(), payload=case.payload)


def test_a_trajectory_through_a_singularity_is_refused():
    case, _ = _case("set1")
    robot = case.robot.to_core()
    reach = robot.proximal.length + robot.distal.length
    far = _Rest.at((robot.base_offset - 0.001, reach - 0.002), 0.01, 20_000.0)   # right leg stretched
    with pytest.raises(ReachError):
        simulate_cycle(robot, far, payload=0.1)


# ----------------------------------------------------------------------------- compiled engine
# The compiled engine (dynamics/engine/*.c) is a second implementation of the formulas of
# dynamics/closed_loop.py and of the Newmark recurrence of dynamics/integrators.py; the numpy
# code is the reference it is held to (a test of two independent codings of one model).  The
# fixture ``compiled_engine`` (conftest.py) skips these tests where the engine is not built, or
# fails them under ADEPTSIM_REQUIRE_ENGINE=1 (make test, CI).
def test_the_compiled_engine_is_in_use_when_built(compiled_engine):
    from adeptsim.dynamics import integrators

    assert closed_loop.ENGINE == integrators.ENGINE == "c"


@pytest.mark.parametrize("name", ("set2", "set4"))
def test_compiled_rigid_terms_equal_the_numpy_reduced_model(name, monkeypatch, compiled_engine):
    case, traj = _case(name, ("profile.law=bangbang",))
    robot = case.robot.to_core()
    des = desired_motion(traj, hold_time=0.0)
    rig = rigid_motion(robot, des["t"], des["X"], des["V"], des["A"])
    mech = mm.build_mechanism(robot)
    sel = slice(0, None, 97)
    args = (mech, rig["q_a"][sel], None, rig["q_p"][sel], rig["qd_a"][sel])
    c = closed_loop.reduced_dynamics(*args, payload=case.payload, gravity=case.gravity)
    monkeypatch.setattr(closed_loop, "ENGINE", "numpy")
    ref = closed_loop.reduced_dynamics(*args, payload=case.payload, gravity=case.gravity)
    for got, want in zip((c.M, c.H, c.J, c.gamma, c.qd_p), (ref.M, ref.H, ref.J, ref.gamma, ref.qd_p)):
        assert np.max(np.abs(got - want)) <= 1e-11 * max(np.max(np.abs(want)), 1.0)


def test_compiled_elastic_motion_and_recurrence_equal_the_numpy_ones(monkeypatch, compiled_engine):
    from adeptsim.dynamics import integrators

    a = _run("set1", ("profile.law=trapezoid", "profile.accel_fraction=0.125"))
    monkeypatch.setattr(closed_loop, "ENGINE", "numpy")
    monkeypatch.setattr(integrators, "ENGINE", "numpy")
    b = _run("set1", ("profile.law=trapezoid", "profile.accel_fraction=0.125"))
    for key in ("q_e", "tau", "X_actual", "V_actual", "A_actual"):
        x, y = getattr(a, key), getattr(b, key)
        assert np.max(np.abs(x - y)) <= 1e-9 * np.max(np.abs(y)), key


def test_distinct_runs_marks_each_run_of_equal_samples_once():
    """The hold window's repeated sample: one run; values[new][idx] gives every sample back."""
    from adeptsim.dynamics.time_grid import distinct_runs

    a = np.array([[0.0, 1.0], [0.0, 1.0], [2.0, 1.0], [2.0, 1.0], [2.0, 1.0], [0.0, 1.0]])
    b = np.array([5.0, 5.0, 5.0, 6.0, 6.0, 6.0])          # compared together with a, row by row
    new, idx = distinct_runs(a, b)
    assert new.tolist() == [True, False, True, True, False, True]
    assert idx.tolist() == [0, 0, 1, 2, 2, 3]
    assert np.array_equal(a[new][idx], a) and np.array_equal(b[new][idx], b)
