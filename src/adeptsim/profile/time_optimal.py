"""Time-optimal law under motor limits, by TOPP-RA (``law: time_optimal``; Pham and Pham 2018).

The blended path is parameterised by the normalised arc length ``s`` in ``[0, 1]``
(``X(s)``, ``X_s = L T``, ``X_ss = L^2 kappa N``, exact from :class:`~adeptsim.path.CyclePath`).
With ``u = s_ddot`` and ``x = s_dot^2`` the rigid actuator torques are affine in ``(u, x)``::

    tau(s) = a(s) u + b(s) x + c(s),
    c = tau_r(X, 0, 0),  a = tau_r(X, 0, X_s) - c,  b = tau_r(X, X_s, X_ss) - c

where ``tau_r(X, V, A)`` is the independent rigid inverse dynamics of the five-bar
(:func:`adeptsim.dynamics.rigid.rigid_inverse_dynamics`, with the payload and gravity): it is
linear in ``A`` and quadratic in ``V``.  The actuated joints give ``qd_a = q_s s_dot`` and
``qdd_a = q_s u + q_ss x`` (``q_s``, ``q_ss`` from :func:`adeptsim.kinematics.joint_rates` /
``joint_accels`` with ``V = X_s``, ``A = X_ss``), hence the speed limit
``x <= min_k (w_k / |q_s,k|)^2`` and, if given, the acceleration limit as a second linear
constraint.  These are TOPP-RA's canonical linear constraints; TOPP-RA (``seidel`` solver,
interpolation discretisation: each constraint holds at both ends of every grid interval)
returns the fastest ``x(s)`` from rest to rest on :data:`GRID` intervals.

Between grid points the path acceleration ``u`` is constant (the TOPP-RA parameterisation:
``x`` linear in ``s``), so ``s(t)`` is piecewise quadratic in time; its pieces form a
:class:`~adeptsim.profile.base.MotionLaw` whose ``duration`` is the cycle time (an output).
"""

from __future__ import annotations

import numpy as np

from adeptsim.errors import InputError

from .base import MotionLaw
from .registry import register_law

__all__ = ["TimeOptimal", "GRID", "path_torque_coefficients"]

#: Grid intervals of TOPP-RA along the path.
GRID = 600


class _Traj:
    def __init__(self, X, V, A):
        self.position, self.velocity, self.acceleration = X, V, A


def path_torque_coefficients(path, robot, s, *, payload: float, gravity):
    """``a, b, c`` ``(n, 2)`` of ``tau = a u + b x + c`` and ``q_s, q_ss`` ``(n, 2)`` of the
    actuated joints at normalised arc lengths ``s`` (module doc)."""
    from adeptsim import kinematics
    from adeptsim.dynamics.rigid import rigid_inverse_dynamics

    L = path.length
    X, T, kappa = path.evaluate(np.clip(np.asarray(s, dtype=float) * L, 0.0, L))
    N = np.column_stack([-T[:, 1], T[:, 0]])
    Xs, Xss = L * T, (L**2) * kappa[:, None] * N
    zero = np.zeros_like(X)
    kw = dict(payload=payload, gravity=gravity)
    c = rigid_inverse_dynamics(robot, X, zero, zero, **kw)
    a = rigid_inverse_dynamics(robot, X, zero, Xs, **kw) - c
    b = rigid_inverse_dynamics(robot, X, Xs, Xss, **kw) - c
    q = kinematics.igm(robot, X, unwrap=True)
    qs, qss = kinematics.joint_motion(robot, q, Xs, Xss)
    return a, b, c, qs[:, [0, 2]], qss[:, [0, 2]]


@register_law("time_optimal")
class TimeOptimal(MotionLaw):
    """The fastest rest-to-rest law of the path under the motor limits (module doc).

    Parameters
    ----------
    path : :class:`~adeptsim.path.CyclePath`; robot : :class:`~adeptsim.robot.Robot`;
    payload [kg]; gravity ``(2,)`` [m/s^2]; max_torque ``(2,)`` [N m]; max_speed ``(2,)``
    [rad/s]; max_accel ``(2,)`` [rad/s^2] or None; grid : number of TOPP-RA intervals.
    """

    jump_nodes = True

    @classmethod
    def build(cls, params, context):
        if context.motors is None:
            raise InputError("robot.motors", "law 'time_optimal' needs robot.motors "
                             "{max_torque: [l, r] N m, max_speed: [l, r] rad/s, max_accel: optional}")
        m = context.motors
        return cls(context.path, context.robot, payload=context.payload, gravity=context.gravity,
                   max_torque=m.max_torque, max_speed=m.max_speed, max_accel=m.max_accel, **params)

    def __init__(self, path, robot, *, payload: float, gravity, max_torque, max_speed, max_accel=None,
                 grid: int = GRID):
        import toppra
        from toppra.constraint import DiscretizationType, LinearConstraint
        from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

        tau_max = np.asarray(max_torque, dtype=float).reshape(2)
        w_max = np.asarray(max_speed, dtype=float).reshape(2)
        acc_max = None if max_accel is None else np.asarray(max_accel, dtype=float).reshape(2)
        for key, val in (("max_torque", tau_max), ("max_speed", w_max), ("max_accel", acc_max)):
            if val is not None and not np.all(np.isfinite(val) & (val > 0)):
                raise InputError(f"robot.motors.{key}", f"{key} = {val.tolist()}; two finite positive values are required")
        self.max_torque, self.max_speed, self.max_accel = tau_max, w_max, acc_max
        L = path.length
        cuts = np.asarray(path.breakpoints, dtype=float) / L
        s = np.unique(np.concatenate([np.linspace(0.0, 1.0, grid + 1), np.clip(cuts, 0.0, 1.0)]))
        s = s[np.concatenate([[True], np.diff(s) > 1e-9])]
        s[-1] = 1.0
        a, b, c, qs, qss = path_torque_coefficients(path, robot, s, payload=payload, gravity=gravity)
        static = np.max(np.abs(c) / tau_max, axis=1)
        if np.max(static) > 1.0:
            k = int(np.argmax(static))
            raise InputError("robot.motors.max_torque",
                             f"max_torque = {tau_max.tolist()} N m cannot even hold the robot still: the static "
                             f"torque at s = {s[k]:.3g} of the path is {np.abs(c[k]).round(3).tolist()} N m; "
                             "no trajectory meets these motor limits")
        with np.errstate(divide="ignore"):
            xmax = np.min((w_max / np.maximum(np.abs(qs), 1e-300)) ** 2, axis=1)

        rows_a, rows_b, rows_c, lim = [a], [b], [c], [tau_max]
        if acc_max is not None:
            rows_a.append(qs)
            rows_b.append(qss)
            rows_c.append(np.zeros_like(qs))
            lim.append(acc_max)
        A_, B_, C_ = (np.concatenate(r, axis=1) for r in (rows_a, rows_b, rows_c))
        g_lim = np.concatenate(lim)
        m = A_.shape[1]
        F = np.vstack([np.eye(m), -np.eye(m)])
        g = np.concatenate([g_lim, g_lim])

        class _Limits(LinearConstraint):
            def __init__(self):
                super().__init__()
                self.identical = True
                self.discretization_type = DiscretizationType.Interpolation

            def compute_constraint_params(self, path_, gridpoints, *args, **kwargs):
                xb = np.column_stack([np.zeros_like(xmax), xmax])
                a_, b_, c_, F_, g_, xb_, _ = canlinear_colloc_to_interpolate(A_, B_, C_, F, g, xb, None, gridpoints,
                                                                            identical=True)
                return a_, b_, c_, F_, g_, None, xb_

        dummy = toppra.SplineInterpolator(s, np.column_stack([s, s]))
        algo = toppra.algorithm.TOPPRA([_Limits()], dummy, gridpoints=s, solver_wrapper="seidel")
        _, sd, _ = algo.compute_parameterization(0.0, 0.0)
        if sd is None or not np.all(np.isfinite(sd)):
            raise InputError("robot.motors", f"no trajectory of this path meets the motor limits "
                             f"(max_torque = {tau_max.tolist()} N m, max_speed = {w_max.tolist()} rad/s"
                             + (f", max_accel = {acc_max.tolist()} rad/s^2" if acc_max is not None else "") + ")")
        x = np.maximum(np.asarray(sd, dtype=float), 0.0) ** 2
        ds = np.diff(s)
        rd = np.sqrt(x)
        dt = 2.0 * ds / (rd[:-1] + rd[1:])
        u = (x[1:] - x[:-1]) / (2.0 * ds)
        t = np.concatenate([[0.0], np.cumsum(dt)])
        T = float(t[-1])
        self.duration = T
        self.grid_s, self.grid_sd = s, rd
        self._pieces = [(t[k] / T, np.array([s[k], rd[k] * T, 0.5 * u[k] * T**2])) for k in range(len(ds))]
        self.breakpoints = t[1:-1] / T
        self._coeffs = (s, a, b, c)

    def rigid_torque_at_grid(self) -> np.ndarray:
        """``|tau| / max_torque`` at the grid points with the left and right path acceleration
        (``(n-1, 2, 2)``: interval, end, motor) -- the constraint TOPP-RA enforced."""
        s, a, b, c = self._coeffs
        x = self.grid_sd**2
        u = (x[1:] - x[:-1]) / (2.0 * np.diff(s))
        lo = a[:-1] * u[:, None] + b[:-1] * x[:-1, None] + c[:-1]
        hi = a[1:] * u[:, None] + b[1:] * x[1:, None] + c[1:]
        return np.abs(np.stack([lo, hi], axis=1)) / self.max_torque
