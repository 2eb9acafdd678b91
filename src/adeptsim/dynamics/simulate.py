"""Simulation of one Adept cycle with a perfect joint controller (chapter 4 of the thesis).

:func:`simulate_cycle` takes a sampled task-space trajectory (any object with ``t``,
``position``, ``velocity``, ``acceleration``, e.g. :func:`adeptsim.trajectory.sample_trajectory`)
and

1. extends it with a hold window (after ``t_f`` the actuators hold still for ``hold_time``)
   and builds the integration grid (:mod:`~adeptsim.dynamics.time_grid`);
2. computes the rigid inverse kinematics ``q_a(t)`` of the desired motion
   (:mod:`adeptsim.kinematics`, eqs. 2.58-2.85): the perfect controller of chapter 4;
3. starts from static equilibrium at the pick pose (``q_e`` deflected under gravity and the
   payload, at rest; :func:`~adeptsim.dynamics.idm.static_equilibrium`);
4. integrates the elastic coordinates with the inverse dynamic model (eq. 2.49) and computes
   the torques (eq. 2.50), :func:`~adeptsim.dynamics.idm.inverse_dynamics` (linearised LTV
   model by default, full nonlinear terms with ``nonlinear=True``);
5. computes the actual end-effector motion of the deformed mechanism
   (:func:`~adeptsim.dynamics.end_effector.end_effector_motion`) and the metrics
   (:mod:`~adeptsim.dynamics.metrics`; definitions in ``docs/metrics.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from adeptsim import kinematics
from adeptsim.checks import finite_vector, fraction, number
from adeptsim.dynamics import closed_loop, end_effector, idm
from adeptsim.dynamics.metrics import PSD_FLOOR_HZ, PSD_MAX_PEAKS, PSD_PROMINENCE, compute_metrics, psd_peaks
from adeptsim.dynamics.time_grid import DEFAULT_DT, DEFAULT_HOLD_TIME, JUMP_TOL, desired_motion, distinct_runs
from adeptsim.errors import ClosureError, InputError, ReachError
from adeptsim.model import mechanism as mm
from adeptsim.model.mechanism import N_A
from adeptsim.robot import Robot

__all__ = [
    "SimulationResult",
    "simulate_cycle",
    "rigid_motion",
    "desired_motion",
    "psd_peaks",
    "DEFAULT_DT",
    "DEFAULT_HOLD_TIME",
    "DEFAULT_SETTLE_BAND",
    "JUMP_TOL",
    "PSD_FLOOR_HZ",
    "PSD_PROMINENCE",
    "PSD_MAX_PEAKS",
    "SERIAL_MARGIN",
]

#: Default band of the settling time [m].
DEFAULT_SETTLE_BAND = 1e-5
#: Smallest |sin| of a leg's link angle accepted along the trajectory (type I singularity).
SERIAL_MARGIN = 1e-4


@dataclass(frozen=True)
class SimulationResult:
    """Result of :func:`simulate_cycle`; time along axis 0 (a repeated time marks a jump).

    t : ``(n,)`` [s].
    q_a, qd_a, qdd_a : ``(n, 2)`` actuated coordinates [rad, rad/s, rad/s^2].
    q_e, qd_e, qdd_e : ``(n, n_e)`` elastic coordinates [m, m/s, m/s^2].
    q_p : ``(n, 8)`` passive coordinates of the deformed mechanism.
    tau : ``(n, 2)`` actuator torques [N m].
    X_desired, V_desired, A_desired, X_actual, V_actual, A_actual : ``(n, 2)``.
    position_error, velocity_error, accel_error : ``(n, 2)`` actual minus desired.
    X_static : ``(2,)`` static equilibrium of the end effector at the place point [m].
    cycle_time, hold_time : [s]; i_f : index of the node at ``t_f`` (left limit).
    uniform : ``(n,)`` bool, one node per time (for spectra).
    metrics : dict (module docstring).  info : formulation, step, jumps, iterations.
    """

    t: np.ndarray
    q_a: np.ndarray
    qd_a: np.ndarray
    qdd_a: np.ndarray
    q_e: np.ndarray
    qd_e: np.ndarray
    qdd_e: np.ndarray
    q_p: np.ndarray
    tau: np.ndarray
    X_desired: np.ndarray
    V_desired: np.ndarray
    A_desired: np.ndarray
    X_actual: np.ndarray
    V_actual: np.ndarray
    A_actual: np.ndarray
    position_error: np.ndarray
    velocity_error: np.ndarray
    accel_error: np.ndarray
    X_static: np.ndarray
    cycle_time: float
    hold_time: float
    i_f: int
    uniform: np.ndarray
    metrics: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def initial_state(self) -> dict:
        """``{q_a, qd_a, q_e, qd_e}`` at ``t[0]``, for :func:`~adeptsim.dynamics.ddm.direct_dynamics`."""
        return {"q_a": self.q_a[0].copy(), "qd_a": self.qd_a[0].copy(),
                "q_e": self.q_e[0].copy(), "qd_e": self.qd_e[0].copy()}


def rigid_motion(robot: Robot, t, X, V, A) -> dict:
    """Rigid inverse kinematics of the desired motion: ``q_a, qd_a, qdd_a`` and the rigid
    passive coordinates ``q_p`` (eqs. 2.58-2.85).  Raises :class:`ReachError` outside the
    workspace or at a serial (type I, ``SERIAL_MARGIN``) or parallel (type II) singularity.

    Runs of equal samples (the hold window) are computed once."""
    new, idx = distinct_runs(X, V, A)
    X, V, A, t = X[new], V[new], A[new], np.asarray(t)[new]
    chk = kinematics.check_reachable(robot, t, X, margin=SERIAL_MARGIN, parallel_margin=mm.DEFAULT_SINGULAR_TOL,
                                     transmission=False)
    q = chk["q"]                                     # the unwrapped IGM of the samples
    qd, qdd = kinematics.joint_motion(robot, q, V, A)
    if not (np.all(np.isfinite(qd)) and np.all(np.isfinite(qdd))):
        raise ReachError("the trajectory passes through a serial (type I) singularity: infinite joint rates")
    a, l1 = robot.base_offset, robot.proximal.length
    qp = np.column_stack([
        -a + l1 * np.cos(q[:, 0]), l1 * np.sin(q[:, 0]), q[:, 1],
        a + l1 * np.cos(q[:, 2]), l1 * np.sin(q[:, 2]), q[:, 3], X[:, 0], X[:, 1],
    ])
    act = [0, 2]                                     # the actuated joints q_11, q_21
    return {"q_a": q[:, act].take(idx, axis=0), "qd_a": qd[:, act].take(idx, axis=0),
            "qdd_a": qdd[:, act].take(idx, axis=0), "q_p": qp.take(idx, axis=0)}


def _held(rigid: dict, t: np.ndarray) -> dict:
    """The rigid joint motion ``rigid`` of the cycle (on the first nodes of the grid ``t``),
    extended over the hold window at rest: the last pose, zero rates and accelerations."""
    tc = np.asarray(rigid["t"], dtype=float)
    n = tc.size
    if n > t.size or not np.array_equal(tc, t[:n]):
        raise InputError("rigid", "the joint motion is not on this trajectory's integration grid "
                         f"({n} nodes to {tc[-1]:.6g} s against {t.size} nodes of this trajectory)")
    k = t.size - n
    out = {}
    for name in ("q_a", "q_p"):
        a = np.asarray(rigid[name], dtype=float)
        out[name] = np.concatenate([a, np.repeat(a[-1:], k, axis=0)])
    for name in ("qd_a", "qdd_a"):
        a = np.asarray(rigid[name], dtype=float)
        out[name] = np.concatenate([a, np.zeros((k, a.shape[1]))])
    return out


def simulate_cycle(
    robot: Robot,
    traj: Any,
    *,
    payload: float,
    gravity=(0.0, 9.81),
    hold_time: float = DEFAULT_HOLD_TIME,
    damping_ratio: float = 0.0,
    settle_band: float = DEFAULT_SETTLE_BAND,
    dt: float | None = None,
    nonlinear: bool = False,
    progress: Callable[[float], None] | None = None,
    initial_q_e=None,
    initial_qd_e=None,
    rigid: dict | None = None,
) -> SimulationResult:
    """Simulate one cycle with a perfect joint controller (module docstring).

    Parameters
    ----------
    robot:
        Geometry, material and modes (:class:`~adeptsim.robot.Robot`).
    traj:
        Sampled desired trajectory: ``t (n,)`` [s] from 0 to ``t_f``, ``position``,
        ``velocity``, ``acceleration`` ``(n, 2)``, ending at rest.
    payload:
        Lumped mass at the end effector [kg], >= 0.
    gravity:
        Gravitational acceleration ``(gx, gy)`` [m/s^2]; default ``(0, +9.81)`` (+y away from
        the base, docs/thesis_account.md).
    hold_time:
        Hold window after ``t_f`` [s].
    damping_ratio:
        Modal damping ratio of every elastic mode at the pick pose
        (:func:`~adeptsim.dynamics.idm.modal_damping`), in [0, 1).
    settle_band:
        Band on ``|X_actual - X_static|`` for ``settling_time_s`` [m], > 0.
    dt:
        Integration step [s]; ``None`` means ``DEFAULT_DT``.
    nonlinear:
        Full nonlinear model instead of the linearised one (:mod:`~adeptsim.dynamics.idm`).
    progress:
        Optional ``progress(fraction)`` callable, fraction in [0, 1].
    initial_q_e, initial_qd_e:
        Initial elastic state ``(n_e,)`` instead of static equilibrium at rest (tests).
    rigid:
        The rigid joint motion of the cycle on its integration grid, as :func:`rigid_motion`
        returns it with its times ``t`` (the ``ik`` stage computes it once): used instead of
        solving the inverse kinematics again; the hold window is added at rest.

    Raises
    ------
    InputError
        ``payload`` < 0, ``settle_band`` <= 0, ``damping_ratio`` outside [0, 1),
        ``hold_time`` < 0, ``dt`` <= 0, malformed ``trajectory`` (the parameter at fault).
    ReachError
        The trajectory leaves the workspace or passes through a singularity.
    """
    m = number(payload, "payload", "kg", strict=False)
    g = finite_vector(gravity, "gravity", 2, "m/s^2")
    band = number(settle_band, "settle_band", "m")
    z = fraction(damping_ratio, "damping_ratio")
    mech = mm.build_mechanism(robot)

    def report(x):
        if progress is not None:
            progress(float(x))

    report(0.0)
    des = desired_motion(traj, hold_time=hold_time, dt=dt)
    t = des["t"]
    rig = rigid_motion(robot, t, des["X"], des["V"], des["A"]) if rigid is None else _held(rigid, t)
    qa, qda, qdda, qp0 = rig["q_a"], rig["qd_a"], rig["qdd_a"], rig["q_p"]
    report(0.05)
    # initial state: static equilibrium at the pick pose, at rest
    qe_s, _ = idm.static_equilibrium(mech, qa[:1], qp0[:1], payload=m, gravity=g, nonlinear=nonlinear)
    qe0 = qe_s[0] if initial_q_e is None else np.asarray(initial_q_e, dtype=float).reshape(mech.n_e)
    C = None
    if z > 0:
        rest = closed_loop.reduced_dynamics(mech, qa[:1], None, qp0[:1], np.zeros((1, 2)), payload=m, gravity=g)
        C = idm.modal_damping(mech, rest.M[0, 2:, 2:], z)
    sol = idm.inverse_dynamics(
        mech, t, qa, qda, qdda, qp0, payload=m, gravity=g, q_e0=qe0, qd_e0=initial_qd_e, damping=C,
        nonlinear=nonlinear, progress=None if progress is None else (lambda x: report(0.05 + 0.85 * x)),
    )
    try:
        X_act, V_act, A_act, qp_act = end_effector.end_effector_motion(
            mech, qa, sol.q_e, sol.q_p, qda, sol.qd_e, qdda, sol.qdd_e)
    except ClosureError as exc:
        k = getattr(exc, "index", None)
        tk = float(t[k]) if k is not None else None
        raise ClosureError(f"the deformed mechanism cannot close its loops at t = {tk:.4g} s "
                           "(the elastic deformation is too large)" if tk is not None else str(exc), t=tk) from None
    # static equilibrium at the place point
    i_end = t.size - 1
    qe_f, qp_f = idm.static_equilibrium(mech, qa[i_end:], qp0[i_end:], payload=m, gravity=g, nonlinear=nonlinear)
    rest_a, rest_e = np.zeros((1, N_A)), np.zeros((1, mech.n_e))
    X_static = end_effector.end_effector_motion(mech, qa[i_end:], qe_f, qp_f, rest_a, rest_e, rest_a, rest_e)[0][0]
    report(0.95)
    metrics = compute_metrics(t, sol.tau, sol.q_e, des["X"], des["V"], des["A"], X_act, V_act, A_act,
                              X_static, des["i_f"], band, des["uniform"], des["h"])
    info = {"formulation": "nonlinear" if nonlinear else "linearised", "dt_s": des["h"],
            "n_steps": int(t.size - 1), "jump_times_s": des["jump_times"], "iterations": sol.iterations,
            "damping_ratio": z, "payload_kg": m, "gravity_m_s2": g.tolist()}
    report(1.0)
    return SimulationResult(
        t=t, q_a=qa, qd_a=qda, qdd_a=qdda, q_e=sol.q_e, qd_e=sol.qd_e, qdd_e=sol.qdd_e, q_p=qp_act, tau=sol.tau,
        X_desired=des["X"], V_desired=des["V"], A_desired=des["A"], X_actual=X_act, V_actual=V_act,
        A_actual=A_act, position_error=X_act - des["X"], velocity_error=V_act - des["V"],
        accel_error=A_act - des["A"], X_static=X_static, cycle_time=des["t_f"], hold_time=des["n_hold"] * des["h"],
        i_f=des["i_f"], uniform=des["uniform"], metrics=metrics, info=info,
    )
