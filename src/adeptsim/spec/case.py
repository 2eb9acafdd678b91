"""Case specification: the YAML file a user writes, validated by pydantic (v2).

Every model forbids unknown keys.  SI units and radians throughout; defaults are those of the
thesis (Table 2.2 for the robot, docs/thesis_account.md for the placement of the Adept cycle and gravity).
The key names are a public interface (scripts and sweeps rely on them): add keys, never
rename them.

One place for each default: the robot's (Table 2.2) are the defaults of the core dataclasses
in :mod:`adeptsim.robot`, and :class:`RobotSpec` reads them from there; every other default is
written once, in this module.

Validation (issue 13) runs before any stage does:

* every number of every section is finite and not a boolean (:class:`_Model`, so fields added
  later get it too) and lies in a physically meaningful range (each field's bounds);
* the products that set an array size are bounded (:data:`MIN_SAMPLES`, :data:`MAX_SAMPLES`;
  the path grid is bounded by the lengths, :data:`MAX_LENGTH`);
* a partial section is merged with the section's defaults (``robot: {proximal: {length: 0.3}}``);
* duplicate YAML keys are refused with the key and its lines (:mod:`adeptsim.spec.loading`);
* the case name is one safe path component;
* every error is listed on one line with its dotted field, and a value given with ``--set`` is
  named as such (``cases/x.yaml (--set payload=1e30): payload: ...``; :mod:`adeptsim.spec.loading`).

This module is at the I/O edge: it holds the schema and converts the validated case into the
plain objects of the numerical core (:class:`adeptsim.robot.Robot`); reading the YAML and
applying the ``--set`` overrides is :mod:`adeptsim.spec.loading` (re-exported here:
``from adeptsim.spec import load_case``).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import typing
import warnings
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..canonical import digest
from ..errors import RenamedKeyWarning
from ..path.base import BLENDS
from ..profile.registry import SHAPERS, law_names, shaper_names
from ..profile.trapezoid import DEFAULT_ACCEL_FRACTION
from ..robot import Link, Robot
from .optimize import OptimizeSpec
from .space import check_space

PositiveFloat = float  # for readability below; positivity is enforced with Field(gt=0)

MAX_LENGTH = 10.0
"""[m] bound of every length and coordinate of the robot and the path (the path grid of the
``path`` stage, one point per 0.1 mm, then has at most 3e5 points)."""
MIN_SAMPLES = 100
"""Fewest time samples per cycle (``profile.cycle_time x sampling.rate``): the spectra and the
settling analysis need a resolved cycle."""
MAX_SAMPLES = 500_000
"""Most time samples of a run, ``(profile.cycle_time + simulation.hold_time) x sampling.rate``
(each is a Newmark step of ``simulate``; 500 000 hold a 25 s cycle at 20 kHz)."""

_ROBOT = Robot()  # the defaults of Table 2.2 (adeptsim.robot holds them)
_LAW_NAMES = law_names()        # registry-derived choices (adeptsim.profile, adeptsim.path)
_SHAPER_NAMES = shaper_names()
_BLEND_NAMES = tuple(BLENDS)
#: ProfileSpec keys that belong to one law (checked against the law's ``parameters``).
_LAW_KEYS = ("accel_fraction", "max_speed", "max_accel", "max_jerk", "jerk_time", "objective", "ocp_intervals",
             "ocp_modes", "vibration_weight")


def _default(cls: type, name: str) -> Any:
    """The default of field ``name`` of the core dataclass ``cls``."""
    return next(f.default for f in dataclasses.fields(cls) if f.name == name)


Coordinate = Annotated[float, Field(ge=-MAX_LENGTH, le=MAX_LENGTH)]
Acceleration = Annotated[float, Field(ge=-100.0, le=100.0)]


def _deep_merge(base: dict, given: dict) -> dict:
    """``given`` with the keys it lacks taken from ``base`` (recursively; ``given`` wins)."""
    out = dict(given)
    for k, v in base.items():
        if k not in out:
            out[k] = v
        elif isinstance(v, dict) and isinstance(out[k], dict):
            out[k] = _deep_merge(v, out[k])
    return out


def _wants_number(annotation: Any) -> bool:
    """True if ``annotation`` holds a float or int (not bool, not a Literal)."""
    if annotation in (float, int):
        return True
    if typing.get_origin(annotation) is Literal:
        return False
    return any(_wants_number(a) for a in typing.get_args(annotation) if not isinstance(a, (str, bytes)))


class _Model(BaseModel):
    """Base of every section of the case.

    Unknown keys are refused; every float is finite (``allow_inf_nan=False``); a boolean is
    refused where a number is expected (YAML's ``yes``/``on`` would be read as 1.0); a
    sub-section given in part is merged with that field's default, so that
    ``robot: {proximal: {length: 0.3}}`` keeps the default diameter.  Sections written by
    other modules subclass this to get the same rules."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _merge_section_defaults(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        out = dict(data)
        for name, info in cls.model_fields.items():
            default = info.default
            if isinstance(default, BaseModel) and name in out:
                given = {} if out[name] is None else out[name]
                if isinstance(given, dict):
                    out[name] = _deep_merge(default.model_dump(exclude_unset=True), given)
        return out

    @field_validator("*", mode="before")
    @classmethod
    def _no_boolean_numbers(cls, value: Any, info) -> Any:
        is_bool = isinstance(value, bool) or (
            isinstance(value, (list, tuple)) and any(isinstance(v, bool) for v in value))
        if is_bool and _wants_number(cls.model_fields[info.field_name].annotation):
            raise ValueError(f"a number is required, got the boolean {value!r}")
        return value


class LinkSpec(_Model):
    """A uniform circular link."""

    length: float = Field(ge=1e-3, le=MAX_LENGTH, description="link length l_i [m], 1 mm to 10 m")
    diameter: float = Field(ge=1e-4, le=1.0, description="diameter D_i of the circular section [m], 0.1 mm to 1 m")
    n_modes: int = Field(_default(Link, "n_modes"), ge=1, le=8, description="number of assumed modes on this link")
    n_bending_modes: int = Field(
        _default(Link, "n_bending_modes"), ge=0, le=8,
        description="distal link only: pinned-pinned bending modes next to the axial ones "
        "(0 = the thesis's rigid-in-bending distal link; docs/distal_bending.md)",
    )


class MotorSpec(_Model):
    """Actuator limits of the left and right motor (the ``time_optimal`` law; issue 10)."""

    max_torque: tuple[Annotated[float, Field(gt=0, le=1e5)], Annotated[float, Field(gt=0, le=1e5)]] = Field(
        description="torque limit of each motor [N m]")
    max_speed: tuple[Annotated[float, Field(gt=0, le=1e4)], Annotated[float, Field(gt=0, le=1e4)]] = Field(
        description="speed limit of each motor [rad/s]")
    max_accel: tuple[Annotated[float, Field(gt=0, le=1e7)], Annotated[float, Field(gt=0, le=1e7)]] | None = Field(
        None, description="acceleration limit of each motor [rad/s^2] (optional)")


class RobotSpec(_Model):
    """The five-bar mechanism (Table 2.2; the defaults are those of :class:`adeptsim.robot.Robot`).

    A link given in part keeps the default of the keys it lacks (``proximal: {length: 0.3}``)."""

    base_offset: float = Field(_ROBOT.base_offset, gt=0, le=MAX_LENGTH,
                               description="a: actuated joints at (-a, 0) and (+a, 0) [m]")
    proximal: LinkSpec = LinkSpec(**dataclasses.asdict(_ROBOT.proximal))
    distal: LinkSpec = LinkSpec(**dataclasses.asdict(_ROBOT.distal))
    density: float = Field(_ROBOT.density, ge=10.0, le=1e5,
                           description="material density rho [kg/m^3], 10 to 1e5")
    youngs_modulus: float = Field(_ROBOT.youngs_modulus, ge=1e6, le=1e13,
                                  description="Young's modulus Y [Pa], 1e6 (rubber) to 1e13 (above diamond)")
    working_mode: tuple[Literal[1, -1], Literal[1, -1]] = Field(
        _ROBOT.working_mode, description="eps of the left and right leg in eqs. 2.61/2.63 (docs/thesis_account.md: (+1, -1))"
    )
    motors: MotorSpec | None = Field(None, description="motor limits (time_optimal law); not part of the elastic model")

    @model_validator(mode="after")
    def _proximal_bending(self):
        if self.proximal.n_bending_modes:
            raise ValueError("proximal.n_bending_modes: must be 0 (the proximal links already bend: "
                             "their `modes` are bending modes); n_bending_modes is for the distal links")
        return self

    def to_core(self) -> Robot:
        return Robot(
            base_offset=self.base_offset,
            proximal=Link(self.proximal.length, self.proximal.diameter, self.proximal.n_modes),
            distal=Link(self.distal.length, self.distal.diameter, self.distal.n_modes,
                        self.distal.n_bending_modes),
            density=self.density,
            youngs_modulus=self.youngs_modulus,
            working_mode=tuple(int(e) for e in self.working_mode),
        )


class BlendSpec(_Model):
    """Corner blend of the Adept cycle (section 3.1)."""

    type: Literal[_BLEND_NAMES] = "lame"
    d: float = Field(0.025, gt=0, le=MAX_LENGTH, description="ray length along the vertical leg [m] (d <= lift)")
    e: float = Field(0.025, gt=0, le=MAX_LENGTH, description="ray length along the horizontal leg [m] (2 e <= traverse)")
    degree: float = Field(3.0, ge=2.0, le=100.0, description="degree m of the Lame curve (eq. 3.14), 2 to 100; lame only")


class PathSpec(_Model):
    """The Adept cycle: lift ``lift`` towards the base (-y), traverse ``traverse`` along +x, lower."""

    pick: tuple[Coordinate, Coordinate] = Field((-0.175, 0.325), description="start point (x, y) [m], |x|, |y| <= 10 m")
    lift: float = Field(0.025, gt=0, le=MAX_LENGTH, description="h: lift height [m], at most 10 m")
    traverse: float = Field(0.35, gt=0, le=MAX_LENGTH, description="L: traverse length [m], at most 10 m")
    blend: BlendSpec = BlendSpec()

    @model_validator(mode="after")
    def _blend_fits(self) -> "PathSpec":
        b = self.blend
        if b.type == "sharp":
            return self
        if b.d > self.lift:
            raise ValueError(f"blend.d = {b.d:g} m exceeds lift = {self.lift:g} m; allowed: 0 < d <= lift")
        if 2 * b.e > self.traverse:
            raise ValueError(
                f"blend.e = {b.e:g} m: 2 e exceeds traverse = {self.traverse:g} m; allowed: 0 < e <= traverse/2"
            )
        if b.type == "polar" and b.d != b.e:
            raise ValueError(f"polar blend is symmetric: d = {b.d:g} m and e = {b.e:g} m must be equal")
        return self


class ShaperSpec(_Model):
    """Input shaper of the motion law (issue 10; docs/shaping.md).  The choices of ``type`` are
    the registry :data:`adeptsim.profile.SHAPERS`."""

    type: Literal[_SHAPER_NAMES] = Field(description="impulse sequence: zv, zvd, mzv, ei, 2hump_ei")
    modes: tuple[Annotated[int, Field(ge=1, le=64)], ...] = Field(
        (1, 2), min_length=1, max_length=4, description="modes to cancel, 1 = the lowest (one shaper each, convolved)")
    frequency: Literal["auto"] | tuple[Annotated[float, Field(gt=0, le=1e5)], ...] = Field(
        "auto", description="'auto': the modal model's frequencies along the trajectory with the payload "
        "(a time-varying shaper); or one frequency per mode [Hz]")
    damping_ratio: float = Field(0.0, ge=0, lt=1, description="damping ratio the shaper is designed for, below "
                                 "the shaper's largest (ei: 0.4, 2hump_ei: 0.3; Klipper's table)")
    space: Literal["path", "task"] = Field(
        "task", description="task (default): shape the task-space X(t), which the modes respond to linearly "
        "(corners cut by path_deviation_m); path: shape the path coordinate s(t) (stays on the path, but "
        "leaves the centripetal excitation unshaped)")

    @field_validator("damping_ratio")
    @classmethod
    def _within_the_shapers_table(cls, z: float, info) -> float:
        kind = info.data.get("type")
        top = SHAPERS[kind].max_damping_ratio if kind in SHAPERS else None
        if top is not None and z > top:
            raise ValueError(f"damping_ratio = {z:g}: the {kind} shaper is designed for damping ratios up to "
                             f"{top} (Klipper's table); use zv, zvd or mzv above")
        return z

    @model_validator(mode="after")
    def _consistent(self) -> "ShaperSpec":
        if len(set(self.modes)) != len(self.modes):
            raise ValueError(f"modes = {list(self.modes)} repeats a mode")
        if self.frequency != "auto" and len(self.frequency) != len(self.modes):
            raise ValueError(f"frequency lists {len(self.frequency)} values for {len(self.modes)} modes; "
                             "give one frequency [Hz] per mode or 'auto'")
        return self


class ProfileSpec(_Model):
    """Motion law s(eta), eta = t / t_f, over the whole one-way path (section 3.2), optionally
    shaped.  The choices of ``law`` are the registry :data:`adeptsim.profile.LAWS`."""

    law: Literal[_LAW_NAMES] = "poly7"
    cycle_time: float = Field(0.3, gt=0, le=3600.0, description="t_f: time of the one-way cycle [s], at most 1 h "
                              "(with a shaper: the total, shaper included; jerk_limited: the minimum duration; "
                              "time_optimal: not used, the cycle time is an output)")
    accel_fraction: float | None = Field(
        None, gt=0, le=0.5, description="tau in (0, 0.5]: acceleration fraction (trapezoid only; default "
        f"{DEFAULT_ACCEL_FRACTION})"
    )
    max_speed: float | None = Field(None, gt=0, le=100.0, description="jerk_limited: speed limit along the path [m/s]")
    max_accel: float | None = Field(None, gt=0, le=1e4, description="jerk_limited: acceleration limit along the path [m/s^2]")
    max_jerk: float | None = Field(None, gt=0, le=1e9, description="jerk_limited, time_optimal, elastic_optimal: jerk limit "
                                    "along the path [m/s^3]")
    jerk_time: Literal["auto"] | Annotated[float, Field(gt=0, le=10.0)] | None = Field(
        None, description="jerk_limited: duration of the jerk phases [s] (max_jerk = max_accel / jerk_time), "
        "or 'auto' = one period of the lowest mode at the pick pose")
    objective: Literal["time", "torque", "energy"] | None = Field(
        None, description="elastic_optimal: what is optimal: 'time' (default: the shortest cycle), 'torque' (the "
        "least peak torque at cycle_time) or 'energy' (the least integral of the squared torques at cycle_time)")
    ocp_intervals: int | None = Field(None, ge=20, le=2000, description="elastic_optimal: shooting intervals of "
                                      "the optimal control problem (default 150)")
    ocp_modes: int | None = Field(None, ge=1, le=64, description="elastic_optimal: elastic modes of the reduced "
                                  "model the problem is solved on (default 2, the lowest)")
    vibration_weight: float | None = Field(None, ge=0, le=100, description="elastic_optimal: weight of the modal "
                                           "rates in the objective (default 0.15): 0 is the fastest law of the "
                                           "linearised model, which rings its modes during the motion and is the "
                                           "least robust to what that model leaves out")
    shaper: ShaperSpec | None = Field(None, description="input shaper (default none: the thesis's laws unchanged)")

    @model_validator(mode="before")
    @classmethod
    def _default_of_the_law(cls, data: Any) -> Any:
        """The trapezoid's acceleration fraction, when not given, is the law's default
        (:data:`adeptsim.profile.trapezoid.DEFAULT_ACCEL_FRACTION`), written into the case so
        that every artefact records the value it was made with."""
        if isinstance(data, dict) and data.get("law") == "trapezoid" and data.get("accel_fraction") is None:
            data = {**data, "accel_fraction": DEFAULT_ACCEL_FRACTION}
        return data

    @model_validator(mode="after")
    def _params_of_the_law(self) -> "ProfileSpec":
        from ..profile import LAWS

        takes = LAWS[self.law].parameters
        for key in _LAW_KEYS:
            if getattr(self, key) is not None and key not in takes:
                users = [n for n, c in LAWS.items() if key in c.parameters]
                raise ValueError(f"{key} applies only to law {' or '.join(repr(u) for u in users)}, not '{self.law}'")
        return self

    @property
    def law_params(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in _LAW_KEYS if getattr(self, k) is not None}


class SamplingSpec(_Model):
    rate: float = Field(20000.0, ge=1000.0, le=1e7, description="sampling rate of the trajectory [Hz], at least "
                        "1 kHz: it is the time step of simulate, which must resolve the first elastic modes "
                        "(about 130 Hz), and the spectra's bands reach 1 kHz (see also MAX_SAMPLES)")


class IkSpec(_Model):
    """Reachability checks of the ``ik`` stage."""

    singularity_margin: float = Field(
        0.05, ge=0, lt=1, description="smallest allowed singularity measure (|sin| of the relevant link angle)"
    )


class SimulationSpec(_Model):
    """Settings of the ``simulate`` stage (chapter 4)."""

    hold_time: float = Field(0.2, ge=0, le=60.0, description="time the actuators hold still after t_f [s], at most 60 s")
    damping_ratio: float = Field(0.0, ge=0, lt=1, description="modal damping ratio of the elastic modes")
    settle_band: float = Field(10e-6, gt=0, le=1.0, description="end-effector error band for the settling time [m], at most 1 m")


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


#: Case keys renamed, old dotted key -> new: the old name is accepted for one release with a
#: warning (:class:`~adeptsim.errors.RenamedKeyWarning`), given alone.
RENAMED_KEYS = {
    "simulation.settle_time": "simulation.hold_time",
    "profile.shaper.damping": "profile.shaper.damping_ratio",
    "robot.proximal.modes": "robot.proximal.n_modes",
    "robot.distal.modes": "robot.distal.n_modes",
    "robot.proximal.bending_modes": "robot.proximal.n_bending_modes",
    "robot.distal.bending_modes": "robot.distal.n_bending_modes",
}


def _renamed(data: dict) -> dict:
    """``data`` with every old key of :data:`RENAMED_KEYS` moved to its new name, with a warning;
    both names given is an error."""
    out = data
    for old, new in RENAMED_KEYS.items():
        *parents, leaf = old.split(".")
        node = out
        for p in parents:
            node = node.get(p) if isinstance(node, dict) else None
        if not isinstance(node, dict) or leaf not in node:
            continue
        new_leaf = new.split(".")[-1]
        if new_leaf in node:
            raise ValueError(f"{old} is the old name of {new}; give only {new}")
        out = copy.deepcopy(out) if out is data else out
        node = out
        for p in parents:
            node = node[p]
        node[new_leaf] = node.pop(leaf)
        warnings.warn(RenamedKeyWarning(f"the case key {old} is now {new}; the old name is accepted in this "
                                        "release only"), stacklevel=2)
    return out


class Case(_Model):
    """A complete case file."""

    name: str = Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9._+-]+$",
                      description="case name: the output folder, one path component (letters, digits, . _ + -)")
    robot: RobotSpec = RobotSpec()
    gravity: tuple[Acceleration, Acceleration] = Field(
        (0.0, 9.81), description="gravity vector (gx, gy) [m/s^2], each within +-100; +y points away from the base")
    payload: float = Field(0.1, ge=0, le=1000.0, description="lumped mass at the end effector [kg], 0 to 1000")
    path: PathSpec = PathSpec()
    profile: ProfileSpec = ProfileSpec()
    sampling: SamplingSpec = SamplingSpec()
    ik: IkSpec = IkSpec()
    simulation: SimulationSpec = SimulationSpec()
    optimize: OptimizeSpec | None = Field(None, description="what `adeptsim optimize` searches (read by that stage only)")
    control: ControlSpec | None = Field(None, description="closed-loop joint control (read by the track and loop "
                                        "stages only)")

    @field_validator("name")
    @classmethod
    def _one_path_component(cls, name: str) -> str:
        if set(name) == {"."}:
            raise ValueError(f"'{name}' is not a folder name; a case name is one path component "
                             "of letters, digits and . _ + - that is not '.' or '..'")
        return name

    @model_validator(mode="before")
    @classmethod
    def _old_key_names(cls, data: Any) -> Any:
        return _renamed(data) if isinstance(data, dict) else data

    @field_validator("optimize")
    @classmethod
    def _space_of_this_schema(cls, opt: OptimizeSpec | None) -> OptimizeSpec | None:
        """The searched keys are keys of this schema, of the right kind (:mod:`adeptsim.spec.space`)."""
        if opt is not None:
            check_space(opt.space, cls)
        return opt

    @model_validator(mode="after")
    def _motors_for_the_law(self) -> "Case":
        """A law designed under motor limits needs them (refused before any stage runs)."""
        from ..profile import LAWS

        law = self.profile.law
        if getattr(LAWS[law], "needs_motors", False) and self.robot.motors is None:
            raise ValueError(f"robot.motors: law '{law}' needs robot.motors {{max_torque: [l, r] N m, "
                             "max_speed: [l, r] rad/s, max_accel: optional}")
        return self

    @model_validator(mode="after")
    def _array_sizes(self) -> "Case":
        """Bound the number of time samples (the arrays of profile, ik and simulate)."""
        rate = self.sampling.rate
        t_f = getattr(self.profile, "cycle_time", None)
        if t_f is None:  # a law that finds its own cycle time is checked by its stage
            return self
        n_cycle = t_f * rate
        if n_cycle < MIN_SAMPLES:
            raise ValueError(
                f"sampling.rate x profile.cycle_time = {rate:g} Hz x {t_f:g} s = {n_cycle:.3g} samples per "
                f"cycle; at least {MIN_SAMPLES} are needed: raise sampling.rate to >= {math.ceil(MIN_SAMPLES / t_f):g} Hz"
                " or profile.cycle_time")
        t_run = t_f + self.simulation.hold_time
        if t_run * rate > MAX_SAMPLES:
            raise ValueError(
                f"(profile.cycle_time + simulation.hold_time) x sampling.rate = {t_run:g} s x {rate:g} Hz = "
                f"{t_run * rate:.3g} time samples; at most {MAX_SAMPLES} are allowed: lower sampling.rate "
                f"(<= {math.floor(MAX_SAMPLES / t_run):g} Hz for these times) or the times")
        return self

    @model_validator(mode="after")
    def _servo_schedule(self) -> "Case":
        """The servo period is a whole number of integration steps; the delay is shorter than
        the cycle."""
        c = self.control
        if c is None:
            return self
        from ..dynamics.time_grid import DEFAULT_DT

        rate = self.sampling.rate
        h_s = 1.0 / rate                # the integration step of the elastic models (time_grid)
        h = math.floor(DEFAULT_DT / h_s) * h_s if DEFAULT_DT >= h_s else h_s / math.ceil(h_s / DEFAULT_DT - 1e-9)
        servo = rate if c.servo_rate_hz is None else c.servo_rate_hz
        ratio = 1.0 / (servo * h)
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * max(ratio, 1.0):
            raise ValueError(f"control.servo_rate_hz = {servo:g} Hz: the servo period is {ratio:.4g} integration "
                             f"steps of {h:.6g} s (sampling.rate {rate:g} Hz); allowed: {1.0 / h:g} Hz divided by "
                             "1, 2, 3, ...")
        t_f = getattr(self.profile, "cycle_time", None)
        if t_f is not None and c.delay_samples / servo >= t_f:
            raise ValueError(f"control.delay_samples = {c.delay_samples}: {c.delay_samples / servo:g} s at "
                             f"{servo:g} Hz is not shorter than the {t_f:g} s cycle (profile.cycle_time)")
        return self

    # ---- hashing -------------------------------------------------------------------------
    def section_hash(self, sections: tuple[str, ...]) -> str:
        """SHA-256 (hex, 16 chars) of the named sections (dotted keys such as
        ``robot.base_offset`` select a part of a section), canonical JSON."""
        data = self.model_dump(mode="json")
        sub = {}
        for key in sections:
            node = data
            for part in key.split("."):
                node = node[part]
            sub[key] = node
        return digest(sub)

    def full_hash(self) -> str:
        return digest(self.model_dump(mode="json"))

    def to_yaml(self) -> str:
        # libyaml's dumper where PyYAML has it: the same text as safe_dump, faster
        return yaml.dump(self.model_dump(mode="json"), Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper),
                         sort_keys=False)


def schema_json() -> str:
    return json.dumps(Case.model_json_schema(), indent=2)
