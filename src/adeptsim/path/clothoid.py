"""Clothoid-pair corner blend, eqs. (3.1)-(3.13) of the thesis (after Walton and Meek)."""

from __future__ import annotations

import math

import numpy as np

from adeptsim.errors import InputError

from .base import Blend, _check_ray, register_blend

__all__ = ["ClothoidBlend", "fresnel_thesis", "ray_ratio_limit", "admissible_e"]


def fresnel(z):  # scipy imported on first use: keeps `import adeptsim.spec` light
    from scipy.special import fresnel as _fresnel

    return _fresnel(z)


def brentq(*args, **kwargs):
    from scipy.optimize import brentq as _brentq

    return _brentq(*args, **kwargs)

ALPHA = 0.5 * math.pi  #: turning angle of an Adept-cycle corner [rad]


def fresnel_thesis(theta) -> tuple[np.ndarray, np.ndarray]:
    """Fresnel integrals in the normalisation of eq. (3.2), ``(C(theta), S(theta))``.

    ``C(theta) = 1/sqrt(2 pi) int_0^theta cos(u)/sqrt(u) du``; substituting
    ``u = pi t^2 / 2`` gives ``C(theta) = C_std(sqrt(2 theta / pi))`` with the standard
    ``C_std(z) = int_0^z cos(pi t^2/2) dt`` of :func:`scipy.special.fresnel` (same for S).
    """
    s, c = fresnel(np.sqrt(2.0 * np.asarray(theta, dtype=float) / np.pi))
    return c, s


def ray_ratio_limit(alpha: float = ALPHA) -> float:
    """Largest ray-length ratio ``k* = (longer ray)/(shorter ray)`` of a clothoid pair, eq. (3.12).

    Eq. (3.12): ``k* = C(alpha)/S(alpha) sin(alpha) - cos(alpha)``; for the right-angle corner
    ``k* = C(pi/2)/S(pi/2) = 1.779526`` (eq. 3.2 normalisation).  It is where the root of
    eq. (3.11) reaches ``theta0 = 0`` (one clothoid shrinks to a point).  Eq. (3.13) as printed
    gives ``k* = 0`` at ``alpha = pi/2`` and is not used: by the symmetry of the pair
    (swapping the roles of the rays) the bound for a longer *outgoing* ray is the same k*.
    """
    c, s = fresnel_thesis(alpha)
    return float(c / s * math.sin(alpha) - math.cos(alpha))


def admissible_e(d: float) -> tuple[float, float]:
    """Open interval ``(e_min, e_max) = (d / k*, d k*)`` of outgoing rays [m] that a
    clothoid pair can blend for an incoming ray ``d`` at a right-angle corner (eq. 3.12)."""
    k = ray_ratio_limit()
    return d / k, d * k


def _f(theta0: float, d: float, e: float) -> float:
    """Eq. (3.11) at alpha = pi/2, multiplied by e (k = d/e):
    ``sqrt(t0) [e C(t0) - d S(t0)] + sqrt(t1) [e S(t1) - d C(t1)]``, ``t1 = pi/2 - t0``."""
    t1 = ALPHA - theta0
    c0, s0 = fresnel_thesis(theta0)
    c1, s1 = fresnel_thesis(t1)
    return float(math.sqrt(theta0) * (e * c0 - d * s0) + math.sqrt(t1) * (e * s1 - d * c1))


@register_blend("clothoid")
class ClothoidBlend(Blend):
    """Pair of clothoids blending a right-angle corner, symmetric (eq. 3.4) or not (eqs. 3.5-3.11).

    Clothoid ``A0`` starts at ``P0 = (-d, 0)`` with tangent ``T0 = (1, 0)`` and normal
    ``N0 = (0, 1)``; clothoid ``A1`` starts (travelled backwards) at ``P1 = (0, e)`` with
    tangent ``-T1 = (0, -1)`` and normal ``N1 = (-1, 0)``.  By eqs. (3.1)-(3.3) a clothoid of
    sharpness ``a`` turned by ``theta`` has arc length ``a sqrt(2 theta/pi)``, tangent angle
    ``theta = pi s^2/(2 a^2)`` and curvature ``kappa = sqrt(2 pi theta)/a = pi s / a^2``
    (linear in arc length, zero at ``P0`` and ``P1``).  The two meet at ``P`` with equal
    tangent and curvature (``theta0 + theta1 = alpha = pi/2``, ``a1 = a0 sqrt(theta1/theta0)``).

    Eqs. (3.7)-(3.10) at alpha = pi/2 (their printed forms are partly garbled and reduce to
    these) are::

        a0 C(theta0) + a1 S(theta1) = d,        a0 S(theta0) + a1 C(theta1) = e

    whose ratio is eq. (3.11) with ``k = d/e`` (the printed "k = a/e" is garbled).  Solved
    here for ``theta0`` in ``(0, pi/2)`` by :func:`scipy.optimize.brentq`: ``f(0) < 0 < f(pi/2)``
    (after scaling) exactly when ``1/k* < e/d < k*`` (:func:`ray_ratio_limit`), otherwise
    no pair exists and :class:`~adeptsim.errors.InputError` names the admissible e.  Then, in
    a form that stays finite as ``theta0 -> 0``::

        a0 = d sqrt(theta0) / W,   a1 = d sqrt(theta1) / W,   W = sqrt(theta0) C(theta0) + sqrt(theta1) S(theta1)

    For d = e, ``theta0 = pi/4`` and ``a = d / (C(pi/4) + S(pi/4) tan(pi/4))`` (eq. 3.4; its
    printed right-hand side "= a" must read "= d").

    With exact Fresnel integrals the symmetric pair for d = e = 25 mm is 41.998 mm long, not
    the 41.333 mm of Table 3.1; 41.998 mm is what Tables 4.3 and 4.12 imply
    (``docs/thesis_account.md``).  For d = 25 mm the admissible e is below
    ``25 k* = 44.488`` mm (the thesis rounds it to 44.5 mm); e = 44 mm gives 56.692 mm.

    Parameters
    ----------
    d, e : ray lengths [m] on the incoming and outgoing leg.
    """

    def __init__(self, d: float, e: float):
        d = _check_ray("d", "d", d)
        e = _check_ray("e", "e", e)
        self.d, self.e = d, e
        e_min, e_max = admissible_e(d)
        if e >= e_max:
            raise InputError(
                "e",
                f"e = {e:.4f} m exceeds the clothoid ray-length ratio limit (e/d < k* = "
                f"C(pi/2)/S(pi/2) = {ray_ratio_limit():.6f}, eq. 3.12); the largest admissible e "
                f"for d = {d:.4g} m is {math.floor(e_max * 1e5) / 1e5:.5f} m (supremum {e_max:.7f} m)",
            )
        if e <= e_min:
            raise InputError(
                "e",
                f"e = {e:.4f} m is below the clothoid ray-length ratio limit (d/e < k* = "
                f"{ray_ratio_limit():.6f}, eq. 3.12); the smallest admissible e for d = {d:.4g} m "
                f"is {math.ceil(e_min * 1e5) / 1e5:.5f} m (infimum {e_min:.7f} m)",
            )
        if d == e:
            theta0 = 0.25 * math.pi  # symmetric pair, eq. (3.4)
        else:
            if not _f(0.0, d, e) < 0.0 < _f(ALPHA, d, e):  # only within rounding of the limit
                raise InputError(
                    "e",
                    f"e = {e:.7f} m is within rounding of the clothoid ray-length ratio limit "
                    f"for d = {d:.4g} m (admissible: {e_min:.7f} m < e < {e_max:.7f} m); no pair exists",
                )
            theta0 = brentq(_f, 0.0, ALPHA, args=(d, e), xtol=1e-16, rtol=4 * np.finfo(float).eps, maxiter=200)
        theta1 = ALPHA - theta0
        c0, s0 = fresnel_thesis(theta0)
        c1, s1 = fresnel_thesis(theta1)
        w = math.sqrt(theta0) * c0 + math.sqrt(theta1) * s1
        self.theta0, self.theta1 = theta0, theta1
        self.a0 = d * math.sqrt(theta0) / w
        self.a1 = d * math.sqrt(theta1) / w
        self.length0 = self.a0 * math.sqrt(2.0 * theta0 / math.pi)
        self.length1 = self.a1 * math.sqrt(2.0 * theta1 / math.pi)
        self._length = self.length0 + self.length1

    @property
    def length(self) -> float:
        return self._length

    @property
    def breakpoints(self) -> np.ndarray:
        """The meeting point P of the two clothoids (curvature peaks there, with a kink)."""
        return np.array([self.length0])

    def evaluate(self, s):
        """Eqs. (3.1)-(3.3) evaluated in closed form with :func:`scipy.special.fresnel`."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self._length)
        n = s.shape[0]
        position = np.empty((n, 2))
        tangent = np.empty((n, 2))
        curvature = np.empty(n)
        first = s <= self.length0
        if np.any(first):  # A0 from P0: P0 + a0 C T0 + a0 S N0 (eq. 3.7)
            a, u = self.a0, s[first]
            fs, fc = fresnel(u / a)
            psi = 0.5 * np.pi * (u / a) ** 2
            position[first] = np.column_stack([-self.d + a * fc, a * fs])
            tangent[first] = np.column_stack([np.cos(psi), np.sin(psi)])
            curvature[first] = np.pi * u / a**2
        second = ~first
        if np.any(second):  # A1 from P1 backwards: P1 - a1 C T1 + a1 S N1 (eq. 3.8)
            a = self.a1
            u = np.clip(self._length - s[second], 0.0, self.length1)
            fs, fc = fresnel(u / a)
            psi = 0.5 * np.pi * (u / a) ** 2
            position[second] = np.column_stack([-a * fs, self.e - a * fc])
            tangent[second] = np.column_stack([np.sin(psi), np.cos(psi)])
            curvature[second] = np.pi * u / a**2
        return position, tangent, curvature
