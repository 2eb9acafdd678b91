"""What a law may need beyond its own parameters: the path, the cycle time, the robot.

The stage layer (:mod:`adeptsim.binding`) fills a :class:`LawContext` from the case;
the analytic laws ignore it, ``jerk_limited`` reads the path length (and the modal period for
``jerk_time: auto``), ``time_optimal`` the path, robot, payload, gravity and motor limits, ``elastic_optimal`` also
the simulation settings it is judged with, and
``frequency: auto`` shaping the modal frequencies along the path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

__all__ = ["LawContext", "Motors"]


@dataclass(frozen=True)
class Motors:
    """Actuator limits, left and right motor: torque [N m], speed [rad/s], acceleration [rad/s^2]."""

    max_torque: tuple[float, float]
    max_speed: tuple[float, float]
    max_accel: tuple[float, float] | None = None


@dataclass(frozen=True)
class LawContext:
    """path : :class:`~adeptsim.path.CyclePath`; cycle_time [s]; robot
    (:class:`~adeptsim.robot.Robot`); payload [kg]; gravity ``(2,)`` [m/s^2]; motors or None;
    frequencies : callable ``positions (n, 2) [m] -> (n, n_e) [Hz]`` (lowest first) of the
    modal model with the payload; n_modes : number of modes the model has; damping_ratio,
    settle_band [m], hold_time [s], sample_rate [Hz]: the simulation that judges a law designed
    on the elastic model (``elastic_optimal``); progress : optional ``progress(fraction)`` of a
    law that takes a while to design."""

    path: Any
    cycle_time: float
    robot: Any = None
    payload: float = 0.0
    gravity: tuple[float, float] = (0.0, 9.81)
    motors: Motors | None = None
    frequencies: Callable[[np.ndarray], np.ndarray] | None = None
    n_modes: int = 0
    damping_ratio: float = 0.0
    settle_band: float = 1e-5
    hold_time: float = 0.2
    sample_rate: float = 20000.0
    progress: Callable[[float], None] | None = None

    def under_motors(self, law: str) -> dict:
        """The plant and the motor limits a law designed under ``robot.motors`` is built with
        (``path``, ``robot``, ``payload``, ``gravity``, ``max_torque``, ``max_speed``,
        ``max_accel``); :class:`~adeptsim.errors.InputError` without motors."""
        from adeptsim.errors import InputError

        if self.motors is None:
            raise InputError("motors", f"law '{law}' needs robot.motors "
                             "{max_torque: [l, r] N m, max_speed: [l, r] rad/s, max_accel: optional}")
        m = self.motors
        return dict(path=self.path, robot=self.robot, payload=self.payload, gravity=self.gravity,
                    max_torque=m.max_torque, max_speed=m.max_speed, max_accel=m.max_accel)

    def position_of_s(self, s) -> np.ndarray:
        """End-effector position ``(n, 2)`` at normalised path coordinates ``s``."""
        L = self.path.length
        return self.path.evaluate(np.clip(np.asarray(s, dtype=float) * L, 0.0, L))[0]
