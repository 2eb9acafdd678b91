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

Jerk limit (``max_jerk`` [m/s^3] along the path)
    TOPP-RA's acceleration jumps at every grid point; on the elastic robot each jump is a torque
    step that overshoots by up to its size at any stiffness.  With ``max_jerk`` the TOPP-RA
    profile is re-timed by a moving average of width ``w`` (a box filter):
    ``s_w(t) = (1/w) int_{t-w}^{t} s``, so ``s_w''' = (s_ddot(t) - s_ddot(t - w)) / w``, at most
    ``(max - min s_ddot) / w``: with ``w = L (max u - min u) / max_jerk`` the path jerk is
    bounded by ``max_jerk`` exactly, the acceleration is continuous, the law stays rest to rest
    and lasts ``T + w``.  The jerk actually reached, ``max |s_ddot(t) - s_ddot(t - w)| / w``, is
    often lower, so ``w`` is then narrowed by bisection on the exact jerk of the filtered law.
    A box-filtered piecewise quadratic is piecewise cubic (knots ``t_k`` and ``t_k + w``): the
    pieces are built exactly (:func:`~adeptsim.profile.retiming.box_filtered`).
    The filtered law passes each point of the path with a locally averaged speed and
    acceleration, so its rigid torque may exceed the limit TOPP-RA was given (it does at the
    corners, where TOPP-RA slows down).  The limits given to TOPP-RA are therefore scaled, one
    factor for the torque and acceleration limits and one for the speed limit
    (:func:`~adeptsim.profile.retiming.fit_limit_factors`), until the filtered law's largest
    ``peak / limit`` lies in :data:`~adeptsim.profile.retiming.RATIO_WINDOW`, checked with
    :func:`path_torque_coefficients` on the filtered law's own pieces (:meth:`TimeOptimal.limit_ratios`: every piece end, both sides, and points at
    most :data:`CHECK_STEP` apart).  When the jerk phases dominate (``w`` grows with the
    factor), a lower torque factor gives a shorter law: then the shortest law within the limits
    is searched for along that factor.

``design`` reports the design model (``"rigid"``), the motor torque limit and the peak rigid
torque of the law; the stages put it in the profile's JSON.  :meth:`TimeOptimal.with_limit_factor`
re-designs the law for scaled limits (the headroom a shaper needs,
:func:`adeptsim.binding.build_law`).
"""

from __future__ import annotations

import numpy as np

from adeptsim.errors import InputError

from .base import MotionLaw, positive_param
from .registry import register_law
from .retiming import RATIO_WINDOW, box_filtered, fit_limit_factors

__all__ = ["TimeOptimal", "GRID", "path_torque_coefficients"]

#: Grid intervals of TOPP-RA along the path.
GRID = 600
#: Bisection steps on the box width of the jerk-limited law.
WIDTH_STEPS = 12
#: Largest time step [s] between the points where the limits of a law are checked (40 kHz)
#: and the fewest intervals per piece.
CHECK_STEP = 2.5e-5
CHECK_POINTS = 4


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
    [rad/s]; max_accel ``(2,)`` [rad/s^2] or None; max_jerk [m/s^3] along the path or None
    (None: TOPP-RA's profile itself, with its acceleration jumps); grid : number of TOPP-RA
    intervals; limit_factor : design for scaled limits, a factor or a pair (torque and
    acceleration limits, speed limit); topp_factor : the pair of factors of the TOPP-RA limits
    a jerk-limited law starts its search from, or (``refit=False``) uses as they are.

    ``design`` (a dict): the design model (``"rigid"``), the motor torque limit, the peak
    rigid torque of the law on its check points (:meth:`limit_ratios`) and the factors;
    ``speed_active``: whether the speed limit bounds the TOPP-RA profile somewhere.
    """

    parameters = ("max_jerk",)
    jump_nodes = True
    needs_motors = True

    @classmethod
    def build(cls, params, context):
        return cls(**context.under_motors("time_optimal"), **params)

    def __init__(self, path, robot, *, payload: float, gravity, max_torque, max_speed, max_accel=None,
                 max_jerk=None, grid: int = GRID, limit_factor=1.0, topp_factor=None, refit: bool = True):
        import toppra
        from toppra.constraint import DiscretizationType, LinearConstraint
        from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

        tau_max = np.asarray(max_torque, dtype=float).reshape(2)
        w_max = np.asarray(max_speed, dtype=float).reshape(2)
        acc_max = None if max_accel is None else np.asarray(max_accel, dtype=float).reshape(2)
        for key, val in (("max_torque", tau_max), ("max_speed", w_max), ("max_accel", acc_max)):
            if val is not None and not np.all(np.isfinite(val) & (val > 0)):
                raise InputError(f"motors.{key}",
                                 f"{key} = {val.tolist()}; two finite positive values are required")
        self.max_torque, self.max_speed, self.max_accel = tau_max, w_max, acc_max
        self.max_jerk = None if max_jerk is None else positive_param("max_jerk", max_jerk)
        g = np.broadcast_to(np.asarray(limit_factor, dtype=float), (2,)).copy()
        if not np.all(np.isfinite(g) & (g > 0)):
            raise ValueError(f"limit_factor = {limit_factor!r}; finite positive factors are required")
        self.limit_factor = (float(g[0]), float(g[1]))
        self._args = dict(path=path, robot=robot, payload=payload, gravity=gravity, max_torque=max_torque,
                          max_speed=max_speed, max_accel=max_accel, max_jerk=max_jerk, grid=grid)
        self._path, self._robot, self._payload, self._gravity = path, robot, payload, gravity
        L = path.length
        cuts = np.asarray(path.breakpoints, dtype=float) / L
        s = np.unique(np.concatenate([np.linspace(0.0, 1.0, grid + 1), np.clip(cuts, 0.0, 1.0)]))
        s = s[np.concatenate([[True], np.diff(s) > 1e-9])]
        s[-1] = 1.0
        a, b, c, qs, qss = path_torque_coefficients(path, robot, s, payload=payload, gravity=gravity)
        static = np.max(np.abs(c) / tau_max, axis=1)
        if np.max(static) > 1.0:
            k = int(np.argmax(static))
            raise InputError("motors.max_torque",
                             f"max_torque = {tau_max.tolist()} N m cannot even hold the robot still: the static "
                             f"torque at s = {s[k]:.3g} of the path is {np.abs(c[k]).round(3).tolist()} N m; "
                             "no trajectory meets these motor limits")
        A_, B_, C_ = (np.concatenate(r, axis=1) for r in (([a, qs], [b, qss], [c, np.zeros_like(qs)])
                                                            if acc_max is not None else ([a], [b], [c])))
        m = A_.shape[1]
        F = np.vstack([np.eye(m), -np.eye(m)])

        def speed_cap(fw):
            with np.errstate(divide="ignore"):
                return np.min((w_max * fw / np.maximum(np.abs(qs), 1e-300)) ** 2, axis=1)

        def solve(ft: float, fw: float) -> np.ndarray:
            """``s_dot`` at the grid points of the fastest profile under ``ft`` times the torque
            and acceleration limits and ``fw`` times the speed limit."""
            tau_f, w_f = tau_max * ft, w_max * fw
            acc_f = None if acc_max is None else acc_max * ft
            xmax = speed_cap(fw)
            g_lim = tau_f if acc_f is None else np.concatenate([tau_f, acc_f])
            g_ = np.concatenate([g_lim, g_lim])

            class _Limits(LinearConstraint):
                def __init__(self):
                    super().__init__()
                    self.identical = True
                    self.discretization_type = DiscretizationType.Interpolation

                def compute_constraint_params(self, path_, gridpoints, *args, **kwargs):
                    xb = np.column_stack([np.zeros_like(xmax), xmax])
                    a_, b_, c_, F_, g2, xb_, _ = canlinear_colloc_to_interpolate(A_, B_, C_, F, g_, xb, None,
                                                                                gridpoints, identical=True)
                    return a_, b_, c_, F_, g2, None, xb_

            dummy = toppra.SplineInterpolator(s, np.column_stack([s, s]))
            algo = toppra.algorithm.TOPPRA([_Limits()], dummy, gridpoints=s, solver_wrapper="seidel")
            _, sd, _ = algo.compute_parameterization(0.0, 0.0)
            if sd is None or not np.all(np.isfinite(sd)):
                raise InputError("motors", f"no trajectory of this path meets the motor limits "
                                 f"(max_torque = {tau_f.tolist()} N m, max_speed = {w_f.tolist()} rad/s"
                                 + (f", max_accel = {acc_f.tolist()} rad/s^2" if acc_f is not None else "") + ")")
            return np.asarray(sd, dtype=float)

        def profile(sd):
            """Knots [s], ``s_dot`` at the grid points and the constant ``s_ddot`` of each interval."""
            x = np.maximum(sd, 0.0) ** 2
            ds = np.diff(s)
            rd = np.sqrt(x)
            dt = 2.0 * ds / (rd[:-1] + rd[1:])
            u = (x[1:] - x[:-1]) / (2.0 * ds)
            return np.concatenate([[0.0], np.cumsum(dt)]), rd, u

        self._coeffs = (s, a, b, c)
        gt, gw = self.limit_factor
        if self.max_jerk is None:
            sd = solve(gt, gw)
            t, rd, u = profile(sd)
            self.speed_active = bool(np.any(np.maximum(sd, 0.0) ** 2 >= (1.0 - 1e-3) * speed_cap(gw)))
            T = float(t[-1])
            self.duration = T
            self.grid_s, self.grid_sd = s, rd
            self._pieces = [(t[k] / T, np.array([s[k], rd[k] * T, 0.5 * u[k] * T**2])) for k in range(len(s) - 1)]
            self.breakpoints = t[1:-1] / T
            C = np.column_stack([s[:-1], rd[:-1], 0.5 * u, np.zeros_like(u)])
            ratios, peak = self.limit_ratios(t, C)
            self.topp_factor, self.topp_duration, self.jerk_time = self.limit_factor, T, 0.0
        else:
            laws, checks = {}, {}

            def filtered(f):
                """The TOPP-RA profile under the factors ``f``, box-filtered to the jerk limit."""
                if f not in laws:
                    sd = solve(*f)
                    t, rd, u = profile(sd)
                    width = L * float(np.max(u) - np.min(u)) / self.max_jerk  # the bound of the jerk
                    knots, C = box_filtered(t, s, rd, u, width)
                    # the jerk reached, max |u(t) - u(t - w)| / w, is often below that bound: the
                    # narrowest box within the limit by bisection on w (exact jerk of each box)
                    jerk = 6.0 * L * float(np.max(np.abs(C[:, 3])))
                    lo = width * jerk / self.max_jerk  # no narrower box keeps the jerk within the limit
                    for _ in range(WIDTH_STEPS if jerk < self.max_jerk * (1.0 - 1e-6) else 0):
                        w2 = 0.5 * (lo + width)
                        k2, C2 = box_filtered(t, s, rd, u, w2)
                        if 6.0 * L * float(np.max(np.abs(C2[:, 3]))) <= self.max_jerk:
                            width, knots, C = w2, k2, C2
                        else:
                            lo = w2
                    speed_active = bool(np.any(np.maximum(sd, 0.0) ** 2 >= (1.0 - 1e-3) * speed_cap(f[1])))
                    laws[f] = (t, rd, width, knots, C, speed_active)
                return laws[f]

            def duration(f):
                return float(filtered(f)[3][-1])

            def evaluate(f):
                if f not in checks:
                    t, rd, width, knots, C, speed_active = filtered(f)
                    checks[f] = self.limit_ratios(knots, C)
                ratios, peak = checks[f]  # against the limits the law is designed for
                return ratios / np.array(self.limit_factor), (True, laws[f][5]), duration(f), peak

            start = (gt, gw) if topp_factor is None else tuple(float(x) for x in np.broadcast_to(topp_factor, (2,)))
            if refit:
                f, _, _ = fit_limit_factors(evaluate, start, what="jerk-limited time_optimal law")
            else:
                f = start
                evaluate(f)
            ft, fw = f
            if refit and duration((0.98 * ft, fw)) < duration(f):
                # jerk-bound: the jerk phases (w grows with the factor) outweigh the faster
                # TOPP-RA profile, so a lower torque factor gives a shorter law
                from scipy.optimize import minimize_scalar

                def duration_log(y):
                    try:
                        return duration((float(np.exp(y)), fw))
                    except InputError:  # below the static torque: no profile
                        return np.inf

                lo = max(0.1 * ft, 1.05 * float(np.max(static)))
                if lo < 0.98 * ft:
                    minimize_scalar(duration_log, bounds=(np.log(lo), np.log(0.98 * ft)), method="bounded",
                                    options={"xatol": 1e-3})
            for fk in sorted(laws, key=duration) if refit else ():  # the shortest law within the limits
                if np.max(evaluate(fk)[0]) <= RATIO_WINDOW[1]:
                    f = fk
                    break
            ratios, peak = checks[f]
            t, rd, width, knots, C, self.speed_active = laws[f]
            D = float(knots[-1])
            self.duration = D
            self.grid_s, self.grid_sd = s, rd
            scale = D ** np.arange(4)
            pieces = [(knots[k] / D, C[k] * scale) for k in range(len(C))]
            pieces[0] = (0.0, np.array([0.0, 0.0, 0.0, C[0, 3] * scale[3]]))    # rest at the start ...
            pieces[-1] = (1.0, np.array([1.0, 0.0, 0.0, C[-1, 3] * scale[3]]))  # ... and at the end, exactly
            self._pieces = pieces
            self.breakpoints = knots[1:-1] / D
            self.topp_factor, self.topp_duration, self.jerk_time = (float(f[0]), float(f[1])), float(t[-1]), width
        self.design = {"design_model": "rigid",
                       "max_torque_limit_nm": tau_max.tolist(),
                       "designed_max_torque_nm": peak.tolist(),
                       "designed_torque_ratio": float(np.max(peak / tau_max)),
                       "designed_limit_ratio": float(np.max(ratios)),
                       "limit_factor": list(self.limit_factor)}
        if self.max_jerk is not None:
            self.design.update({"max_jerk_m_s3": self.max_jerk, "jerk_time_s": self.jerk_time,
                                "topp_limit_factor": list(self.topp_factor)})

    def evaluate(self, eta, piece: int | None = None):
        """``(s, s', s'', s''')`` w.r.t. eta (:meth:`MotionLaw.evaluate`, the same values),
        vectorised over the pieces: a law of a thousand pieces is sampled in one pass."""
        eta = np.atleast_1d(np.asarray(eta, dtype=float))
        if getattr(self, "_matrix", None) is None or self._matrix[0] is not self._pieces:
            anchors = np.array([a for a, _ in self._pieces])
            coeffs = np.zeros((len(self._pieces), 4))
            for k, (_, c) in enumerate(self._pieces):
                coeffs[k, :c.size] = c
            self._matrix = (self._pieces, anchors, coeffs, coeffs.tolist())
        _, anchors, coeffs, rows = self._matrix
        if piece is not None:  # one piece, continued beyond its ends (a shaped law asks piece by piece)
            c0, c1, c2, c3 = rows[piece]
            x = eta - anchors[piece]
            return (c0 + x * (c1 + x * (c2 + x * c3)), c1 + x * (2.0 * c2 + 3.0 * c3 * x), 2.0 * c2 + 6.0 * c3 * x,
                    np.full_like(x, 6.0 * c3))
        k = np.clip(self.piece_index(eta), 0, len(anchors) - 1)
        x = eta - anchors[k]
        c0, c1, c2, c3 = (coeffs[k, i] for i in range(4))
        out = [c0 + x * (c1 + x * (c2 + x * c3)), c1 + x * (2.0 * c2 + 3.0 * c3 * x), 2.0 * c2 + 6.0 * c3 * x,
               6.0 * c3]
        outside = (eta < 0.0) | (eta > 1.0)
        for arr in out:
            arr[outside] = 0.0
        out[0][eta > 1.0] = 1.0
        return tuple(out)

    def limit_ratios(self, knots, C):
        """``(ratios, peak)``: the largest ``peak / limit`` of the rigid torque and (if limited)
        joint acceleration, and of the joint speed, against the motor limits, and the peak
        ``|tau|`` [N m] of each motor, for the law with pieces ``C`` (``(m, 4)``, in powers of
        ``t - knots[k]`` [s]) on every piece's ends (both one-sided limits at every knot), points
        at most :data:`CHECK_STEP` apart, where it crosses a joint of the path, and 16 times
        finer around the largest values found."""
        h = np.diff(knots)
        n = np.maximum(CHECK_POINTS, np.ceil(h / CHECK_STEP).astype(int))
        idx = np.repeat(np.arange(h.size), n + 1)
        j = np.arange(idx.size) - np.repeat(np.cumsum(n + 1) - (n + 1), n + 1)
        x = h[idx] * j / n[idx]

        def at(idx, x):
            c0, c1, c2, c3 = (C[idx, i] for i in range(4))
            return c0 + x * (c1 + x * (c2 + x * c3)), c1 + x * (2.0 * c2 + 3.0 * c3 * x), 2.0 * c2 + 6.0 * c3 * x

        def ratios_at(idx, x):
            """Per point: ``|tau| / max_torque``, ``|qd| / max_speed``, ``|qdd| / max_accel`` (or
            None), each ``(n, 2)``, and ``|tau|``."""
            sv, sd, sdd = at(idx, x)
            a, b, c, qs, qss = path_torque_coefficients(self._path, self._robot, np.clip(sv, 0.0, 1.0),
                                                        payload=self._payload, gravity=self._gravity)
            tau = np.abs(a * sdd[:, None] + b * (sd**2)[:, None] + c)
            out = [tau / self.max_torque, np.abs(qs * sd[:, None]) / self.max_speed]
            if self.max_accel is not None:
                out.append(np.abs(qs * sdd[:, None] + qss * (sd**2)[:, None]) / self.max_accel)
            return out, tau

        # where the law crosses a joint of the path (a kink of the torque: the slope of the
        # curvature jumps there), by Newton steps from the check point before it
        sv = at(idx, x)[0]
        cuts = np.asarray(self._path.breakpoints, dtype=float) / self._path.length
        cuts = cuts[(cuts > 0.0) & (cuts < 1.0)]
        k = np.clip(np.searchsorted(sv, cuts) - 1, 0, sv.size - 1)
        ci, cx = idx[k], x[k].copy()
        for _ in range(8):
            v, d, _ = at(ci, cx)
            cx = np.clip(cx - np.where(d > 0, (v - cuts) / np.where(d > 0, d, 1.0), 0.0), 0.0, h[ci])
        idx, x = np.concatenate([idx, ci]), np.concatenate([x, cx])
        rows, tau = ratios_at(idx, x)
        # finer around the 8 largest values of each quantity (between check points the law is
        # smooth, so its maximum is within one step of a largest check point)
        top = np.unique(np.concatenate([np.argsort(np.max(r, axis=1))[-8:] for r in rows]))
        step = (h / n)[idx[top]]
        fine = np.linspace(-1.0, 1.0, 33)
        fi = np.repeat(idx[top], fine.size)
        fx = np.clip((x[top][:, None] + step[:, None] * fine[None, :]).ravel(), 0.0, h[fi])
        rows_f, tau_f = ratios_at(fi, fx)
        peak = np.maximum(np.max(tau, axis=0), np.max(tau_f, axis=0))
        r = [max(float(np.max(a)), float(np.max(b))) for a, b in zip(rows, rows_f)]
        return np.array([max(r[0], r[2]) if len(r) > 2 else r[0], r[1]]), peak

    def with_limit_factor(self, factor) -> "TimeOptimal":
        """The same law for scaled motor limits, ``factor`` (a number, or a pair for the torque
        and acceleration limits and the speed limit) times each limit: TOPP-RA's profile under
        them, or with ``max_jerk`` the box-filtered TOPP-RA profile under this law's TOPP-RA
        limits scaled alike (no new search: the caller checks the law it makes of it).  The hook
        of :func:`adeptsim.binding.build_law` that gives a shaper its headroom."""
        g = np.broadcast_to(np.asarray(factor, dtype=float), (2,))
        if self.max_jerk is None:
            return TimeOptimal(**self._args, limit_factor=g)
        topp = np.asarray(self.topp_factor) * g / np.asarray(self.limit_factor)
        return TimeOptimal(**self._args, limit_factor=g, topp_factor=topp, refit=False)

    def rigid_torque_at_grid(self) -> np.ndarray:
        """``|tau| / max_torque`` at the grid points with the left and right path acceleration
        (``(n-1, 2, 2)``: interval, end, motor) -- the constraint TOPP-RA enforced (on the
        TOPP-RA profile, before any re-timing for ``max_jerk``)."""
        s, a, b, c = self._coeffs
        x = self.grid_sd**2
        u = (x[1:] - x[:-1]) / (2.0 * np.diff(s))
        lo = a[:-1] * u[:, None] + b[:-1] * x[:-1, None] + c[:-1]
        hi = a[1:] * u[:, None] + b[1:] * x[1:, None] + c[1:]
        return np.abs(np.stack([lo, hi], axis=1)) / self.max_torque
