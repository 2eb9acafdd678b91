"""The joint controllers and their registry.

Each controller turns its design parameters into the per-node gain matrices the sampled loop
reads (:class:`adeptsim.dynamics.stepping.Servo`): ``K_p, K_d, K_i`` ``(n, 3, 2, 2)`` acting on
the joint error ``e = q_ref - q_m`` and its rate (:mod:`adeptsim.control.loop`).

* ``pd``: ``u = K_p e + K_d ed`` per motor;
* ``pid``: plus ``K_i`` times the integral of ``e`` (not integrated while a motor saturates);
* ``computed_torque``: ``u = M*_aa(q) (K_p e + K_d ed [+ K_i int e])``, PD (or PID) on the joint
  error through the rigid reduced mass of the current configuration, gains per unit mass.

Gains: ``bandwidth_hz`` and ``damping_ratio`` of the rigid joint loop
(:func:`~adeptsim.control.gains.pole_gains`), with the rigid inertia at the design ``pose``
(actuated angles; default the first reference node, the pick pose of a cycle;
``schedule="pose"``) or at every reference node (``schedule="path"``); or explicit ``kp``, ``kd`` (``ki``) per motor [N m/rad, N m s/rad,
N m/(rad s)]; per unit mass for ``computed_torque`` [1/s^2, 1/s, 1/s^3].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from adeptsim.checks import number
from adeptsim.control.gains import pole_gains
from adeptsim.errors import InputError

__all__ = ["Controller", "PD", "PID", "ComputedTorque", "CONTROLLERS", "make_controller", "SCHEDULES"]

SCHEDULES = ("pose", "path")


def _pair(value, name):
    if value is None:
        return None
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.size == 1:
        v = np.repeat(v, 2)
    if v.size != 2 or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise InputError(name, f"{name} = {value!r}; allowed: one value >= 0 per motor (2)")
    return v


@dataclass(frozen=True)
class Controller:
    """Base of the joint controllers (module docstring)."""

    name: ClassVar[str] = ""
    computed_torque: ClassVar[bool] = False
    integral: ClassVar[bool] = False

    bandwidth_hz: float | None = None
    damping_ratio: float = 0.7
    kp: tuple | None = None
    kd: tuple | None = None
    ki: tuple | None = None
    integral_ratio: float = 0.25
    schedule: str = "pose"
    pose: tuple | None = None

    def __post_init__(self):
        explicit = self.kp is not None or self.kd is not None or self.ki is not None
        if (self.bandwidth_hz is None) == (not explicit):
            raise InputError("bandwidth_hz", "give either bandwidth_hz (with damping_ratio) or explicit kp, kd"
                             + (", ki" if self.integral else "") + " per motor, not both")
        if self.bandwidth_hz is not None:
            number(self.bandwidth_hz, "bandwidth_hz", "Hz")
            number(self.damping_ratio, "damping_ratio")
            if self.integral:   # a PID needs an integral pole; computed torque may have none
                number(self.integral_ratio, "integral_ratio", strict=not self.computed_torque)
        else:
            if self.kp is None or self.kd is None:
                raise InputError("kp", "explicit gains need both kp and kd per motor")
            if self.ki is not None and not self.integral:
                raise InputError("ki", f"controller '{self.name}' has no integral action; use 'pid'")
            _pair(self.kp, "kp"), _pair(self.kd, "kd"), _pair(self.ki, "ki")
        if self.schedule not in SCHEDULES:
            raise InputError("schedule", f"schedule = {self.schedule!r}; allowed: {', '.join(SCHEDULES)}")
        if self.pose is not None:
            p = np.asarray(self.pose, dtype=float).reshape(-1)
            if p.size != 2 or not np.all(np.isfinite(p)):
                raise InputError("pose", f"pose = {self.pose!r}; allowed: the actuated angles (q11, q21) [rad]")
            if self.schedule == "path":
                raise InputError("pose", "a design pose goes with schedule='pose'")

    def gains(self, inertia) -> np.ndarray:
        """``(n, 3, 2, 2)`` gains at the nodes whose rigid reduced mass is ``inertia (n, 2, 2)``
        (only its first row is used with ``schedule="pose"``)."""
        m = np.asarray(inertia, dtype=float)
        n = m.shape[0]
        if self.bandwidth_hz is not None:
            if self.computed_torque:
                m = np.broadcast_to(np.eye(2), (n, 2, 2))
            elif self.schedule == "pose":
                m = np.broadcast_to(m[:1], (n, 2, 2))
            return pole_gains(self.bandwidth_hz, self.damping_ratio, m,
                              integral_ratio=self.integral_ratio if self.integral else 0.0)
        out = np.zeros((n, 3, 2, 2))
        for j, v in enumerate((self.kp, self.kd, self.ki)):
            p = _pair(v, ("kp", "kd", "ki")[j])
            if p is not None:
                out[:, j] = np.diag(p)
        return out


@dataclass(frozen=True)
class PD(Controller):
    """Proportional-derivative control of each motor on its joint error."""

    name: ClassVar[str] = "pd"


@dataclass(frozen=True)
class PID(Controller):
    """PD plus the integral of the joint error (conditional integration under saturation)."""

    name: ClassVar[str] = "pid"
    integral: ClassVar[bool] = True


@dataclass(frozen=True)
class ComputedTorque(Controller):
    """PD (PID with ``ki`` or ``integral_ratio > 0``) on the joint error through the rigid
    reduced mass ``M*_aa`` of the current configuration; gains per unit mass."""

    name: ClassVar[str] = "computed_torque"
    computed_torque: ClassVar[bool] = True
    integral: ClassVar[bool] = True
    integral_ratio: float = 0.0


#: The controller types by name.
CONTROLLERS: dict[str, type[Controller]] = {c.name: c for c in (PD, PID, ComputedTorque)}


def make_controller(kind: str, **params) -> Controller:
    """The controller ``kind`` (a key of :data:`CONTROLLERS`) with its parameters."""
    try:
        cls = CONTROLLERS[kind]
    except KeyError:
        raise InputError("controller", f"controller = {kind!r}; allowed: {', '.join(CONTROLLERS)}") from None
    try:
        return cls(**params)
    except TypeError as exc:
        raise InputError("controller", f"{kind}: {exc}") from None
