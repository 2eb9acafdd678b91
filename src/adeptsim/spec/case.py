"""Case specification: the YAML file a user writes, validated by pydantic (v2).

Every model forbids unknown keys.  SI units and radians throughout; defaults are those of the
thesis (Table 2.2 for the robot, docs/thesis_account.md for the placement of the Adept cycle
and gravity).  The key names are a public interface (scripts and sweeps rely on them): a key
that is renamed keeps its old name for one release, with a warning (:data:`RENAMED_KEYS`).

One place for each default: the robot's (Table 2.2) are the defaults of the core dataclasses
in :mod:`adeptsim.robot`, and :class:`~adeptsim.spec.sections.RobotSpec` reads them from there;
a law's parameters are the law's own (the trapezoid's acceleration fraction); every other
default is written once, in this package.

Validation runs before any stage does:

* every number of every section is finite and not a boolean (:class:`~adeptsim.spec.base._Model`,
  so fields added later get it too) and lies in a physically meaningful range;
* the products that set an array size are bounded (``MIN_SAMPLES``, ``MAX_SAMPLES``; the path
  grid is bounded by the lengths, ``MAX_LENGTH``: :mod:`adeptsim.spec.base`);
* a partial section is merged with the section's defaults (``robot: {proximal: {length: 0.3}}``);
* duplicate YAML keys are refused with the key and its lines (:mod:`adeptsim.spec.loading`);
* the case name is one safe path component;
* every error is listed on one line with its dotted field, and a value given with ``--set`` is
  named as such (``cases/x.yaml (--set payload=1e30): payload: ...``; :mod:`adeptsim.spec.loading`).

The schema converts the validated case into the plain objects of the numerical core
(:class:`adeptsim.robot.Robot`); the binding (:mod:`adeptsim.binding`) turns it into core calls.
"""
from __future__ import annotations

import copy
import json
import math
import warnings
from typing import Any

import yaml
from pydantic import Field, field_validator, model_validator

from ..canonical import digest
from ..errors import RenamedKeyWarning
from .optimize import OptimizeSpec
from .space import check_space

from .base import MAX_SAMPLES, MIN_PHASE_SAMPLES, MIN_SAMPLES, Acceleration, _Model
from .control import ControlSpec
from .sections import IkSpec, PathSpec, ProfileSpec, RobotSpec, SamplingSpec, SimulationSpec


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
        tau = getattr(self.profile, "accel_fraction", None)
        if self.profile.law == "trapezoid" and tau is not None and tau * t_f * rate < MIN_PHASE_SAMPLES:
            raise ValueError(
                f"profile.accel_fraction = {tau:g}: the acceleration phase lasts {tau * t_f:.3g} s, "
                f"{tau * t_f * rate:.3g} samples at {rate:g} Hz (sampling.rate); at least {MIN_PHASE_SAMPLES} are "
                f"needed to resolve it: allowed: {MIN_PHASE_SAMPLES / (t_f * rate):.3g} <= accel_fraction <= 0.5")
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
        rate = self.sampling.rate
        h = 1.0 / rate                  # the integration step of the elastic models (binding.time_step)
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
