"""Inverse dynamic model with a perfect joint controller (eqs. 2.49-2.50, chapter 4).

``q_a(t)`` is the rigid inverse kinematics of the desired trajectory; ``q_e`` follows from the
elastic rows (eq. 2.49)::

    M*_ee qdd_e + C_d qd_e + K q_e = -(M*_ea qdd_a + H*_e)
    tau = M*_aa qdd_a + M*_ae qdd_e + H*_a                                       (eq. 2.50)

``C_d`` is an optional modal damping matrix (:func:`modal_damping`).  Two formulations:

* **linearised (default)**: ``M*``, ``H*`` are evaluated along the rigid motion
  (``q_e = 0``, ``qd_e = 0``, passive coordinates from the rigid kinematics): a linear
  time-varying (LTV) system in ``q_e`` with all coefficients precomputed, vectorised over the
  samples, and integrated by :func:`~adeptsim.dynamics.integrators.newmark_ltv`.  It drops
  the terms of order ``q_e`` relative to the rigid-body terms (relative size ``|q_e| / l``,
  about 1e-4 here) and the gyroscopic terms linear in ``qd_e``.
* **nonlinear** (``nonlinear=True``): the full ``M*(q_a, q_e)``, ``H*(q_a, q_e, qd_a, qd_e)``
  with the passive coordinates of the deformed mechanism (elastic geometric model,
  :func:`~adeptsim.model.mechanism.solve_passive`).  The implicit Newmark equations are
  solved by a fixed-point iteration over the whole time history (waveform relaxation): the
  nonlinear remainder ``R = (M*_ee(q) - M0_ee) qdd_e + (M*_ea(q) - M0_ea) qdd_a + H*_e(q, qd) -
  H0_e`` of the previous iterate is moved to the right-hand side of the linearised system and
  the LTV system is solved again.  Its fixed point satisfies the Newmark relations and the full
  nonlinear equation at every node, i.e. it is the Newmark solution with Newton iterations;
  the iteration stops when ``q_e`` changes by less than ``NONLINEAR_TOL`` relative.

On the thesis sets the two differ by about 0.1 % in peak torque and peak deflection and by
up to 2 % in the residual vibration amplitude (``tests/test_dynamics.py`` holds them to 0.5 %,
0.5 % and 5 %), far below the deviations from the thesis, so the linearised model (tens of
times faster) is the default.  With acceleration jumps and the 6 kg payload (set 2, 1/8
trapezoid, two distal bending modes) they differ by 2.1 % in the right motor's peak torque:
the dropped gyroscopic terms are about 0.5 % of the elastic forces there, in step with the
ringing the jumps excite; against the finite-element model the nonlinear one is the faithful
comparison (``docs/distal_bending.md``, ``docs/convergence.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from adeptsim.dynamics.closed_loop import ReducedTerms, reduced_dynamics
from adeptsim.dynamics.closure import _arr
from adeptsim.dynamics.integrators import _newmark as _engine
from adeptsim.dynamics.time_grid import distinct_runs
from adeptsim.errors import InputError
from adeptsim.model import mechanism as mm
from adeptsim.model.mechanism import N_A, N_P, Mechanism

__all__ = [
    "static_equilibrium",
    "modal_damping",
    "IdmResult",
    "inverse_dynamics",
    "NONLINEAR_TOL",
    "NONLINEAR_MAX_ITER",
]

#: Relative change of ``q_e`` (max norm) that ends the nonlinear fixed-point iteration.
NONLINEAR_TOL = 1e-10
#: Iteration limit of the nonlinear fixed-point iteration.
NONLINEAR_MAX_ITER = 20


# ----------------------------------------------------------------------------- statics, damping
def static_equilibrium(
    mech: Mechanism, q_a, q_p, *, payload: float, gravity, nonlinear: bool = False,
    tol: float = 1e-14, max_iter: int = 30,
) -> tuple[np.ndarray, np.ndarray]:
    """Elastic coordinates at rest under gravity with the actuators held, ``K q_e = -H*_e``.

    ``H*_e`` at rest is ``-(Q_e + J_e^T Q_p)``: the reduced gravity forces (eqs. 2.30-2.33,
    2.45 with ``qd = 0``), the same load as :func:`adeptsim.model.modal.static_deflection`
    with ``gravity``.  Linear: ``H*_e`` of the undeformed mechanism.  ``nonlinear=True``:
    fixed-point iteration with ``H*_e`` and ``q_p`` of the deformed mechanism.
    Returns ``(q_e (n, n_e), q_p (n, 8))`` (``q_p`` of the deformed mechanism if nonlinear,
    else the input).
    """
    qa = _arr(q_a, N_A, "q_a")
    qp = _arr(q_p, N_P, "q_p", qa.shape[0])
    K = np.asarray(mech.stiffness)
    cho = scipy.linalg.cho_factor(K)
    zero = np.zeros_like(qa)
    red = reduced_dynamics(mech, qa, None, qp, zero, payload=payload, gravity=gravity)
    qe = -scipy.linalg.cho_solve(cho, red.H[:, N_A:].T).T
    if not nonlinear:
        return qe, qp
    qp_d = qp
    for _ in range(max_iter):
        qp_d = mm.solve_passive(mech, qa, qe, qp_d)
        red = reduced_dynamics(mech, qa, qe, qp_d, zero, payload=payload, gravity=gravity)
        new = -scipy.linalg.cho_solve(cho, red.H[:, N_A:].T).T
        done = np.max(np.abs(new - qe)) <= tol * max(np.max(np.abs(new)), 1e-300)
        qe = new
        if done:
            break
    return qe, mm.solve_passive(mech, qa, qe, qp_d)


def modal_damping(mech: Mechanism, M_ee: np.ndarray, damping_ratio: float) -> np.ndarray:
    """Modal damping matrix ``C = M Phi diag(2 zeta omega) Phi^T M`` ``(n_e, n_e)`` [N s/m].

    ``M_ee`` is ``M*_ee`` (= ``M_freq`` of eq. 2.104 with the tool mass) at one configuration
    (the pick pose in :func:`~adeptsim.dynamics.simulate.simulate_cycle`) and ``Phi`` are the
    mass-normalised modes of ``(K - omega^2 M_ee) phi = 0`` (eq. 2.98).  With
    ``Phi^T M Phi = I`` this gives ``Phi^T C Phi = diag(2 zeta omega)``: every mode at that
    configuration gets the damping ratio ``zeta`` (no Rayleigh fit); elsewhere along the
    path the same constant ``C`` is used.  ``zeta = 0`` gives the zero matrix.
    """
    z = float(damping_ratio)
    if not 0.0 <= z < 1.0:
        raise InputError("damping_ratio", f"must be in [0, 1), got {damping_ratio!r}")
    ne = mech.n_e
    if z == 0.0:
        return np.zeros((ne, ne))
    K = np.asarray(mech.stiffness)
    w2, Phi = scipy.linalg.eigh(K, M_ee)  # Phi^T M Phi = I
    MP = M_ee @ Phi
    return MP @ np.diag(2.0 * z * np.sqrt(w2)) @ MP.T


# ----------------------------------------------------------------------------- IDM
def _node_mv(red: ReducedTerms, idx: np.ndarray, x: np.ndarray, rows: slice, c0: int = 0) -> np.ndarray:
    """``M*[idx[k], rows, c0:c0 + w] x[k] + H*[idx[k], rows]`` for every node ``k`` (``x (n, w)``):
    the forcing of eq. 2.49 and the torques of eq. 2.50 from the tabled terms of the distinct
    configurations, without gathering the tables node by node."""
    x = np.ascontiguousarray(x, dtype=float)
    r0, r1 = rows.start or 0, rows.stop
    if _engine is not None:
        out = np.empty((x.shape[0], r1 - r0))
        _engine.node_mv(red.M, red.H, np.ascontiguousarray(idx, dtype=np.int64), x, red.M.shape[-1],
                        r0, r1 - r0, c0, x.shape[1], out)
        return out
    return (np.einsum("nij,nj->ni", red.M[idx, r0:r1, c0:c0 + x.shape[1]], x) + red.H[idx, r0:r1])


def _reduced_unique(mech, qa, qp, qda, payload, gravity) -> tuple[ReducedTerms, np.ndarray]:
    """:func:`reduced_dynamics` of the rigid motion, evaluated once per run of identical
    configurations (the hold window repeats one configuration at rest).  Returns the terms of
    the distinct configurations and the index ``(n,)`` of each node's configuration."""
    new, idx = distinct_runs(qa, qp, qda)
    red = reduced_dynamics(mech, qa[new], None, qp[new], qda[new], payload=payload, gravity=gravity,
                           closure_terms=False)
    return red, idx


@dataclass(frozen=True)
class IdmResult:
    """Solution of :func:`inverse_dynamics` on the time grid ``t`` (time along axis 0).

    q_e, qd_e, qdd_e : ``(n, n_e)`` [m, m/s, m/s^2].
    tau : ``(n, 2)`` actuator torques (eq. 2.50) [N m].
    q_p : ``(n, 8)`` passive coordinates of the configuration the model was evaluated at
        (rigid motion for the linearised model, deformed mechanism for the nonlinear one).
    iterations : fixed-point iterations of the nonlinear model (0 for the linearised one).
    """

    q_e: np.ndarray
    qd_e: np.ndarray
    qdd_e: np.ndarray
    tau: np.ndarray
    q_p: np.ndarray
    iterations: int


def inverse_dynamics(
    mech: Mechanism, t, q_a, qd_a, qdd_a, q_p, *, payload: float, gravity, q_e0, qd_e0=None,
    damping=None, nonlinear: bool = False, progress=None,
) -> IdmResult:
    """Elastic response and torques for prescribed actuated motion, eqs. (2.49)-(2.50).

    Parameters
    ----------
    mech:
        The mechanism.
    t ``(n,)`` [s]:
        Non-decreasing time grid; a repeated time is a zero-length step that switches to
        the right-hand limit of a discontinuous acceleration
        (:func:`~adeptsim.dynamics.integrators.newmark_ltv`).
    q_a, qd_a, qdd_a ``(n, 2)``:
        Prescribed actuated motion [rad, rad/s, rad/s^2] (rigid inverse kinematics).
    q_p ``(n, 8)``:
        Passive coordinates of the rigid motion (``q_e = 0``).
    payload, gravity:
        Payload [kg] and gravitational acceleration ``(2,)`` [m/s^2].
    q_e0, qd_e0 ``(n_e,)``:
        Initial elastic state (``qd_e0`` default 0).
    damping:
        ``(n_e, n_e)`` damping matrix (:func:`modal_damping`) or ``None``.
    nonlinear:
        Full nonlinear terms (module docstring) instead of the linearised LTV model.
    progress:
        Optional callable ``progress(fraction)``.
    """
    from adeptsim.dynamics.integrators import newmark_ltv

    ta = np.asarray(t, dtype=float)
    n, ne = ta.shape[0], mech.n_e
    qa = _arr(q_a, N_A, "q_a", n)
    qda = _arr(qd_a, N_A, "qd_a", n)
    qdda = _arr(qdd_a, N_A, "qdd_a", n)
    qp = _arr(q_p, N_P, "q_p", n)
    K = np.asarray(mech.stiffness)
    C = None if damping is None or not np.any(damping) else np.asarray(damping, dtype=float)
    x0 = np.asarray(q_e0, dtype=float).reshape(ne)
    v0 = np.zeros(ne) if qd_e0 is None else np.asarray(qd_e0, dtype=float).reshape(ne)

    def report(x):
        if progress is not None:
            progress(float(min(max(x, 0.0), 1.0)))

    share = 0.3 if not nonlinear else 0.1
    red, idx = _reduced_unique(mech, qa, qp, qda, payload, gravity)
    report(share)
    f0 = -_node_mv(red, idx, qdda, slice(N_A, N_A + ne))       # -(M*_ea qdd_a + H*_e), eq. 2.49
    Mee_u = red.M[:, N_A:, N_A:]                          # read in place by the recurrence
    sym = C is None or np.array_equal(C, C.T)             # M* is symmetrised, K symmetric
    sol = newmark_ltv(ta, red.M, K, f0, x0, v0, C=C, index=idx, symmetric=sym, offset=N_A,
                      progress=None if progress is None else (lambda x: report(share + (1 - share) * x)))
    qe, qde, qdde = sol
    it = 0
    qp_out = qp
    if nonlinear:
        M_ea, H_e = red.M[idx, N_A:, :N_A], red.H[idx, N_A:]
        qp_d = qp
        scale = max(np.max(np.abs(qe)), 1e-300)
        for it in range(1, NONLINEAR_MAX_ITER + 1):
            qp_d = mm.solve_passive(mech, qa, qe, qp_d)
            rd = reduced_dynamics(mech, qa, qe, qp_d, qda, qde, payload=payload, gravity=gravity)
            R = (np.einsum("nij,nj->ni", rd.M[:, N_A:, N_A:] - Mee_u[idx], qdde)
                 + np.einsum("nij,nj->ni", rd.M[:, N_A:, :N_A] - M_ea, qdda)
                 + rd.H[:, N_A:] - H_e)
            new = newmark_ltv(ta, red.M, K, f0 - R, x0, v0, C=C, index=idx, symmetric=sym, offset=N_A)
            change = np.max(np.abs(new[0] - qe))
            qe, qde, qdde = new
            report(0.1 + 0.9 * it / NONLINEAR_MAX_ITER)
            if change <= NONLINEAR_TOL * scale:
                break
        qp_out = mm.solve_passive(mech, qa, qe, qp_d)
        rd = reduced_dynamics(mech, qa, qe, qp_out, qda, qde, payload=payload, gravity=gravity)
        tau = (np.einsum("nij,nj->ni", rd.M[:, :N_A, :N_A], qdda) + np.einsum("nij,nj->ni", rd.M[:, :N_A, N_A:], qdde)
               + rd.H[:, :N_A])
    else:
        tau = _node_mv(red, idx, np.concatenate([qdda, qdde], axis=1), slice(0, N_A))   # eq. 2.50
    report(1.0)
    return IdmResult(q_e=qe, qd_e=qde, qdd_e=qdde, tau=tau, q_p=qp_out, iterations=it)
