"""Re-timing a law to the motor limits: the box filter that bounds the jerk of a piecewise
quadratic ``s(t)`` (the jerk-limited ``time_optimal`` law, :mod:`adeptsim.profile.time_optimal`)
and the search for the factors of the limits a re-timed or shaped law is designed for, so that
it meets the limits themselves (:func:`fit_limit_factors`; also used for a shaped
``time_optimal`` law by :func:`adeptsim.stages.common.build_law`).
"""

from __future__ import annotations

import numpy as np

from adeptsim.errors import InputError

__all__ = ["box_filtered", "fit_limit_factors", "RATIO_WINDOW", "FACTOR_STEPS"]

#: Window of the largest ``peak / limit`` (rigid torque, joint speed and acceleration) a
#: re-timed or shaped law is brought into by :func:`fit_limit_factors`.
RATIO_WINDOW = (0.995, 1.0)
#: Evaluations of :func:`fit_limit_factors` at most.
FACTOR_STEPS = 30


def box_filtered(t, s, v, u, width: float):
    """``s(t)`` convolved with a box of ``width`` [s] (a moving average,
    ``s_w(t) = (1/w) int_{t-w}^{t} s``): knots ``(m+1,)`` and coefficients ``(m, 4)`` of
    ``s_w`` in powers of ``t - knots[k]`` on each interval.

    ``s`` is piecewise quadratic, ``s[k] + v[k] x + u[k] x^2 / 2`` with ``x = t - t[k]`` on
    ``[t[k], t[k+1]]``, and at rest outside ``[0, T]`` (0 before, 1 after).  On each interval
    between the knots ``t`` and ``t + w`` both ``t`` and ``t - w`` stay in one piece, so ``s_w``
    is a cubic whose Taylor coefficients at the interval's start are exact differences:
    ``s_w = (S(t) - S(t - w)) / w`` (``S`` the integral of ``s``), ``s_w' = (s(t) - s(t - w)) / w``,
    and so on.
    """
    n = len(t) - 1
    T = float(t[-1])
    h = np.diff(t)
    S = np.concatenate([[0.0], np.cumsum(h * (s[:-1] + h * (v[:-1] / 2.0 + h * u / 6.0)))])
    knots = np.unique(np.concatenate([t, t + width]))
    knots = knots[np.concatenate([[True], np.diff(knots) > 1e-12 * knots[-1]])]
    knots[-1] = T + width
    start, mid = knots[:-1], 0.5 * (knots[:-1] + knots[1:])

    def at(tau, inner):
        i = np.searchsorted(t, inner, side="right") - 1  # -1: before the motion, n: after it
        inside, after = (i >= 0) & (i < n), i >= n
        k = np.clip(i, 0, n - 1)
        x = tau - t[k]
        integral = np.where(inside, S[k] + x * (s[k] + x * (v[k] / 2.0 + x * u[k] / 6.0)),
                            np.where(after, S[-1] + (tau - T), 0.0))
        pos = np.where(inside, s[k] + x * (v[k] + 0.5 * u[k] * x), np.where(after, 1.0, 0.0))
        return integral, pos, np.where(inside, v[k] + u[k] * x, 0.0), np.where(inside, u[k], 0.0)

    S1, p1, v1, a1 = at(start, mid)
    S0, p0, v0, a0 = at(start - width, mid - width)
    return knots, np.column_stack([S1 - S0, p1 - p0, 0.5 * (v1 - v0), (a1 - a0) / 6.0]) / width


def fit_limit_factors(evaluate, start, *, window=RATIO_WINDOW, steps: int = FACTOR_STEPS, what: str = "law"):
    """The factors ``f`` (one per group of limits: torque and acceleration, speed) of the motor
    limits a law is designed for such that the re-timed or shaped law meets the limits with the
    shortest duration, its largest ``peak / limit`` in ``window``.

    ``evaluate(f) -> (ratios, active, duration, result)``: the ``peak / limit`` of each group
    of the resulting law, whether the group's limit is active in the design (None: unknown)
    and the law's duration.  Each factor is stepped on its own ratio (Jacobi): until a bracket
    of the window is known, a secant through the last two attempts or a proportional step
    ``f * mid / ratio``, at least 2 % and at most a factor 2 (the ratio need not be monotone
    over a short range); then regula falsi in the bracket, kept 2 % inside it (a bisection
    after two steps that did not halve it).  A group is left alone while its ratio is under
    the window and either its limit is not active or a larger factor no longer raises its
    ratio (saturated: a jerk-bound law whose jerk phases grow with the factor).  Done when no
    ratio is over the window and every group left is in it.

    Returns ``(factors, ratios, result)`` of the shortest attempt with no ratio over the
    window's upper end (:class:`InputError` if there is none).
    """
    lo_w, hi_w = window
    mid = 0.5 * (lo_w + hi_w)
    f = np.array(start, dtype=float).reshape(-1)
    n = f.size
    below, above = [None] * n, [None] * n  # (f, r): the largest f under the window, the smallest over it
    last = [None] * n
    idle = [False] * n
    widths, stalls = [np.inf] * n, [0] * n
    feasible = []
    for _ in range(steps):
        r, active, duration, res = evaluate(tuple(f))
        r = np.asarray(r, dtype=float).reshape(n)
        if np.max(r) <= hi_w:
            feasible.append((float(duration), tuple(f), r, res))
        nxt = f.copy()
        for i in range(n):
            fi, ri = f[i], r[i]
            if ri > hi_w:
                idle[i] = False
                if above[i] is None or fi < above[i][0]:
                    above[i] = (fi, ri)
            elif ri < lo_w:
                saturated = (last[i] is not None and last[i][1] < lo_w and fi > last[i][0] and ri <= last[i][1])
                if saturated or (active is not None and not active[i]):
                    idle[i] = True
                if below[i] is None or fi > below[i][0]:
                    below[i] = (fi, ri)
            prev, last[i] = last[i], (fi, ri)
            if lo_w <= ri <= hi_w or (idle[i] and ri < lo_w):
                continue
            if below[i] is not None and above[i] is not None and below[i][0] < above[i][0]:
                (f1, r1), (f2, r2) = below[i], above[i]
                width = f2 - f1
                if width > 0.5 * widths[i]:  # the last step did not halve the bracket
                    stalls[i] += 1
                widths[i] = width
                x = f1 + (mid - r1) * width / (r2 - r1)
                nxt[i] = (0.5 * (f1 + f2) if stalls[i] >= 2 or not np.isfinite(x)
                          else min(max(x, f1 + 0.02 * width), f2 - 0.02 * width))
                stalls[i] = 0 if stalls[i] >= 2 else stalls[i]
            else:
                lo_f, hi_f = (0.5 * fi, 0.98 * fi) if ri > hi_w else (1.02 * fi, 2.0 * fi)
                x = fi * mid / ri
                if prev is not None and prev[0] != fi and prev[1] != ri:  # secant through the last two
                    y = fi + (mid - ri) * (fi - prev[0]) / (ri - prev[1])
                    x = y if lo_f <= y <= hi_f else x
                nxt[i] = min(max(x, lo_f), hi_f)
        if np.array_equal(nxt, f) or any(b is not None and a is not None and a[0] - b[0] <= 1e-9 * a[0]
                                         and b[0] < a[0] for a, b in zip(above, below)):
            break
        f = nxt
    if not feasible:
        raise InputError("motors", f"the {what} could not be brought within the motor limits "
                         f"(peak / limit {np.round(r, 4).tolist()} at the last attempt)")
    _, fs, r, res = min(feasible, key=lambda x: x[0])
    return fs, r, res
