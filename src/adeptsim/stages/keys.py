"""Where a core error's parameter is in the case: the one table from the core's own parameter
names to the case keys, per stage.

The numerical core raises :class:`~adeptsim.errors.InputError` on its own parameter names
(``cycle_time``, ``rate``, ``d``, ``damping_ratio``, ``motors.max_torque``, ...), which know
nothing of the case file.  A stage passes case values to the core, so the stage layer names the
case key that gave the value: :func:`case_error` rewrites the field of an error raised while a
stage ran (:func:`adeptsim.store` applies it where a stage's ``run`` is called), so that the
user reads ``case.yaml: profile.cycle_time: ...``.  A name a table does not hold (a stage's own
error, already on a case key or a ``--option``; ``payload`` and ``gravity``, which are case keys
as they are) is left as it is.
"""

from __future__ import annotations

from ..errors import InputError

#: The path of the cycle (:func:`adeptsim.path.build_cycle`), rebuilt from the case by every stage
#: that needs it.
_PATH = {
    "pick": "path.pick",
    "lift": "path.lift",
    "traverse": "path.traverse",
    "blend": "path.blend.type",
    "d": "path.blend.d",
    "e": "path.blend.e",
    "degree": "path.blend.degree",
}

#: The robot (:class:`adeptsim.robot.Robot`; the spec checks its geometry and materials itself).
_ROBOT = {
    "working_mode": "robot.working_mode",
}

#: A motion law and its sampling (:mod:`adeptsim.profile`, :mod:`adeptsim.trajectory`): the law's
#: parameters, the motor limits of a law designed under them (``LawContext.motors``) and the
#: settling band ``elastic_optimal`` is judged by.
_LAW = {
    "law": "profile.law",
    "cycle_time": "profile.cycle_time",
    "accel_fraction": "profile.accel_fraction",
    "max_speed": "profile.max_speed",
    "max_accel": "profile.max_accel",
    "max_jerk": "profile.max_jerk",
    "jerk_time": "profile.jerk_time",
    "objective": "profile.objective",
    "ocp_intervals": "profile.ocp_intervals",
    "ocp_modes": "profile.ocp_modes",
    "vibration_weight": "profile.vibration_weight",
    "motors": "robot.motors",
    "motors.max_torque": "robot.motors.max_torque",
    "motors.max_speed": "robot.motors.max_speed",
    "motors.max_accel": "robot.motors.max_accel",
    "settle_band": "simulation.settle_band",
    "rate": "sampling.rate",
}

#: An input shaper (:func:`adeptsim.profile.get_shaper`, :func:`adeptsim.profile.shape_law`).
_SHAPER = {
    "shaper": "profile.shaper.type",
    "shapers": "profile.shaper",
    "frequencies": "profile.shaper.frequency",
    "damping_ratio": "profile.shaper.damping_ratio",
}

#: The elastic simulation (:func:`adeptsim.dynamics.simulate.simulate_cycle`).
_SIMULATION = {
    "damping_ratio": "simulation.damping_ratio",
    "settle_band": "simulation.settle_band",
    "hold_time": "simulation.hold_time",
    "cycle_time": "profile.cycle_time",
    "rate": "sampling.rate",
}

#: The joint loop (:mod:`adeptsim.control`): the controller, the sampled loop, the feedforward.
_CONTROL = {
    "controller": "control.type",
    "bandwidth_hz": "control.bandwidth_hz",
    "integral_ratio": "control.integral_ratio",
    "schedule": "control.schedule",
    "kp": "control.kp",
    "kd": "control.kd",
    "ki": "control.ki",
    "feedforward": "control.feedforward",
    "rate_hz": "control.servo_rate_hz",
    "delay": "control.delay_samples",
    "counts_per_rev": "control.encoder_counts",
    "rotor_inertia": "control.rotor_inertia",
    "max_torque": "robot.motors.max_torque",
    "hold_time": "simulation.hold_time",
    "settle_band": "simulation.settle_band",
    "cycle_time": "profile.cycle_time",
    "rate": "sampling.rate",
}

#: Stage name -> {core parameter name -> case key}.  Within a stage a core name means one case
#: key: the profile and shape stages design shapers (``damping_ratio`` is the shaper's design
#: damping there), the simulate and fecheck stages simulate (the modal damping of the case).
KEYS: dict[str, dict[str, str]] = {
    "path": {**_PATH},
    "profile": {**_PATH, **_ROBOT, **_LAW, **_SHAPER},
    "ik": {**_PATH, **_ROBOT, "cycle_time": "profile.cycle_time", "rate": "sampling.rate"},
    "workspace": {**_ROBOT},
    "modal": {**_PATH, **_ROBOT},
    "simulate": {**_PATH, **_ROBOT, **_SIMULATION},
    "shape": {**_PATH, **_ROBOT, **_SIMULATION, **_LAW, **_SHAPER},
    "shaping": {**_PATH, **_ROBOT, **_SIMULATION, **_LAW, **_SHAPER},
    "fecheck": {**_PATH, **_ROBOT, **_SIMULATION},
    # the controller's damping_ratio is the loop's (control.damping_ratio); the modal damping
    # (simulation.damping_ratio) reaches the core as a plain float the schema has checked
    "track": {**_PATH, **_ROBOT, **_CONTROL, "damping_ratio": "control.damping_ratio"},
    "loop": {**_PATH, **_ROBOT, **_CONTROL, "damping_ratio": "control.damping_ratio"},
}


def case_key(stage: str, name: str) -> str:
    """The case key of the core parameter ``name`` in ``stage`` (``name`` itself when the stage's
    table does not hold it)."""
    return KEYS.get(stage, {}).get(name, name)


def case_error(stage: str, exc: InputError) -> InputError:
    """``exc`` with its field on the case key (:func:`case_key`): a new :class:`InputError` of
    the same message, or ``exc`` itself when its field is already what the user wrote."""
    key = case_key(stage, exc.field)
    if key == exc.field:
        return exc
    return InputError(key, exc.message)
