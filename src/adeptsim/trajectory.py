"""Task-space trajectory: a geometric path traversed with a motion law (section 3.3).

``sigma(t) = L_total s(t / t_f)`` (the law drives the whole one-way path, docs/thesis_account.md), so with
``s', s'', s'''`` the eta-derivatives of the law::

    sigma_dot = L s'/t_f,   sigma_ddot = L s''/t_f^2,   sigma_dddot = L s'''/t_f^3
    X'  = T sigma_dot
    X'' = T sigma_ddot + kappa N sigma_dot^2        (N = T rotated by +pi/2, left normal)

all evaluated from the exact path (:meth:`adeptsim.path.CyclePath.evaluate`), no finite
differences.  The speed is ``|sigma_dot|`` and the acceleration norm
``sqrt(sigma_ddot^2 + kappa^2 sigma_dot^4)``, which are the quantities of Table 3.4.

Impulses are not represented: the jerk of the trapezoid and bang-bang laws has Dirac parts
at the jumps of ``s''`` (ignored, :mod:`adeptsim.profile`), and a ``sharp`` corner has a
velocity jump whose impulsive acceleration is not in ``acceleration``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from adeptsim.roots import bracketed_roots

from adeptsim.errors import InputError

__all__ = ["Trajectory", "Peaks", "evaluate_trajectory", "sample_trajectory", "trajectory_peaks", "jump_grid",
           "path_deviation", "sampled_peaks"]


@dataclass(frozen=True)
class Trajectory:
    """A task-space trajectory at times ``t``; time along axis 0, planar vectors ``(n, 2)``.

    Units: t [s], eta [1], sigma [m], sigma_dot [m/s], sigma_ddot [m/s^2], sigma_dddot
    [m/s^3], position [m], velocity [m/s], acceleration [m/s^2], speed [m/s], accel_norm
    [m/s^2], curvature [1/m] (of the path at sigma(t), + = left turn).
    """

    t: np.ndarray
    eta: np.ndarray
    sigma: np.ndarray
    sigma_dot: np.ndarray
    sigma_ddot: np.ndarray
    sigma_dddot: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    speed: np.ndarray
    accel_norm: np.ndarray
    curvature: np.ndarray


@dataclass(frozen=True)
class Peaks:
    """Peak speed [m/s] and acceleration norm [m/s^2] of a trajectory and the (earliest)
    times [s] where they occur.  At a jump of the acceleration the peak is the supremum
    (one-sided limit) and its time is the time of the jump."""

    max_speed: float
    max_accel: float
    t_max_speed: float
    t_max_accel: float


def _check_cycle_time(cycle_time) -> float:
    try:
        t_f = float(cycle_time)
    except (TypeError, ValueError):
        raise InputError("cycle_time", f"cycle_time = {cycle_time!r} is not a number") from None
    if not np.isfinite(t_f) or t_f <= 0.0:
        raise InputError("cycle_time", f"cycle_time = {t_f:g} s; a finite positive cycle time t_f [s] is required")
    return t_f


def evaluate_trajectory(path, law, cycle_time: float, t) -> Trajectory:
    """Section 3.3: the trajectory of ``path`` (a :class:`~adeptsim.path.CyclePath`) under ``law`` (a
    :class:`~adeptsim.profile.MotionLaw`) with cycle time ``cycle_time`` [s] at times ``t`` [s].

    Times outside ``[0, t_f]`` are at rest at the pick (before) or place (after) point.
    Velocity ``T sigma_dot`` and acceleration ``T sigma_ddot + kappa N sigma_dot^2`` (module doc).
    """
    t_f = _check_cycle_time(cycle_time)
    t = np.atleast_1d(np.asarray(t, dtype=float))
    eta = t / t_f
    s, s1, s2, s3 = law.evaluate(eta)
    L = path.length
    sigma = np.clip(L * s, 0.0, L)
    sigma_dot = L * s1 / t_f
    sigma_ddot = L * s2 / t_f**2
    sigma_dddot = L * s3 / t_f**3
    position, tangent, curvature = path.evaluate(sigma)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    velocity = tangent * sigma_dot[:, None]
    normal_accel = curvature * sigma_dot**2
    acceleration = tangent * sigma_ddot[:, None] + normal * normal_accel[:, None]
    speed, accel_norm = np.abs(sigma_dot), np.hypot(sigma_ddot, normal_accel)
    if getattr(law, "space", "path") == "task":
        # shaped in task space (adeptsim.profile.shaped): the position is the convolution of
        # the base trajectory's positions; sigma(t) stays the path-space shaped coordinate
        position, velocity, acceleration = law.task_motion(path, t)
        speed, accel_norm = np.linalg.norm(velocity, axis=1), np.linalg.norm(acceleration, axis=1)
    return Trajectory(
        t=t, eta=eta, sigma=sigma, sigma_dot=sigma_dot, sigma_ddot=sigma_ddot, sigma_dddot=sigma_dddot,
        position=position, velocity=velocity, acceleration=acceleration, speed=speed,
        accel_norm=accel_norm, curvature=curvature,
    )


def sample_trajectory(path, law, cycle_time: float, rate: float) -> Trajectory:
    """Sample the trajectory of section 3.3 at ``rate`` [Hz] over one cycle:
    ``t = arange(n) / rate`` with ``n = round(t_f rate) + 1`` samples, so ``t = 0`` and ``t_f``
    are included when ``t_f rate`` is an integer; otherwise the grid is cut before ``t_f`` and
    ``t_f`` is added as the last node (the trajectory ends at rest).  Laws with ``jump_nodes``
    (shaped, jerk-limited, time-optimal) also get a node at every breakpoint (:func:`jump_grid`).

    Raises :class:`~adeptsim.errors.InputError` on ``cycle_time`` or ``rate``.
    """
    t_f = _check_cycle_time(cycle_time)
    try:
        rate = float(rate)
    except (TypeError, ValueError):
        raise InputError("rate", f"rate = {rate!r} is not a number") from None
    if not np.isfinite(rate) or rate <= 0.0:
        raise InputError("rate", f"rate = {rate:g} Hz; a finite positive sampling rate [Hz] is required")
    n = int(round(t_f * rate)) + 1
    if n < 2:
        raise InputError("rate", f"rate = {rate:g} Hz gives fewer than 2 samples in t_f = {t_f:g} s")
    t = np.arange(n) / rate  # uniform grid
    h_s = 1.0 / rate
    if getattr(law, "jump_nodes", False):
        t = jump_grid(t, np.asarray(law.breakpoints, dtype=float) * t_f, t_f, rate)
    elif abs(t[-1] - t_f) > 1e-9 * h_s:  # t_f not on the grid: end exactly at t_f, at rest
        t = jump_grid(t, np.empty(0), t_f, rate)
    return evaluate_trajectory(path, law, t_f, t)


def jump_grid(t: np.ndarray, jumps: np.ndarray, t_f: float, rate: float) -> np.ndarray:
    """The uniform grid ``t`` cut at ``t_f`` and with ``t_f`` and every jump time as nodes.

    For laws that are not one of the analytic laws (shaped, jerk-limited, time-optimal): their
    breakpoints fall anywhere, and a node at each one lets the simulation carry the
    acceleration jump exactly (a breakpoint is sampled with the piece before it, the left
    limit; :func:`adeptsim.dynamics.simulate.desired_motion` recovers the right limit from the
    sampled velocity).  A jump within ``1e-6`` of a sample spacing of a grid node replaces it.
    """
    h = 1.0 / rate
    t = t[t < t_f - 1e-6 * h]
    extra = np.concatenate([jumps[(jumps > 0) & (jumps < t_f)], [t_f]])
    near = np.abs(t[np.clip(np.rint(extra * rate).astype(int), 0, t.size - 1)] - extra) <= 1e-6 * h
    keep = np.ones(t.size, bool)
    keep[np.clip(np.rint(extra[near] * rate).astype(int), 0, t.size - 1)] = False
    return np.unique(np.concatenate([t[keep], extra]))


def _eta_of_sigma(law, path_length: float, sigma) -> np.ndarray:
    """Invert ``L s(eta) = sigma`` (s is continuous and non-decreasing) by bisection, for all
    the ``sigma`` at once (:func:`adeptsim.roots.bracketed_roots`)."""
    target = np.atleast_1d(np.asarray(sigma, dtype=float)) / path_length
    if not target.size:
        return np.empty(0)
    return bracketed_roots(lambda x, i: law.evaluate(x)[0] - target[i], np.zeros(target.size),
                           np.ones(target.size), xtol=1e-15, rtol=4 * np.finfo(float).eps)


def _refine_max(f, lo, hi, points: int = 65, rounds: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """``(max, argmax)`` of a smooth ``f`` on each bracket ``[lo_i, hi_i]`` holding one local
    maximum: the bracket around the best of ``points`` samples is zoomed ``rounds`` times (each
    by ``(points - 1) / 2``, so from a bracket of 1/64 to about 1e-11; the value is then exact to
    rounding, its error being quadratic in the location's).  Each round is one vectorised
    evaluation of ``f`` on all the brackets (``f`` elementwise)."""
    lo, hi = np.atleast_1d(np.asarray(lo, dtype=float)), np.atleast_1d(np.asarray(hi, dtype=float))
    rows = np.arange(lo.size)
    for _ in range(rounds):
        x = np.linspace(lo, hi, points, axis=1)
        i = np.argmax(f(x.ravel()).reshape(x.shape), axis=1)
        lo, hi = x[rows, np.maximum(i - 1, 0)], x[rows, np.minimum(i + 1, points - 1)]
    x = np.linspace(lo, hi, points, axis=1)
    v = f(x.ravel()).reshape(x.shape)
    i = np.argmax(v, axis=1)
    return v[rows, i], x[rows, i]


def trajectory_peaks(path, law, cycle_time: float) -> Peaks:
    """Peak speed and acceleration norm (the quantities of Table 3.4), independent of any sampling.

    Speed: ``L max s' / t_f`` from :meth:`~adeptsim.profile.MotionLaw.peak_rate` (exact).
    Acceleration: ``[0, 1]`` in eta is cut at the law's breakpoints and at the times where
    ``sigma(t)`` crosses a path breakpoint (``path.breakpoints``: line/blend junctions and the
    clothoid meeting point); on each piece the acceleration norm is smooth and is evaluated
    with that piece's formulas (so piece ends give one-sided limits) on 129 points, and the
    three best local maxima are refined by zooming a sampled bracket (:func:`_refine_max`, to
    about 1e-11 in eta).
    """
    t_f = _check_cycle_time(cycle_time)
    L = path.length
    eta_v, s1_max = law.peak_rate()

    cuts = [0.0, 1.0, *law.breakpoints, *_eta_of_sigma(law, L, path.breakpoints[1:-1])]
    cuts = np.unique(np.clip(cuts, 0.0, 1.0))

    found: list[tuple[float, float]] = []  # (acceleration norm * t_f^2, eta)
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b - a <= 1e-14:
            continue
        mid = 0.5 * (a + b)
        k = int(law.piece_index(mid))
        seg = int(path.segment_index(L * law.evaluate(mid)[0][0]))

        def norm(eta, k=k, seg=seg):
            eta = np.atleast_1d(eta)
            s, s1, s2, _ = law.evaluate(eta, piece=k)
            _, _, kappa = path.evaluate(np.clip(L * s, 0.0, L), segment=seg)
            return np.hypot(L * s2, kappa * (L * s1) ** 2)

        grid = np.linspace(a, b, 129)
        val = norm(grid)
        cand = [(float(val[i]), float(grid[i])) for i in (0, len(grid) - 1)]
        inner = np.flatnonzero((val[1:-1] >= val[:-2]) & (val[1:-1] >= val[2:])) + 1
        best = inner[np.argsort(val[inner])[::-1][:3]]
        cand += [(float(val[i]), float(grid[i])) for i in best]
        if best.size:
            vmax, xmax = _refine_max(norm, grid[best - 1], grid[best + 1])
            cand += [(float(v), float(x)) for v, x in zip(vmax, xmax)]
        found.extend(cand)

    values = np.array([v for v, _ in found])
    best_val = float(values.max())
    best_eta = min(x for v, x in found if v >= best_val * (1.0 - 1e-12))  # earliest of equal peaks
    return Peaks(max_speed=L * s1_max / t_f, max_accel=best_val / t_f**2,
                 t_max_speed=eta_v * t_f, t_max_accel=best_eta * t_f)


def path_deviation(path, position, sigma_guess) -> np.ndarray:
    """Distance [m] from each point of ``position`` ``(n, 2)`` to the geometric path: the foot
    point is found by Newton steps on the arc length from ``sigma_guess`` (``(n,)`` [m])
    (``sigma += (X - P(sigma)) . T(sigma)``, projected to ``[0, L]``)."""
    L = path.length
    sig = np.clip(np.asarray(sigma_guess, dtype=float), 0.0, L)
    X = np.asarray(position, dtype=float)
    for _ in range(8):
        P_, T_, _ = path.evaluate(sig)
        sig = np.clip(sig + np.einsum("ij,ij->i", X - P_, T_), 0.0, L)
    return np.linalg.norm(X - path.evaluate(sig)[0], axis=1)


def sampled_peaks(path, law, cycle_time: float, traj: Trajectory) -> Peaks:
    """Peaks of a law that is not piecewise polynomial (a shaped law): the largest speed and
    acceleration norm over the samples of ``traj`` and over the right limits at the law's
    breakpoints (evaluated ``1e-10`` s after each jump; the samples hold the left limits).
    Between samples such a law is smooth, so at 20 kHz the peaks are exact to about
    ``(2 pi f h)^2 / 8`` for content at ``f`` (1e-5 at 100 Hz)."""
    t_f = _check_cycle_time(cycle_time)
    t, speed, acc = traj.t, traj.speed, traj.accel_norm
    bp = np.asarray(getattr(law, "breakpoints", np.empty(0)), dtype=float) * t_f
    if bp.size:
        right = evaluate_trajectory(path, law, t_f, bp + 1e-10)
        t = np.concatenate([t, right.t])
        speed = np.concatenate([speed, right.speed])
        acc = np.concatenate([acc, right.accel_norm])
    i, j = int(np.argmax(speed)), int(np.argmax(acc))
    return Peaks(max_speed=float(speed[i]), max_accel=float(acc[j]), t_max_speed=float(t[i]),
                 t_max_accel=float(t[j]))
