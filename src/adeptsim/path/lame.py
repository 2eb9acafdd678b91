"""Lamé-curve (superellipse) corner blend, eqs. (3.14)-(3.16) of the thesis."""

from __future__ import annotations

import numpy as np

from adeptsim.errors import InputError

from .base import PhiBlend, _check_ray, register_blend

__all__ = ["LameBlend"]


@register_blend("lame")
class LameBlend(PhiBlend):
    """Lamé curve ``|u|^m + |v|^m = 1`` of degree ``m`` as a corner blend, eq. (3.14).

    Placement.  The thesis normalises ``u = x2/d``, ``v = z2/e`` in the frame of its missing
    figure 3.2 and calls d and e "half lengths of the curve axes".  Here the placement is fixed
    by the definition of the rays (section 3.1: d is the blending length on the vertical leg,
    e on the horizontal one): the curve meets the incoming leg at distance ``d`` from the
    corner and the outgoing leg at distance ``e``.  A quarter superellipse meets the tangent
    line through the end of one semi-axis at a distance equal to the *other* semi-axis from
    the corner, so in the quadrant frame of :class:`~adeptsim.path.base.PhiBlend`
    (corner ``(e, d)``) the curve is ``(x/e)^m + (y/d)^m = 1``: the semi-axis parallel to
    each leg is that leg's ray length.  The arc length is symmetric in (d, e), so Table 3.1
    (42.156 mm for d = e = 25 mm, 59.307 mm for d = 25, e = 44.5 mm, m = 3) does not depend
    on this choice; the shape of the path does.

    Parameterisation, eqs. (3.15)-(3.16) generalised to degree m and written without
    ``tan`` (which overflows at ``phi = pi/2``): with ``c = cos phi``, ``s = sin phi``,
    ``D = c^m + s^m``, ``g = D^(-1/m)``::

        x = e c g  (= e / (1 + tan^m phi)^(1/m)),   y = d s g  (= d tan phi / (1 + tan^m phi)^(1/m))
        dx/dphi = -e s^(m-1) D^(-1/m-1),            dy/dphi = d c^(m-1) D^(-1/m-1)

    (the derivative follows from ``D' = m s c (s^(m-2) - c^(m-2))``).  The curvature is that
    of the implicit curve ``F = (x/e)^m + (y/d)^m - 1``, ``kappa = (F_y^2 F_xx + F_x^2 F_yy) /
    |grad F|^3``, which with ``u = c g``, ``v = s g`` (``u^m + v^m = 1``) simplifies to::

        kappa = (m - 1) (u v)^(m-2) / (e^2 d^2 (u^(2m-2)/e^2 + v^(2m-2)/d^2)^(3/2))

    For m = 2 and d = e = R this is the quarter circle, kappa = 1/R.  For m > 2 the curvature
    vanishes at both junctions, so it is continuous with the straight legs (m = 3 is the
    lowest integer degree with a continuous, piecewise differentiable curvature, as the thesis
    chooses).  Degrees below 2 are refused (infinite curvature at the junctions).

    Parameters
    ----------
    d, e : ray lengths [m] on the incoming and outgoing leg (module doc of ``base``).
    degree : m >= 2 (default 3, the cubic Lamé curve of the thesis).
    """

    parameters = ("degree",)

    def __init__(self, d: float, e: float, degree: float = 3.0):
        self.d = _check_ray("d", "d", d)
        self.e = _check_ray("e", "e", e)
        try:
            m = float(degree)
        except (TypeError, ValueError):
            raise InputError("degree", f"degree = {degree!r} is not a number; a degree m >= 2 is required") from None
        if not np.isfinite(m) or m < 2.0:
            raise InputError("degree", f"degree = {m:g}; the Lame degree m must be finite and >= 2")
        self.degree = m
        # |r'| has terms sin^m, cos^m: not smooth at the ends unless m is an integer.
        self._graded_ends = not m.is_integer()
        self._setup()

    def _cs(self, phi):
        c = np.clip(np.cos(phi), 0.0, 1.0)
        s = np.clip(np.sin(phi), 0.0, 1.0)
        return c, s

    def _point(self, phi):
        m = self.degree
        c, s = self._cs(phi)
        g = (c**m + s**m) ** (-1.0 / m)
        return self.e * c * g, self.d * s * g

    def _derivative(self, phi):
        m = self.degree
        c, s = self._cs(phi)
        f = (c**m + s**m) ** (-1.0 / m - 1.0)
        return -self.e * s ** (m - 1.0) * f, self.d * c ** (m - 1.0) * f

    def _curvature(self, phi):
        m, d, e = self.degree, self.d, self.e
        c, s = self._cs(phi)
        g = (c**m + s**m) ** (-1.0 / m)
        u, v = c * g, s * g
        den = e**2 * d**2 * (u ** (2 * m - 2) / e**2 + v ** (2 * m - 2) / d**2) ** 1.5
        return (m - 1.0) * (u * v) ** (m - 2.0) / den
