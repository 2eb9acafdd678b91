"""Closed-loop run of a cycle: the direct model (eq. 2.46) with the sampled joint controller.

:func:`track` takes the same trajectory and case parameters as
:func:`~adeptsim.dynamics.simulate.simulate_cycle` and

1. runs the perfect-controller simulation (or takes it as ``reference``): the time grid with
   the hold window, the planned joint motion ``q_ref(t)`` (rigid inverse kinematics), the static
   equilibrium at the pick pose, the elastic inverse model's torques, ``X_static``;
2. builds the feedforward (:mod:`~adeptsim.control.feedforward`; plus ``J_r qdd_ref``, the
   torque of the motors' rotors, :class:`~adeptsim.control.loop.ServoLoop`), the gains at the nodes
   (:mod:`~adeptsim.control.controllers`, rigid reduced mass at the pick pose or along the
   path) and the servo schedule (:mod:`~adeptsim.control.loop`);
3. steps the direct model with the controller inside the step, from the static equilibrium at
   the pick pose (:func:`~adeptsim.dynamics.stepping.step_direct`, compiled): a PID's integrator
   starts at the static holding torque the feedforward lacks, so that a PID starts at rest; a PD
   without feedforward starts at the pick pose and sags to its static error;
4. computes the actual end-effector motion of the deformed mechanism
   (:func:`~adeptsim.dynamics.end_effector.end_effector_motion`) and the metrics of the simulate
   stage with the same definitions (:func:`~adeptsim.dynamics.metrics.compute_metrics`, applied
   torques) plus the tracking metrics.

A run that diverges (``|q_ref - q_a| > max_error``, ``|q_e| > max_deflection``, non-finite
state, loop closure lost) stops there: the result holds the nodes computed so far,
``stable=False``, and the metrics that need the hold window (``residual_vibration_m``,
``settling_time_s``) are ``inf``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from adeptsim.checks import number
from adeptsim.control.controllers import Controller
from adeptsim.control.feedforward import feedforward_torques
from adeptsim.control.gains import joint_inertia
from adeptsim.control.loop import ServoLoop, servo
from adeptsim.dynamics import idm
from adeptsim.dynamics.closed_loop import reduced_dynamics
from adeptsim.dynamics.closure import rigid_passive
from adeptsim.dynamics.end_effector import end_effector_motion
from adeptsim.dynamics.metrics import compute_metrics
from adeptsim.dynamics.simulate import DEFAULT_HOLD_TIME, DEFAULT_SETTLE_BAND, SimulationResult, simulate_cycle
from adeptsim.dynamics.stepping import step_direct
from adeptsim.errors import ClosureError, InputError, ReachError
from adeptsim.model import mechanism as mm

__all__ = ["TrackResult", "track", "holding_torque", "pose_step_response", "DEFAULT_MAX_ERROR", "DEFAULT_MAX_DEFLECTION"]

#: Divergence limits of a run: joint tracking error [rad] and elastic coordinate [m].
DEFAULT_MAX_ERROR = 0.2
DEFAULT_MAX_DEFLECTION = 1e-2


@dataclass(frozen=True)
class TrackResult:
    """Result of :func:`track` (time along axis 0; a repeated time marks a jump).

    t : ``(n,)`` [s]; q_a, qd_a : ``(n, 2)``; q_e, qd_e : ``(n, n_e)``; q_ref, qd_ref : ``(n, 2)``
    planned joint motion; tracking_error : ``(n, 2)`` ``q_ref - q_a`` [rad];
    tau_cmd, tau : ``(n, 2)`` torque asked of / applied by the motors, tau_ff : feedforward [N m];
    X, V, A : ``(n, 2)`` actual end-effector motion; X_desired : ``(n, 2)``; position_error :
    ``(n, 2)`` ``X - X_desired`` [m]; deviation : ``(n, 2)`` ``X`` minus the perfect-controller
    run's [m]; X_static : ``(2,)``; i_f : index of ``t_f``; stable : the run did not diverge;
    status : :data:`~adeptsim.dynamics.stepping.STATUS`; metrics : dict (module docstring);
    info : the loop and controller parameters.
    """

    t: np.ndarray
    q_a: np.ndarray
    qd_a: np.ndarray
    q_e: np.ndarray
    qd_e: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    tracking_error: np.ndarray
    tau_cmd: np.ndarray
    tau: np.ndarray
    tau_ff: np.ndarray
    X: np.ndarray
    V: np.ndarray
    A: np.ndarray
    X_desired: np.ndarray
    position_error: np.ndarray
    deviation: np.ndarray
    X_static: np.ndarray
    i_f: int
    stable: bool
    status: str
    metrics: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)


def holding_torque(mech, q_a, *, payload: float, gravity) -> np.ndarray:
    """Static torque ``H*_a`` ``(2,)`` [N m] that holds the robot at rest at ``q_a (2,)`` (eq. 2.46
    with ``qd = qdd = 0``: gravity; the deflection does not enter the actuated rows of the
    linearised model)."""
    qa = np.asarray(q_a, dtype=float).reshape(1, 2)
    red = reduced_dynamics(mech, qa, None, rigid_passive(mech.robot, qa), np.zeros((1, 2)), payload=payload,
                           gravity=gravity, closure_terms=False)
    return red.H[0, :2].copy()


def _control_metrics(t, err, tau, tau_cmd, tmax) -> dict:
    lim = np.full(2, np.inf) if tmax is None else np.asarray(tmax, dtype=float).reshape(2)
    return {
        "max_tracking_error_rad": [float(x) for x in np.max(np.abs(err), axis=0)],
        "rms_tracking_error_rad": [float(x) for x in np.sqrt(np.mean(err ** 2, axis=0))],
        "max_torque_nm": [float(x) for x in np.max(np.abs(tau), axis=0)],
        "saturated_fraction": [float(x) for x in np.mean(np.abs(tau_cmd) > lim[None, :], axis=0)],
    }


def _end_effector(mech, st):
    """The elastic end-effector motion of the nodes of ``st``, or of its longest prefix whose
    deformed loops close (a diverging run may end beyond them)."""
    def motion(m):
        X, V, A, _ = end_effector_motion(mech, st.q_a[:m], st.q_e[:m], st.q_p[:m], st.qd_a[:m], st.qd_e[:m],
                                         st.qdd_a[:m], st.qdd_e[:m])
        return X, V, A

    n = st.t.size
    try:
        return (n, *motion(n))
    except ReachError:                 # ClosureError included
        pass
    lo, hi = 1, n                      # motion(lo) succeeds (the initial state closes), motion(hi) fails
    while hi - lo > 1:
        mid = (lo + hi) // 2
        try:
            motion(mid)
            lo = mid
        except ReachError:
            hi = mid
    return (lo, *motion(lo))


def track(
    robot, traj, controller: Controller, loop: ServoLoop, *, payload: float, gravity=(0.0, 9.81),
    feedforward="elastic", hold_time: float = DEFAULT_HOLD_TIME, damping_ratio: float = 0.0,
    settle_band: float = DEFAULT_SETTLE_BAND, dt: float | None = None, reference: SimulationResult | None = None,
    max_error: float = DEFAULT_MAX_ERROR, max_deflection: float = DEFAULT_MAX_DEFLECTION, tol: float = 1e-9,
) -> TrackResult:
    """Closed-loop run of the cycle ``traj`` (module docstring).

    Parameters
    ----------
    robot, traj, payload, gravity, hold_time, damping_ratio, settle_band, dt:
        As :func:`~adeptsim.dynamics.simulate.simulate_cycle`.
    controller:
        :class:`~adeptsim.control.controllers.Controller` (``make_controller``).
    loop:
        :class:`~adeptsim.control.loop.ServoLoop`: rate, delay, encoder, torque limits.
    feedforward:
        ``"none"``, ``"rigid"``, ``"elastic"`` or a torque series ``(n, 2)`` on the nodes of the
        reference run (:mod:`~adeptsim.control.feedforward`).
    reference:
        The perfect-controller run of the same inputs, if already computed.
    max_error [rad], max_deflection [m]:
        Divergence limits.
    tol:
        Tolerance of the implicit steps (:mod:`~adeptsim.dynamics.stepping`).
    """
    if not isinstance(controller, Controller):
        raise InputError("controller", f"expected a controller ({type(controller).__name__} given)")
    if not isinstance(loop, ServoLoop):
        raise InputError("loop", f"expected a ServoLoop ({type(loop).__name__} given)")
    number(max_error, "max_error", "rad")
    number(max_deflection, "max_deflection", "m")
    m = number(payload, "payload", "kg", strict=False)
    g = np.asarray(gravity, dtype=float)
    ref = reference if reference is not None else simulate_cycle(
        robot, traj, payload=m, gravity=g, hold_time=hold_time, damping_ratio=damping_ratio,
        settle_band=settle_band, dt=dt)
    mech = mm.build_mechanism(robot)
    t = ref.t
    q_ref, qd_ref = ref.q_a, ref.qd_a
    jr = loop.rotor
    ff = feedforward_torques(feedforward, mech, ref, payload=m, gravity=g)
    if isinstance(feedforward, str) and feedforward != "none":
        ff = ff + ref.qdd_a * jr[None, :]          # the rotors follow the plan too
    along = controller.schedule == "path" and not controller.computed_torque and controller.bandwidth_hz is not None
    qp_ref = rigid_passive(robot, q_ref if along else q_ref[:1])
    if controller.pose is not None and not along:
        inertia = joint_inertia(robot, np.asarray(controller.pose, dtype=float).reshape(1, 2), payload=m)
    else:
        inertia = joint_inertia(robot, q_ref if along else q_ref[:1], payload=m, q_p=qp_ref)
    inertia = inertia + np.diag(jr)[None]
    if inertia.shape[0] == 1:
        inertia = np.broadcast_to(inertia, (t.size, 2, 2))
    gains = controller.gains(inertia)
    # a PID starts at rest: its integrator holds the static torque the feedforward lacks
    integ = np.zeros(2)
    ki0 = gains[0, 2]
    if np.any(ki0):
        hold = holding_torque(mech, q_ref[0], payload=m, gravity=g)
        m0 = joint_inertia(robot, q_ref[:1], payload=m)[0] + np.diag(jr)
        ki_eff = m0 @ ki0 if controller.computed_torque else ki0
        integ = np.linalg.solve(ki_eff, hold - ff[0])
    sv = servo(loop, t, q_ref, qd_ref, gains, computed_torque=controller.computed_torque, integrator=integ)
    C = None
    z = float(damping_ratio)
    if z > 0:
        rest = reduced_dynamics(mech, q_ref[:1], None, qp_ref[:1], np.zeros((1, 2)), payload=m, gravity=g)
        C = idm.modal_damping(mech, rest.M[0, 2:, 2:], z)
    st = step_direct(mech, t, ff, (ref.q_a[0], ref.qd_a[0], ref.q_e[0], ref.qd_e[0]), payload=m, gravity=g,
                     damping=C, servo=sv, max_torque=loop.max_torque, rotor_inertia=jr, tol=tol, max_error=max_error,
                     max_deflection=max_deflection)
    status = st.status
    nk, X, V, A = _end_effector(mech, st)
    if nk < st.t.size:                 # the deformed loops no longer close: diverged there
        status = "closure"
    sl = slice(0, nk)
    stable = status == "complete"
    err = q_ref[sl] - st.q_a[sl]
    cm = _control_metrics(t[sl], err, st.tau[sl], st.tau_cmd[sl], loop.max_torque)
    if stable:
        h = float(ref.metrics["dt_s"])
        metrics = compute_metrics(t, st.tau, st.q_e, ref.X_desired, ref.V_desired, ref.A_desired, X, V, A,
                                  ref.X_static, ref.i_f, settle_band, ref.uniform, h)
    else:
        metrics = {"residual_vibration_m": float("inf"), "settling_time_s": float("inf"),
                   "max_position_error_m": float(np.max(np.linalg.norm(X - ref.X_desired[sl], axis=1))),
                   "diverged_at_s": float(t[nk - 1]), "n_steps": int(nk - 1), "dt_s": float(ref.metrics["dt_s"])}
    metrics.update(cm)
    metrics["stable"] = bool(stable)
    info = {"controller": controller.name, "bandwidth_hz": controller.bandwidth_hz,
            "damping_ratio_loop": controller.damping_ratio, "schedule": controller.schedule,
            "servo_rate_hz": float(loop.rate_hz), "delay_samples": int(loop.delay),
            "counts_per_rev": loop.counts_per_rev, "rotor_inertia_kg_m2": jr.tolist(),
            "max_torque_nm": None if loop.max_torque is None else [float(x) for x in loop.max_torque],
            "feedforward": feedforward if isinstance(feedforward, str) else "series", "hold_feedforward": bool(loop.hold_feedforward), "status": status,
            "mean_sweeps": float(np.mean(st.sweeps[1:nk])) if nk > 1 else 0.0}
    return TrackResult(
        t=t[sl].copy(), q_a=st.q_a[sl], qd_a=st.qd_a[sl], q_e=st.q_e[sl], qd_e=st.qd_e[sl], q_ref=q_ref[sl].copy(),
        qd_ref=qd_ref[sl].copy(), tracking_error=err, tau_cmd=st.tau_cmd[sl], tau=st.tau[sl], tau_ff=ff[sl].copy(),
        X=X, V=V, A=A, X_desired=ref.X_desired[sl].copy(), position_error=X - ref.X_desired[sl],
        deviation=X - ref.X_actual[sl], X_static=ref.X_static.copy(), i_f=int(ref.i_f), stable=stable,
        status=status, metrics=metrics, info=info)


def pose_step_response(
    robot, q_a, controller: Controller, loop: ServoLoop, *, payload: float, gravity=(0.0, 9.81), motor: int = 0,
    amplitude: float = 1e-5, start: int = 5, duration: float = 0.1, damping_ratio: float = 0.0,
    dt: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Small-motion closed-loop simulation at a pose: the robot at static equilibrium at the
    actuated angles ``q_a (2,)`` [rad], held by its static torque as the feedforward, the reference
    of ``motor`` stepping by ``amplitude`` [rad] at servo sample ``start``; ``duration`` [s];
    integration step ``dt`` (default: a tenth of the servo period, at most 50 us).  The
    counterpart of :meth:`~adeptsim.control.linear.LoopAnalysis.step` on the direct model.

    Returns the servo instants ``(m,)`` [s] and the deviations from rest of the joint angles
    ``(m, 2)`` [rad] and of the end effector ``(m, 2)`` [m] there."""
    if motor not in (0, 1):
        raise InputError("motor", f"motor = {motor!r}; allowed: 0 (left), 1 (right)")
    number(duration, "duration", "s")
    mech = mm.build_mechanism(robot)
    m = number(payload, "payload", "kg", strict=False)
    g = np.asarray(gravity, dtype=float)
    q0 = np.asarray(q_a, dtype=float).reshape(2)
    Ts = loop.period
    if dt is None:
        sub = max(1, int(np.ceil(Ts / min(5e-5, Ts / 10.0))))
    else:
        h = number(dt, "dt", "s")
        sub = round(Ts / h)
        if sub < 1 or abs(sub * h - Ts) > 1e-9 * Ts:
            raise InputError("dt", f"dt = {dt!r} s; allowed: the servo period {Ts:.6g} s divided by 1, 2, 3, ...")
    n_s = int(np.floor(duration / Ts)) + 1
    n = (n_s - 1) * sub + 1
    t = np.arange(n) * (Ts / sub)
    qp0 = rigid_passive(robot, q0[None, :])
    qe0, _ = idm.static_equilibrium(mech, q0[None, :], qp0, payload=m, gravity=g)
    jr = loop.rotor
    inertia = joint_inertia(robot, q0[None, :], payload=m) + np.diag(jr)[None]
    gains = controller.gains(np.broadcast_to(inertia, (n, 2, 2)))
    q_ref = np.tile(q0, (n, 1))
    q_ref[int(start) * sub:, motor] += float(amplitude)
    sv = servo(loop, t, q_ref, np.zeros((n, 2)), gains, computed_torque=controller.computed_torque)
    hold = holding_torque(mech, q0, payload=m, gravity=g)
    C = None
    if float(damping_ratio) > 0:
        rest = reduced_dynamics(mech, q0[None, :], None, qp0, np.zeros((1, 2)), payload=m, gravity=g)
        C = idm.modal_damping(mech, rest.M[0, 2:, 2:], float(damping_ratio))
    st = step_direct(mech, t, np.tile(hold, (n, 1)), (q0, np.zeros(2), qe0[0], np.zeros(mech.n_e)), payload=m,
                     gravity=g, damping=C, servo=sv, rotor_inertia=jr, max_error=1e3 * abs(amplitude) + 1e-9)
    if not st.complete:
        raise ClosureError(f"the closed loop at the pose diverged at t = {st.t[-1]:.4g} s ({st.status})",
                           t=float(st.t[-1]))
    k = np.arange(0, n, sub)
    X, _, _, _ = end_effector_motion(mech, st.q_a[k], st.q_e[k], st.q_p[k], st.qd_a[k], st.qd_e[k], st.qdd_a[k],
                                     st.qdd_e[k])
    return t[k], st.q_a[k] - q0, X - X[0]
