"""The sampled joint loop: servo rate, zero-order hold, delay, encoder, torque limits.

:class:`ServoLoop` holds the loop's parameters; :func:`servo_nodes` finds the integration nodes
of the servo instants ``j / rate_hz``; :func:`servo` assembles the
:class:`~adeptsim.dynamics.stepping.Servo` the stepping reads.  The controller samples the
state at a servo instant, its command is applied ``delay`` samples later and held until the
next command (zero-order hold); the measured angles are the actual ones rounded to the encoder
step ``2 pi / counts_per_rev``; the motors apply the command clipped to ``max_torque``.  The
feedforward series is held with the feedback (``hold_feedforward=True``, a drive that updates
its whole command at the servo rate) or added at every integration node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adeptsim.checks import number
from adeptsim.dynamics.stepping import Servo
from adeptsim.errors import InputError

__all__ = ["ServoLoop", "servo_nodes", "servo"]


@dataclass(frozen=True)
class ServoLoop:
    """Parameters of the sampled loop (module docstring).

    rate_hz : servo rate [Hz]; delay : samples between measuring and applying (>= 0);
    counts_per_rev : encoder counts per revolution (``None``: exact angles);
    max_torque : ``(2,)`` [N m] torque limits of the motors (``None``: none);
    rotor_inertia : ``(2,)`` [kg m^2] rotor inertia of the motors (``None``: 0, the thesis model);
    hold_feedforward : the feedforward is sampled and held with the feedback.

    The thesis model has no rotor inertia: at high frequency an actuated joint then drives only
    ``M*_aa - M*_ae M*_ee^-1 M*_ea``, about 2e-5 kg m^2 on the thesis robot (4000 times less than
    ``M*_aa``), the joints take part in modes up to 20 kHz and a sampled PD is stable at low
    bandwidths only (5 Hz at 20 kHz with 2 % modal damping, :mod:`~adeptsim.control.linear`), and
    its simulation needs an integration step well below the servo period.  A drive's rotor of
    0.01-1 kg m^2 makes loops of tens (1 kg m^2: thousands) of hertz stable.
    """

    rate_hz: float
    delay: int = 0
    counts_per_rev: int | None = None
    max_torque: tuple | None = None
    rotor_inertia: tuple | None = None
    hold_feedforward: bool = True

    def __post_init__(self):
        number(self.rate_hz, "rate_hz", "Hz")
        if int(self.delay) != self.delay or self.delay < 0:
            raise InputError("delay", f"delay = {self.delay!r}; allowed: a whole number of servo samples >= 0")
        if self.counts_per_rev is not None and (int(self.counts_per_rev) != self.counts_per_rev
                                                or self.counts_per_rev < 1):
            raise InputError("counts_per_rev", f"counts_per_rev = {self.counts_per_rev!r}; allowed: a whole "
                             "number >= 1 or None")
        if self.max_torque is not None:
            v = np.asarray(self.max_torque, dtype=float).reshape(-1)
            if v.size != 2 or not np.all(v > 0):
                raise InputError("max_torque", f"max_torque = {self.max_torque!r}; allowed: two values > 0 N m")
        if self.rotor_inertia is not None:
            v = np.asarray(self.rotor_inertia, dtype=float).reshape(-1)
            if v.size != 2 or not np.all(np.isfinite(v)) or np.any(v < 0):
                raise InputError("rotor_inertia", f"rotor_inertia = {self.rotor_inertia!r}; allowed: two values "
                                 ">= 0 kg m^2")

    @property
    def rotor(self) -> np.ndarray:
        """Rotor inertia ``(2,)`` [kg m^2]."""
        return np.zeros(2) if self.rotor_inertia is None else np.asarray(self.rotor_inertia, dtype=float).reshape(2)

    @property
    def period(self) -> float:
        """Servo period ``T_s`` [s]."""
        return 1.0 / float(self.rate_hz)

    @property
    def resolution(self) -> float:
        """Encoder step [rad] (0: exact angles)."""
        return 0.0 if self.counts_per_rev is None else 2.0 * np.pi / float(self.counts_per_rev)


def servo_nodes(t, rate_hz: float) -> np.ndarray:
    """``(n,)`` bool: the nodes of ``t`` at the servo instants ``j / rate_hz`` (the last node of
    a repeated time).  The servo period must be a whole number of integration steps.

    Raises :class:`InputError` (``rate_hz``) otherwise."""
    ta = np.asarray(t, dtype=float)
    T = 1.0 / number(rate_hz, "rate_hz", "Hz")
    steps = np.diff(ta)
    h = float(np.median(steps[steps > 0])) if np.any(steps > 0) else T
    j = np.arange(int(np.floor((ta[-1] - ta[0]) / T + 1e-9)) + 1)
    ts = ta[0] + j * T
    k = np.searchsorted(ta, ts + 1e-6 * h, side="right") - 1   # last node at or before each instant
    if np.any(np.abs(ta[k] - ts) > 1e-6 * h):
        ratio = T / h
        raise InputError("rate_hz", f"rate_hz = {rate_hz:g} Hz: the servo period {T:.6g} s is {ratio:.4g} "
                         f"integration steps of {h:.6g} s; allowed: rates whose period is a whole number of steps "
                         f"({1.0 / h:g} Hz divided by 1, 2, 3, ...)")
    out = np.zeros(ta.size, dtype=bool)
    out[k] = True
    return out


def servo(loop: ServoLoop, t, q_ref, qd_ref, gains, *, computed_torque: bool, integrator=(0.0, 0.0)) -> Servo:
    """The :class:`~adeptsim.dynamics.stepping.Servo` of ``loop`` on the nodes ``t``."""
    return Servo(servo=servo_nodes(t, loop.rate_hz), q_ref=np.asarray(q_ref, dtype=float),
                 qd_ref=np.asarray(qd_ref, dtype=float), gains=np.asarray(gains, dtype=float), period=loop.period,
                 delay=int(loop.delay), resolution=loop.resolution, computed_torque=bool(computed_torque),
                 hold_feedforward=bool(loop.hold_feedforward), integrator=tuple(float(x) for x in integrator))
