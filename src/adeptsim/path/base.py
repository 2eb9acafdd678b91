"""The corner-blend interface shared by every blend of the Adept cycle (section 3.1).

Local frame of a blend
----------------------
Every blend joins two perpendicular straight legs and turns **left** by pi/2.  It is
written once, in a *canonical local frame*:

* the corner (the intersection of the two legs, the skeleton-ray vertex) is the origin;
* the incoming leg runs along +x and ends at the corner;
* the outgoing leg leaves the corner along +y.

The blend starts on the incoming leg at ``(-d, 0)`` with unit tangent ``(1, 0)`` and ends on
the outgoing leg at ``(0, e)`` with unit tangent ``(0, 1)``: ``d`` is the ray length (distance
from the junction to the corner) on the incoming leg and ``e`` the one on the outgoing leg.
Curvature is signed, positive for a left turn, so it is >= 0 for every blend here.  A blend
is evaluated at its own arc length ``s`` in ``[0, length]`` and returns position ``(n, 2)``,
unit tangent ``(n, 2)`` and curvature ``(n,)``.

Both corners of the Adept cycle are left turns (down -> right, right -> up), so a placed
corner is the canonical blend rotated and translated.  The second corner has its rays the
other way round (``e`` incoming, ``d`` outgoing); :class:`MirroredBlend` obtains it from the
first by reflection in the corner bisector and reversal of the direction of travel, which
keeps it a left turn and guarantees that the two corners are exact mirror images.

A registry (:data:`BLENDS`) maps the YAML name (``path.blend.type``) to the class, so a new
blend is one class with ``@register_blend("name")``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from adeptsim.errors import InputError

__all__ = ["Blend", "PhiBlend", "MirroredBlend", "SharpCorner", "BLENDS", "register_blend"]

#: YAML name (``path.blend.type``) -> blend class.
BLENDS: dict[str, type["Blend"]] = {}


def register_blend(name: str):
    """Class decorator: register a :class:`Blend` subclass under ``name``."""

    def deco(cls: type["Blend"]) -> type["Blend"]:
        cls.name = name
        BLENDS[name] = cls
        return cls

    return deco


def _check_ray(field: str, symbol: str, value: float) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError(field, f"{symbol} = {value!r} is not a number; a positive length [m] is required") from None
    if not np.isfinite(value) or value <= 0.0:
        raise InputError(field, f"{symbol} = {value:g} m; a finite positive ray length [m] is required")
    return value


class Blend(ABC):
    """A left-turning right-angle corner blend in the canonical local frame (module doc).

    Subclasses set ``parameters`` to the names of the extra keyword arguments they accept
    (e.g. ``("degree",)`` for the Lame curve); :func:`adeptsim.path.build_cycle` passes only
    those.
    """

    name: ClassVar[str] = ""
    parameters: ClassVar[tuple[str, ...]] = ()

    d: float  #: ray length on the incoming leg [m]
    e: float  #: ray length on the outgoing leg [m]

    @property
    @abstractmethod
    def length(self) -> float:
        """Arc length of the blend [m]."""

    @property
    def breakpoints(self) -> np.ndarray:
        """Interior arc lengths [m] where the curve is pieced together (curvature smooth on
        either side but not across), e.g. the meeting point of a clothoid pair.  Empty by default."""
        return np.empty(0)

    @abstractmethod
    def evaluate(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position ``(n, 2)`` [m], unit tangent ``(n, 2)`` and signed curvature ``(n,)`` [1/m]
        at arc lengths ``s`` (array, [m], within ``[0, length]``) in the canonical frame."""



class _Hermite:
    """Piecewise cubic Hermite interpolant of ``y(x)`` with slopes ``dy`` at increasing knots
    ``x`` (the end pieces extend beyond the knots): what ``scipy.interpolate.CubicHermiteSpline``
    computes, in numpy (importing scipy.interpolate costs seconds with scipy 1.17)."""

    def __init__(self, x, y, dy):
        self.x, self.y, self.dy = (np.asarray(a, dtype=float) for a in (x, y, dy))

    def __call__(self, s):
        x, y, dy = self.x, self.y, self.dy
        s = np.asarray(s, dtype=float)
        k = np.clip(np.searchsorted(x, s, side="right") - 1, 0, x.size - 2)
        h = x[k + 1] - x[k]
        u = (s - x[k]) / h
        u2, u3 = u * u, u * u * u
        return ((2 * u3 - 3 * u2 + 1) * y[k] + (u3 - 2 * u2 + u) * h * dy[k]
                + (-2 * u3 + 3 * u2) * y[k + 1] + (u3 - u2) * h * dy[k + 1])

class PhiBlend(Blend):
    """A blend given as a curve ``r(phi)``, ``phi`` in ``[0, pi/2]``, in a *quadrant frame*,
    re-parameterised exactly by arc length.

    Quadrant frame: the curve starts at ``(e, 0)`` on the line ``x = e`` heading +y and ends at
    ``(0, d)`` on the line ``y = d`` heading -x (counter-clockwise), the corner is ``(e, d)``.
    This is how eqs. 3.15-3.16 (Lame) and 3.18-3.19 (polar polynomial) are written.  The map
    to the canonical frame is the rotation by -pi/2 about the corner:
    ``(x, y) -> (y - d, e - x)``, tangent ``(tx, ty) -> (ty, -tx)``; curvature is unchanged.

    Arc length ``S(phi) = int_0^phi |r'(p)| dp`` is computed by composite Gauss-Legendre
    quadrature (20 nodes per panel; 64 uniform panels, plus geometrically graded panels at
    both ends when the integrand is not smooth there).  ``phi(s)`` is started from a cubic
    Hermite interpolant of the panel-edge table (slopes ``1/|r'|``, error ~1e-9 rad) and
    refined by Newton's method on ``S(phi) - s`` with ``S`` evaluated by quadrature on the
    partial panel, to a residual below ~1e-15 of the blend length.  No interpolated values
    are returned.

    Subclasses implement :meth:`_point`, :meth:`_derivative` (``dr/dphi``) and
    :meth:`_curvature` in the quadrant frame; all take and return numpy arrays.
    """

    _GL_ORDER: ClassVar[int] = 20
    _N_PANELS: ClassVar[int] = 64
    _graded_ends: bool = False

    def _setup(self) -> None:
        """Build the arc-length table; call at the end of the subclass ``__init__``."""
        x, w = np.polynomial.legendre.leggauss(self._GL_ORDER)
        self._gl_x = 0.5 * (x + 1.0)  # nodes on [0, 1]
        self._gl_w = 0.5 * w
        half_pi = 0.5 * np.pi
        edges = np.linspace(0.0, half_pi, self._N_PANELS + 1)
        if self._graded_ends:
            grade = edges[1] * 0.5 ** np.arange(1, 40)
            edges = np.unique(np.concatenate([edges, grade, half_pi - grade]))
        self._edges = edges
        a, b = edges[:-1], edges[1:]
        nodes = a[:, None] + (b - a)[:, None] * self._gl_x[None, :]
        panel = (b - a) * (self._speed(nodes) @ self._gl_w)
        self._cum = np.concatenate([[0.0], np.cumsum(panel)])
        self._length = float(self._cum[-1])
        self._guess = _Hermite(self._cum, edges, 1.0 / self._speed(edges))

    # -- quadrant-frame curve, supplied by subclasses ------------------------------------
    @abstractmethod
    def _point(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) in the quadrant frame."""

    @abstractmethod
    def _derivative(self, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(dx/dphi, dy/dphi) in the quadrant frame."""

    @abstractmethod
    def _curvature(self, phi: np.ndarray) -> np.ndarray:
        """Signed curvature (+ counter-clockwise) [1/m]."""

    # -- arc length ------------------------------------------------------------------------
    def _speed(self, phi: np.ndarray) -> np.ndarray:
        dx, dy = self._derivative(phi)
        return np.hypot(dx, dy)

    def arc_length(self, phi) -> np.ndarray:
        """Arc length ``S(phi) = int_0^phi |r'| dphi`` [m] of the curve of eqs. 3.15-3.16 or
        3.18-3.19 (quadrature, see class doc)."""
        phi = np.clip(np.asarray(phi, dtype=float), 0.0, 0.5 * np.pi)
        j = np.clip(np.searchsorted(self._edges, phi, side="right") - 1, 0, len(self._edges) - 2)
        a = self._edges[j]
        h = phi - a
        nodes = a[..., None] + h[..., None] * self._gl_x
        return self._cum[j] + h * (self._speed(nodes) @ self._gl_w)

    def phi_of_s(self, s) -> np.ndarray:
        """Invert ``S(phi) = s`` (Hermite start + Newton, see class doc)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self._length)
        phi = np.clip(self._guess(s), 0.0, 0.5 * np.pi)
        tol = 1e-15 * self._length
        for _ in range(8):
            r = self.arc_length(phi) - s
            phi = np.clip(phi - r / self._speed(phi), 0.0, 0.5 * np.pi)
            if np.all(np.abs(r) <= tol):
                break
        return phi

    @property
    def length(self) -> float:
        return self._length

    _CHUNK: ClassVar[int] = 1 << 16

    def evaluate(self, s):
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if s.size > self._CHUNK:  # bound the (n, GL order) temporaries of the quadrature
            parts = [self.evaluate(s[i:i + self._CHUNK]) for i in range(0, s.size, self._CHUNK)]
            return tuple(np.concatenate(p) for p in zip(*parts))
        phi = self.phi_of_s(s)
        x, y = self._point(phi)
        dx, dy = self._derivative(phi)
        speed = np.hypot(dx, dy)
        position = np.column_stack([y - self.d, self.e - x])
        tangent = np.column_stack([dy / speed, -dx / speed])
        return position, tangent, self._curvature(phi)


class MirroredBlend(Blend):
    """The blend ``base`` reflected in the corner bisector and travelled backwards.

    With ``M = [[0, -1], [-1, 0]]`` (reflection in the line ``y = -x``) and ``l`` the length:
    ``q(s) = M p(l - s)``, ``T_q(s) = -M T_p(l - s)``, ``kappa_q(s) = kappa_p(l - s)``
    (reflection and reversal each flip the sign of the curvature).  The result starts at
    ``(-base.e, 0)`` and ends at ``(0, base.d)``, so its rays are ``d = base.e``, ``e = base.d``.
    """

    _M = np.array([[0.0, -1.0], [-1.0, 0.0]])

    def __init__(self, base: Blend):
        self.base = base
        self.d, self.e = base.e, base.d
        self.name = base.name

    @property
    def length(self) -> float:
        return self.base.length

    @property
    def breakpoints(self) -> np.ndarray:
        return np.sort(self.base.length - self.base.breakpoints)

    def evaluate(self, s):
        s = np.atleast_1d(np.asarray(s, dtype=float))
        p, t, k = self.base.evaluate(self.base.length - s)
        return p @ self._M.T, -(t @ self._M.T), k


@register_blend("sharp")
class SharpCorner(Blend):
    """No blend: the legs meet at the corner point (zero length, zero rays).

    The path's tangent jumps by pi/2 at the corner, so a trajectory through it has a velocity
    jump (an impulsive acceleration that the evaluated acceleration does not contain).
    """

    def __init__(self, d: float = 0.0, e: float = 0.0):
        self.d = 0.0
        self.e = 0.0

    @property
    def length(self) -> float:
        return 0.0

    def evaluate(self, s):
        s = np.atleast_1d(np.asarray(s, dtype=float))
        n = s.shape[0]
        return np.zeros((n, 2)), np.tile([1.0, 0.0], (n, 1)), np.zeros(n)
