"""Input shapers: impulse sequences that cancel the residual vibration of a mode.

A shaper is a sequence of impulses ``A_i`` at phases ``theta_i = omega_d t_i`` of the mode
(``omega_d = 2 pi f sqrt(1 - zeta^2)``, the damped angular frequency); the shaped command is
the convolution of the command with the sequence.  For a mode of damping ratio ``zeta`` the
residual vibration of the shaped command, relative to the unshaped one, is

    V(r) = |sum_i A_i exp(zeta_r theta_i) exp(j r theta_i)|  /  sum_i A_i   (undamped: zeta_r = 0)

at a frequency ratio ``r = f / f_design`` (Singer and Seering 1990, eq. 4; Singhose, Seering
and Singer 1994 for the insensitive shapers).  With ``K = exp(-zeta pi / sqrt(1 - zeta^2))``:

``zv``
    ``A = [1, K] / (1 + K)`` at ``theta = [0, pi]`` (half a damped period); undamped
    ``V(r) = |cos(pi r / 2)|``.
``zvd``
    ``A = [1, 2K, K^2] / (1 + K)^2`` at ``[0, pi, 2 pi]``: ``V`` and ``dV/dr`` vanish at r = 1.
``mzv``
    The modified ZV of Singhose (three impulses two-thirds of a ZVD apart, ``theta = [0, 3 pi/4,
    3 pi/2]``, ``A = [1 - 1/sqrt 2, (sqrt 2 - 1) K', (1 - 1/sqrt 2) K'^2]`` normalised, with
    ``K' = exp(-3 zeta pi / (4 sqrt(1 - zeta^2)))``): shorter than ZVD, more robust than ZV.
``ei``
    Extra-insensitive (Singhose et al. 1994) for a tolerable vibration ``V_tol = 5 %``:
    ``A = [(1 + V)/4, (1 - V) K / 2, (1 + V) K^2 / 4]`` normalised at ``[0, pi, 2 pi]``; its
    residual is ``V_tol`` at r = 1 and stays below it over a wider band than ZVD.
``2hump_ei``
    Two-hump EI, four impulses at ``[0, pi, 2 pi, 3 pi]`` with
    ``X = (V^2 (sqrt(1 - V^2) + 1))^(1/3)``, ``A_1 = (3 X^2 + 2 X + 3 V^2) / (16 X)``,
    ``A_2 = (1/2 - A_1) K``, ``A_3 = A_2 K``, ``A_4 = A_1 K^3`` (normalised).

The damped amplitude corrections of ``ei`` and ``2hump_ei`` are the usual first-order ones
(exact for ``zeta = 0``, the design case of this project: the simulations are undamped).
:mod:`adeptsim.profile.shaped` applies a sequence to a motion law, with a phase that follows
the local frequency of the mode along the trajectory.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from adeptsim.errors import InputError

from .registry import SHAPERS, register_shaper

__all__ = ["Shaper", "ZV", "ZVD", "MZV", "EI", "TwoHumpEI", "get_shaper", "sensitivity", "V_TOL", "SHAPERS"]

#: Tolerable residual vibration of the EI shapers (5 %).
V_TOL = 0.05


class Shaper:
    """An impulse sequence: ``amplitudes`` (sum 1) at ``phases`` [rad] of the damped mode."""

    name: ClassVar[str] = ""
    amplitudes: np.ndarray
    phases: np.ndarray

    def __init__(self, damping: float = 0.0):
        z = float(damping)
        if not (0.0 <= z < 1.0):
            raise InputError("profile.shaper.damping", f"damping = {damping!r}; allowed: 0 <= zeta < 1")
        self.damping = z
        a, th = self._sequence(z)
        a = np.asarray(a, dtype=float)
        self.amplitudes = a / a.sum()
        self.phases = np.asarray(th, dtype=float)

    def _sequence(self, zeta: float):  # pragma: no cover - abstract
        raise NotImplementedError

    @staticmethod
    def _K(zeta: float, factor: float = 1.0) -> float:
        return math.exp(-factor * zeta * math.pi / math.sqrt(1.0 - zeta * zeta))

    @property
    def phase_span(self) -> float:
        """Phase of the last impulse [rad] (its duration is ``phase_span / omega_d``)."""
        return float(self.phases[-1])

    def duration(self, frequency_hz: float) -> float:
        """Duration [s] at a constant natural frequency ``frequency_hz`` [Hz]."""
        wd = 2 * math.pi * frequency_hz * math.sqrt(1.0 - self.damping**2)
        return self.phase_span / wd

    def __repr__(self) -> str:
        return f"{type(self).__name__}(damping={self.damping!r})"


@register_shaper("zv")
class ZV(Shaper):
    """Zero vibration (Singer and Seering 1990): two impulses half a damped period apart."""

    def _sequence(self, z):
        K = self._K(z)
        return [1.0, K], [0.0, math.pi]


@register_shaper("zvd")
class ZVD(Shaper):
    """Zero vibration and derivative (Singer and Seering 1990): three impulses."""

    def _sequence(self, z):
        K = self._K(z)
        return [1.0, 2 * K, K * K], [0.0, math.pi, 2 * math.pi]


@register_shaper("mzv")
class MZV(Shaper):
    """Modified ZV (Singhose): three impulses at 3/8 of a damped period."""

    def _sequence(self, z):
        K = self._K(z, 0.75)
        a1 = 1.0 - 1.0 / math.sqrt(2.0)
        return [a1, (math.sqrt(2.0) - 1.0) * K, a1 * K * K], [0.0, 0.75 * math.pi, 1.5 * math.pi]


@register_shaper("ei")
class EI(Shaper):
    """Extra-insensitive shaper (Singhose, Seering and Singer 1994), ``V_tol = 5 %``."""

    def _sequence(self, z):
        K, v = self._K(z), V_TOL
        return [0.25 * (1 + v), 0.5 * (1 - v) * K, 0.25 * (1 + v) * K * K], [0.0, math.pi, 2 * math.pi]


@register_shaper("2hump_ei")
class TwoHumpEI(Shaper):
    """Two-hump extra-insensitive shaper (Singhose), ``V_tol = 5 %``: four impulses."""

    def _sequence(self, z):
        K, v2 = self._K(z), V_TOL**2
        X = (v2 * (math.sqrt(1.0 - v2) + 1.0)) ** (1.0 / 3.0)
        a1 = (3 * X * X + 2 * X + 3 * v2) / (16 * X)
        a2 = (0.5 - a1) * K
        return [a1, a2, a2 * K, a1 * K**3], [0.0, math.pi, 2 * math.pi, 3 * math.pi]


def get_shaper(name: str, damping: float = 0.0) -> Shaper:
    """The shaper registered as ``name``; :class:`InputError` on ``profile.shaper.type``."""
    if name not in SHAPERS:
        raise InputError("profile.shaper.type", f"unknown shaper {name!r}; allowed: {', '.join(SHAPERS)}")
    return SHAPERS[name](damping)


def sensitivity(shaper: Shaper, ratio, zeta: float = 0.0) -> np.ndarray:
    """Residual vibration of ``shaper`` relative to an unshaped impulse, for a mode at
    ``ratio = f / f_design`` with damping ``zeta`` (Singer and Seering 1990, eq. 4, for the
    design damping; the phase of impulse ``i`` scales with ``ratio``)."""
    r = np.atleast_1d(np.asarray(ratio, dtype=float))[:, None]
    th = shaper.phases[None, :] / math.sqrt(1.0 - shaper.damping**2)  # omega_n t_i
    wn_t = r * th
    decay = np.exp(zeta * wn_t - zeta * wn_t[:, -1:])
    wd_t = wn_t * math.sqrt(1.0 - zeta * zeta)
    c = np.sum(shaper.amplitudes * decay * np.cos(wd_t), axis=1)
    s = np.sum(shaper.amplitudes * decay * np.sin(wd_t), axis=1)
    return np.hypot(c, s)
