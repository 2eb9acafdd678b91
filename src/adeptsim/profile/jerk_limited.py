"""Jerk-limited law from Ruckig (``law: jerk_limited``; Berscheid and Kroeger 2021).

Ruckig plans the time-optimal third-order profile of the arc length ``sigma`` from 0 to the
path length ``L`` under ``|sigma_dot| <= max_speed``, ``|sigma_ddot| <= max_accel``,
``|sigma_dddot| <= max_jerk``, with the case's cycle time as its *minimum duration*: when the
limits allow a faster motion Ruckig stretches it to exactly ``t_f``; when they do not, the
duration is Ruckig's minimum (the law's ``duration``, reported as ``cycle_time_s``).

``jerk_time`` sets the duration of the jerk phases instead of the jerk limit; ``jerk_time:
auto`` makes it one period of the lowest mode at the pick pose (the acceleration then ramps
over exactly one period, a moving average whose transfer function vanishes at that
frequency: the ramp itself does not excite the mode).  A ramp of jerk ``j`` lasts ``a_peak /
j``, so ``max_jerk = max_accel / jerk_time`` gives ramps of ``jerk_time`` only when the
acceleration limit is reached; when it is not (a motion stretched to ``t_f``, or the speed
limit reached first) the peak ``a_peak < max_accel`` and the ramps are shorter (12.7 ms
instead of the 17.0 ms period on set 2 with ``max_accel = 100``).  The jerk is then lowered
until the ramps last ``jerk_time``: ``max_jerk`` solves ``ramp(max_jerk) = jerk_time`` (Brent's
method on Ruckig's profile, started from the closed form ``L / (T^2 (t_f - 2 T))`` of the
stretched profile with no constant-acceleration phase, ``L = j T^2 (t_f - 2 T)``), and the
ramps last ``jerk_time`` whichever limit is active.

Ruckig's profile is piecewise cubic in time (up to seven phases, constant jerk in each): its
phases become the pieces of a :class:`~adeptsim.profile.base.MotionLaw`, exact to rounding.
"""

from __future__ import annotations


import numpy as np

from adeptsim.errors import InputError

from .base import MotionLaw, positive_param
from .registry import register_law

__all__ = ["JerkLimited"]


@register_law("jerk_limited")
class JerkLimited(MotionLaw):
    """Ruckig's third-order profile along the path (module doc).

    Parameters
    ----------
    length : path length L [m]; cycle_time : minimum duration [s];
    max_speed [m/s], max_accel [m/s^2], max_jerk [m/s^3] along the path; or jerk_time [s]:
    the duration of the jerk phases (``max_jerk`` is then the jerk that gives it, module doc).
    """

    parameters = ("max_speed", "max_accel", "max_jerk", "jerk_time")
    jump_nodes = True

    @classmethod
    def build(cls, params, context):
        p = dict(params)
        if p.get("jerk_time") == "auto":
            if context.frequencies is None:
                raise InputError("jerk_time", "jerk_time: auto needs the modal model of the robot")
            f1 = float(np.asarray(context.frequencies(np.atleast_2d(context.position_of_s([0.0]))))[0, 0])
            p["jerk_time"] = 1.0 / f1
        return cls(context.path.length, context.cycle_time, **p)

    def __init__(self, length: float, cycle_time: float, max_speed=None, max_accel=None, max_jerk=None,
                 jerk_time=None):
        if max_speed is None or max_accel is None:
            raise InputError("max_speed" if max_speed is None else "max_accel",
                             "law 'jerk_limited' needs max_speed [m/s] and max_accel [m/s^2] along the path")
        self.max_speed, self.max_accel = positive_param("max_speed", max_speed), positive_param("max_accel", max_accel)
        if (max_jerk is None) == (jerk_time is None):
            raise InputError("max_jerk", "law 'jerk_limited' needs exactly one of max_jerk [m/s^3] "
                             "and jerk_time [s] (or jerk_time: auto)")
        self.jerk_time = None if jerk_time is None else positive_param("jerk_time", jerk_time)
        L, t_min = float(length), float(cycle_time)
        if self.jerk_time is None:
            self.max_jerk = positive_param("max_jerk", max_jerk)
            traj = self._plan(L, t_min, self.max_jerk)
        else:
            self.max_jerk, traj = self._jerk_for_ramp(L, t_min, self.jerk_time)
        T = float(traj.duration)
        prof = traj.profiles[0][0]
        starts = np.concatenate([[0.0], np.cumsum(prof.t)])
        pieces, bps = [], []
        for k, dt in enumerate(prof.t):
            if dt <= 1e-12 * T:
                continue
            c = np.array([prof.p[k], prof.v[k] * T, 0.5 * prof.a[k] * T**2, prof.j[k] * T**3 / 6.0]) / L
            pieces.append((starts[k] / T, c))
            bps.append(starts[k + 1] / T)
        self.breakpoints = np.array(bps[:-1])
        self._pieces = pieces
        self.duration = T
        self.length = L

    def _plan(self, L: float, t_min: float, max_jerk: float):
        """Ruckig's trajectory from rest at 0 to rest at ``L`` with the limits and ``max_jerk``."""
        from ruckig import InputParameter, Result, Ruckig, Trajectory

        inp = InputParameter(1)
        inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
        inp.target_position, inp.target_velocity, inp.target_acceleration = [L], [0.0], [0.0]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [self.max_speed], [self.max_accel], [float(max_jerk)]
        inp.minimum_duration = t_min
        traj = Trajectory(1)
        res = Ruckig(1).calculate(inp, traj)
        if res not in (Result.Working, Result.Finished):
            raise InputError("max_speed", f"Ruckig found no profile for these limits ({res})")
        return traj

    @staticmethod
    def ramp_time(traj) -> float:
        """Duration [s] of the first jerk phase of a Ruckig trajectory (the acceleration ramp;
        rest to rest the four ramps are equal)."""
        return float(traj.profiles[0][0].t[0])

    def _jerk_for_ramp(self, L: float, t_min: float, T: float):
        """The jerk limit whose profile ramps over ``T`` [s] (module doc) and its trajectory."""
        from scipy.optimize import brentq

        j_acc = self.max_accel / T
        traj = self._plan(L, t_min, j_acc)
        if self.ramp_time(traj) >= T * (1.0 - 1e-12):  # max_accel reached: the ramps last T
            return j_acc, traj
        D = float(traj.duration)
        g = lambda j: self.ramp_time(self._plan(L, t_min, j)) - T  # noqa: E731  (> 0 for a small j)
        lo = min(j_acc, L / (T * T * max(D - 2.0 * T, T))) * 0.5
        while g(lo) <= 0.0:
            lo *= 0.5
            if lo < 1e-12 * j_acc:  # pragma: no cover - the ramp grows without bound as j -> 0
                raise InputError("jerk_time", f"no jerk limit gives ramps of jerk_time = {T:g} s")
        j = brentq(g, lo, j_acc, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
        return j, self._plan(L, t_min, j)
