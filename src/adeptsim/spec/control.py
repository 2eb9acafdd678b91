"""The ``control`` section of the case: the closed joint loop of ``adeptsim track`` and ``adeptsim loop``."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator


from .base import _Model


#: The choices of adeptsim.control's registries (CONTROLLERS, FEEDFORWARD), written here so that
#: importing the schema does not import the dynamics (tests/test_track_stage.py checks they agree).
_CONTROLLER_NAMES = ("pd", "pid", "computed_torque")
_FEEDFORWARD_NAMES = ("none", "rigid", "elastic")
Gain = Annotated[float, Field(gt=0, le=1e9)]


class ControlSpec(_Model):
    """The closed joint loop of the ``track`` and ``loop`` stages (docs/control.md).

    Gains from ``bandwidth_hz`` and ``damping_ratio`` of the rigid joint loop (the rigid reduced
    mass plus the rotor inertia, at the pick pose or scheduled along the path), or explicit
    ``kp``, ``kd`` (``ki``) per motor.  Saturation at ``robot.motors.max_torque`` when given."""

    type: Literal[_CONTROLLER_NAMES] = Field(
        "pd", description="joint controller: pd, pid or computed_torque (PD/PID through the rigid reduced mass "
        "of the current configuration, gains per unit mass)")
    bandwidth_hz: float | None = Field(
        None, gt=0, le=1e5, description="bandwidth of the rigid joint loop [Hz], > 0 and at most 100 kHz "
        "(instead of kp, kd, ki)")
    damping_ratio: float = Field(0.7, gt=0, le=10.0, description="damping ratio of the rigid joint loop "
                                 "(with bandwidth_hz), > 0 and at most 10")
    integral_ratio: float | None = Field(
        None, gt=0, le=10.0, description="pid, computed_torque with bandwidth_hz: integral pole at this ratio of "
        "the bandwidth (default 0.25 for pid, none for computed_torque)")
    schedule: Literal["pose", "path"] = Field(
        "pose", description="with bandwidth_hz: gains from the rigid inertia at the pick pose, or at every node "
        "of the path")
    kp: tuple[Gain, Gain] | None = Field(
        None, description="explicit proportional gains per motor (left, right) [N m/rad; computed_torque 1/s^2], "
        "> 0")
    kd: tuple[Gain, Gain] | None = Field(
        None, description="explicit derivative gains per motor [N m s/rad; computed_torque 1/s], > 0")
    ki: tuple[Gain, Gain] | None = Field(
        None, description="explicit integral gains per motor, pid and computed_torque only [N m/(rad s); "
        "computed_torque 1/s^3], > 0")
    feedforward: Literal[_FEEDFORWARD_NAMES] = Field(
        "elastic", description="feedforward torques: none, rigid (rigid inverse dynamics of the planned motion) or "
        "elastic (the perfect-controller torques of simulate, eq. 2.50)")
    hold_feedforward: bool = Field(
        True, description="the feedforward is sampled and held with the feedback (a drive updating its whole "
        "command at the servo rate: half a servo period late); false: added at every integration step")
    servo_rate_hz: float | None = Field(
        None, gt=0, le=1e7, description="servo rate [Hz] (zero-order hold), > 0; its period must be a whole "
        "number of integration steps (sampling.rate divided by 1, 2, 3, ...); default: sampling.rate")
    delay_samples: int = Field(0, ge=0, le=100_000, description="servo samples between measuring and applying "
                               "the command, >= 0 and shorter than the cycle")
    encoder_counts: int | None = Field(
        None, ge=1, le=2 ** 40, description="encoder counts per revolution (measured angles rounded to "
        "2 pi / counts), >= 1; default: exact angles")
    rotor_inertia: tuple[Annotated[float, Field(ge=0, le=1e3)], Annotated[float, Field(ge=0, le=1e3)]] = Field(
        (0.0, 0.0), description="rotor inertia of each motor (left, right) [kg m^2], 0 to 1000; 0 is the thesis "
        "model, under which a sampled loop is unstable for all but low bandwidths (docs/control.md)")

    @model_validator(mode="after")
    def _gains(self) -> "ControlSpec":
        explicit = [k for k in ("kp", "kd", "ki") if getattr(self, k) is not None]
        if self.bandwidth_hz is None and not explicit:
            raise ValueError("give bandwidth_hz (with damping_ratio) or explicit kp and kd per motor")
        if self.bandwidth_hz is not None and explicit:
            raise ValueError(f"give bandwidth_hz or explicit gains, not both ({', '.join(explicit)} given)")
        if explicit and (self.kp is None or self.kd is None):
            raise ValueError("explicit gains need both kp and kd per motor")
        if self.ki is not None and self.type == "pd":
            raise ValueError("ki: controller 'pd' has no integral action; use type pid or computed_torque")
        if self.integral_ratio is not None and (self.type == "pd" or self.bandwidth_hz is None):
            raise ValueError("integral_ratio applies to type pid or computed_torque with bandwidth_hz")
        if self.schedule == "path" and self.bandwidth_hz is None:
            raise ValueError("schedule: path applies to gains from bandwidth_hz")
        return self
