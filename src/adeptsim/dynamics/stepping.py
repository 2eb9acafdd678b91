"""Direct dynamic model (eq. 2.46) stepped one implicit Newmark step at a time, with an optional
sampled joint controller evaluated inside the step.

The model is the linearised formulation of :mod:`~adeptsim.dynamics.idm` and
:mod:`~adeptsim.dynamics.ddm`::

    (M*(q_a, qd_a) + blockdiag(J_r, 0)) qdd_i + H*(q_a, qd_a) + (0, K q_e + C_d qd_e) = (tau, 0)
                                                                                 (eq. 2.46)

``M*``, ``H*`` (eqs. 2.44-2.45) of the undeformed mechanism at ``(q_a, qd_a)`` (passive
coordinates by the rigid loop closure), integrated with the average-acceleration Newmark scheme
(:mod:`~adeptsim.dynamics.integrators`): ``K`` and ``C_d`` enter the effective matrix
``M* + blockdiag(0, gamma h C_d + beta h^2 K)`` and ``M*``, ``H*`` are evaluated at the
end-of-step state; ``J_r`` is the rotor inertia of the motors (``diag``, default 0: the thesis
model, whose actuated joints have no inertia of their own).  Per step the implicit equations are solved by a fixed-point iteration on the
coefficients' arguments ``(q_a, qd_a)``: the first sweep at the Newmark predictor with the
acceleration extrapolated linearly from the last two nodes, each next sweep at the state of the
previous one (the effective matrix of the first sweep, with one refinement step: ``a_j = a_j-1 +
S_1^-1 (r_j - S_j a_j-1)``).  The contraction ``rho`` of the ``q_a`` accelerations between sweeps (about
``|dqdd/dqd| gamma h``, 1e-3 here) is observed, and a step is accepted when the estimated error
of its accelerations ``rho / (1 - rho) |a_j - a_j-1|`` is below ``tol`` times the running
maximum of ``|a|`` of its group (``q_a`` / ``q_e``; floor 1e-3): two sweeps per step on the
thesis sets, whose second brings the error to about ``rho`` times the first's (a single sweep
accepted at ``tol`` would make the open-loop direct model drift by 1e-9 rad over a cycle).  This is the implicit solution of :func:`~adeptsim.dynamics.ddm.direct_dynamics`
(whose block waveform relaxation stops when two sweeps agree within ``tol``), step by step.

Torques
-------
At node ``k`` the motors are asked ``tau_cmd = u_held + f_k`` and apply ``tau = clip(tau_cmd,
-tau_max, tau_max)``, where ``f`` is the given torque series (open loop: the torques; closed
loop: the feedforward, unless it is held with the feedback) and ``u_held`` the controller's
command of the last servo instant, applied ``delay`` servo samples after it was computed
(zero-order hold).  At a servo node the controller samples the state of that node and the
node's acceleration is recomputed with the new torque (its right limit: the zero-length step of
:func:`~adeptsim.dynamics.integrators.newmark_ltv`), so the held torque is exactly piecewise
constant.  The controller (:class:`Servo`; gains from :mod:`adeptsim.control`) at servo sample
``j``::

    q_m = res round(q_a / res)                   encoder quantisation (res = 2 pi / counts)
    e = q_ref - q_m,  ed = (e_j - e_j-1) / T_s      (e_-1 = e_0 - T_s (qd_ref - qd_a) at t_0)
    I += T_s e                                   (not while the motor saturates in that sense)
    w = K_p e + K_d ed + K_i I                   2 x 2 gain matrices of the node
    u = w  or  M*_aa w (computed torque: the rigid reduced mass of the current configuration)
    u += f_k  if the feedforward is held with the feedback

Two implementations of the same stepping: the compiled ``_engine.direct_step`` (used when
built) and :func:`_step_numpy` (the reference, one configuration at a time through
:func:`~adeptsim.dynamics.closed_loop.reduced_dynamics`); ``tests/test_control_engine.py``
compares them.  A run that diverges (non-finite state, ``|q_a - q_ref| > max_error``,
``|q_e| > max_deflection``, loop closure lost) stops there and says so in ``status``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adeptsim.dynamics.closed_loop import _link_table, reduced_dynamics
from adeptsim.dynamics.closure import solve_passive
from adeptsim.dynamics.integrators import BETA, GAMMA
from adeptsim.errors import InputError
from adeptsim.model.mechanism import DEFAULT_SINGULAR_TOL, N_A, Mechanism

try:
    from adeptsim.dynamics import _engine
except ImportError:  # pragma: no cover - depends on the build
    _engine = None
if _engine is not None and not hasattr(_engine, "direct_step"):  # pragma: no cover - a stale build
    _engine = None

__all__ = ["Servo", "StepResult", "step_direct", "STATUS", "ENGINE"]

#: ``"c"`` when the compiled stepping is in use, else ``"numpy"``.
ENGINE = "c" if _engine is not None else "numpy"

#: Status of a run by the engine's code.
STATUS = ("complete", "singular", "closure", "no_convergence", "diverged", "singular_matrix")

_CLOSURE_TOL = 1e-13
_CLOSURE_ITER = 30
_SCALE_FLOOR = 1e-3


@dataclass(frozen=True)
class Servo:
    """The sampled joint controller as the stepping reads it (module docstring).

    servo : ``(n,)`` bool, the servo nodes (one per servo instant).
    q_ref, qd_ref : ``(n, 2)`` joint reference [rad, rad/s].
    gains : ``(n, 3, 2, 2)`` ``K_p`` [N m/rad], ``K_d`` [N m s/rad], ``K_i`` [N m/(rad s)] at each
        node (per unit rigid reduced mass when ``computed_torque``: [1/s^2], [1/s], [1/s^3]).
    period : servo period ``T_s`` [s]; delay : samples between computing and applying a command.
    resolution : encoder step [rad] (0: exact angles).
    computed_torque, hold_feedforward : see the module docstring.
    integrator : ``(2,)`` initial integrator state [rad s].
    """

    servo: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    gains: np.ndarray
    period: float
    delay: int = 0
    resolution: float = 0.0
    computed_torque: bool = False
    hold_feedforward: bool = True
    integrator: tuple = (0.0, 0.0)


@dataclass(frozen=True)
class StepResult:
    """Result of :func:`step_direct` on the nodes ``0 .. k_last`` (time along axis 0).

    t : ``(m,)``; q_a, qd_a, qdd_a : ``(m, 2)``; q_e, qd_e, qdd_e : ``(m, n_e)``;
    q_p : ``(m, 8)`` rigid passive coordinates of ``q_a``; tau_cmd, tau : ``(m, 2)`` torque asked
    of and applied by the motors (right limits at the servo nodes) [N m]; sweeps : ``(m,)``
    fixed-point sweeps per step; status : one of :data:`STATUS`; k_last : last node computed.
    """

    t: np.ndarray
    q_a: np.ndarray
    qd_a: np.ndarray
    qdd_a: np.ndarray
    q_e: np.ndarray
    qd_e: np.ndarray
    qdd_e: np.ndarray
    q_p: np.ndarray
    tau_cmd: np.ndarray
    tau: np.ndarray
    sweeps: np.ndarray
    status: str
    k_last: int

    @property
    def complete(self) -> bool:
        return self.status == "complete"


def _open_servo(n):
    z = np.zeros((n, 2))
    return Servo(servo=np.zeros(n, dtype=bool), q_ref=z, qd_ref=z, gains=np.zeros((n, 3, 2, 2)), period=1.0,
                 hold_feedforward=False)


def step_direct(
    mech: Mechanism, t, forcing, state0, *, payload: float, gravity, damping=None, servo: Servo | None = None,
    max_torque=None, rotor_inertia=None, tol: float = 1e-9, max_iter: int = 20, max_error: float = np.inf,
    max_deflection: float = np.inf, engine: str | None = None,
) -> StepResult:
    """Step eq. (2.46) over the nodes ``t`` (module docstring).

    Parameters
    ----------
    mech:
        The mechanism (:func:`~adeptsim.model.mechanism.build_mechanism`).
    t ``(n,)`` [s]:
        Non-decreasing nodes (a repeated time is a zero-length step).
    forcing ``(n, 2)`` [N m]:
        Torque series at the nodes (linear between them): the torques of an open-loop run, the
        feedforward of a closed-loop one.
    state0:
        ``(q_a (2,), qd_a (2,), q_e (n_e,), qd_e (n_e,))`` at ``t[0]``.
    payload, gravity:
        Payload [kg] and gravitational acceleration ``(2,)`` [m/s^2] or ``None``.
    damping:
        ``(n_e, n_e)`` damping matrix ``C_d`` or ``None``.
    servo:
        The sampled controller, or ``None`` (open loop).
    max_torque ``(2,)`` [N m]:
        Torque limits of the motors (``None``: none).
    rotor_inertia ``(2,)`` [kg m^2]:
        Rotor inertia of the motors (``None``: 0).
    tol, max_iter:
        Tolerance and sweep limit of the per-step fixed point.
    max_error [rad], max_deflection [m]:
        Divergence limits on ``|q_a - q_ref|`` and ``|q_e|``.
    engine:
        ``"c"`` or ``"numpy"`` (default: :data:`ENGINE`).
    """
    ta = np.asarray(t, dtype=float).ravel()
    n, ne = ta.size, mech.n_e
    ni = N_A + ne
    F = np.ascontiguousarray(forcing, dtype=float)
    if F.shape != (n, 2):
        raise InputError("forcing", f"expected shape ({n}, 2), got {F.shape}")
    if n < 1 or np.any(np.diff(ta) < 0):
        raise InputError("t", "time nodes must be non-decreasing")
    try:
        qa0, qda0, qe0, qde0 = (np.asarray(s, dtype=float).ravel() for s in state0)
    except (TypeError, ValueError):
        raise InputError("state0", "expected (q_a, qd_a, q_e, qd_e)") from None
    if (qa0.size, qda0.size, qe0.size, qde0.size) != (2, 2, ne, ne) or not all(
            np.all(np.isfinite(v)) for v in (qa0, qda0, qe0, qde0)):
        raise InputError("state0", f"expected finite q_a (2,), qd_a (2,), q_e ({ne},), qd_e ({ne},)")
    sv = servo if servo is not None else _open_servo(n)
    tmax = np.full(2, np.inf) if max_torque is None else np.asarray(max_torque, dtype=float).reshape(2)
    if not np.all(tmax > 0):
        raise InputError("max_torque", f"must be > 0 N m, got {tmax.tolist()}")
    jr = np.zeros(2) if rotor_inertia is None else np.asarray(rotor_inertia, dtype=float).reshape(2)
    if not np.all(np.isfinite(jr)) or np.any(jr < 0):
        raise InputError("rotor_inertia", f"must be >= 0 kg m^2, got {jr.tolist()}")
    K = np.ascontiguousarray(mech.stiffness, dtype=float)
    C = np.zeros((ne, ne)) if damping is None else np.ascontiguousarray(damping, dtype=float)
    g = (0.0, 0.0) if gravity is None else tuple(float(x) for x in np.asarray(gravity, dtype=float))
    eng = engine or ENGINE
    if eng == "c" and _engine is None:
        raise InputError("engine", "the compiled engine is not built")
    from adeptsim.dynamics.closure import rigid_passive

    qp0 = rigid_passive(mech.robot, qa0[None, :])[0]
    ref = np.ascontiguousarray(np.concatenate([sv.q_ref, sv.qd_ref], axis=1), dtype=float)
    gains = np.ascontiguousarray(np.asarray(sv.gains, dtype=float).reshape(n, 12))
    flags = np.asarray(sv.servo, dtype=bool).ravel()
    if ref.shape != (n, 4) or flags.size != n:
        raise InputError("servo", f"reference and servo nodes must have {n} rows")
    res_q = float(sv.resolution)
    args = dict(h=np.diff(ta), F=F, ref=ref, gains=gains, flags=flags, K=K, C=C, tmax=tmax, tol=float(tol),
                max_iter=int(max_iter), emax=float(max_error), qemax=float(max_deflection), jr=jr)
    z = np.zeros((n, 3 * ni))
    z[0, :N_A], z[0, ni:ni + N_A], z[0, N_A:ni], z[0, ni + N_A:2 * ni] = qa0, qda0, qe0, qde0
    QP = np.zeros((n, 8))
    QP[0] = qp0
    TAU = np.zeros((n, 4))
    its = np.zeros(n, dtype=np.int64)
    if eng == "c":
        li, ld = _link_table(mech)
        dpar = np.array([mech.robot.base_offset, float(payload), g[0], g[1], DEFAULT_SINGULAR_TOL,
                         float(gravity is not None), BETA, GAMMA, float(tol), float(sv.period), res_q, tmax[0], tmax[1],
                         float(max_error), float(max_deflection), _CLOSURE_TOL, *map(float, sv.integrator), jr[0], jr[1]])
        sym = int(_symmetric(K) and _symmetric(C))     # Cholesky (the lower triangle), else LU
        ipar = np.array([ne, int(max_iter), int(sv.delay), int(sv.computed_torque), int(sv.hold_feedforward),
                         _CLOSURE_ITER, sym, int(not np.any(C))], dtype=np.int64)
        k_last, code = _engine.direct_step(np.ascontiguousarray(args["h"]), F, ref, gains,
                                           np.ascontiguousarray(flags, dtype=np.int64), K, C, li, ld, dpar, ipar,
                                           z, QP, TAU, its)
    else:
        k_last, code = _step_numpy(mech, sv, z, QP, TAU, its, payload=float(payload),
                                   gravity=None if gravity is None else np.asarray(g), **args)
    m = k_last + 1
    z = z[:m]
    return StepResult(t=ta[:m].copy(), q_a=z[:, :N_A].copy(), qd_a=z[:, ni:ni + N_A].copy(),
                      qdd_a=z[:, 2 * ni:2 * ni + N_A].copy(), q_e=z[:, N_A:ni].copy(), qd_e=z[:, ni + N_A:2 * ni].copy(),
                      qdd_e=z[:, 2 * ni + N_A:].copy(), q_p=QP[:m].copy(), tau_cmd=TAU[:m, :2].copy(),
                      tau=TAU[:m, 2:].copy(), sweeps=its[:m].copy(), status=STATUS[code], k_last=int(k_last))


def _symmetric(A) -> bool:
    """Symmetric to rounding (the assembled stiffness is, to 1e-17 of its largest entry)."""
    return bool(np.all(np.abs(A - A.T) <= 1e-12 * max(float(np.max(np.abs(A), initial=0.0)), 1e-300)))


class _Closure(Exception):
    def __init__(self, code):
        self.code = code


def _terms(mech, qa, qda, qp, payload, gravity, jr):
    """``M*``, ``H*`` of the undeformed mechanism at one configuration and its rigid passive
    coordinates (Newton from ``qp``)."""
    from adeptsim.errors import ClosureError, ReachError

    try:
        qp = solve_passive(mech, qa[None, :], np.zeros((1, mech.n_e)), qp[None, :], tol=_CLOSURE_TOL,
                           max_iter=_CLOSURE_ITER)
        red = reduced_dynamics(mech, qa[None, :], None, qp, qda[None, :], payload=payload, gravity=gravity,
                               closure_terms=False)
    except ClosureError:
        raise _Closure(2) from None
    except ReachError:
        raise _Closure(1) from None
    M = red.M[0].copy()
    M[0, 0] += jr[0]
    M[1, 1] += jr[1]
    return M, red.H[0], qp[0]


class _Ctl:
    """The controller of the module docstring (numpy reference of ``servo_update``)."""

    def __init__(self, sv: Servo):
        self.sv = sv
        self.first = True
        self.e_prev = np.zeros(2)
        self.integ = np.array(sv.integrator, dtype=float)
        self.sat = np.zeros(2)

    def update(self, q, qd, ref, gn, ff, M):
        sv = self.sv
        res = float(sv.resolution)
        qm = res * np.rint(q / res) if res > 0 else q.copy()
        e = ref[:2] - qm
        ep = e - sv.period * (ref[2:] - qd) if self.first else self.e_prev
        ed = (e - ep) / sv.period
        kp, kd, ki = gn[0:4].reshape(2, 2), gn[4:8].reshape(2, 2), gn[8:12].reshape(2, 2)
        push = ki @ e
        upd = ~((self.sat != 0) & (push * self.sat > 0))
        self.integ = np.where(upd, self.integ + sv.period * e, self.integ)
        w = kp @ e + kd @ ed + ki @ self.integ
        u = M[:2, :2] @ w if sv.computed_torque else w
        if sv.hold_feedforward:
            u = u + ff
        self.e_prev = e
        self.first = False
        return u


def _step_numpy(mech, sv, z, QP, TAU, its, *, h, F, ref, gains, flags, K, C, tmax, tol, max_iter, emax, qemax,
                payload, gravity, jr):
    """The stepping of ``_engine.direct_step`` in numpy, one configuration at a time (reference)."""
    n, ne = F.shape[0], mech.n_e
    ni = N_A + ne
    czero = not np.any(C)
    ctl = _Ctl(sv)
    held = np.zeros(2)
    queue: list = []
    delay = int(sv.delay)

    def torque_at(k):
        c = held + (0.0 if sv.hold_feedforward else F[k])
        TAU[k, :2] = c
        TAU[k, 2:] = np.clip(c, -tmax, tmax)
        ctl.sat = np.where(c > tmax, 1.0, np.where(c < -tmax, -1.0, 0.0))

    def sample(k, x, v, M):
        nonlocal held
        u = ctl.update(x[:2], v[:2], ref[k], gains[k], F[k], M)
        if not queue:
            queue.extend([u] * (delay + 1))
        queue.append(u)
        queue.pop(0)
        held = queue[0].copy()

    def elastic(xe, ve):
        return K @ xe + (0.0 if czero else C @ ve)

    x0, v0 = z[0, :ni].copy(), z[0, ni:2 * ni].copy()
    try:
        M, H, qp = _terms(mech, x0[:2], v0[:2], QP[0], payload, gravity, jr)
    except _Closure as exc:
        return 0, exc.code
    QP[0] = qp
    if flags[0]:
        sample(0, x0, v0, M)
    torque_at(0)
    rhs = -H.copy()
    rhs[:2] += TAU[0, 2:]
    rhs[2:] -= elastic(x0[2:], v0[2:])
    z[0, 2 * ni:] = np.linalg.solve(M, rhs)
    scale = np.maximum([_SCALE_FLOOR, _SCALE_FLOOR], [np.max(np.abs(z[0, 2 * ni:2 * ni + 2])),
                                                     np.max(np.abs(z[0, 2 * ni + 2:]), initial=0.0)])
    k_last = 0
    for k in range(n - 1):
        hk = h[k]
        cx, cv = BETA * hk * hk, GAMMA * hk
        x, v, a = z[k, :ni], z[k, ni:2 * ni], z[k, 2 * ni:]
        torque_at(k + 1)
        xp = x + hk * v + hk * hk * (0.5 - BETA) * a
        vp = v + hk * (1.0 - GAMMA) * a
        hprev = h[k - 1] if k > 0 else 0.0
        ap = a + (a - z[k - 1, 2 * ni:]) * (hk / hprev) if (hprev > 0 and hk > 0) else a.copy()
        fe = elastic(xp[2:], vp[2:])
        qpw = QP[k].copy()
        dprev = 0.0
        conv = False
        it = 0
        for it in range(1, max_iter + 1):
            try:
                M, H, qpw = _terms(mech, xp[:2] + cx * ap[:2], vp[:2] + cv * ap[:2], qpw, payload, gravity, jr)
            except _Closure as exc:
                its[k + 1] = it
                return k_last, exc.code
            S = M.copy()
            S[2:, 2:] += cx * K + (0.0 if czero else cv * C)
            rhs = -H.copy()
            rhs[:2] += TAU[k + 1, 2:]
            rhs[2:] -= fe
            try:
                if it == 1:
                    S1 = S
                    anew = np.linalg.solve(S, rhs)
                else:                  # a refinement step with the first sweep's matrix
                    anew = ap + np.linalg.solve(S1, rhs - S @ ap)
            except np.linalg.LinAlgError:
                its[k + 1] = it
                return k_last, 5
            da = np.max(np.abs(anew[:2] - ap[:2]))
            de = np.max(np.abs(anew[2:] - ap[2:]), initial=0.0)
            if hk == 0.0:
                conv = True
                break
            if it > 1:
                rho = da / dprev if dprev > 0 else 0.0
                fac = rho / (1.0 - rho) if rho < 0.5 else 1e300
                ok_a = da <= 1e-3 * tol * scale[0] or fac * da <= tol * scale[0]
                ok_e = de <= 1e-3 * tol * scale[1] or fac * de <= tol * scale[1]
                if ok_a and ok_e:
                    conv = True
                    break
            dprev = da
            ap = anew
        its[k + 1] = min(it, max_iter)
        if not conv:
            return k_last, 3
        z[k + 1, 2 * ni:] = anew
        z[k + 1, :ni] = xp + cx * anew
        z[k + 1, ni:2 * ni] = vp + cv * anew
        QP[k + 1] = qpw
        k_last = k + 1
        x1 = z[k + 1]
        if (not np.all(np.isfinite(x1)) or not np.all(np.abs(x1[:2] - ref[k + 1, :2]) <= emax)
                or not np.all(np.abs(x1[2:ni]) <= qemax)):
            return k_last, 4
        if flags[k + 1]:
            t_old = TAU[k + 1, 2:].copy()
            sample(k + 1, x1[:ni], x1[ni:2 * ni], M)
            torque_at(k + 1)
            dt = TAU[k + 1, 2:] - t_old
            if np.any(dt != 0):
                r = np.zeros(ni)
                r[:2] = dt
                z[k + 1, 2 * ni:] += np.linalg.solve(M, r)
        a1 = z[k + 1, 2 * ni:]
        scale = np.maximum(scale, [np.max(np.abs(a1[:2])), np.max(np.abs(a1[2:]), initial=0.0)])
    return k_last, 0
