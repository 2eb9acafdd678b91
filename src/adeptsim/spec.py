"""Case specification: the YAML file a user writes, validated by pydantic (v2).

Every model forbids unknown keys.  SI units and radians throughout; defaults are those of the
thesis (Table 2.2 for the robot, NOTES.md for the placement of the Adept cycle and gravity).
The key names are a public interface (scripts and sweeps rely on them): add keys, never
rename them.

This module is at the I/O edge: it reads YAML, applies ``--set`` overrides and converts the
validated case into the plain objects of the numerical core (:class:`adeptsim.robot.Robot`).
"""

from __future__ import annotations

import copy
import hashlib
import json
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .errors import InputError
from .robot import Link, Robot

PositiveFloat = float  # for readability below; positivity is enforced with Field(gt=0)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class LinkSpec(_Model):
    """A uniform circular link."""

    length: float = Field(gt=0, description="link length l_i [m]")
    diameter: float = Field(gt=0, description="diameter D_i of the circular section [m]")
    modes: int = Field(3, ge=1, le=8, description="number of assumed modes on this link")
    bending_modes: int = Field(
        0, ge=0, le=8,
        description="distal link only: pinned-pinned bending modes next to the axial ones "
        "(0 = the thesis's rigid-in-bending distal link; docs/distal_bending.md)",
    )


class RobotSpec(_Model):
    """The five-bar mechanism (Table 2.2)."""

    base_offset: float = Field(0.1, gt=0, description="a: actuated joints at (-a, 0) and (+a, 0) [m]")
    proximal: LinkSpec = LinkSpec(length=0.24, diameter=0.035, modes=3)
    distal: LinkSpec = LinkSpec(length=0.38079, diameter=0.035, modes=3)
    density: float = Field(2710.0, gt=0, description="material density rho [kg/m^3]")
    youngs_modulus: float = Field(70.0e9, gt=0, description="Young's modulus Y [Pa]")
    working_mode: tuple[Literal[1, -1], Literal[1, -1]] = Field(
        (1, -1), description="eps of the left and right leg in eqs. 2.61/2.63 (NOTES.md: (+1, -1))"
    )

    @model_validator(mode="after")
    def _proximal_bending(self):
        if self.proximal.bending_modes:
            raise ValueError("proximal.bending_modes: must be 0 (the proximal links already bend: "
                             "their `modes` are bending modes); bending_modes is for the distal links")
        return self

    def to_core(self) -> Robot:
        return Robot(
            base_offset=self.base_offset,
            proximal=Link(self.proximal.length, self.proximal.diameter, self.proximal.modes),
            distal=Link(self.distal.length, self.distal.diameter, self.distal.modes,
                        self.distal.bending_modes),
            density=self.density,
            youngs_modulus=self.youngs_modulus,
            working_mode=tuple(int(e) for e in self.working_mode),
        )


class BlendSpec(_Model):
    """Corner blend of the Adept cycle (section 3.1)."""

    type: Literal["lame", "clothoid", "polar", "sharp"] = "lame"
    d: float = Field(0.025, gt=0, description="ray length along the vertical leg [m] (d <= lift)")
    e: float = Field(0.025, gt=0, description="ray length along the horizontal leg [m] (2 e <= traverse)")
    degree: float = Field(3.0, ge=2.0, description="degree m of the Lame curve (eq. 3.14); lame only")


class PathSpec(_Model):
    """The Adept cycle: lift ``lift`` towards the base (-y), traverse ``traverse`` along +x, lower."""

    pick: tuple[float, float] = Field((-0.175, 0.325), description="start point (x, y) [m]")
    lift: float = Field(0.025, gt=0, description="h: lift height [m]")
    traverse: float = Field(0.35, gt=0, description="L: traverse length [m]")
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


class ProfileSpec(_Model):
    """Motion law s(eta), eta = t / t_f, over the whole one-way path (section 3.2)."""

    law: Literal["poly7", "trapezoid", "bangbang"] = "poly7"
    cycle_time: float = Field(0.3, gt=0, description="t_f: time of the one-way cycle [s]")
    accel_fraction: float | None = Field(
        None, gt=0, le=0.5, description="tau in (0, 0.5]: acceleration fraction (trapezoid only; default 0.25)"
    )

    @model_validator(mode="after")
    def _tau_only_for_trapezoid(self) -> "ProfileSpec":
        if self.accel_fraction is not None and self.law != "trapezoid":
            raise ValueError(f"accel_fraction applies only to law 'trapezoid', not '{self.law}'")
        return self

    @property
    def law_params(self) -> dict[str, float]:
        if self.law == "trapezoid":
            return {"accel_fraction": 0.25 if self.accel_fraction is None else self.accel_fraction}
        return {}


class SamplingSpec(_Model):
    rate: float = Field(20000.0, gt=0, description="sampling rate of the trajectory [Hz]")


class IkSpec(_Model):
    """Reachability checks of the ``ik`` stage."""

    singularity_margin: float = Field(
        0.05, ge=0, lt=1, description="smallest allowed singularity measure (|sin| of the relevant link angle)"
    )


class SimulationSpec(_Model):
    """Settings of the ``simulate`` stage (chapter 4)."""

    settle_time: float = Field(0.2, ge=0, description="time the actuators hold still after t_f [s]")
    damping_ratio: float = Field(0.0, ge=0, lt=1, description="modal damping ratio of the elastic modes")
    settle_band: float = Field(10e-6, gt=0, description="end-effector error band for the settling time [m]")


class Case(_Model):
    """A complete case file."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9._+-]+$", description="case name (used as output folder)")
    robot: RobotSpec = RobotSpec()
    gravity: tuple[float, float] = Field((0.0, 9.81), description="gravity vector (gx, gy) [m/s^2]; +y points away from the base")
    payload: float = Field(0.1, ge=0, description="lumped mass at the end effector [kg]")
    path: PathSpec = PathSpec()
    profile: ProfileSpec = ProfileSpec()
    sampling: SamplingSpec = SamplingSpec()
    ik: IkSpec = IkSpec()
    simulation: SimulationSpec = SimulationSpec()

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
        return _hash_obj(sub)

    def full_hash(self) -> str:
        return _hash_obj(self.model_dump(mode="json"))

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.model_dump(mode="json"), sort_keys=False)


def _hash_obj(obj: Any) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ---- loading ---------------------------------------------------------------------------------


def parse_override(text: str) -> tuple[list[str], Any]:
    """Parse ``dotted.key=value`` (value as YAML) into (keys, value)."""
    if "=" not in text:
        raise InputError("--set", f"'{text}' is not of the form dotted.key=value")
    key, raw = text.split("=", 1)
    keys = key.strip().split(".")
    if not all(keys):
        raise InputError("--set", f"'{key}' is not a dotted key such as profile.cycle_time")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise InputError(f"--set {key}", f"value '{raw}' is not valid YAML ({exc.__class__.__name__})") from None
    return keys, value


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Return a deep copy of ``data`` with every ``--set`` override applied (the input is not changed)."""
    out = copy.deepcopy(data)
    for text in overrides:
        keys, value = parse_override(text)
        node = out
        for i, k in enumerate(keys[:-1]):
            nxt = node.get(k)
            if nxt is None:
                nxt = node[k] = {}
            if not isinstance(nxt, dict):
                raise InputError(".".join(keys[: i + 1]), f"is a value, not a section; cannot set '{'.'.join(keys)}'")
            node = nxt
        node[keys[-1]] = value
    return out


def override_tag(overrides: list[str]) -> str:
    """Short stable hash of the overrides (order-insensitive for distinct keys), for output folders."""
    parsed = sorted((".".join(k), json.dumps(v, sort_keys=True)) for k, v in map(parse_override, overrides))
    return _hash_obj(parsed)[:8]


def _format_validation_error(source: str, exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"] if not str(p).startswith(("function-after", "literal")))
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if err["type"] == "extra_forbidden":
        msg = "unknown key (see `adeptsim schema` for the allowed keys)"
    elif "input" in err and not isinstance(err["input"], (dict, list)) and err["type"] != "missing":
        msg = f"{msg} (got {err['input']!r})"
    more = len(exc.errors()) - 1
    suffix = f" [+{more} more]" if more else ""
    return f"{source}: {loc or '<case>'}: {msg}{suffix}"


def load_case(path: str | Path, overrides: list[str] | None = None) -> Case:
    """Read, override and validate a case file.  Raises :class:`InputError` with a one-line message."""
    path = Path(path)
    overrides = overrides or []
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError("", f"{path}: case file not found") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise InputError("", f"{path}: cannot read case file ({exc.__class__.__name__})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise InputError("", f"{path}: malformed YAML{where}: {problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError("", f"{path}: a case file must be a YAML mapping of keys, got {type(data).__name__}")
    try:
        data = apply_overrides(data, overrides)
    except InputError as exc:
        raise InputError("", f"{path}: {exc}") from None
    source = f"{path}" + (" (with --set overrides)" if overrides else "")
    try:
        return Case.model_validate(data)
    except ValidationError as exc:
        raise InputError("", _format_validation_error(source, exc)) from None


def schema_json() -> str:
    return json.dumps(Case.model_json_schema(), indent=2)
