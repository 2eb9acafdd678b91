"""The linearised elastic model along a path, as functions of the path coordinate ``s``.

Along a path ``X(s)`` (``s`` in ``[0, 1]``, the normalised arc length) traversed with
``s_dot`` and ``u = s_ddot`` (``x = s_dot^2``), the rigid inverse kinematics give the actuated
joints (eqs. 2.58-2.85)::

    qd_a = q_s s_dot,     qdd_a = q_s u + q_ss x

and the reduced terms of the linearised model, evaluated along the rigid motion as
:func:`adeptsim.dynamics.idm.inverse_dynamics` does (``q_e = 0`` in ``M*`` and ``H*``), are
``M*(s)`` and ``H*(s, s_dot) = H0(s) + H2(s) x`` (gravity plus terms quadratic in the rates;
the rates scale with ``s_dot``).  Eq. (2.49) and eq. (2.50) then read::

    M*_ee qdd_e + C qd_e + K q_e = -(M*_ea q_s u + (M*_ea q_ss + H2_e) x + H0_e)
    tau = M*_aa q_s u + (M*_aa q_ss + H2_a) x + H0_a + M*_ae qdd_e

affine in ``u``, ``x`` and ``qdd_e``.  The elastic coordinates are reduced to the ``n_modes``
lowest modes of one constant basis ``q_e = Phi eta`` (mass-normalised modes of
``(K, M*_ee)`` at mid-path, eq. 2.98): ``Phi^T M*_ee(s) Phi``, ``Phi^T K Phi`` and
``Phi^T C Phi`` with ``C`` the simulation's own modal damping matrix at the pick pose
(:func:`adeptsim.dynamics.idm.modal_damping`).  The modes left out (the distal axial modes
and the higher bending modes, above 1.8 kHz on the thesis's robot against 55-90 Hz for the
two lowest) respond quasi-statically and carry almost none of the torque, which depends on
``qdd_e`` only; the law is judged with the full model anyway
(:mod:`adeptsim.profile.elastic_optimal.law`).

:func:`path_model` tabulates every coefficient on a grid of ``s``; the transcription
interpolates the table with cubic B-splines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

__all__ = ["PathModel", "path_model", "COEFFICIENTS"]

#: Name and width (with ``r`` modes) of each tabulated coefficient, in table order.
COEFFICIENTS = ("Mr_inv", "Ae", "Be", "Ce", "a", "b", "c", "G", "q_s", "q_ss")


def _widths(r: int) -> dict[str, int]:
    return {"Mr_inv": r * r, "Ae": r, "Be": r, "Ce": r, "a": 2, "b": 2, "c": 2, "G": 2 * r, "q_s": 2, "q_ss": 2}


@dataclass(frozen=True)
class PathModel:
    """The reduced elastic model along a path (module doc); time along nothing: every array has
    the ``s`` grid along axis 0.

    s : ``(n,)`` grid of the normalised arc length.
    table : ``(n, m)`` the coefficients of :data:`COEFFICIENTS`, each flattened row-major:
        ``Mr_inv`` ``(r, r)`` inverse reduced mass [1/kg]; ``Ae``, ``Be``, ``Ce`` ``(r,)``
        modal forcing ``-(Ae u + Be x + Ce)``; ``a``, ``b``, ``c`` ``(2,)`` rigid torque
        ``a u + b x + c`` [N m]; ``G`` ``(2, r)`` torque per modal acceleration; ``q_s``,
        ``q_ss`` ``(2,)`` [rad] joint rates and accelerations per ``s_dot`` and ``x``.
    K_r, C_r : ``(r, r)`` modal stiffness and damping.
    basis : ``(n_e, r)`` the modes ``Phi``.
    frequencies_hz : ``(r,)`` of the basis at mid-path.
    eta_static : ``(2, r)`` modal coordinates at static equilibrium at the pick and the place.
    length : path length [m].
    """

    s: np.ndarray
    table: np.ndarray
    K_r: np.ndarray
    C_r: np.ndarray
    basis: np.ndarray
    frequencies_hz: np.ndarray
    eta_static: np.ndarray
    length: float

    @property
    def n_modes(self) -> int:
        return self.K_r.shape[0]

    def slices(self) -> dict[str, slice]:
        """Column slice of every coefficient in :attr:`table`."""
        out, i = {}, 0
        for name, w in _widths(self.n_modes).items():
            out[name] = slice(i, i + w)
            i += w
        return out

    def at(self, name: str, k=slice(None)) -> np.ndarray:
        """Coefficient ``name`` at grid index ``k``, in its own shape (``(n, r, r)`` etc.)."""
        r = self.n_modes
        v = self.table[k, self.slices()[name]]
        shape = {"Mr_inv": (r, r), "G": (2, r)}.get(name)
        return v if shape is None else v.reshape(v.shape[:-1] + shape)

    def rigid_and_elastic_torque(self, s, s_dot, u, eta, eta_dot) -> tuple[np.ndarray, np.ndarray]:
        """Rigid torque ``a u + b x + c`` and the elastic torque of eq. (2.50) ``(n, 2)`` [N m]
        at states on the path (linear interpolation of the table: for plotting and checks)."""
        s = np.asarray(s, dtype=float)
        tab = np.column_stack([np.interp(s, self.s, col) for col in self.table.T])
        view = PathModel(s, tab, self.K_r, self.C_r, self.basis, self.frequencies_hz, self.eta_static, self.length)
        x = np.asarray(s_dot, dtype=float) ** 2
        u = np.asarray(u, dtype=float)
        rigid = view.at("a") * u[:, None] + view.at("b") * x[:, None] + view.at("c")
        f = -(view.at("Ae") * u[:, None] + view.at("Be") * x[:, None] + view.at("Ce"))
        f -= np.asarray(eta_dot) @ self.C_r.T + np.asarray(eta) @ self.K_r.T
        eta_dd = np.einsum("nij,nj->ni", view.at("Mr_inv"), f)
        return rigid, rigid + np.einsum("nai,ni->na", view.at("G"), eta_dd)


def path_model(path, robot, *, payload: float, gravity, damping_ratio: float, n_modes: int,
               n_grid: int = 401) -> PathModel:
    """Tabulate the reduced elastic model of ``robot`` along ``path`` (module doc; eqs. 2.49-2.50
    along the rigid motion, the modal basis of eq. 2.98, the damping of
    :func:`~adeptsim.dynamics.idm.modal_damping`).

    ``payload`` [kg], ``gravity`` ``(2,)`` [m/s^2], ``damping_ratio`` in [0, 1), ``n_modes``
    >= 1 modes kept (at most the model's ``n_e``), ``n_grid`` points of ``s`` (the path's
    breakpoints added).
    """
    from adeptsim import kinematics
    from adeptsim.dynamics.closed_loop import reduced_dynamics
    from adeptsim.dynamics.idm import modal_damping
    from adeptsim.model.mechanism import N_A, build_mechanism

    mech = build_mechanism(robot)
    ne = mech.n_e
    r = int(n_modes)
    if not 1 <= r <= ne:
        raise ValueError(f"n_modes = {n_modes}: the elastic model has {ne} modes (1..{ne})")
    L = float(path.length)
    cuts = np.clip(np.asarray(path.breakpoints, dtype=float) / L, 0.0, 1.0)
    s = np.unique(np.concatenate([np.linspace(0.0, 1.0, n_grid), cuts]))
    s = s[np.concatenate([[True], np.diff(s) > 1e-9])]
    s[-1] = 1.0
    X, T, kappa = path.evaluate(s * L)
    N = np.column_stack([-T[:, 1], T[:, 0]])
    Xs, Xss = L * T, (L ** 2) * kappa[:, None] * N
    q = kinematics.igm(robot, X, unwrap=True)
    qs, qss = kinematics.joint_motion(robot, q, Xs, Xss)
    a0, l1 = robot.base_offset, robot.proximal.length
    qp = np.column_stack([-a0 + l1 * np.cos(q[:, 0]), l1 * np.sin(q[:, 0]), q[:, 1],
                          a0 + l1 * np.cos(q[:, 2]), l1 * np.sin(q[:, 2]), q[:, 3], X[:, 0], X[:, 1]])
    qa, qs_a, qss_a = q[:, [0, 2]], qs[:, [0, 2]], qss[:, [0, 2]]
    g = np.asarray(gravity, dtype=float)
    kw = dict(payload=float(payload), gravity=g, closure_terms=False)
    rest = reduced_dynamics(mech, qa, None, qp, np.zeros_like(qa), **kw)
    moving = reduced_dynamics(mech, qa, None, qp, qs_a, **kw)         # s_dot = 1
    M, H0 = rest.M, rest.H
    H2 = moving.H - rest.H                                            # H* is quadratic in the rates
    K = np.asarray(mech.stiffness)
    mid = int(np.argmin(np.abs(s - 0.5)))
    w2, Phi = scipy.linalg.eigh(K, M[mid, N_A:, N_A:])               # Phi^T M Phi = I
    P = Phi[:, :r]
    C = modal_damping(mech, M[0, N_A:, N_A:], damping_ratio)          # as simulate_cycle: at the pick
    Mee, Mea, Maa, Mae = M[:, N_A:, N_A:], M[:, N_A:, :N_A], M[:, :N_A, :N_A], M[:, :N_A, N_A:]
    Mr = np.einsum("ei,nef,fj->nij", P, Mee, P)
    cols = {
        "Mr_inv": np.linalg.inv(Mr),
        "Ae": np.einsum("ei,nea,na->ni", P, Mea, qs_a),
        "Be": np.einsum("ei,nea,na->ni", P, Mea, qss_a) + H2[:, N_A:] @ P,
        "Ce": H0[:, N_A:] @ P,
        "a": np.einsum("nab,nb->na", Maa, qs_a),
        "b": np.einsum("nab,nb->na", Maa, qss_a) + H2[:, :N_A],
        "c": H0[:, :N_A],
        "G": np.einsum("nae,ei->nai", Mae, P),
        "q_s": qs_a,
        "q_ss": qss_a,
    }
    table = np.concatenate([cols[k].reshape(s.size, -1) for k in COEFFICIENTS], axis=1)
    K_r, C_r = P.T @ K @ P, P.T @ C @ P
    eta_static = -np.linalg.solve(K_r, cols["Ce"][[0, -1]].T).T       # K_r eta = -Ce at rest
    return PathModel(s=s, table=table, K_r=K_r, C_r=C_r, basis=P, frequencies_hz=np.sqrt(w2[:r]) / (2 * np.pi),
                     eta_static=eta_static, length=L)
