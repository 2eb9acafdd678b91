"""Assumed-mode shape functions of the links (section 2.1.3 of the thesis).

Two families, both functions of the dimensionless abscissa ``xi = x / l`` in ``[0, 1]``:

* :class:`BendingModes`: clamped-free Euler-Bernoulli modes of the proximal links, eq. (2.4)::

      phi_k(xi) = sin(b_k xi) + a_k cos(b_k xi) - sinh(b_k xi) - a_k cosh(b_k xi),

  with ``b_k = alpha_k l`` the k-th positive root of the clamped-free frequency equation
  ``1 + cos(b) cosh(b) = 0`` (found by bisection, :func:`adeptsim.roots.bracketed_root`, any number of modes;
  Table 2.1 prints the first three rounded: 1.8751, 4.6941, 7.8548) and
  ``a_k = -(cosh b_k + cos b_k) / (sinh b_k - sin b_k)``, the value that makes the free end
  moment-free (``phi''(1) = 0``; the clamped conditions ``phi(0) = phi'(0) = 0`` hold for any
  ``a_k``).  Table 2.1 prints ``a_k`` = -1.3622, -0.98186, -1.0008.

  Normalisation is that of the thesis, i.e. none beyond eq. (2.4) itself: ``phi_k`` is the
  classical unit-mass mode ``cosh - cos - sigma_k (sinh - sin)`` divided by
  ``sigma_k = -1/a_k``, so ``int_0^1 phi_k^2 dxi = a_k^2`` (1.8556, 0.9640, 1.0016, ...; the
  printed eq. 2.54 has 1.8564 and 0.9641 and drops the third).  ``phi_k(1) = 2 (-1)^(k+1) |a_k|``.

* :class:`AxialModes`: fixed-free tension-compression modes of the distal links, eq. (2.5)::

      phi_k(xi) = sin((2k - 1) pi xi / 2),   int_0^1 phi_k^2 dxi = 1/2.

* :class:`PinnedModes`: pinned-pinned (simply supported) bending modes of the distal links, an
  extension beyond the thesis (``robot.distal.n_bending_modes``, see ``docs/distal_bending.md``)::

      phi_k(xi) = sin(k pi xi),   int_0^1 phi_k^2 dxi = 1/2.

All three classes evaluate values and derivatives with respect to ``xi`` (not ``x``) at an array
of points, vectorised, returning ``(n_points, n_modes)``.

Numerics of eq. (2.4): for the higher modes ``sinh + a cosh`` is a difference of two numbers of
size ``e^b / 2`` (``a_k -> -1``).  It is evaluated as ``((1 + a) e^(b xi) - (1 - a) e^(-b xi)) / 2``
with ``1 + a_k = -(e^-b + sin b + cos b) / (sinh b - sin b)`` computed without cancellation,
so the functions stay accurate to machine precision for any practical number of modes.

Printed-value note (see ``docs/convergence.md``): with the *rounded* Table 2.1 coefficients the
third bending mode no longer satisfies the free-end conditions (``a_3`` is off by 2e-5 and
multiplies ``cosh(7.85) ~ 1300``); that is where the printed 0.2586, 0.03587 and 3952 of
eqs. 2.54/2.55 come from.  The exact coefficients give 0.2546, 0.03244 and 3812.
:class:`BendingModes` accepts explicit ``alpha_l`` and ``a`` to reproduce the printed values.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from adeptsim.roots import bracketed_root

from adeptsim.errors import InputError

__all__ = [
    "clamped_free_roots",
    "clamped_free_coefficients",
    "BendingModes",
    "AxialModes",
    "PinnedModes",
    "TABLE_2_1",
]

#: Table 2.1 of the thesis as printed (rounded): ``(a_k, alpha_k l)`` for k = 1, 2, 3.
TABLE_2_1 = ((-1.3622, 1.8751), (-0.98186, 4.6941), (-1.0008, 7.8548))


def _check_count(n: int, name: str = "n_modes") -> int:
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(name, f"must be a positive integer, got {n!r}")
    return int(n)


@lru_cache(maxsize=None)
def _roots(n: int) -> tuple[float, ...]:
    # 1 + cos b cosh b = 0  <=>  g(b) = cos b + 1/cosh b = 0 (same sign, no overflow).
    # g(0) = 2 > 0 and g(k pi) = (-1)^k + 1/cosh(k pi) has the sign of (-1)^k for k >= 1, and
    # g has exactly one zero in each ((k - 1) pi, k pi): bracket the k-th root there.
    def g(b: float) -> float:
        return np.cos(b) + 1.0 / np.cosh(b)

    return tuple(bracketed_root(g, (k - 1) * np.pi, k * np.pi, xtol=1e-15, rtol=4 * np.finfo(float).eps)
                 for k in range(1, n + 1))


def clamped_free_roots(n: int) -> np.ndarray:
    """First ``n`` roots ``alpha_k l`` of ``1 + cos(b) cosh(b) = 0`` (Table 2.1) [-]."""
    return np.array(_roots(_check_count(n)))


def clamped_free_coefficients(alpha_l: np.ndarray) -> np.ndarray:
    """``a_k`` of eq. (2.4) for the roots ``alpha_l``: ``-(cosh b + cos b) / (sinh b - sin b)``."""
    b = np.asarray(alpha_l, dtype=float)
    return -(np.cosh(b) + np.cos(b)) / (np.sinh(b) - np.sin(b))


def _as_xi(xi) -> np.ndarray:
    x = np.asarray(xi, dtype=float)
    if x.ndim > 1:
        raise InputError("xi", f"expected a scalar or 1-D array of abscissae, got shape {x.shape}")
    return np.atleast_1d(x)


def _check_derivative(derivative: int) -> int:
    if isinstance(derivative, bool) or int(derivative) != derivative or derivative < 0:
        raise InputError("derivative", f"must be a non-negative integer, got {derivative!r}")
    return int(derivative)


@dataclass(frozen=True, eq=False)
class BendingModes:
    """Clamped-free bending shape functions, eq. (2.4).

    Parameters
    ----------
    n_modes:
        Number of modes ``k``.
    alpha_l, a:
        Optional explicit modal parameters ``alpha_k l`` and ``a_k`` (``(n_modes,)`` each).
        By default the exact roots and the matching ``a_k`` are used; pass
        ``TABLE_2_1`` values only to reproduce printed numbers of the thesis.
    """

    n_modes: int
    alpha_l: np.ndarray | None = None
    a: np.ndarray | None = None
    _one_plus_a: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = _check_count(self.n_modes)
        if self.alpha_l is None:
            b = clamped_free_roots(n)
        else:
            b = np.asarray(self.alpha_l, dtype=float).reshape(-1)
            if b.shape != (n,):
                raise InputError("alpha_l", f"expected {n} values, got {b.shape}")
        if self.a is None:
            a = clamped_free_coefficients(b)
            # 1 + a without cancellation (exact coefficients only)
            one_plus_a = -(np.exp(-b) + np.sin(b) + np.cos(b)) / (np.sinh(b) - np.sin(b))
        else:
            a = np.asarray(self.a, dtype=float).reshape(-1)
            if a.shape != (n,):
                raise InputError("a", f"expected {n} values, got {a.shape}")
            one_plus_a = 1.0 + a
        object.__setattr__(self, "alpha_l", b)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "_one_plus_a", one_plus_a)

    kind = "bending"

    def values(self, xi, derivative: int = 0) -> np.ndarray:
        """``d^derivative phi_k / d xi^derivative`` at ``xi``; shape ``(n_points, n_modes)``."""
        d = _check_derivative(derivative)
        x = _as_xi(xi)[:, None]
        b, a, ap = self.alpha_l, self.a, self._one_plus_a
        am = 1.0 - a
        t = b * x
        # trigonometric part: d^d/dt^d (sin t + a cos t) = sin(t + d pi/2) + a cos(t + d pi/2)
        trig = np.sin(t + d * np.pi / 2) + a * np.cos(t + d * np.pi / 2)
        # hyperbolic part sinh t + a cosh t = ((1+a) e^t - (1-a) e^-t)/2; derivatives alternate sign of e^-t
        ep, em = np.exp(t), np.exp(-t)
        hyp = 0.5 * (ap * ep - (-1) ** d * am * em)
        return b**d * (trig - hyp)

    def __call__(self, xi, derivative: int = 0) -> np.ndarray:
        return self.values(xi, derivative)


@dataclass(frozen=True)
class AxialModes:
    """Fixed-free tension-compression shape functions, eq. (2.5): ``sin((2k-1) pi xi / 2)``."""

    n_modes: int

    def __post_init__(self) -> None:
        _check_count(self.n_modes)

    kind = "axial"

    @property
    def wavenumbers(self) -> np.ndarray:
        """``(2k - 1) pi / 2`` for k = 1..n_modes [-]."""
        return (2 * np.arange(1, self.n_modes + 1) - 1) * np.pi / 2

    def values(self, xi, derivative: int = 0) -> np.ndarray:
        """``d^derivative phi_k / d xi^derivative`` at ``xi``; shape ``(n_points, n_modes)``."""
        d = _check_derivative(derivative)
        x = _as_xi(xi)[:, None]
        g = self.wavenumbers
        return g**d * np.sin(g * x + d * np.pi / 2)

    def __call__(self, xi, derivative: int = 0) -> np.ndarray:
        return self.values(xi, derivative)


@dataclass(frozen=True)
class PinnedModes:
    """Pinned-pinned bending shape functions of a distal link: ``phi_k(xi) = sin(k pi xi)``.

    Not in the thesis, whose distal links are rigid in bending.  Why this family: inside the
    closed loop a distal link is held by a pin at each end (the elbow and the end effector),
    so its transverse displacement relative to the chord joining the two pins vanishes at both
    ends, and so does the bending moment (frictionless pins).  Taking the floating frame of the
    link as that chord (its ``x`` axis from pin to pin, the frame the loop closure of eqs.
    2.87/2.89 already uses), admissible functions satisfy ``phi(0) = phi(1) = 0`` and
    ``phi_xixi(0) = phi_xixi(1) = 0``.  The Euler-Bernoulli eigenproblem
    ``EI w_xxxx = rho A omega^2 w`` with these conditions has the exact modes ``sin(k pi xi)``
    and the frequencies ``omega_k = (k pi)^2 sqrt(EI / (rho A l^4))`` (a simply supported
    beam).  As exact modes of the isolated pinned link they are orthogonal in mass and
    stiffness, and their zero end values mean that bending does not move the pins: the loop
    closure and the end-effector position do not depend on ``q_ey`` (to first order; the
    second-order foreshortening ``-1/2 int w_x^2`` is neglected, as it is for the proximal
    links).  The coupling with the rigid motion comes through the inertia only (``int phi``,
    ``int xi phi`` in the mass matrix, eq. 2.14 in its general form) and through gravity.

    The clamped-free modes of eq. (2.4) would fit badly: they describe a link clamped at its
    base and free at its tip, whereas the loop holds the tip of a distal link transversely and
    the pin leaves its base free to turn; the loop closure would have to cancel their tip
    motion, and a series of them converges slowly to the pinned link's modes.
    """

    n_modes: int

    def __post_init__(self) -> None:
        _check_count(self.n_modes)

    kind = "pinned"

    @property
    def wavenumbers(self) -> np.ndarray:
        """``k pi`` for k = 1..n_modes [-]."""
        return np.arange(1, self.n_modes + 1) * np.pi

    def values(self, xi, derivative: int = 0) -> np.ndarray:
        """``d^derivative phi_k / d xi^derivative`` at ``xi``; shape ``(n_points, n_modes)``.

        Even derivatives are set to exactly 0 at ``xi = 0`` and ``xi = 1`` (the pins), where
        floating point would leave ``sin(k pi) ~ 1e-16``.
        """
        d = _check_derivative(derivative)
        x = _as_xi(xi)[:, None]
        g = self.wavenumbers
        out = g**d * np.sin(g * x + d * np.pi / 2)
        if d % 2 == 0:
            out[(x[:, 0] == 0.0) | (x[:, 0] == 1.0)] = 0.0
        return out

    def __call__(self, xi, derivative: int = 0) -> np.ndarray:
        return self.values(xi, derivative)
