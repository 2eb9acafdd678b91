"""The rules every section of the case follows (:class:`_Model`) and the bounds of its sizes."""

from __future__ import annotations

import dataclasses
import typing
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


PositiveFloat = float  # for readability below; positivity is enforced with Field(gt=0)

MAX_LENGTH = 10.0
"""[m] bound of every length and coordinate of the robot and the path (the path grid of the
``path`` stage, one point per 0.1 mm, then has at most 3e5 points)."""
MIN_SAMPLES = 100
"""Fewest time samples per cycle (``profile.cycle_time x sampling.rate``): the spectra and the
settling analysis need a resolved cycle."""
MIN_PHASE_SAMPLES = 4
"""Fewest time samples in each acceleration phase of the trapezoid law
(``profile.accel_fraction x profile.cycle_time x sampling.rate``): a shorter phase falls
between samples, and the sampled law would miss its acceleration."""
MAX_SAMPLES = 500_000
"""Most time samples of a run, ``(profile.cycle_time + simulation.hold_time) x sampling.rate``
(each is a Newmark step of ``simulate``; 500 000 hold a 25 s cycle at 20 kHz)."""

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
