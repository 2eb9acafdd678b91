"""Direct dynamic model, eq. (2.46): actuated and elastic motion under given torques.

``[qdd_a; qdd_e] = M*^-1 ([tau; 0] - H* - [0; K q_e + C_d qd_e])`` with ``M*``, ``H*`` of
:func:`~adeptsim.dynamics.closed_loop.reduced_dynamics` (eqs. 2.44-2.45).  Both ``q_a`` and ``q_e`` are
integrated with the same implicit Newmark scheme as the inverse model
(:mod:`~adeptsim.dynamics.integrators`, average acceleration): ``K`` and ``C_d`` enter the
effective matrix ``M* + blockdiag(0, gamma h C_d + beta h^2 K)``, so the stiff elastic
coordinates are treated implicitly, and the configuration-dependent ``M*``, ``H*`` are
evaluated at the end-of-step state.  This replaces the thesis's "alternate formulation"
(eqs. 2.47-2.48), which it introduced because its explicit integration of eq. 2.46 was
unstable.

Solution of the implicit equations: block waveform relaxation
--------------------------------------------------------------
Evaluating ``M*``, ``H*`` one configuration at a time costs about a millisecond (numpy
overhead), so the steps are grouped into blocks of about ``BLOCK_TIME`` (5 ms).  For a block,
``M*`` and ``H*`` are evaluated at all its nodes at once for a guessed motion (first: a Taylor
extrapolation of the state at the block start), the block is marched with these coefficients
(one small linear solve per step), and the evaluation is repeated at the marched states until
the accelerations change by less than ``tol`` (relative, per group ``q_a`` / ``q_e``).  The
fixed point satisfies the Newmark relations and eq. 2.46 at every node with the coefficients
of that node's own state, i.e. it is the implicit Newmark solution.  The contraction factor is
about ``|dqdd/dqd| T_b + |dqdd/dq| T_b^2 / 2`` (a few percent); a block that does not converge
in ``max_iter`` iterations is halved.

Solution of the implicit equations: the compiled stepping
---------------------------------------------------------
For the linearised formulation (the default) with the compiled engine built, the steps are
solved one at a time by :func:`~adeptsim.dynamics.stepping.step_direct` (``engine/stepping.c``,
``direct_step``): the same Newmark equations, ``M*``, ``H*`` at the end-of-step state, solved
by a per-step fixed point accepted at the same tolerance ``tol`` (two sweeps per step), at 1.2-1.6
times the cost of the perfect-controller simulation of the same cycle instead of 25-45 times it
(``bench/bench_simulate.py``).  The two solutions of the implicit
equations agree within that tolerance: on thesis sets 1 and 2 driven by the inverse model's
torques, ``q_a`` within 3e-13 rad, ``q_e`` within 1e-17 m, ``X`` within 1e-13 m and the
accelerations within 1e-8 of their peak (set 2: ``qdd_a`` 3e-7 of 210 rad/s^2, ``qdd_e`` 3e-8
of 4.3 m/s^2; ``tests/test_control_engine.py``).  ``nonlinear=True`` (and a build without the
engine) uses the block relaxation below.

The same two formulations as the inverse model:

* linearised (default): ``M*``, ``H*`` of the undeformed mechanism at ``(q_a, qd_a)``
  (``q_e = qd_e = 0``; passive coordinates by the rigid loop closure), the exact inverse of
  the default :func:`~adeptsim.dynamics.idm.inverse_dynamics`;
* ``nonlinear=True``: ``M*(q_a, q_e)``, ``H*(q_a, q_e, qd_a, qd_e)`` of the deformed mechanism.

The actual end-effector motion is computed afterwards with the elastic geometric and
kinematic models (:func:`~adeptsim.dynamics.end_effector.end_effector_motion`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adeptsim.dynamics import closed_loop, closure, end_effector, idm
from adeptsim.dynamics import stepping as _stepping
from adeptsim.dynamics.integrators import BETA, GAMMA
from adeptsim.dynamics.integrators import _newmark as _engine
from adeptsim.errors import ClosureError, InputError, ReachError
from adeptsim.model import mechanism as mm
from adeptsim.model.mechanism import N_A
from adeptsim.robot import Robot

__all__ = ["DdmResult", "direct_dynamics", "BLOCK_TIME"]

#: Length of the blocks of the waveform relaxation [s].
BLOCK_TIME = 5e-3


@dataclass(frozen=True)
class DdmResult:
    """Solution of :func:`direct_dynamics` (time along axis 0).

    t : ``(n,)`` [s]; q_a, qd_a, qdd_a : ``(n, 2)``; q_e, qd_e, qdd_e : ``(n, n_e)``;
    q_p : ``(n, 8)`` passive coordinates of the deformed mechanism;
    X, V, A : ``(n, 2)`` actual end-effector position, velocity, acceleration;
    iterations : corrector iterations per step ``(n - 1,)``.
    """

    t: np.ndarray
    q_a: np.ndarray
    qd_a: np.ndarray
    qdd_a: np.ndarray
    q_e: np.ndarray
    qd_e: np.ndarray
    qdd_e: np.ndarray
    q_p: np.ndarray
    X: np.ndarray
    V: np.ndarray
    A: np.ndarray
    iterations: np.ndarray


def _state(initial_state, ne):
    try:
        get = initial_state.__getitem__
        qa = np.asarray(get("q_a"), dtype=float).reshape(2)
        qda = np.asarray(get("qd_a"), dtype=float).reshape(2)
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise InputError("initial_state", f"needs q_a (2,) and qd_a (2,) ({exc})") from None
    keys = initial_state.keys() if hasattr(initial_state, "keys") else ()
    qe = np.asarray(initial_state["q_e"], dtype=float).reshape(ne) if "q_e" in keys else np.zeros(ne)
    qde = np.asarray(initial_state["qd_e"], dtype=float).reshape(ne) if "qd_e" in keys else np.zeros(ne)
    return qa, qda, qe, qde


def direct_dynamics(
    robot: Robot, t, tau, initial_state, *, payload: float, gravity=(0.0, 9.81), damping_ratio: float = 0.0,
    damping=None, nonlinear: bool = False, tol: float = 1e-9, max_iter: int = 40, progress=None,
) -> DdmResult:
    """Integrate eq. (2.46) under the torques ``tau`` (module docstring).

    Parameters
    ----------
    robot:
        The robot.
    t : ``(n,)`` [s]:
        Non-decreasing times; a repeated time switches the torque to its right limit (as in
        :class:`~adeptsim.dynamics.simulate.SimulationResult`).
    tau : ``(n, 2)`` [N m]:
        Actuator torques at ``t`` (linear between the nodes).
    initial_state:
        Mapping with ``q_a``, ``qd_a`` (2,) and optionally ``q_e``, ``qd_e`` (n_e,) (default 0),
        e.g. :meth:`SimulationResult.initial_state`.
    payload, gravity:
        Tool mass [kg] and gravitational acceleration ``(2,)`` [m/s^2].
    damping_ratio:
        Modal damping ratio at the initial configuration (the same construction as
        :func:`~adeptsim.dynamics.simulate.simulate_cycle`, which uses the pick pose); or pass an
        explicit ``damping`` matrix ``(n_e, n_e)``.
    nonlinear:
        Full nonlinear model instead of the linearised one.
    tol, max_iter:
        Relative tolerance and iteration limit of the block relaxation.

    Raises
    ------
    InputError
        ``--torques`` if ``tau`` is not ``(len(t), 2)``; ``payload`` < 0.
    ReachError
        At a type II singularity.
    """
    ta = np.asarray(t, dtype=float).ravel()
    T = np.asarray(tau, dtype=float)
    n = ta.shape[0]
    if T.ndim != 2 or T.shape != (n, 2):
        raise InputError("--torques", f"expected torques of shape ({n}, 2) for {n} time samples, got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise InputError("--torques", "torques must be finite")
    if n < 1 or np.any(np.diff(ta) < 0):
        raise InputError("--torques", "time samples must be non-decreasing")
    m = float(payload)
    if not m >= 0.0:
        raise InputError("payload", f"payload = {payload!r} kg; a lumped mass >= 0 kg is required")
    g = np.asarray(gravity, dtype=float)
    mech = mm.build_mechanism(robot)
    ne = mech.n_e
    ni = N_A + ne
    K = np.asarray(mech.stiffness)
    qa0, qda0, qe0, qde0 = _state(initial_state, ne)
    qp = closure.rigid_passive(robot, qa0[None, :])
    if nonlinear:
        qp = mm.solve_passive(mech, qa0[None, :], qe0[None, :], qp)
    if damping is not None:
        Cd = np.asarray(damping, dtype=float)
    else:
        rest = closed_loop.reduced_dynamics(mech, qa0[None, :], None, closure.rigid_passive(robot, qa0[None, :]),
                                    np.zeros((1, 2)), payload=m, gravity=g)
        Cd = idm.modal_damping(mech, rest.M[0, N_A:, N_A:], damping_ratio)

    if not nonlinear and _stepping.ENGINE == "c":
        return _compiled(mech, robot, ta, T, (qa0, qda0, qe0, qde0), m, g, Cd, tol, max_iter, progress)

    def terms(x, v, qp_guess):
        """M*, H* at the nodes of a block (x, v (b, n_i)); rigid or deformed passive coordinates."""
        qa, qe = x[:, :N_A], x[:, N_A:]
        if nonlinear:
            qp_new = closure.solve_passive(mech, qa, qe, qp_guess)
            red = closed_loop.reduced_dynamics(mech, qa, qe, qp_new, v[:, :N_A], v[:, N_A:], payload=m, gravity=g)
        else:
            qp_new = closure.solve_passive(mech, qa, np.zeros_like(qe), qp_guess)
            red = closed_loop.reduced_dynamics(mech, qa, None, qp_new, v[:, :N_A], payload=m, gravity=g)
        return red.M, red.H, qp_new

    x = np.empty((n, ni))
    v = np.empty((n, ni))
    a = np.empty((n, ni))
    QP = np.empty((n, 8))
    its = np.zeros(max(n - 1, 0), dtype=int)
    x[0, :N_A], x[0, N_A:] = qa0, qe0
    v[0, :N_A], v[0, N_A:] = qda0, qde0
    Mst, H, qp = terms(x[:1], v[:1], qp)
    rhs = -H[0]
    rhs[:N_A] += T[0]
    rhs[N_A:] -= K @ qe0 + Cd @ qde0
    a[0] = np.linalg.solve(Mst[0], rhs)
    QP[0] = qp[0]
    h_all = np.diff(ta)
    h_typ = float(np.median(h_all)) if n > 1 else 1.0
    b_max = int(min(max(8, round(BLOCK_TIME / max(h_typ, 1e-12))), 512))
    k0 = 0
    jerk = np.zeros(ni)
    while k0 < n - 1:
        b = min(b_max, n - 1 - k0)
        while True:
            try:
                ok, xb, vb, ab, qpb, it = _block(k0, b, x[k0], v[k0], a[k0], jerk, QP[k0], ta, T, terms, K, Cd,
                                                 tol, max_iter)
            except ClosureError as exc:
                j = getattr(exc, "index", None)
                tk = float(ta[min(k0 + 1 + j, n - 1)]) if j is not None else float(ta[k0])
                raise ClosureError(f"direct dynamics: the mechanism cannot close its loops near t = {tk:.4g} s",
                                   t=tk) from None
            if ok or b == 1:
                break
            b = max(1, b // 2)
        if not ok:
            raise ClosureError(f"direct dynamics: no convergence at t = {ta[k0]:.6g} s (singular or too stiff motion)",
                               t=float(ta[k0]))
        sl = slice(k0 + 1, k0 + 1 + b)
        x[sl], v[sl], a[sl], QP[sl] = xb, vb, ab, qpb
        its[k0:k0 + b] = it
        hb = ta[k0 + b] - ta[max(k0 + b - 1, 0)]
        jerk = (a[k0 + b] - a[k0 + b - 1]) / hb if hb > 0 else np.zeros(ni)
        k0 += b
        if progress is not None:
            progress(k0 / (n - 1))
    qa, qe = x[:, :N_A], x[:, N_A:]
    qda, qde = v[:, :N_A], v[:, N_A:]
    qdda, qdde = a[:, :N_A], a[:, N_A:]
    try:
        X, V, A, qp_def = end_effector.end_effector_motion(mech, qa, qe, QP, qda, qde, qdda, qdde)
    except ClosureError as exc:
        k = getattr(exc, "index", None)
        tk = float(ta[k]) if k is not None else None
        raise ClosureError(f"direct dynamics: the deformed mechanism cannot close its loops at t = {tk:.4g} s"
                           if tk is not None else str(exc), t=tk) from None
    return DdmResult(t=ta, q_a=qa.copy(), qd_a=qda.copy(), qdd_a=qdda.copy(), q_e=qe.copy(), qd_e=qde.copy(),
                     qdd_e=qdde.copy(), q_p=qp_def, X=X, V=V, A=A, iterations=its)


def _compiled(mech, robot, ta, T, state0, m, g, Cd, tol, max_iter, progress) -> DdmResult:
    """The linearised model by the compiled stepping (module docstring)."""
    st = _stepping.step_direct(mech, ta, T, state0, payload=m, gravity=g, damping=Cd, tol=tol,
                               max_iter=max_iter)
    if not st.complete:
        k = min(st.k_last + 1, ta.size - 1)
        tk = float(ta[k])
        if st.status == "singular":
            raise ReachError(f"direct dynamics: parallel (type II) singularity near t = {tk:.4g} s "
                             "(the loop-closure matrix A of eq. 2.93 is singular)")
        if st.status == "closure":
            raise ClosureError(f"direct dynamics: the mechanism cannot close its loops near t = {tk:.4g} s", t=tk)
        raise ClosureError(f"direct dynamics: no convergence at t = {tk:.6g} s (singular or too stiff motion)", t=tk)
    if progress is not None:
        progress(1.0)
    try:
        X, V, A, qp_def = end_effector.end_effector_motion(mech, st.q_a, st.q_e, st.q_p, st.qd_a, st.qd_e, st.qdd_a,
                                                          st.qdd_e)
    except ClosureError as exc:
        k = getattr(exc, "index", None)
        tk = float(ta[k]) if k is not None else None
        raise ClosureError(f"direct dynamics: the deformed mechanism cannot close its loops at t = {tk:.4g} s"
                           if tk is not None else str(exc), t=tk) from None
    return DdmResult(t=ta, q_a=st.q_a, qd_a=st.qd_a, qdd_a=st.qdd_a, q_e=st.q_e, qd_e=st.qd_e, qdd_e=st.qdd_e,
                     q_p=qp_def, X=X, V=V, A=A, iterations=st.sweeps[1:])


def _converged(acc, a_old, ne, tol) -> bool:
    """The accelerations of two relaxation sweeps agree within ``tol`` (relative, per group
    ``q_a`` / ``q_e``)."""
    sa = max(np.max(np.abs(acc[:, :N_A])), 1e-300)
    se = max(np.max(np.abs(acc[:, N_A:])), 1e-300) if ne else 1.0
    da = np.max(np.abs(acc[:, :N_A] - a_old[:, :N_A])) / sa
    de = np.max(np.abs(acc[:, N_A:] - a_old[:, N_A:])) / se if ne else 0.0
    return max(da, de) <= tol


def _block(k0, b, x0, v0, a0, jerk, qp0, t, T, terms, K, Cd, tol, max_iter):
    """Waveform relaxation on the steps k0 .. k0+b (module docstring)."""
    ni = x0.size
    ne = K.shape[0]
    tt = t[k0 + 1:k0 + 1 + b] - t[k0]
    h = np.diff(t[k0:k0 + 1 + b])
    # first guess: Taylor extrapolation of the state at the block start
    xg = x0 + tt[:, None] * v0 + 0.5 * tt[:, None] ** 2 * a0 + tt[:, None] ** 3 / 6.0 * jerk
    vg = v0 + tt[:, None] * a0 + 0.5 * tt[:, None] ** 2 * jerk
    qpg = np.repeat(qp0[None, :], b, axis=0)
    a_old = None
    cx = BETA * h * h
    cv = GAMMA * h
    if _engine is not None:
        Kf = np.zeros((ni, ni))
        Kf[N_A:, N_A:] = K
        Cf = np.zeros((ni, ni))
        Cf[N_A:, N_A:] = Cd
        flags = int(np.array_equal(Kf, Kf.T) and np.array_equal(Cf, Cf.T)) | (2 * int(not np.any(Cf)))
        rows = np.concatenate([[0], np.arange(b)]).astype(np.int64)   # node 0's row is never read
    for it in range(1, max_iter + 1):
        Mst, H, qpg = terms(xg, vg, qpg)
        if _engine is not None:
            # the block's Newmark march with frozen coefficients: the compiled recurrence
            f = np.zeros((b + 1, ni))
            f[1:] = -H
            f[1:, :N_A] += T[k0 + 1:k0 + 1 + b]
            z = np.empty((b + 1, 3 * ni))
            z[0, :ni], z[0, ni:2 * ni], z[0, 2 * ni:] = x0, v0, a0
            bad = _engine.newmark(np.ascontiguousarray(h), rows, np.ascontiguousarray(Mst), Kf, Cf, f, z, ni, 0, 0,
                                  BETA, GAMMA, flags, ni, 0)
            if bad >= 0:
                return False, None, None, None, qpg, it
            xs, vs, acc = z[1:, :ni], z[1:, ni:2 * ni], z[1:, 2 * ni:]
            if a_old is not None and _converged(acc, a_old, ne, tol):
                return True, xs, vs, acc, qpg, it
            a_old = acc
            xg, vg = xs, vs
            continue
        S = Mst.copy()
        S[:, N_A:, N_A:] += cx[:, None, None] * K + cv[:, None, None] * Cd
        Sinv = np.linalg.inv(S)
        xs = np.empty((b, ni))
        vs = np.empty((b, ni))
        acc = np.empty((b, ni))
        xk, vk, ak = x0, v0, a0
        for j in range(b):
            hj = h[j]
            xp = xk + hj * vk + hj * hj * (0.5 - BETA) * ak
            vp = vk + hj * (1.0 - GAMMA) * ak
            rhs = -H[j]
            rhs[:N_A] += T[k0 + 1 + j]
            rhs[N_A:] -= K @ xp[N_A:] + Cd @ vp[N_A:]
            ak = Sinv[j] @ rhs
            xk = xp + cx[j] * ak
            vk = vp + cv[j] * ak
            xs[j], vs[j], acc[j] = xk, vk, ak
        if a_old is not None and _converged(acc, a_old, ne, tol):
            return True, xs, vs, acc, qpg, it
        a_old = acc
        xg, vg = xs, vs
    return False, xs, vs, acc, qpg, max_iter
