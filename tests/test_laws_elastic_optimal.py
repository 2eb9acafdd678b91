"""The ``elastic_optimal`` law (optimal control on the elastic model, CasADi + IPOPT).

Judged by what the law was not designed on: the full elastic simulation of ``simulate``
(every elastic coordinate, its own integrator), the independent rigid inverse dynamics of the
five-bar (:mod:`adeptsim.dynamics.rigid`), the static equilibrium of the full model and
finite differences of the sampled law.  The coarse instance (50 intervals) solves in a few
seconds; the acceptance case (150 intervals) is ``bench/bench_elastic_optimal.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from adeptsim.dynamics import idm
from adeptsim.dynamics.closed_loop import reduced_dynamics
from adeptsim.dynamics.rigid import rigid_inverse_dynamics
from adeptsim.dynamics.simulate import rigid_motion, simulate_cycle
from adeptsim.model.mechanism import build_mechanism
from adeptsim.profile.elastic_optimal.coefficients import path_model
from adeptsim.spec import load_case
from adeptsim.binding import build_law, build_path
from adeptsim.trajectory import sample_trajectory

pytestmark = pytest.mark.xdist_group("elastic_optimal")

CASE = "cases/optimize/adept_6kg.yaml"
COARSE = ["profile.law=elastic_optimal", "profile.ocp_intervals=50"]


def _simulate(case, law):
    path = build_path(case.path)
    tr = sample_trajectory(path, law, law.duration, case.sampling.rate)
    sim = case.simulation
    res = simulate_cycle(case.robot.to_core(), tr, payload=case.payload, gravity=case.gravity,
                         hold_time=sim.hold_time, damping_ratio=sim.damping_ratio, settle_band=sim.settle_band)
    return tr, res


@pytest.fixture(scope="module")
def coarse():
    case = load_case(CASE, COARSE)
    law = build_law(case)
    tr, res = _simulate(case, law)
    return case, law, tr, res


def test_full_model_meets_the_limit_and_arrives_settled(coarse):
    case, law, tr, res = coarse
    limit = np.asarray(case.robot.motors.max_torque)
    peak = np.max(np.abs(res.tau), axis=0)
    assert np.all(peak <= limit), peak                      # the full model meets the limit ...
    assert np.max(peak / limit) >= 0.98, peak               # ... within 2 % (time-optimal: it uses it)
    m = res.metrics
    assert m["settling_time_s"] == 0.0                      # inside the 20 um band at t_f
    assert m["residual_vibration_m"] < case.simulation.settle_band
    # faster than the thesis's best trajectory of the case (poly7, Lame, 0.43 s) and not faster
    # than the rigid time-optimal bound of the same limits
    assert law.design["rigid_bound_s"] <= law.duration < 0.30


def test_reduced_model_predicts_the_full_torque_within_1_percent(coarse):
    """The truncation to the two lowest modes of one basis: the design model's torque at its
    nodes against the full model's (all twelve elastic coordinates, pose-dependent M*, its own
    Newmark integration) at the same times."""
    case, law, _, res = coarse
    sol = law.solution
    t_nodes = np.linspace(0.0, sol.t_f, sol.jerk.size + 1)
    first = np.searchsorted(res.t, t_nodes)            # a node time is a sample of the full run
    full = res.tau[np.minimum(first, res.t.size - 1)]
    limit = np.asarray(case.robot.motors.max_torque)
    assert np.all(np.abs(full - sol.torque) <= 0.01 * limit), np.max(np.abs(full - sol.torque), axis=0)


def test_law_is_rest_to_rest_and_c2(coarse):
    _, law, tr, _ = coarse
    s, s1, s2, _ = law.evaluate(np.array([0.0, 1.0]))
    assert abs(s[0]) < 1e-9 and abs(s[1] - 1.0) < 1e-7
    assert np.all(np.abs(s1) < 1e-6) and np.all(np.abs(s2) < 1e-4 * np.max(np.abs(law.evaluate(
        np.linspace(0, 1, 501))[2])))
    # continuity of s, s', s'' across every breakpoint (one-sided limits of both pieces)
    for k, b in enumerate(law.breakpoints):
        left = np.array(law.evaluate([b], piece=k)[:3]).ravel()
        right = np.array(law.evaluate([b], piece=k + 1)[:3]).ravel()
        assert np.allclose(left, right, rtol=1e-6, atol=1e-6 * np.abs(left).max()), (k, left, right)
    # the sampled path speed never goes backwards
    assert np.all(tr.sigma_dot >= -1e-9)


def test_path_model_rigid_torque_is_the_rigid_inverse_dynamics():
    """The tabulated ``a u + b x + c`` against the independent rigid model of the five-bar,
    at random path states."""
    case = load_case(CASE)
    path, robot = build_path(case.path), case.robot.to_core()
    model = path_model(path, robot, payload=case.payload, gravity=case.gravity, damping_ratio=0.01, n_modes=2)
    rng = np.random.default_rng(1)
    k = rng.integers(0, model.s.size, 40)
    s = model.s[k]
    sd, u = rng.uniform(0, 8, 40), rng.uniform(-150, 150, 40)
    rigid, _ = model.rigid_and_elastic_torque(s, sd, u, np.zeros((40, 2)), np.zeros((40, 2)))
    L = path.length
    X, T, kappa = path.evaluate(s * L)
    N = np.column_stack([-T[:, 1], T[:, 0]])
    V = T * (L * sd)[:, None]
    A = T * (L * u)[:, None] + N * (kappa * (L * sd) ** 2)[:, None]
    ref = rigid_inverse_dynamics(robot, X, V, A, payload=case.payload, gravity=case.gravity)
    assert np.allclose(rigid, ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(ref)))


def test_path_model_static_equilibrium_is_the_full_models():
    """``K_r eta = -Ce`` at both ends against the static equilibrium of all the elastic
    coordinates (``idm.static_equilibrium``), projected on the basis."""
    case = load_case(CASE)
    path, robot = build_path(case.path), case.robot.to_core()
    model = path_model(path, robot, payload=case.payload, gravity=case.gravity, damping_ratio=0.0, n_modes=2)
    mech = build_mechanism(robot)
    X = path.evaluate(np.array([0.0, path.length]))[0]
    rig = rigid_motion(robot, np.array([0.0, 1.0]), X, np.zeros_like(X), np.zeros_like(X))
    qe, _ = idm.static_equilibrium(mech, rig["q_a"], rig["q_p"], payload=case.payload, gravity=case.gravity)
    M = reduced_dynamics(mech, rig["q_a"], None, rig["q_p"], np.zeros((2, 2)), payload=case.payload,
                         gravity=case.gravity).M[:, 2:, 2:]
    P = model.basis
    for i in range(2):   # the modal coordinates of the full deflection, eta = (P^T M P)^-1 P^T M q_e
        eta = np.linalg.solve(P.T @ M[i] @ P, P.T @ M[i] @ qe[i])
        assert np.allclose(model.eta_static[i], eta, rtol=0.02), (model.eta_static[i], eta)


def test_jerk_bound_holds_on_the_sampled_law():
    case = load_case(CASE, COARSE + ["profile.max_jerk=20000"])
    law = build_law(case)
    path = build_path(case.path)
    tr = sample_trajectory(path, law, law.duration, case.sampling.rate)
    # finite differences of the sampled path acceleration: the jerk along the path [m/s^3]
    jerk = np.diff(tr.sigma_ddot) / np.diff(tr.t)
    assert np.max(np.abs(jerk)) <= 20000 * 1.001
    tr2, res = _simulate(case, law)
    assert np.max(np.abs(res.tau)) <= 63.0 and res.metrics["settling_time_s"] == 0.0


# ----------------------------------------------------------------------------- bad input
MOTORLESS = "cases/thesis/set1.yaml"


@pytest.mark.parametrize("sets, needles", [
    ([], ("robot.motors", "elastic_optimal")),                                   # refused by the schema
    (["robot.motors.max_torque=[1, 1]"], ("robot.motors.max_torque", "cannot even hold")),
    (["profile.objective=torque", "profile.cycle_time=0.1"], ("profile.cycle_time", "fastest rigid cycle")),
    (["profile.ocp_modes=3"], ("profile.ocp_modes", "too fast")),
    (["profile.ocp_modes=13"], ("profile.ocp_modes", "12 modes")),
    (["profile.objective=fastest"], ("profile.objective",)),
    (["profile.vibration_weight=-1"], ("profile.vibration_weight",)),
])
def test_bad_limits_end_in_one_line(workdir, runner, sets, needles):
    from cli_helpers import failed_cleanly, run

    case = MOTORLESS if not sets else CASE
    args = ["profile", case, "--set", "profile.law=elastic_optimal"]
    for s in sets:
        args += ["--set", s]
    res = run(runner, *args)
    assert failed_cleanly(res, *needles)
    assert not list(workdir.glob("outputs/**/profile*.h5"))


def test_a_band_below_the_models_resolution_is_refused(workdir, runner):
    """A 1 nm band: the designed law ends a few tenths of a micrometre from equilibrium."""
    from cli_helpers import failed_cleanly, run

    res = run(runner, "profile", CASE, "--set", "profile.law=elastic_optimal", "--set", "profile.ocp_intervals=50",
              "--set", "simulation.settle_band=1e-9")
    assert failed_cleanly(res, "simulation.settle_band", "below what the designed law reaches")
    assert not list(workdir.glob("outputs/**/profile*.h5"))


@pytest.mark.slow
def test_ctrl_c_during_the_solve_is_an_interrupt(tmp_path):
    """CasADi turns a SIGINT inside IPOPT into a failed solve; the stage reports an interrupt
    (exit 130, no artefact), not a solver failure."""
    import shutil
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    exe = Path(sys.executable).with_name("adeptsim")
    cmd = [str(exe)] if exe.exists() else [shutil.which("adeptsim")]
    case = Path(__file__).resolve().parents[1] / CASE
    p = subprocess.Popen(cmd + ["profile", str(case), "--set", "profile.law=elastic_optimal"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(6.0)            # start-up, TOPP-RA and the model table take 1-3 s; the solve 10-30 s
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "interrupted" in err.strip().splitlines()[-1] and "Traceback" not in err
    assert not list(tmp_path.glob("outputs/**/profile*.h5"))
