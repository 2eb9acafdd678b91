"""The ``optimize`` section of a case file: what ``adeptsim optimize`` searches, minimises and
requires.

```yaml
optimize:
  space:                                   # dotted case keys -> choices (a list) or a range
    path.blend.type: [lame, clothoid, polar]
    path.blend.e: {low: 0.005, high: 0.175}
    profile.law: [poly7, trapezoid, bangbang]
    profile.accel_fraction: {low: 0.05, high: 0.5}     # sampled only where it applies
    profile.cycle_time: {low: 0.2, high: 0.6}
  objectives: [total_time]                 # one or more of OBJECTIVES, all minimised
  constraints: {max_torque_nm: 63.0, max_joint_rate_rad_s: 30.0, min_transmission: 0.2, settled: true}
  trials: 300
  seed: 0
  sampler: auto                            # auto: TPE for one objective, NSGA-II for several
```

The keys of ``space`` are checked against the case schema itself (:mod:`adeptsim.spec`), so a
key that a newer schema adds (a shaper, a motion law's parameter) can be searched without a
change here.  This section enters only the identity of the ``optimize`` stage: every other
stage hashes the sections it reads, and none reads ``optimize``.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

#: Objective name -> (description, unit).  All are minimised.
OBJECTIVES: dict[str, tuple[str, str]] = {
    "total_time": ("t_f plus the settling time into simulation.settle_band about the static "
                   "equilibrium at the place point", "s"),
    "max_torque": ("peak actuator torque of the elastic robot over both motors", "N m"),
    "residual_vibration": ("max |X - X_static| over the settle window", "m"),
    "rms_accel_error": ("RMS end-effector acceleration error over the cycle (eq. 4.1)", "m/s^2"),
}


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)  # as adeptsim.spec._Model


class RangeSpec(_Model):
    """A numeric interval of a searched key (uniform, or log-uniform with ``log: true``)."""

    low: float
    high: float
    log: bool = False

    @model_validator(mode="after")
    def _ordered(self) -> "RangeSpec":
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise ValueError(f"range bounds must be finite numbers, got low = {self.low!r}, high = {self.high!r}")
        if self.low > self.high:
            raise ValueError(f"range low = {self.low:g} > high = {self.high:g}; allowed: low <= high")
        if self.log and self.low <= 0:
            raise ValueError(f"a log range needs low > 0, got low = {self.low:g}")
        return self


class ConstraintsSpec(_Model):
    """Feasibility of a design; a limit left out is not imposed."""

    max_torque_nm: float | None = Field(None, gt=0, description="peak elastic torque of each motor [N m]")
    max_joint_rate_rad_s: float | None = Field(None, gt=0, description="peak actuated joint speed [rad/s]")
    min_transmission: float | None = Field(
        None, gt=0, lt=1, description="smallest transmission index (inverse condition number of dX/dq_a) along the path")
    settled: bool = Field(False, description="the end effector must settle into the band within simulation.hold_time")


class OptimizeSpec(_Model):
    """What ``adeptsim optimize`` searches (``space``), minimises and requires."""

    space: dict[str, Any] = Field(
        min_length=1, description="dotted case key -> list of choices or {low, high, log}")
    objectives: list[Literal["total_time", "max_torque", "residual_vibration", "rms_accel_error"]] = Field(
        ["total_time"], min_length=1, description="minimised, in this order")
    constraints: ConstraintsSpec = ConstraintsSpec()
    trials: int = Field(100, ge=1, le=100000, description="number of finished trials the study aims for")
    seed: int = Field(0, ge=0, le=2**31 - 1, description="seed of the sampler (with one job, the same seed gives the same trials)")
    sampler: Literal["auto", "tpe", "nsga2", "random"] = Field(
        "auto", description="auto: TPE for one objective, NSGA-II for several")

    @model_validator(mode="after")
    def _check(self) -> "OptimizeSpec":
        if len(set(self.objectives)) != len(self.objectives):
            raise ValueError(f"objectives repeat a name: {self.objectives}")
        for key, dom in self.space.items():
            if isinstance(dom, dict):
                try:
                    RangeSpec(**dom)
                except (TypeError, ValidationError) as exc:
                    raise ValueError(f"space.{key}: {_first_error(exc)}") from None
            elif isinstance(dom, list):
                if not dom:
                    raise ValueError(f"space.{key}: an empty list of choices")
                if len({repr(v) for v in dom}) != len(dom):
                    raise ValueError(f"space.{key}: choices repeat a value: {dom}")
                for v in dom:
                    if isinstance(v, (dict, list)):
                        raise ValueError(f"space.{key}: a choice must be a plain value, got {v!r}")
            else:
                raise ValueError(f"space.{key}: give a list of choices or a range {{low: .., high: .., log: false}}, "
                                 f"got {dom!r}")
        return self  # the keys themselves are checked against the case schema by Case


def _first_error(exc: Exception) -> str:
    if isinstance(exc, ValidationError):
        err = exc.errors()[0]
        msg = err["msg"].removeprefix("Value error, ")
        loc = ".".join(str(p) for p in err["loc"])
        if err["type"] == "extra_forbidden":
            msg = "unknown key; a range has low, high and log"
        return f"{loc}: {msg}" if loc else msg
    return str(exc)

    
def range_of(dom: dict) -> RangeSpec:
    """The validated range of a ``space`` entry given as a mapping."""
    return RangeSpec(**dom)
