"""Simulation of one Adept cycle with a perfect joint controller (chapter 4 of the thesis).

:func:`simulate_cycle` takes a sampled task-space trajectory (any object with ``t``,
``position``, ``velocity``, ``acceleration``, e.g. :func:`adeptsim.trajectory.sample_trajectory`)
and

1. extends it with a hold window: after ``t_f`` the end effector is held at the place point
   (the actuators hold still) for ``settle_time``;
2. builds the integration grid (see *Time grid* below) and the rigid inverse kinematics
   ``q_a(t)`` of the desired motion (:mod:`adeptsim.kinematics`, eqs. 2.58-2.85): the perfect
   controller of chapter 4;
3. starts from static equilibrium at the pick pose (``q_e`` deflected under gravity and the
   payload, at rest; :func:`~adeptsim.dynamics.idm.static_equilibrium`);
4. integrates the elastic coordinates with the inverse dynamic model (eq. 2.49) and computes
   the torques (eq. 2.50), :func:`~adeptsim.dynamics.idm.inverse_dynamics` (linearised LTV
   model by default, full nonlinear terms with ``nonlinear=True``);
5. computes the actual end-effector motion of the deformed mechanism
   (:func:`~adeptsim.dynamics.idm.end_effector_motion`) and its errors, and the metrics.

Time grid
---------
``dt=None`` means ``DEFAULT_DT``.  The trajectory samples are always grid nodes: if ``dt`` is
at least the sample spacing ``h_s``, every ``m = floor(dt / h_s)``-th sample is used (and the
last); otherwise each sample interval is cut into ``ceil(h_s / dt)`` equal steps and the
desired motion between samples is the quintic Hermite interpolant of the sampled position,
velocity and acceleration.  The hold window uses the same step; its length is rounded to a
whole number of steps.  ``DEFAULT_DT = 50 us`` (20 kHz, the case default sampling rate) is
converged: halving it changes the peak torque by < 0.1 %, the peak deflection by < 0.5 % and
the residual amplitude by < 1 % on the four thesis simulation sets
(``tests/test_dynamics.py``).  The thesis ran at 10 MHz.

Acceleration jumps (trapezoid and bang-bang laws, and the end of the cycle) are carried as
a repeated time node holding the left and the right limit
(:mod:`~adeptsim.dynamics.integrators`): the result arrays then contain that time twice.
:func:`adeptsim.trajectory.sample_trajectory` samples a breakpoint with the piece before it
(left limit); a jump at a sample ``k`` is recognised from the sampled velocity, whose
increment over ``[t_k, t_k+1]`` gives the right limit ``A_k+ = 2 (V_k+1 - V_k) / h - A_k+1``
(exact to O(h^2) for an acceleration that is smooth on each side).  It is taken as a jump if
``A_k+`` differs from ``A_k`` by more than ``JUMP_TOL`` of the peak acceleration and agrees with
``A_k+1`` (jump at the node, not inside the interval); a jump strictly inside an interval is
left to the scheme (smeared over one step).  The end of the cycle is always a jump to rest.

Metrics (``SimulationResult.metrics``; keys carry units for the JSON summary)
-----------------------------------------------------------------------------
Errors are actual minus desired, with the desired motion at rest at the place point after
``t_f``.  The *cycle* is ``0 <= t <= t_f`` (the node at ``t_f`` holds the left limit: the end
of the deceleration), the *settle window* ``t_f < t <= t_f + settle_time``.

``max_torque_nm``
    ``[max |tau_1|, max |tau_2|]`` over the whole simulation (cycle and hold) [N m]
    (Tables 4.4, 4.8, 4.10, 4.12).
``rms_accel_error_m_s2``
    Eq. 4.1, ``sqrt(mean_k |A_desired - A_actual|^2)`` over the nodes of the cycle, ``|.|`` the
    Euclidean norm of the planar error [m/s^2].
``max_deflection_m``
    ``max |q_e|`` over all elastic coordinates and the whole simulation [m] (the thesis's
    "maximum deflection in the elastic coordinates", a modal amplitude of a bending mode).
``max_position_error_m``
    ``max |X_actual - X_desired|`` over the whole simulation [m].
``terminal_position_error_m``, ``terminal_velocity_error_m_s``, ``terminal_accel_error_m_s2``
    ``(x, y)`` errors at ``t_f`` against the desired rest state at the place point (desired
    velocity and acceleration 0, as Tables 4.2/4.6 state), the acceleration being the left
    limit (the deceleration still acting; e.g. about -39 m/s^2 in y for the 1/8 trapezoid of
    set 1, Table 4.2: -41.7).
``residual_position_m``, ``residual_velocity_m_s``, ``residual_accel_m_s2``
    Max over the settle window of ``|X_actual - X_place|``, ``|V_actual|``, ``|A_actual|``
    (Tables 4.5, 4.9, 4.11, 4.13, "residual norms at end-effector end points").  The position
    norm includes the static sag under gravity and payload.
``static_offset_m``
    ``|X_static - X_place|``: the sag of the static equilibrium at the place point.
``residual_vibration_m``
    Max over the settle window of ``|X_actual - X_static|``: the vibration alone.
``settling_time_s``
    Time after ``t_f`` from which ``|X_actual - X_static|`` stays within ``settle_band`` up to
    the end of the simulation (the static sag is excluded: a perfect joint controller cannot
    remove it).  0 if it never leaves the band after ``t_f``; ``inf`` if it is outside the band
    at the end of the window (not settled within ``settle_time``); ``nan`` without a settle
    window.
``max_speed_m_s``, ``max_accel_m_s2``
    Peaks of ``|V_actual|`` and ``|A_actual|`` over the whole simulation (Tables 4.3, 4.7);
    ``max_speed_desired_m_s``, ``max_accel_desired_m_s2`` the same of the desired motion at the
    nodes.
``psd_peaks_hz``
    Frequencies of the peaks of the power spectral density of ``q_e`` (Welch,
    :func:`adeptsim.spectral.psd` at the default 2 Hz resolution, summed over the elastic
    coordinates, whole simulation, one node per time), found with
    :func:`scipy.signal.find_peaks` above ``PSD_FLOOR_HZ`` with a prominence of at least
    ``PSD_PROMINENCE`` of the largest PSD value there, highest first, at most ``PSD_MAX_PEAKS``
    (figures 4.7 and 4.14).
``n_steps``, ``dt_s``
    Number of time steps and the step [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from adeptsim import kinematics
from adeptsim.dynamics import idm
from adeptsim.errors import InputError, ReachError
from adeptsim.model import mechanism as mm
from adeptsim.robot import Robot
from adeptsim.spectral import psd

__all__ = [
    "SimulationResult",
    "simulate_cycle",
    "desired_motion",
    "DEFAULT_DT",
    "DEFAULT_SETTLE_TIME",
    "DEFAULT_SETTLE_BAND",
    "JUMP_TOL",
    "PSD_FLOOR_HZ",
    "PSD_PROMINENCE",
    "PSD_MAX_PEAKS",
    "SERIAL_MARGIN",
]

#: Default integration step [s] (converged, see the module docstring).
DEFAULT_DT = 5e-5
DEFAULT_SETTLE_TIME = 0.2
DEFAULT_SETTLE_BAND = 1e-5
#: Relative size (of the peak acceleration) of a jump recognised at a sample.
JUMP_TOL = 1e-2
#: PSD peak search: lowest frequency [Hz], relative prominence, number of peaks.
PSD_FLOOR_HZ = 20.0
PSD_PROMINENCE = 1e-3
PSD_MAX_PEAKS = 6
#: Smallest |sin| of a leg's link angle accepted along the trajectory (type I singularity).
SERIAL_MARGIN = 1e-4


@dataclass(frozen=True)
class SimulationResult:
    """Result of :func:`simulate_cycle`; time along axis 0 (a repeated time marks a jump).

    t : ``(n,)`` [s].
    q_a, qd_a, qdd_a : ``(n, 2)`` actuated coordinates [rad, rad/s, rad/s^2].
    q_e, qd_e, qdd_e : ``(n, n_e)`` elastic coordinates [m, m/s, m/s^2].
    q_p : ``(n, 8)`` passive coordinates of the deformed mechanism.
    tau : ``(n, 2)`` actuator torques [N m].
    X_desired, V_desired, A_desired, X_actual, V_actual, A_actual : ``(n, 2)``.
    position_error, velocity_error, accel_error : ``(n, 2)`` actual minus desired.
    X_static : ``(2,)`` static equilibrium of the end effector at the place point [m].
    cycle_time, settle_time : [s]; i_f : index of the node at ``t_f`` (left limit).
    uniform : ``(n,)`` bool, one node per time (for spectra).
    metrics : dict (module docstring).  info : formulation, step, jumps, iterations.
    """

    t: np.ndarray
    q_a: np.ndarray
    qd_a: np.ndarray
    qdd_a: np.ndarray
    q_e: np.ndarray
    qd_e: np.ndarray
    qdd_e: np.ndarray
    q_p: np.ndarray
    tau: np.ndarray
    X_desired: np.ndarray
    V_desired: np.ndarray
    A_desired: np.ndarray
    X_actual: np.ndarray
    V_actual: np.ndarray
    A_actual: np.ndarray
    position_error: np.ndarray
    velocity_error: np.ndarray
    accel_error: np.ndarray
    X_static: np.ndarray
    cycle_time: float
    settle_time: float
    i_f: int
    uniform: np.ndarray
    metrics: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def initial_state(self) -> dict:
        """``{q_a, qd_a, q_e, qd_e}`` at ``t[0]``, for :func:`~adeptsim.dynamics.ddm.direct_dynamics`."""
        return {"q_a": self.q_a[0].copy(), "qd_a": self.qd_a[0].copy(),
                "q_e": self.q_e[0].copy(), "qd_e": self.qd_e[0].copy()}


# ----------------------------------------------------------------------------- desired motion
_HERMITE = np.array([  # quintic Hermite basis, coefficients of u^0..u^5
    [1, 0, 0, -10, 15, -6],      # p0
    [0, 1, 0, -6, 8, -3],        # h v0
    [0, 0, 0.5, -1.5, 1.5, -0.5],  # h^2 a0
    [0, 0, 0, 10, -15, 6],       # p1
    [0, 0, 0, -4, 7, -3],        # h v1
    [0, 0, 0, 0.5, -1, 0.5],     # h^2 a1
], dtype=float)


def _hermite(u, h, p0, v0, a0, p1, v1, a1):
    """Quintic Hermite interpolant at ``u`` in [0, 1] (arrays (n,), values (n, 2))."""
    pw = np.stack([u**k for k in range(6)], axis=1)                               # (n, 6)
    dpw = np.stack([k * u ** max(k - 1, 0) for k in range(6)], axis=1)
    ddpw = np.stack([k * (k - 1) * u ** max(k - 2, 0) for k in range(6)], axis=1)
    hh = h[:, None]
    coef = np.stack([p0, hh * v0, hh**2 * a0, p1, hh * v1, hh**2 * a1], axis=1)   # (n, 6, 2)
    out = []
    for w in (pw, dpw, ddpw):
        out.append(np.einsum("nk,bk,nbd->nd", w, _HERMITE, coef))
    return out[0], out[1] / hh, out[2] / hh**2


def _traj_arrays(traj) -> tuple[np.ndarray, ...]:
    try:
        t = np.asarray(traj.t, dtype=float).ravel()
        X = np.asarray(traj.position, dtype=float)
        V = np.asarray(traj.velocity, dtype=float)
        A = np.asarray(traj.acceleration, dtype=float)
    except AttributeError as exc:
        raise InputError("trajectory", f"needs t, position, velocity and acceleration ({exc})") from None
    n = t.shape[0]
    for name, arr in (("position", X), ("velocity", V), ("acceleration", A)):
        if arr.shape != (n, 2):
            raise InputError("trajectory", f"{name} has shape {arr.shape}, expected ({n}, 2)")
        if not np.all(np.isfinite(arr)):
            raise InputError("trajectory", f"{name} is not finite")
    if n < 2 or not np.all(np.diff(t) > 0):
        raise InputError("trajectory", "needs at least 2 samples at increasing times")
    return t, X, V, A


def _one_sided(t, V, A):
    """Left and right acceleration limits at the samples (module docstring, *Time grid*).

    On ``[t_k, t_k+1]`` the trapezoid rule misses the velocity increment by
    ``m = V_k+1 - V_k - h (A_k + A_k+1) / 2``; for an acceleration that jumps by ``D`` at
    ``t_k + phi h`` (smooth on either side) ``2 m / h = D (1 - 2 phi)``.  Where ``|2 m / h|``
    exceeds ``JUMP_TOL`` of the peak acceleration the jump is moved to the nearer node: the
    right limit at ``t_k`` becomes ``A_k + 2 m / h`` (``phi < 1/2``) or the left limit at
    ``t_k+1`` becomes ``A_k+1 + 2 m / h`` (``phi > 1/2``).  Either way the trapezoid rule then
    reproduces the sampled velocity increment exactly, and for a jump at a node (the thesis
    cases, where a breakpoint is sampled with the piece before it) the limit is exact to O(h^2).
    """
    Am, Ap = A.copy(), A.copy()
    peak = max(float(np.max(np.linalg.norm(A, axis=1))), 1e-300)
    h = np.diff(t)[:, None]
    delta = 2.0 * (V[1:] - V[:-1]) / h - (A[1:] + A[:-1])
    big = np.linalg.norm(delta, axis=1) > JUMP_TOL * peak
    jumps = []
    for k in np.flatnonzero(big):
        d = A[k + 1] - A[k]
        if float(delta[k] @ d) >= 0.0:
            Ap[k] = A[k] + delta[k]
            jumps.append(int(k))
        else:
            Am[k + 1] = A[k + 1] + delta[k]
            jumps.append(int(k) + 1)
    return Am, Ap, sorted(set(jumps))


def desired_motion(traj, *, settle_time: float = DEFAULT_SETTLE_TIME, dt: float | None = None) -> dict:
    """Desired motion on the integration grid (module docstring, *Time grid*).

    Returns a dict with ``t (n,)``, ``X``, ``V``, ``A`` ``(n, 2)``, ``i_f`` (node of ``t_f``,
    left limit), ``h`` (step [s]), ``jump_times`` and ``uniform`` (bool mask, one node per time).
    """
    ts, Xs, Vs, As = _traj_arrays(traj)
    step = _finite(DEFAULT_DT if dt is None else dt, "simulation.dt", "dt", "s", "a positive time step is required")
    settle = float(settle_time)
    if not (settle >= 0 and math.isfinite(settle)):
        raise InputError("simulation.settle_time", f"settle_time = {settle_time!r} s; must be >= 0")
    peakV = max(float(np.max(np.linalg.norm(Vs, axis=1))), 1e-300)
    if np.linalg.norm(Vs[-1]) > 1e-6 * peakV:
        raise InputError("trajectory", f"does not end at rest (|V(t_f)| = {np.linalg.norm(Vs[-1]):.3g} m/s)")
    Am, Ap, jumps = _one_sided(ts, Vs, As)
    hs = float(np.median(np.diff(ts)))
    if step >= hs * (1 - 1e-9):
        m = max(1, int(math.floor(step / hs * (1 + 1e-9))))
        keep = np.arange(0, ts.size, m)
        if keep[-1] != ts.size - 1:
            keep = np.append(keep, ts.size - 1)
        t, X, V, Al, Ar = ts[keep], Xs[keep], Vs[keep], Am[keep], Ap[keep]
        h = hs * m
    else:
        p = int(math.ceil(hs / step * (1 - 1e-9)))
        hk = np.diff(ts)
        sub = np.maximum(1, np.ceil(hk / hs * p - 1e-9).astype(int))
        k_of = np.repeat(np.arange(ts.size - 1), sub)
        j_of = np.concatenate([np.arange(s) for s in sub])
        u = j_of / np.repeat(sub, sub)
        inner = j_of > 0
        k = k_of[inner]
        Xi, Vi, Ai = _hermite(u[inner], hk[k], Xs[k], Vs[k], Ap[k], Xs[k + 1], Vs[k + 1], Am[k + 1])
        tt = np.concatenate([ts[k_of] + u * hk[k_of], ts[-1:]])
        X = np.concatenate([np.where(inner[:, None], 0.0, Xs[k_of]), Xs[-1:]])
        V = np.concatenate([np.where(inner[:, None], 0.0, Vs[k_of]), Vs[-1:]])
        Al = np.concatenate([np.where(inner[:, None], 0.0, Am[k_of]), Am[-1:]])
        Ar = np.concatenate([np.where(inner[:, None], 0.0, Ap[k_of]), Ap[-1:]])
        idx = np.flatnonzero(np.concatenate([inner, [False]]))
        X[idx], V[idx], Al[idx], Ar[idx] = Xi, Vi, Ai, Ai
        t = tt
        h = hs / p
    # hold window: at rest at the place point; jump to rest at t_f
    n_hold = int(round(settle / h))
    t_f = float(t[-1])
    Ar[-1] = 0.0
    if n_hold:
        th = t_f + h * np.arange(1, n_hold + 1)
        t = np.concatenate([t, th])
        X = np.concatenate([X, np.repeat(X[-1:], n_hold, axis=0)])
        V = np.concatenate([V, np.zeros((n_hold, 2))])
        Al = np.concatenate([Al, np.zeros((n_hold, 2))])
        Ar = np.concatenate([Ar, np.zeros((n_hold, 2))])
    i_f_single = t.size - 1 - n_hold
    # expand nodes whose limits differ into two nodes (left, then right)
    peak = max(float(np.max(np.linalg.norm(Al, axis=1))), 1e-300)
    dup = np.linalg.norm(Ar - Al, axis=1) > 1e-12 * peak
    dup[0] = False                                     # t = 0 starts with the right limit
    rep = np.where(dup, 2, 1)
    pos = np.repeat(np.arange(t.size), rep)
    first = np.concatenate([[True], pos[1:] != pos[:-1]])
    A_out = np.where(first[:, None], Al[pos], Ar[pos])
    A_out[0] = Ar[0]
    i_f = int(np.flatnonzero(pos == i_f_single)[0])
    return {"t": t[pos], "X": X[pos], "V": V[pos], "A": A_out, "i_f": i_f, "h": h, "t_f": t_f,
            "jump_times": t[dup].tolist(), "uniform": first, "n_hold": n_hold}


# ----------------------------------------------------------------------------- helpers
def _finite(value, field: str, name: str, unit: str, allowed: str, *, zero_ok: bool = False) -> float:
    """``value`` as a finite float ``> 0`` (``>= 0`` with ``zero_ok``), else :class:`InputError`."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(field, f"{name} = {value!r} is not a number") from None
    if not (math.isfinite(x) and (x >= 0 if zero_ok else x > 0)):
        raise InputError(field, f"{name} = {value!r} {unit}; {allowed}")
    return x


def _check_payload(payload) -> float:
    return _finite(payload, "payload", "payload", "kg", "a lumped mass >= 0 kg is required", zero_ok=True)


def _check_gravity(gravity) -> np.ndarray:
    g = np.asarray(gravity, dtype=float)
    if g.shape != (2,) or not np.all(np.isfinite(g)):
        raise InputError("gravity", f"expected a finite (gx, gy) vector [m/s^2], got {gravity!r}")
    return g


def rigid_motion(robot: Robot, t, X, V, A) -> dict:
    """Rigid inverse kinematics of the desired motion: ``q_a, qd_a, qdd_a`` and the rigid
    passive coordinates ``q_p`` (eqs. 2.58-2.85).  Raises :class:`ReachError` outside the
    workspace or at a serial (type I, ``SERIAL_MARGIN``) or parallel (type II) singularity."""
    kinematics.check_reachable(robot, t, X, margin=SERIAL_MARGIN, parallel_margin=mm.DEFAULT_SINGULAR_TOL)
    q = kinematics.igm(robot, X, unwrap=True)
    qd = kinematics.joint_rates(robot, q, V)
    qdd = kinematics.joint_accels(robot, q, qd, A)
    if not (np.all(np.isfinite(qd)) and np.all(np.isfinite(qdd))):
        raise ReachError("the trajectory passes through a serial (type I) singularity: infinite joint rates")
    a, l1 = robot.base_offset, robot.proximal.length
    qp = np.column_stack([
        -a + l1 * np.cos(q[:, 0]), l1 * np.sin(q[:, 0]), q[:, 1],
        a + l1 * np.cos(q[:, 2]), l1 * np.sin(q[:, 2]), q[:, 3], X[:, 0], X[:, 1],
    ])
    return {"q_a": q[:, [0, 2]], "qd_a": qd[:, [0, 2]], "qdd_a": qdd[:, [0, 2]], "q_p": qp}


def psd_peaks(q_e: np.ndarray, rate: float) -> tuple[list[float], np.ndarray, np.ndarray]:
    """PSD of ``q_e`` summed over the coordinates and its peaks (module docstring)."""
    f, P, _ = psd(q_e, rate)
    total = P.sum(axis=1) if P.ndim == 2 else P
    sel = f >= PSD_FLOOR_HZ
    fs, Ps = f[sel], total[sel]
    if Ps.size < 3 or not np.any(Ps > 0):
        return [], f, total
    from scipy import signal as _signal  # heavy import: only when a spectrum is computed

    idx, _ = _signal.find_peaks(Ps, prominence=PSD_PROMINENCE * float(Ps.max()))
    idx = idx[np.argsort(Ps[idx])[::-1]][:PSD_MAX_PEAKS]
    return [float(x) for x in fs[idx]], f, total


def _settling_time(t, err, i_f, band) -> float:
    after = np.arange(i_f + 1, t.size)
    if after.size == 0:
        return float("nan")
    outside = np.flatnonzero(err[i_f:] > band)
    if outside.size == 0:
        return 0.0
    last = i_f + int(outside[-1])
    if last == t.size - 1:
        return float("inf")
    return float(t[last + 1] - t[i_f])


def compute_metrics(res_t, tau, q_e, X_des, V_des, A_des, X_act, V_act, A_act, X_static, i_f, band, uniform, h):
    """The metrics dict of :class:`SimulationResult` (module docstring)."""
    n = res_t.size
    cyc = slice(0, i_f + 1)
    settle = np.arange(i_f + 1, n)
    settle = settle[res_t[settle] > res_t[i_f]]
    ea = A_act - A_des
    X_place = X_des[i_f]
    nan = float("nan")

    def mx(v):
        return float(np.max(v)) if v.size else nan

    dev = np.linalg.norm(X_act - X_static[None, :], axis=1)
    peaks, _, _ = psd_peaks(q_e[uniform], 1.0 / h)
    return {
        "max_torque_nm": [float(x) for x in np.max(np.abs(tau), axis=0)],
        "rms_accel_error_m_s2": float(np.sqrt(np.mean(np.sum(ea[cyc] ** 2, axis=1)))),
        "max_deflection_m": float(np.max(np.abs(q_e))),
        "max_position_error_m": float(np.max(np.linalg.norm(X_act - X_des, axis=1))),
        "terminal_position_error_m": [float(x) for x in X_act[i_f] - X_place],
        "terminal_velocity_error_m_s": [float(x) for x in V_act[i_f]],
        "terminal_accel_error_m_s2": [float(x) for x in A_act[i_f]],
        "residual_position_m": mx(np.linalg.norm(X_act[settle] - X_place, axis=1)),
        "residual_velocity_m_s": mx(np.linalg.norm(V_act[settle], axis=1)),
        "residual_accel_m_s2": mx(np.linalg.norm(A_act[settle], axis=1)),
        "static_offset_m": float(np.linalg.norm(X_static - X_place)),
        "residual_vibration_m": mx(dev[settle]),
        "settling_time_s": _settling_time(res_t, dev, i_f, band) if settle.size else nan,
        "max_speed_m_s": float(np.max(np.linalg.norm(V_act, axis=1))),
        "max_accel_m_s2": float(np.max(np.linalg.norm(A_act, axis=1))),
        "max_speed_desired_m_s": float(np.max(np.linalg.norm(V_des, axis=1))),
        "max_accel_desired_m_s2": float(np.max(np.linalg.norm(A_des, axis=1))),
        "psd_peaks_hz": peaks,
        "n_steps": int(n - 1),
        "dt_s": float(h),
    }


# ----------------------------------------------------------------------------- driver
def simulate_cycle(
    robot: Robot,
    traj: Any,
    *,
    payload: float,
    gravity=(0.0, 9.81),
    settle_time: float = DEFAULT_SETTLE_TIME,
    damping_ratio: float = 0.0,
    settle_band: float = DEFAULT_SETTLE_BAND,
    dt: float | None = None,
    nonlinear: bool = False,
    progress: Callable[[float], None] | None = None,
    initial_q_e=None,
    initial_qd_e=None,
) -> SimulationResult:
    """Simulate one cycle with a perfect joint controller (module docstring).

    Parameters
    ----------
    robot:
        Geometry, material and modes (:class:`~adeptsim.robot.Robot`).
    traj:
        Sampled desired trajectory: ``t (n,)`` [s] from 0 to ``t_f``, ``position``,
        ``velocity``, ``acceleration`` ``(n, 2)``, ending at rest.
    payload:
        Lumped mass at the end effector [kg], >= 0.
    gravity:
        Gravitational acceleration ``(gx, gy)`` [m/s^2]; default ``(0, +9.81)`` (+y away from
        the base, NOTES.md).
    settle_time:
        Hold window after ``t_f`` [s].
    damping_ratio:
        Modal damping ratio of every elastic mode at the pick pose
        (:func:`~adeptsim.dynamics.idm.modal_damping`), in [0, 1).
    settle_band:
        Band on ``|X_actual - X_static|`` for ``settling_time_s`` [m], > 0.
    dt:
        Integration step [s]; ``None`` means ``DEFAULT_DT``.
    nonlinear:
        Full nonlinear model instead of the linearised one (:mod:`~adeptsim.dynamics.idm`).
    progress:
        Optional ``progress(fraction)`` callable, fraction in [0, 1].
    initial_q_e, initial_qd_e:
        Initial elastic state ``(n_e,)`` instead of static equilibrium at rest (tests).

    Raises
    ------
    InputError
        ``payload`` < 0, ``simulation.settle_band`` <= 0, ``simulation.damping_ratio`` outside
        [0, 1), ``simulation.settle_time`` < 0, ``simulation.dt`` <= 0, malformed ``trajectory``.
    ReachError
        The trajectory leaves the workspace or passes through a singularity.
    """
    m = _check_payload(payload)
    g = _check_gravity(gravity)
    band = _finite(settle_band, "simulation.settle_band", "settle_band", "m", "a positive band is required")
    z = float(damping_ratio)
    if not 0.0 <= z < 1.0:
        raise InputError("simulation.damping_ratio", f"damping_ratio = {damping_ratio!r}; allowed: 0 <= zeta < 1")
    mech = mm.build_mechanism(robot)

    def report(x):
        if progress is not None:
            progress(float(x))

    report(0.0)
    des = desired_motion(traj, settle_time=settle_time, dt=dt)
    t = des["t"]
    rig = rigid_motion(robot, t, des["X"], des["V"], des["A"])
    qa, qda, qdda, qp0 = rig["q_a"], rig["qd_a"], rig["qdd_a"], rig["q_p"]
    report(0.05)
    # initial state: static equilibrium at the pick pose, at rest
    qe_s, _ = idm.static_equilibrium(mech, qa[:1], qp0[:1], tool_mass=m, gravity=g, nonlinear=nonlinear)
    qe0 = qe_s[0] if initial_q_e is None else np.asarray(initial_q_e, dtype=float).reshape(mech.n_e)
    C = None
    if z > 0:
        rest = idm.reduced_dynamics(mech, qa[:1], None, qp0[:1], np.zeros((1, 2)), tool_mass=m, gravity=g)
        C = idm.modal_damping(mech, rest.M[0, 2:, 2:], z)
    sol = idm.inverse_dynamics(
        mech, t, qa, qda, qdda, qp0, tool_mass=m, gravity=g, q_e0=qe0, qd_e0=initial_qd_e, damping=C,
        nonlinear=nonlinear, progress=None if progress is None else (lambda x: report(0.05 + 0.85 * x)),
    )
    X_act, V_act, A_act, qp_act = idm.end_effector_motion(
        mech, qa, sol.q_e, sol.q_p, qda, sol.qd_e, qdda, sol.qdd_e)
    # static equilibrium at the place point
    i_end = t.size - 1
    qe_f, qp_f = idm.static_equilibrium(mech, qa[i_end:], qp0[i_end:], tool_mass=m, gravity=g, nonlinear=nonlinear)
    X_static = mm.solve_passive(mech, qa[i_end:], qe_f, qp_f)[0, 6:8]
    report(0.95)
    metrics = compute_metrics(t, sol.tau, sol.q_e, des["X"], des["V"], des["A"], X_act, V_act, A_act,
                              X_static, des["i_f"], band, des["uniform"], des["h"])
    info = {"formulation": "nonlinear" if nonlinear else "linearised", "dt_s": des["h"],
            "n_steps": int(t.size - 1), "jump_times_s": des["jump_times"], "iterations": sol.iterations,
            "damping_ratio": z, "payload_kg": m, "gravity_m_s2": g.tolist()}
    report(1.0)
    return SimulationResult(
        t=t, q_a=qa, qd_a=qda, qdd_a=qdda, q_e=sol.q_e, qd_e=sol.qd_e, qdd_e=sol.qdd_e, q_p=qp_act, tau=sol.tau,
        X_desired=des["X"], V_desired=des["V"], A_desired=des["A"], X_actual=X_act, V_actual=V_act,
        A_actual=A_act, position_error=X_act - des["X"], velocity_error=V_act - des["V"],
        accel_error=A_act - des["A"], X_static=X_static, cycle_time=des["t_f"], settle_time=des["n_hold"] * des["h"],
        i_f=des["i_f"], uniform=des["uniform"], metrics=metrics, info=info,
    )
