"""The sections of the case: robot, path, profile (and its shaper), sampling, ik, simulation."""

from __future__ import annotations

import dataclasses
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from ..path.base import BLENDS
from ..profile.registry import SHAPERS, law_names, shaper_names
from ..profile.trapezoid import DEFAULT_ACCEL_FRACTION
from ..robot import Link, Robot

from .base import MAX_LENGTH, Coordinate, _Model, _default


_ROBOT = Robot()  # the defaults of Table 2.2 (adeptsim.robot holds them)
_LAW_NAMES = law_names()        # registry-derived choices (adeptsim.profile, adeptsim.path)
_SHAPER_NAMES = shaper_names()
_BLEND_NAMES = tuple(BLENDS)
#: ProfileSpec keys that belong to one law (checked against the law's ``parameters``).
_LAW_KEYS = ("accel_fraction", "max_speed", "max_accel", "max_jerk", "jerk_time", "objective", "ocp_intervals",
             "ocp_modes", "vibration_weight")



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
    """Actuator limits of the left and right motor (the laws ``time_optimal`` and ``elastic_optimal``)."""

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
    """Input shaper of the motion law (docs/shaping.md).  The choices of ``type`` are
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
                        "(about 130 Hz), and the spectra's bands reach 1 kHz; (profile.cycle_time + simulation.hold_time) x rate is "
                        "at most 500 000 samples")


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
