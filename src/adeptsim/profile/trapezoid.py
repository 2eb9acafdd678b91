"""The trapezoidal velocity law of section 3.2, eqs. (3.23)-(3.25)."""

from __future__ import annotations

import numpy as np

from adeptsim.errors import InputError

from .base import MotionLaw
from .registry import register_law

__all__ = ["Trapezoid", "DEFAULT_ACCEL_FRACTION"]

#: Default acceleration fraction tau of the trapezoid (a quarter of t_f accelerating).
DEFAULT_ACCEL_FRACTION = 0.25


@register_law("trapezoid")
class Trapezoid(MotionLaw):
    """Trapezoidal velocity profile, eqs. (3.23)-(3.25), acceleration fraction ``tau``.

    ``k_v = 1/(1 - tau)``, ``k_a = k_v/tau``::

        s = k_a eta^2 / 2                   for eta <= tau
        s = k_v (eta - tau/2)               for tau < eta <= 1 - tau
        s = 1 - k_a (1 - eta)^2 / 2         for eta > 1 - tau

    Eq. (3.25) as printed gives ``+k_a/t_f^2`` in the deceleration phase; the derivative of
    eq. (3.24) is ``-k_a`` there, which is used.  ``tau = 1/2`` is the bang-bang law.
    ``s''`` jumps at 0, tau, 1 - tau and 1 (breakpoints ``[tau, 1 - tau]``); the jerk is 0
    inside the pieces (Dirac impulses at the jumps ignored).

    Parameters
    ----------
    accel_fraction : tau in (0, 0.5] (``profile.accel_fraction``); 1/4 and 1/8 in Table 3.4.
    """

    parameters = ("accel_fraction",)

    def __init__(self, accel_fraction: float = DEFAULT_ACCEL_FRACTION):
        try:
            tau = float(accel_fraction)
        except (TypeError, ValueError):
            raise InputError("accel_fraction",
                             f"accel_fraction = {accel_fraction!r} is not a number; allowed: 0 < tau <= 0.5") from None
        if not (0.0 < tau <= 0.5):
            raise InputError("accel_fraction", f"accel_fraction = {tau:g} is outside (0, 0.5]; "
                             "tau is the fraction of t_f spent accelerating (and again decelerating)")
        self.accel_fraction = tau
        kv = 1.0 / (1.0 - tau)
        ka = kv / tau
        self.k_v, self.k_a = kv, ka
        accel = (0.0, np.array([0.0, 0.0, 0.5 * ka]))
        decel = (1.0, np.array([1.0, 0.0, -0.5 * ka]))
        if tau == 0.5:
            self.breakpoints = np.array([0.5])
            self._pieces = [accel, decel]
        else:
            self.breakpoints = np.array([tau, 1.0 - tau])
            self._pieces = [accel, (tau, np.array([0.5 * tau * kv, kv])), decel]
