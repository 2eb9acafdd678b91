"""The bang-bang law of section 3.2, eqs. (3.26)-(3.28)."""

from __future__ import annotations

import numpy as np

from .base import MotionLaw
from .registry import register_law

__all__ = ["BangBang"]


@register_law("bangbang")
class BangBang(MotionLaw):
    """Bang-bang (constant acceleration, then constant deceleration), eqs. (3.26)-(3.28).

    ``s = 2 eta^2`` for eta <= 1/2 and ``s = 1 - 2 (eta - 1)^2`` for eta > 1/2.  The printed
    eq. (3.26) gives ``-2 (eta - 1)^2`` for the second half, missing the "1 -": it would
    make s negative and discontinuous; eqs. (3.27)-(3.28) (``s' = -4 (eta - 1)``,
    ``s'' = -4``) are the derivatives of the corrected form.  Peak ``s' = 2`` at eta = 1/2;
    ``s''`` jumps at 0, 1/2 and 1, the jerk is 0 inside the pieces.
    """

    def __init__(self):
        self.breakpoints = np.array([0.5])
        self._pieces = [(0.0, np.array([0.0, 0.0, 2.0])), (1.0, np.array([1.0, 0.0, -2.0]))]
