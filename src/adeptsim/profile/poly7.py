"""The seventh-degree polynomial law of section 3.2, eqs. (3.20)-(3.22)."""

from __future__ import annotations

import numpy as np

from .base import MotionLaw
from .registry import register_law

__all__ = ["Poly7"]


@register_law("poly7")
class Poly7(MotionLaw):
    """Seventh-degree polynomial, eqs. (3.20)-(3.22):
    ``s = -20 eta^7 + 70 eta^6 - 84 eta^5 + 35 eta^4``.

    The unique degree-7 polynomial with s(0) = 0, s(1) = 1 and zero first, second and third
    derivatives at both ends (Table 3.2).  The printed general form ends in "a_0 eta^2"
    (read a_0); the printed eqs. 3.21-3.22 are ``s'/t_f`` and ``s''/t_f^2``; the jerk
    ``s''' = -4200 eta^4 + 8400 eta^3 - 5040 eta^2 + 840 eta`` is their derivative.
    Peak ``s' = 35/16`` at eta = 1/2.
    """

    def __init__(self):
        self.breakpoints = np.empty(0)
        self._pieces = [(0.0, np.array([0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0]))]
