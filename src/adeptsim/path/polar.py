"""Polar-polynomial corner blend, eqs. (3.17)-(3.19) of the thesis (Segovia et al.)."""

from __future__ import annotations

import numpy as np

from adeptsim.errors import InputError

from .base import PhiBlend, _check_ray, register_blend

__all__ = ["PolarBlend"]


@register_blend("polar")
class PolarBlend(PhiBlend):
    """Polar polynomial of eq. (3.18) as a right-angle corner blend (symmetric: d = e).

    Eq. (3.18): ``rho(phi) = R [1 + phi^2/2 - phi^3/(pi/2) + phi^4/(pi^2/2)]``,
    ``phi`` in ``[0, pi/2]``, and eq. (3.19) ``x = rho cos phi``, ``y = rho sin phi``.
    The bracket factorises as ``1 + 2 phi^2 (pi/2 - phi)^2 / pi^2``, so rho is symmetric
    about ``phi = pi/4`` and::

        rho'(phi)  = R [phi - 6 phi^2/pi + 8 phi^3/pi^2]
        rho''(phi) = R [1 - 12 phi/pi + 24 phi^2/pi^2]

    How R relates to the ray length (derived here; the thesis does not say): at both ends
    ``rho = R`` and ``rho' = 0``, so the curve leaves ``(R, 0)`` perpendicular to the x axis
    and arrives at ``(0, R)`` perpendicular to the y axis.  The legs are therefore the lines
    ``x = R`` and ``y = R``, the corner is ``(R, R)`` and each junction is ``R`` from the
    corner: **R = d = e**, the pole of the polar coordinates sits at distance d from both legs
    (the quadrant frame of :class:`~adeptsim.path.base.PhiBlend`).  R = 25 mm gives the 41.106
    mm of Table 3.1.  The curvature of a polar curve,
    ``kappa = (rho^2 + 2 rho'^2 - rho rho'') / (rho^2 + rho'^2)^(3/2)``, vanishes at both ends
    (``rho'' = rho = R``, ``rho' = 0`` there), so the blend is curvature-continuous with the legs.
    The curve bulges beyond the quarter circle of radius R by ``R pi^2/128`` at ``phi = pi/4``.

    Unsymmetric rays have no counterpart in eq. (3.18): ``d != e`` raises
    :class:`~adeptsim.errors.InputError` on ``e``.
    """

    def __init__(self, d: float, e: float):
        d = _check_ray("d", "d", d)
        e = _check_ray("e", "e", e)
        if abs(d - e) > 1e-12 * max(d, e):
            raise InputError(
                "e",
                f"e = {e:.4g} m differs from d = {d:.4g} m; the polar polynomial (eq. 3.18) is "
                "symmetric and needs e = d",
            )
        self.d = self.e = self.radius = d
        self._setup()

    def _rho(self, phi):
        R, pi = self.radius, np.pi
        rho = R * (1.0 + 2.0 * phi**2 * (0.5 * pi - phi) ** 2 / pi**2)
        drho = R * (phi - 6.0 * phi**2 / pi + 8.0 * phi**3 / pi**2)
        ddrho = R * (1.0 - 12.0 * phi / pi + 24.0 * phi**2 / pi**2)
        return rho, drho, ddrho

    def _point(self, phi):
        rho, _, _ = self._rho(phi)
        return rho * np.cos(phi), rho * np.sin(phi)

    def _derivative(self, phi):
        rho, drho, _ = self._rho(phi)
        c, s = np.cos(phi), np.sin(phi)
        return drho * c - rho * s, drho * s + rho * c

    def _curvature(self, phi):
        rho, drho, ddrho = self._rho(phi)
        return (rho**2 + 2.0 * drho**2 - rho * ddrho) / (rho**2 + drho**2) ** 1.5
