"""The binding: the one place where a validated case becomes calls of the numerical core.

Like pvlib's ``ModelChain``, it maps the case's keys to the core's own parameter names
(``profile.cycle_time`` -> ``cycle_time``, ``simulation.damping_ratio`` -> ``damping_ratio``,
``payload`` -> ``payload``) and calls the core; every stage, the studies, the benches and the
tests build core objects from a case through it, so a case means one computation wherever it
runs.  Nothing here reads or writes a file.

* :func:`build_path`, :func:`path_params`, :func:`path_from_params`: the Adept cycle;
* :func:`law_context`, :func:`build_law`, :func:`cycle_time_of`, :func:`sample`: the motion
  law (shaped when ``profile.shaper`` is set) and its sampled trajectory;
* :func:`rigid_joint_motion`: the rigid inverse kinematics on the integration grid (the
  ``ik`` stage's joint trajectory, which ``simulate`` reads);
* :func:`simulate`, :func:`direct`: the inverse and direct elastic models under the case's
  simulation settings;
* :func:`controller`, :func:`servo_loop`, :func:`loop_analysis`, :func:`track`: the joint loop
  of the case's ``control`` section, its linear analysis and its closed-loop run.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .dynamics.ddm import direct_dynamics
from .dynamics.simulate import SimulationResult, rigid_motion, simulate_cycle
from .dynamics.time_grid import desired_motion
from .errors import InputError
from .path import build_cycle
from .profile import LAWS, LawContext, Motors, get_shaper, shape_law
from .spec import Case, PathSpec
from .trajectory import sample_trajectory


def path_params(spec: PathSpec) -> dict:
    """The core's parameters of the Adept cycle of ``spec`` (:func:`adeptsim.path.build_cycle`)."""
    b = spec.blend
    return {"pick": [float(v) for v in spec.pick], "lift": float(spec.lift), "traverse": float(spec.traverse),
            "blend": b.type, "d": b.d, "e": b.e, "degree": b.degree}


def path_from_params(params: dict):
    """The exact arc-length evaluator of the Adept cycle with the core parameters ``params``
    (what a ``path`` artefact records), :func:`adeptsim.path.build_cycle`."""
    p = dict(params)
    return build_cycle(pick=tuple(p.pop("pick")), **p)


def build_path(spec: PathSpec):
    """The exact arc-length evaluator of the Adept cycle described by ``spec``."""
    return path_from_params(path_params(spec))


def law_context(case: Case, path=None, robot=None) -> LawContext:
    """The :class:`~adeptsim.profile.LawContext` of ``case`` (``robot`` overrides the case's
    robot, e.g. the nominal one a shaper is designed on)."""
    from .model.mechanism import build_mechanism
    from .model.modal import frequencies

    path = build_path(case.path) if path is None else path
    robot = case.robot.to_core() if robot is None else robot
    m = case.robot.motors
    motors = None if m is None else Motors(tuple(m.max_torque), tuple(m.max_speed),
                                           None if m.max_accel is None else tuple(m.max_accel))
    payload = float(case.payload)

    def freqs(X):
        return frequencies(robot, np.atleast_2d(X), payload)

    sim = case.simulation
    return LawContext(path=path, cycle_time=float(case.profile.cycle_time), robot=robot, payload=payload,
                      gravity=tuple(case.gravity), motors=motors, frequencies=freqs,
                      n_modes=int(build_mechanism(robot).n_e), damping_ratio=float(sim.damping_ratio),
                      settle_band=float(sim.settle_band), hold_time=float(sim.hold_time),
                      sample_rate=float(case.sampling.rate))


def build_law(case: Case, path=None, *, context: LawContext | None = None, shaped: bool = True, progress=None):
    """The motion law of ``case.profile`` (shaped when ``profile.shaper`` is set and ``shaped``);
    ``progress(fraction)`` follows a law that takes a while to design (``elastic_optimal``)."""
    prof = case.profile
    if prof.shaper is None and prof.law in ("poly7", "trapezoid", "bangbang"):
        return LAWS[prof.law].build(prof.law_params, None)  # the analytic laws need no context
    ctx = law_context(case, path) if context is None else context
    if progress is not None:
        ctx = dataclasses.replace(ctx, progress=progress)
    base = LAWS[prof.law].build(prof.law_params, ctx)
    sh = prof.shaper
    if sh is None or not shaped:
        return base
    bad = [m for m in sh.modes if m > ctx.n_modes]
    if bad:
        raise InputError("profile.shaper.modes", f"modes = {list(sh.modes)}: the elastic model of this robot has "
                         f"{ctx.n_modes} modes (1..{ctx.n_modes}); mode {bad[0]} does not exist")
    shapers = [get_shaper(sh.type, sh.damping_ratio) for _ in sh.modes]
    cols = [m - 1 for m in sh.modes]
    if sh.frequency == "auto":
        def f_modes(X):
            return ctx.frequencies(X)[:, cols]
    else:
        f_modes = list(sh.frequency)
    own = base.duration is not None  # jerk_limited, time_optimal: the shaper adds to their duration

    def shape(b):
        return shape_law(b, shapers, duration=b.duration if own else prof.cycle_time,
                         fit="base" if own else "total", frequencies=f_modes, position_of_s=ctx.position_of_s,
                         space=sh.space, names=[sh.type] * len(sh.modes))

    law = shape(base)
    if not (own and ctx.motors is not None and callable(getattr(base, "with_limit_factor", None))):
        return law
    # A law that sets its own duration under the motor limits (time_optimal) meets them itself;
    # the shaper mixes delayed copies of it and may not (a ZVD in path space raises the rigid peak
    # torque of time_optimal by ~20 %).  The shaped law is checked on the rigid model at the
    # sample nodes the profile will have and just after every breakpoint (the right limits of
    # the jumps), and the base law re-designed (`with_limit_factor`) for the factors of the
    # limits (torque and acceleration, speed) that bring the shaped law's largest peak / limit
    # into RATIO_WINDOW; the factors are in its `design`.
    from .dynamics.rigid import rigid_inverse_dynamics
    from .kinematics import igm, joint_motion
    from .profile.retiming import fit_limit_factors
    from .trajectory import evaluate_trajectory

    mot = ctx.motors
    tau_max, w_max = np.asarray(mot.max_torque, dtype=float), np.asarray(mot.max_speed, dtype=float)
    acc_max = None if mot.max_accel is None else np.asarray(mot.max_accel, dtype=float)

    def check(lw):
        T = float(lw.duration)
        nodes = sample_trajectory(ctx.path, lw, T, case.sampling.rate)
        after = evaluate_trajectory(ctx.path, lw, T, (np.asarray(lw.breakpoints, dtype=float) + 1e-10) * T)
        X, V, A = (np.concatenate([getattr(nodes, k), getattr(after, k)])
                   for k in ("position", "velocity", "acceleration"))
        tau = rigid_inverse_dynamics(ctx.robot, X, V, A, payload=ctx.payload, gravity=ctx.gravity)
        qd, qdd = joint_motion(ctx.robot, igm(ctx.robot, X, unwrap=False), V, A)
        peak = np.max(np.abs(tau), axis=0)
        r_tau = float(np.max(peak / tau_max))
        if acc_max is not None:
            r_tau = max(r_tau, float(np.max(np.abs(qdd[:, [0, 2]]) / acc_max)))
        return np.array([r_tau, float(np.max(np.abs(qd[:, [0, 2]]) / w_max))]), peak

    tried = {tuple(np.broadcast_to(np.asarray(base.limit_factor, dtype=float), (2,))): (base, law, check(law))}

    def evaluate(g):
        if g not in tried:
            b = base.with_limit_factor(g)
            lw = shape(b)
            tried[g] = (b, lw, check(lw))
        b, lw, (ratios, peak) = tried[g]
        return ratios, (True, bool(getattr(b, "speed_active", True))), float(lw.duration), (peak, lw, b)

    g, ratios, (peak, law, b) = fit_limit_factors(evaluate, next(iter(tried)),
                                                  what=f"{sh.type}-shaped {prof.law} law")
    law.design = {**getattr(b, "design", {}), "designed_max_torque_nm": peak.tolist(),
                  "designed_torque_ratio": float(np.max(peak / tau_max)),
                  "designed_limit_ratio": float(np.max(ratios)), "limit_factor": [float(x) for x in g],
                  "design_checked_on": f"shaped law ({sh.space} space)"}
    return law


def cycle_time_of(case: Case, law) -> float:
    """The total duration [s] of ``law`` for ``case``: its own, or ``profile.cycle_time``."""
    return float(law.duration) if getattr(law, "duration", None) is not None else float(case.profile.cycle_time)


def sample(case: Case, path, law):
    """The trajectory of ``law`` along ``path`` sampled at ``sampling.rate`` over its cycle time."""
    return sample_trajectory(path, law, cycle_time_of(case, law), case.sampling.rate)


def rigid_joint_motion(case: Case, traj) -> dict:
    """The rigid inverse kinematics of the trajectory ``traj`` (arrays ``t``, ``position``,
    ``velocity``, ``acceleration``) on the grid the elastic models integrate over the cycle
    (:func:`~adeptsim.dynamics.time_grid.desired_motion` without the hold window): ``t`` (a
    repeated time at an acceleration jump), ``q_a``, ``qd_a``, ``qdd_a``, ``q_p``
    (:func:`~adeptsim.dynamics.simulate.rigid_motion`, eqs. 2.58-2.85)."""
    des = desired_motion(traj, hold_time=0.0, dt=time_step(case))
    return {"t": des["t"], **rigid_motion(case.robot.to_core(), des["t"], des["X"], des["V"], des["A"])}


def time_step(case: Case) -> float:
    """The integration step of the elastic models [s]: one sample period, ``1 / sampling.rate``
    (the trajectory samples are the integration grid)."""
    return 1.0 / float(case.sampling.rate)


def simulation_params(case: Case) -> dict:
    """The keyword arguments of :func:`~adeptsim.dynamics.simulate.simulate_cycle` that the case sets."""
    sim = case.simulation
    return {"payload": case.payload, "gravity": case.gravity, "hold_time": sim.hold_time,
            "damping_ratio": sim.damping_ratio, "settle_band": sim.settle_band, "dt": time_step(case)}


def simulate(case: Case, traj, *, robot=None, rigid: dict | None = None, nonlinear: bool = False,
             damping_ratio: float | None = None, progress=None) -> SimulationResult:
    """The perfect-controller run of ``traj`` under the case's simulation settings
    (:func:`~adeptsim.dynamics.simulate.simulate_cycle`, eqs. 2.49-2.50), on ``robot`` (default:
    the case's), from the rigid joint motion ``rigid`` of :func:`rigid_joint_motion` when
    given (the ``ik`` artefact's); ``damping_ratio`` replaces the case's modal damping."""
    params = simulation_params(case)
    if damping_ratio is not None:
        params["damping_ratio"] = damping_ratio
    return simulate_cycle(case.robot.to_core() if robot is None else robot, traj, rigid=rigid,
                          nonlinear=nonlinear, progress=progress, **params)


def direct(case: Case, res: SimulationResult, tau, *, nonlinear: bool = False, progress=None):
    """The direct model (eq. 2.46) driven by the torques ``tau`` on the time nodes of ``res``,
    from its initial state (:func:`~adeptsim.dynamics.ddm.direct_dynamics`)."""
    return direct_dynamics(case.robot.to_core(), res.t, tau, res.initial_state(), payload=case.payload,
                           gravity=case.gravity, damping_ratio=case.simulation.damping_ratio, nonlinear=nonlinear,
                           progress=progress)


def controller(case: Case):
    """The :class:`~adeptsim.control.controllers.Controller` of ``case.control``."""
    from .control import make_controller

    c = case.control
    params: dict = {"schedule": c.schedule}
    if c.bandwidth_hz is not None:
        params.update(bandwidth_hz=c.bandwidth_hz, damping_ratio=c.damping_ratio)
        if c.integral_ratio is not None:
            params["integral_ratio"] = c.integral_ratio
    else:
        params.update(kp=tuple(c.kp), kd=tuple(c.kd))
        if c.ki is not None:
            params["ki"] = tuple(c.ki)
    return make_controller(c.type, **params)


def servo_loop(case: Case, **overrides):
    """The :class:`~adeptsim.control.loop.ServoLoop` of ``case.control`` (servo rate default
    ``sampling.rate``; torque limits ``robot.motors.max_torque`` when given)."""
    from .control import ServoLoop

    c = case.control
    m = case.robot.motors
    kw = dict(rate_hz=float(case.sampling.rate if c.servo_rate_hz is None else c.servo_rate_hz),
              delay=int(c.delay_samples), counts_per_rev=c.encoder_counts,
              max_torque=None if m is None else tuple(float(x) for x in m.max_torque),
              rotor_inertia=tuple(float(x) for x in c.rotor_inertia), hold_feedforward=bool(c.hold_feedforward))
    kw.update(overrides)
    return ServoLoop(**kw)


def loop_analysis(case: Case, q_a, controller, loop):
    """The linear analysis of the sampled loop ``controller``, ``loop`` at the actuated angles
    ``q_a`` (:func:`adeptsim.control.linear.analyse`) with the case's payload, gravity and damping."""
    from .control.linear import analyse

    return analyse(case.robot.to_core(), np.asarray(q_a, dtype=float).reshape(2), controller, loop,
                   payload=float(case.payload), gravity=tuple(case.gravity),
                   damping_ratio=float(case.simulation.damping_ratio))


def track(case: Case, traj, controller, loop, *, reference):
    """The closed-loop run of ``traj`` under ``controller`` and ``loop`` on the direct model
    (:func:`adeptsim.control.track`) with the case's feedforward and simulation settings;
    ``reference`` is the perfect-controller run (the ``simulate`` artefact's)."""
    from .control import track as run

    sim = case.simulation
    return run(case.robot.to_core(), traj, controller, loop, payload=float(case.payload), gravity=tuple(case.gravity),
               feedforward=case.control.feedforward, hold_time=sim.hold_time, damping_ratio=sim.damping_ratio,
               settle_band=sim.settle_band, reference=reference)
