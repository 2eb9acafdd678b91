"""Inertia and stiffness of one elastic link (sections 2.1.4 and 2.1.5 of the thesis).

A link ``j`` of length ``l`` and mass ``m`` has the generalized coordinates (eq. 2.2)::

    q_j = (x_A, y_A, theta, q_e),    q_e = (q_ex, q_ey)      (axial first, then bending; eq. 2.19)

where ``(x_A, y_A)`` locates its base, ``theta`` orients its floating frame and ``q_e`` are the
amplitudes of the assumed modes: ``u_x = Phi_x q_ex`` (tension-compression, eq. 2.5) and
``u_y = Phi_y q_ey`` (bending, eq. 2.4).  Here ``Phi(xi)`` is the ``2 x k`` matrix with rows
``[Phi_x, 0]`` and ``[0, Phi_y]``.

Mass matrix (eqs. 2.9-2.14), derived once for the general case
------------------------------------------------------------------
A point at ``xi`` sits at ``r = r_A + R(theta) p``, ``p = (l xi, 0) + Phi q_e`` (eq. 2.7).  Its
velocity expressed in the floating frame is ``R^T r_dot = N q_dot`` with
``N = [R^T | S p | Phi]``, ``S = R^T dR/dtheta = [[0, -1], [1, 0]]`` (eq. 2.13).  With the
base velocity taken in the floating frame (the rotation is applied later, eq. 2.25),
``M_j = m int_0^1 N^T N dxi`` is::

    M_j / m = [[ I_2,        S c,               Phibar     ],
               [ (S c)^T,    c2,                h^T        ],
               [ Phibar^T,   h,                 G          ]]

    c   = int p dxi       = (l/2, 0) + Phibar q_e                   (first moment, 2-vector)
    c2  = int p.p dxi     = l^2/3 + 2 l (xPhibar_x q_e) + q_e^T G q_e          (Delta of eq. 2.14)
    h   = int (S p)^T Phi = l xPhibar_y + W^T q_e                          (Upsilon of eq. 2.14)

with the shape integrals ``Phibar = int Phi``, ``xPhibar = int xi Phi`` (both ``2 x k``),
``G = int Phi^T Phi`` and ``W = int (Phi_x^T Phi_y - Phi_y^T Phi_x)`` (``k x k``, zero for a
link with only one family).  Eqs. 2.10 and 2.12 are the special cases ``n_x = 0`` and
``n_y = 0``.  The printed eq. 2.14 writes the (theta, q_ex) block as ``-q_ey^T Phi_y^T Phi_x``,
i.e. ``W^T q_e`` restricted to the bending amplitudes; the form above is the complete one.

Stiffness (eqs. 2.15-2.19)
--------------------------
``V_e = 1/2 q_e^T K q_e`` with ``K = blockdiag(EA/l int Phi_x'^T Phi_x', EI/l^3 int Phi_y''^T Phi_y'')``
(primes: derivatives with respect to ``xi``).  Eq. 2.17 prints ``u_y`` for the axial
displacement; it is ``u_x``.  The matrices are computed in full from the quadrature (the
off-diagonal terms vanish to rounding because the modes are orthogonal), never typed in.

Every integral is evaluated by Gauss-Legendre quadrature on ``[0, 1]``
(:func:`numpy.polynomial.legendre.leggauss`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adeptsim.errors import InputError
from adeptsim.model.shape_functions import AxialModes, BendingModes, PinnedModes
from adeptsim.robot import Link, Robot

__all__ = [
    "LinkModel",
    "link_model",
    "proximal_model",
    "distal_model",
    "rotation",
    "DEFAULT_QUADRATURE",
]

#: Default number of Gauss-Legendre nodes on [0, 1]; integrals are converged to rounding for
#: up to about 8 modes per link (checked in the tests against twice as many nodes).
DEFAULT_QUADRATURE = 64

_S = np.array([[0.0, -1.0], [1.0, 0.0]])  # R(theta)^T dR/dtheta


def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def rotation(theta) -> np.ndarray:
    """``R(theta) = [[cos, -sin], [sin, cos]]`` for an array of angles; shape ``(..., 2, 2)``."""
    t = np.asarray(theta, dtype=float)
    c, s = np.cos(t), np.sin(t)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


@dataclass(frozen=True, eq=False)
class LinkModel:
    """Mass and stiffness data of one link, all integrated from the shape functions.

    Attributes
    ----------
    length, mass:
        ``l`` [m] and ``m = rho A l`` [kg].
    n_axial, n_bending:
        Number of axial (eq. 2.5) and bending (eq. 2.4) modes; ``k = n_axial + n_bending``
        elastic coordinates ordered ``(q_ex, q_ey)``.
    phi_int, xi_phi_int:
        ``int_0^1 Phi dxi`` and ``int_0^1 xi Phi dxi``, ``(2, k)`` [-].
    gram:
        ``G = int_0^1 Phi^T Phi dxi``, ``(k, k)`` [-].
    skew:
        ``W = int_0^1 (Phi_x^T Phi_y - Phi_y^T Phi_x) dxi``, ``(k, k)`` [-].
    tip:
        ``Phi(1)``, ``(2, k)`` [-]: local tip displacement per unit amplitude.
    stiffness:
        ``K``, ``(k, k)`` [N/m] (eqs. 2.16, 2.18, 2.19).
    stiffness_integrals:
        The dimensionless integrals ``int Phi_x'^T Phi_x'`` and ``int Phi_y''^T Phi_y''`` in
        one ``(k, k)`` block-diagonal matrix (the bracketed matrices of eqs. 2.55 and 2.57).
    """

    length: float
    mass: float
    n_axial: int
    n_bending: int
    phi_int: np.ndarray
    xi_phi_int: np.ndarray
    gram: np.ndarray
    skew: np.ndarray
    tip: np.ndarray
    stiffness: np.ndarray
    stiffness_integrals: np.ndarray

    @property
    def n_e(self) -> int:
        """Number of elastic coordinates ``k`` of the link."""
        return self.n_axial + self.n_bending

    @property
    def size(self) -> int:
        """Size ``3 + k`` of the link's mass matrix."""
        return 3 + self.n_e

    # -------------------------------------------------------------- q_e handling
    def _q(self, q_e) -> tuple[np.ndarray, tuple[int, ...]]:
        k = self.n_e
        if q_e is None:
            return np.zeros((1, k)), ()
        q = np.asarray(q_e, dtype=float)
        if q.shape[-1:] != (k,):
            raise InputError("q_e", f"expected trailing axis of length {k}, got shape {q.shape}")
        lead = q.shape[:-1]
        return q.reshape(-1, k), lead

    def first_moment(self, q_e=None) -> np.ndarray:
        """``c = int_0^1 p dxi = (l/2, 0) + Phibar q_e`` in the floating frame, ``(..., 2)`` [m].

        ``m R c`` is the first moment of mass about the base; it gives the gravity term of
        eqs. 2.30-2.32: ``V_g = m g^T (r_A + R(theta) c)``.
        """
        q, lead = self._q(q_e)
        c = q @ self.phi_int.T
        c[:, 0] += 0.5 * self.length
        return c.reshape(lead + (2,))

    def tip_displacement(self, q_e) -> np.ndarray:
        """Elastic displacement ``Phi(1) q_e`` of the tip in the floating frame, ``(..., 2)`` [m]."""
        q, lead = self._q(q_e)
        return (q @ self.tip.T).reshape(lead + (2,))

    def mass_matrix(self, q_e=None) -> np.ndarray:
        """Local mass matrix ``M_j(q_e)`` of eqs. (2.10), (2.12), (2.14), ``(..., 3+k, 3+k)`` [kg, kg m, kg m^2].

        ``q_e=None`` gives the matrix at ``q_e = 0`` with shape ``(3+k, 3+k)``.  Coordinate
        order ``(x_A, y_A, theta, q_ex, q_ey)``; base velocity in the floating frame.
        """
        q, lead = self._q(q_e)
        n, k, m, l = q.shape[0], self.n_e, self.mass, self.length
        G = self.gram
        c = q @ self.phi_int.T
        c[:, 0] += 0.5 * l
        Sc = c @ _S.T
        c2 = l * l / 3.0 + 2.0 * l * (q @ self.xi_phi_int[0]) + np.einsum("ni,ij,nj->n", q, G, q)
        h = l * self.xi_phi_int[1][None, :] + q @ self.skew
        M = np.zeros((n, 3 + k, 3 + k))
        M[:, 0, 0] = M[:, 1, 1] = 1.0
        M[:, 0:2, 2] = M[:, 2, 0:2] = Sc
        M[:, 0:2, 3:] = self.phi_int
        M[:, 3:, 0:2] = self.phi_int.T
        M[:, 2, 2] = c2
        M[:, 2, 3:] = M[:, 3:, 2] = h
        M[:, 3:, 3:] = G
        return (m * M).reshape(lead + (3 + k, 3 + k))

    def mass_matrix_gradient(self, q_e=None) -> np.ndarray:
        """``dM_j / dq_e,i`` for i = 1..k, shape ``(..., k, 3+k, 3+k)`` (for eqs. 2.27-2.28).

        ``M_j`` is quadratic in ``q_e``, so this is affine in ``q_e``:
        ``d(S c)/dq_i = S Phibar[:, i]``, ``d c2/dq_i = 2 l xPhibar_x,i + 2 (G q_e)_i``,
        ``d h / dq_i = W[i, :]``.
        """
        q, lead = self._q(q_e)
        n, k, m, l = q.shape[0], self.n_e, self.mass, self.length
        dM = np.zeros((n, k, 3 + k, 3 + k))
        dSc = (self.phi_int.T @ _S.T)  # (k, 2): row i = S Phibar[:, i]
        dM[:, :, 0:2, 2] = dSc
        dM[:, :, 2, 0:2] = dSc
        dM[:, :, 2, 2] = 2.0 * l * self.xi_phi_int[0][None, :] + 2.0 * q @ self.gram
        dM[:, :, 2, 3:] = self.skew
        dM[:, :, 3:, 2] = self.skew
        return (m * dM).reshape(lead + (k, 3 + k, 3 + k))


def link_model(
    length: float,
    diameter: float,
    density: float,
    youngs_modulus: float,
    *,
    n_axial: int = 0,
    n_bending: int = 0,
    n_quad: int = DEFAULT_QUADRATURE,
    bending: BendingModes | PinnedModes | None = None,
) -> LinkModel:
    """Integrate the mass and stiffness data of a uniform circular link.

    Parameters
    ----------
    length, diameter [m], density [kg/m^3], youngs_modulus [Pa]:
        Link properties (Table 2.2).
    n_axial, n_bending:
        Number of modes of each family (at least one mode in all).
    n_quad:
        Gauss-Legendre nodes on [0, 1].
    bending:
        Optional explicit bending family: :class:`BendingModes` with the rounded Table 2.1
        parameters, or :class:`PinnedModes` for a distal link that bends (default: clamped-free
        :class:`BendingModes`); its ``n_modes`` overrides ``n_bending``.
    """
    if bending is not None:
        n_bending = bending.n_modes
    if n_axial < 0 or n_bending < 0 or n_axial + n_bending < 1:
        raise InputError("modes", f"need at least one mode, got n_axial={n_axial}, n_bending={n_bending}")
    if not (length > 0 and diameter > 0 and density > 0 and youngs_modulus > 0):
        raise InputError("link", "length, diameter, density and Young's modulus must be > 0")
    if n_quad < 2:
        raise InputError("n_quad", f"must be >= 2, got {n_quad}")
    area = np.pi * diameter**2 / 4.0
    inertia = np.pi * diameter**4 / 64.0
    mass = density * area * length
    k = n_axial + n_bending
    xi, w = _gauss(n_quad)

    # Phi(xi) as (n_quad, 2, k), and the strain shape functions
    Phi = np.zeros((xi.size, 2, k))
    strain = np.zeros((xi.size, k))  # Phi_x' for axial columns, Phi_y'' for bending columns
    tip = np.zeros((2, k))
    scale = np.zeros(k)
    if n_axial:
        ax = AxialModes(n_axial)
        Phi[:, 0, :n_axial] = ax.values(xi)
        strain[:, :n_axial] = ax.values(xi, 1)
        tip[0, :n_axial] = ax.values(1.0)[0]
        scale[:n_axial] = youngs_modulus * area / length  # eq. 2.17
    if n_bending:
        be = bending if bending is not None else BendingModes(n_bending)
        Phi[:, 1, n_axial:] = be.values(xi)
        strain[:, n_axial:] = be.values(xi, 2)
        tip[1, n_axial:] = be.values(1.0)[0]
        scale[n_axial:] = youngs_modulus * inertia / length**3  # eq. 2.15

    phi_int = np.einsum("q,qrk->rk", w, Phi)
    xi_phi_int = np.einsum("q,q,qrk->rk", w, xi, Phi)
    gram = np.einsum("q,qri,qrj->ij", w, Phi, Phi)
    skew = np.einsum("q,qi,qj->ij", w, Phi[:, 0, :], Phi[:, 1, :])
    skew = skew - skew.T
    sint = np.einsum("q,qi,qj->ij", w, strain, strain)
    # families do not couple in the stiffness (eq. 2.19): keep the two diagonal blocks only
    sint[:n_axial, n_axial:] = 0.0
    sint[n_axial:, :n_axial] = 0.0
    stiff = np.sqrt(scale)[:, None] * sint * np.sqrt(scale)[None, :]
    for arr in (phi_int, xi_phi_int, gram, skew, tip, stiff, sint):
        arr.setflags(write=False)
    return LinkModel(
        length=float(length),
        mass=float(mass),
        n_axial=int(n_axial),
        n_bending=int(n_bending),
        phi_int=phi_int,
        xi_phi_int=xi_phi_int,
        gram=gram,
        skew=skew,
        tip=tip,
        stiffness=stiff,
        stiffness_integrals=sint,
    )


def _from_link(robot: Robot, link: Link, **kw) -> LinkModel:
    return link_model(link.length, link.diameter, robot.density, robot.youngs_modulus, **kw)


def proximal_model(robot: Robot, *, n_quad: int = DEFAULT_QUADRATURE) -> LinkModel:
    """Proximal (actuated) link in pure bending, ``robot.proximal.n_modes`` modes (eqs. 2.10, 2.16)."""
    return _from_link(robot, robot.proximal, n_bending=robot.proximal.n_modes, n_quad=n_quad)


def distal_model(robot: Robot, *, n_quad: int = DEFAULT_QUADRATURE) -> LinkModel:
    """Distal (pin-connected) link: ``robot.distal.n_modes`` axial modes (eqs. 2.12, 2.18) and
    ``robot.distal.n_bending_modes`` pinned-pinned bending modes (:class:`PinnedModes`).

    With ``n_bending_modes = 0`` (the default) this is the thesis's model, rigid in bending.
    Otherwise ``q_e = (q_ex, q_ey)`` and the mass matrix is the general one of the module
    docstring (eq. 2.14 completed), the stiffness ``blockdiag(EA/l int Phi_x'^T Phi_x',
    EI/l^3 int Phi_y''^T Phi_y'')`` (eq. 2.19 with both families); see ``docs/distal_bending.md``.
    """
    nb = int(getattr(robot.distal, "n_bending_modes", 0))
    bending = PinnedModes(nb) if nb else None
    return _from_link(robot, robot.distal, n_axial=robot.distal.n_modes, bending=bending, n_quad=n_quad)
