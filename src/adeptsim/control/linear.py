"""Linear analysis of the sampled joint loop at a pose, with python-control.

Plant
-----
The direct model (eq. 2.46) linearised about static equilibrium at the actuated angles ``q_a``
(``qd = 0``; the linearised formulation, in which ``M*``, ``H*`` depend on ``q_a`` only)::

    (M* + blockdiag(J_r, 0)) dqdd + C_d dqd + (blockdiag(0, K) + dH*/dq_a) dq = (dtau, 0)

``M*`` of eq. 2.44 at rest, ``dH*/dq_a`` the gravity stiffness (central differences of ``H*`` at
rest), ``C_d`` the modal damping of the case damping ratio at this pose
(:func:`~adeptsim.dynamics.idm.modal_damping`) and ``J_r`` the rotor inertia.  The elastic
coordinates are expressed in the modes of the modal model (locked actuators, eq. 2.98,
:func:`~adeptsim.model.modal.mode_shapes`), all of them or the lowest ``n_modes``:
``q_e = Phi eta``.  Outputs: the joint angles and the end-effector position ``dX = J_x dq_i``
(the ``(x, y)`` rows of the closure Jacobian, eq. 2.96).

Controller and loop
-------------------
The controller of :mod:`adeptsim.dynamics.stepping` without the encoder quantisation, at the
servo period ``T_s``: ``u_j = K_p e_j + K_d (e_j - e_j-1) / T_s + K_i T_s sum_i<=j e_i`` (the
gain matrices of :mod:`~adeptsim.control.controllers` at the pose; computed torque: multiplied by
``M*_aa + J_r`` of the pose), applied ``delay`` samples later and held: the plant is discretised
with a zero-order hold (exact), the delay is ``z^-d``.  Loop gains are broken at one motor's
input with the other loop closed (loop at a time), ``L_i``; gain and phase margins per motor
from :func:`control.stability_margins` (with lightly damped modes a loop can cross 0 dB at a
resonance, or cross -180 degrees at low frequency with a large gain, conditionally stable: the
margins are the classical ones of ``L_i``, the verdict is the poles'); closed-loop poles of the whole sampled loop (both motors,
all modes) and stability ``max |z| < 1``; step responses of the joint angles and the end
effector to a step of one motor's reference.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from adeptsim.control.controllers import Controller
from adeptsim.control.gains import joint_inertia
from adeptsim.control.loop import ServoLoop
from adeptsim.dynamics import idm
from adeptsim.dynamics.closed_loop import reduced_dynamics
from adeptsim.dynamics.closure import rigid_passive
from adeptsim.errors import InputError
from adeptsim.model import mechanism as mm
from adeptsim.model import modal

__all__ = ["Plant", "LoopAnalysis", "plant", "analyse", "analyse_poses"]


def _control():
    try:
        import control
    except ImportError:  # pragma: no cover - a dependency
        raise InputError("control", "the linear analysis needs python-control (pip install control)") from None
    return control


@dataclass(frozen=True)
class Plant:
    """The linearised plant at a pose (module docstring).

    q_a : ``(2,)`` pose [rad]; X : ``(2,)`` its end-effector point [m];
    M, C, K : reduced ``(2 + k, 2 + k)`` matrices in ``(q_a, eta)``; B : ``(2 + k, 2)`` torque input;
    Cq, Cx : ``(2, 2 + k)`` outputs ``q_a`` and ``X`` from ``(q_a, eta)``;
    frequencies_hz : ``(k,)`` locked-actuator frequencies of the modes kept;
    system : continuous :class:`control.StateSpace`, inputs ``tau`` (2), outputs ``(q_a, X)`` (4);
    joint_inertia : ``(2, 2)`` ``M*_aa + J_r`` [kg m^2].
    """

    q_a: np.ndarray
    X: np.ndarray
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B: np.ndarray
    Cq: np.ndarray
    Cx: np.ndarray
    frequencies_hz: np.ndarray
    system: object
    joint_inertia: np.ndarray


def plant(robot, q_a, *, payload: float, gravity=(0.0, 9.81), damping_ratio: float = 0.0, damping=None,
          rotor_inertia=None, n_modes: int | None = None, step: float = 1e-6) -> Plant:
    """The linearised plant at the actuated angles ``q_a (2,)`` [rad] (module docstring).

    ``damping``: an explicit ``(n_e, n_e)`` damping matrix instead of ``damping_ratio`` at this
    pose; ``step``: the angle increment of the gravity stiffness [rad]."""
    ctl = _control()
    qa = np.asarray(q_a, dtype=float).reshape(1, 2)
    m = float(payload)
    g = None if gravity is None else np.asarray(gravity, dtype=float)
    mech = mm.build_mechanism(robot)
    ne = mech.n_e
    qp = rigid_passive(robot, qa)
    red = reduced_dynamics(mech, qa, None, qp, np.zeros((1, 2)), payload=m, gravity=g)
    M = red.M[0].copy()
    jr = np.zeros(2) if rotor_inertia is None else np.asarray(rotor_inertia, dtype=float).reshape(2)
    M[:2, :2] += np.diag(jr)
    Jx = red.J[0, 6:8, :]
    X = qp[0, 6:8].copy()
    Kf = np.zeros_like(M)
    Kf[2:, 2:] = np.asarray(mech.stiffness)
    if g is not None:   # gravity stiffness dH*/dq_a at rest
        for k in range(2):
            d = np.zeros((2, 2))
            d[:, k] = (step, -step)
            qs = qa + d
            rs = reduced_dynamics(mech, qs, None, rigid_passive(robot, qs, np.repeat(qp, 2, axis=0)), np.zeros((2, 2)),
                                  payload=m, gravity=g, closure_terms=False)
            Kf[:, k] += (rs.H[0] - rs.H[1]) / (2 * step)
    Cd = (idm.modal_damping(mech, red.M[0, 2:, 2:], damping_ratio) if damping is None
          else np.asarray(damping, dtype=float))
    Cf = np.zeros_like(M)
    Cf[2:, 2:] = Cd
    # the elastic coordinates in the modes of the modal model (locked actuators, eq. 2.98)
    ms = modal.mode_shapes(robot, X, payload=m, n=n_modes)
    Phi = np.asarray(ms.shapes)                    # (n_e, k), Phi^T M_freq Phi = I
    k = Phi.shape[1]
    T = np.zeros((2 + ne, 2 + k))
    T[:2, :2] = np.eye(2)
    T[2:, 2:] = Phi
    Mr, Cr, Kr = T.T @ M @ T, T.T @ Cf @ T, T.T @ Kf @ T
    B = T.T[:, :2].copy()                          # T^T (I, 0)^T
    Cq = T[:2].copy()
    Cx = Jx @ T
    n = 2 + k
    Minv = np.linalg.inv(Mr)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kr, -Minv @ Cr]])
    Bs = np.vstack([np.zeros((n, 2)), Minv @ B])
    Cs = np.vstack([np.hstack([Cq, np.zeros((2, n))]), np.hstack([Cx, np.zeros((2, n))])])
    sys = ctl.ss(A, Bs, Cs, np.zeros((4, 2)))
    return Plant(q_a=qa[0].copy(), X=X, M=Mr, C=Cr, K=Kr, B=B, Cq=Cq, Cx=Cx,
                 frequencies_hz=np.asarray(ms.frequencies, dtype=float), system=sys, joint_inertia=M[:2, :2].copy())


def _controller_ss(ctl, kp, kd, ki, T, delay):
    """The discrete controller ``e -> u`` (module docstring) with its delay line."""
    I2 = np.eye(2)
    # states (e_prev, integral), each only if its gain is used:
    # u = (kp + kd/T + ki T) e + (-kd/T) e_prev + ki I_prev
    blocks = [(np.zeros((2, 2)), I2, -kd / T)] if np.any(kd) else []
    if np.any(ki):
        blocks.append((I2, T * I2, ki))
    D = kp + kd / T + ki * T
    if blocks:
        A = scipy.linalg.block_diag(*[b[0] for b in blocks])
        B = np.vstack([b[1] for b in blocks])
        C = np.hstack([b[2] for b in blocks])
        c = ctl.ss(A, B, C, D, T)
    else:
        c = ctl.ss([], [], [], D, T)
    if delay:
        nd = 2 * delay
        Ad = np.zeros((nd, nd))
        Ad[2:, :-2] = np.eye(nd - 2)
        Bd = np.zeros((nd, 2))
        Bd[:2] = I2
        Cd = np.zeros((2, nd))
        Cd[:, -2:] = I2
        c = ctl.ss(Ad, Bd, Cd, np.zeros((2, 2)), T) * c
    return c


@dataclass(frozen=True)
class LoopAnalysis:
    """Result of :func:`analyse` at one pose (module docstring).

    plant : :class:`Plant`; rate_hz, delay; gains : ``(3, 2, 2)`` ``K_p, K_d, K_i`` applied
    (computed torque: multiplied by the joint inertia); controller, plant_d : discrete systems
    (``e -> u`` with the delay; ``tau -> (q_a, X)``); open_loop : the loop broken at both motors'
    inputs, ``u -> controller output`` (2 x 2); loop : per motor the loop gain ``L_i`` (discrete); gain_margin_db, phase_margin_deg,
    gain_crossover_hz, phase_crossover_hz : ``(2,)`` per motor (``inf`` where a loop has no
    crossover); stability_margin : ``(2,)`` the least distance of ``L_i`` to -1 (``1 / max |S|``);
    closed_loop : discrete system ``q_ref (2) -> (q_a, X) (4)``; poles : its poles
    ``z``; pole_hz, pole_damping : their continuous equivalents ``s = ln z / T_s``;
    stable : ``max |z| < 1``; spectral_radius : ``max |z|``.
    """

    plant: Plant
    rate_hz: float
    delay: int
    gains: np.ndarray
    controller: object
    plant_d: object
    open_loop: object
    loop: list
    gain_margin_db: np.ndarray
    phase_margin_deg: np.ndarray
    gain_crossover_hz: np.ndarray
    phase_crossover_hz: np.ndarray
    stability_margin: np.ndarray
    closed_loop: object
    poles: np.ndarray
    pole_hz: np.ndarray
    pole_damping: np.ndarray
    stable: bool
    spectral_radius: float
    info: dict = field(default_factory=dict)

    def step(self, motor: int, n_samples: int, amplitude: float = 1.0, start: int = 0):
        """Response to a step of ``amplitude`` [rad] of motor ``motor``'s reference from sample
        ``start``: times ``(n,)`` [s], joint angles ``(n, 2)`` [rad] and end-effector motion
        ``(n, 2)`` [m], deviations from the pose, at the servo instants."""
        ctl = _control()
        if motor not in (0, 1):
            raise InputError("motor", f"motor = {motor!r}; allowed: 0 (left), 1 (right)")
        T = 1.0 / self.rate_hz
        t = np.arange(int(n_samples)) * T
        u = np.zeros((2, t.size))
        u[motor, int(start):] = amplitude
        out = ctl.forced_response(self.closed_loop, T=t, U=u)
        y = np.asarray(out.outputs)
        return t, y[:2].T.copy(), y[2:4].T.copy()


def analyse(robot, q_a, controller: Controller, loop: ServoLoop, *, payload: float, gravity=(0.0, 9.81),
            damping_ratio: float = 0.0, damping=None, n_modes: int | None = None, gains=None) -> LoopAnalysis:
    """The sampled loop at the actuated angles ``q_a (2,)`` [rad] (module docstring).

    The controller's gains are designed at its ``pose`` if it has one, else at this pose (what
    :func:`~adeptsim.control.track.track` uses at the pick pose, or along the path when
    scheduled); ``gains``: explicit ``(3, 2, 2)`` gain matrices instead."""
    ctl = _control()
    P = plant(robot, q_a, payload=payload, gravity=gravity, damping_ratio=damping_ratio, damping=damping,
              rotor_inertia=loop.rotor, n_modes=n_modes)
    T = loop.period
    if gains is None:
        design = P.q_a if controller.pose is None else np.asarray(controller.pose, dtype=float).reshape(2)
        inertia = joint_inertia(robot, design[None, :], payload=payload) + np.diag(loop.rotor)[None]
        G = controller.gains(inertia)[0]
    else:
        G = np.asarray(gains, dtype=float).reshape(3, 2, 2)
    if controller.computed_torque:
        G = np.einsum("ij,kjl->kil", P.joint_inertia, G)
    K = _controller_ss(ctl, G[0], G[1], G[2], T, int(loop.delay))
    Pd = ctl.sample_system(P.system, T, method="zoh")
    Pq = Pd[0:2, :]
    Lmimo = K * Pq                                  # u -> controller output (negative feedback)
    gm, pm, wg, wp, sm = (np.full(2, np.inf) for _ in range(5))
    loops = []
    for i in range(2):
        j = 1 - i
        F = np.zeros((2, 2))
        F[j, j] = 1.0
        Li = ctl.feedback(Lmimo, F)[i, i]
        loops.append(Li)
        with warnings.catch_warnings():      # python-control warns about crossings it cannot refine
            warnings.simplefilter("ignore")
            g_, p_, s_, wpc, wgc, _ = ctl.stability_margins(Li)
        gm[i] = 20.0 * np.log10(g_) if np.isfinite(g_) and g_ > 0 else np.inf
        pm[i] = p_ if np.isfinite(p_) else np.inf
        sm[i] = s_
        wp[i], wg[i] = wpc / (2 * np.pi), wgc / (2 * np.pi)
    H = np.hstack([np.eye(2), np.zeros((2, 2))])
    CL = ctl.feedback(Pd * K, H)
    z = np.asarray(CL.poles(), dtype=complex)
    s = np.log(z.astype(complex)) / T
    hz = np.abs(s) / (2 * np.pi)
    zeta = np.where(np.abs(s) > 0, -s.real / np.maximum(np.abs(s), 1e-300), 1.0)
    rho = float(np.max(np.abs(z))) if z.size else 0.0
    return LoopAnalysis(plant=P, rate_hz=float(loop.rate_hz), delay=int(loop.delay), gains=G, controller=K,
                        plant_d=Pd, open_loop=Lmimo, loop=loops, gain_margin_db=gm, phase_margin_deg=pm, gain_crossover_hz=wg,
                        phase_crossover_hz=wp, stability_margin=sm, closed_loop=CL, poles=z, pole_hz=hz, pole_damping=zeta,
                        stable=bool(rho < 1.0 - 1e-12), spectral_radius=rho,
                        info={"controller": controller.name, "n_modes": int(P.frequencies_hz.size)})


def analyse_poses(robot, poses, controller: Controller, loop: ServoLoop, **kw) -> list[LoopAnalysis]:
    """:func:`analyse` at each actuated pose of ``poses (m, 2)`` [rad] (e.g. samples of a path)."""
    q = np.atleast_2d(np.asarray(poses, dtype=float))
    return [analyse(robot, qk, controller, loop, **kw) for qk in q]
