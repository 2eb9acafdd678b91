"""Input shaping of a motion law with a phase that follows the local frequency of each mode.

Constant frequency
    The shaped law is the convolution ``s(t) = sum_i A_i s_b(t - t_i)`` of the base law
    ``s_b`` with the impulse sequence of :mod:`adeptsim.profile.shapers` (``t_i = theta_i /
    omega_d``); a mode of angular frequency ``omega_d`` driven by ``s`` receives the sum of the
    responses to the copies, which cancel after the last impulse because
    ``sum_i A_i exp(j theta_i) = 0`` (undamped ZV: two equal copies half a period apart).

Time-varying frequency (``frequency: auto``)
    On the five-bar the frequency of a mode changes with the pose along the path (mode 2 of
    set 2 from 73 to 86 Hz), so no single delay is half a period everywhere.  With the phase
    of the mode ``phi(t) = int omega_d(t) dt`` (``omega_d`` taken from the modal model at the
    pose of the trajectory at time ``t``), copy ``i`` is delayed so that it lags by the
    *phase* ``theta_i`` rather than by a fixed time::

        s(t) = sum_i A_i s_b(u_i(t)),     phi(u_i(t)) = phi(t) - theta_i.

    For a slowly varying mode (WKB: the response to a force at ``tau`` oscillates as
    ``exp(j (phi(t) - phi(tau)))``, amplitude varying slowly) the residual vibration is
    proportional to ``int F(tau) exp(-j phi(tau)) dtau``; the substitution ``tau = u_i(t)``
    turns the contribution of copy ``i`` into ``exp(-j theta_i)`` times that of the base law,
    so the copies cancel exactly as for a constant frequency, up to terms of the order of the
    change of the frequency over one shaper duration (``u_i' = omega(t) / omega(u_i)`` differs
    from 1 by that much).  The impulse spacing thus follows the local period.  With a
    constant ``omega_d``, ``u_i = t - theta_i / omega_d`` is the ordinary shaper.
    Because the pose depends on the shaped law, the phase is found by a fixed-point iteration
    (:data:`ITERATIONS` passes; the shaped law moves the pose by a few ms of travel only).

Several modes
    The convolution of one shaper per mode: ``u = u^(2)_j(u^(1)_i(t))`` with amplitude
    ``A_i B_j`` (the warp of the first mode of the chain applied to ``t`` first); derivatives
    by the chain rule (Faa di Bruno to third order).  With constant frequencies the warps are
    shifts and commute; with ``frequency: auto`` they do not, and the order matters: the first
    mode of the chain is cancelled to the WKB order above, the others are disturbed by the
    time-varying delays of the warps applied before theirs (the copies of a later shaper are
    spaced for the frequency at the warped time, by the relative change of ``omega_k /
    omega_m`` over the earlier delay).  Which order is better depends on which frequency
    varies and on the shapers (scalar oscillators ``q'' + omega_k(s(t))^2 q = s''``, undamped,
    exact propagation, bang-bang base law over 0.3 s, ZV on both modes,
    ``tests/test_shaper_designs.py``: with ``f_1 = 55 Hz`` constant and ``f_2 = 60 + 40 s`` Hz
    the residual of the worse mode is 0.076 of its quasi-static deflection with mode 1 first
    and 0.036 with mode 2 first; with ``f_1 = 40 Hz`` constant and ``f_2 = 73 + 30 sin(pi s)``
    Hz it is 0.0037 with mode 1 first and 0.0095 with mode 2 first), so no fixed rule (e.g.
    the highest frequency first) is the better one everywhere.
    :func:`shape_law` therefore builds the law for every order (up to 3 modes; with 4, the
    case's order and the orders of decreasing and increasing frequency at the start pose) and
    keeps the one whose largest WKB residual of the modes (:func:`mode_residuals`: the
    integral above for the shaped ``s''``, each mode relative to its quasi-static deflection)
    is the smallest, the case's order first on ties; ``mode_order`` and ``order_residuals`` of
    the law record the choice.  This measure picks the order that the exact oscillators find
    better in all 25 cases measured (5 frequency laws x 5 base laws and shaper pairs), its
    values within a few % of theirs.

Duration
    The last copy ends at ``t_end = u_last^-1(T_b)``.  With ``fit="total"`` (the analytic laws:
    ``profile.cycle_time`` stays the total duration) ``T_b`` is chosen so that ``t_end = t_f``,
    i.e. ``T_b = u_last(t_f)``; with ``fit="base"`` (laws with their own duration) ``T_b`` is kept
    and the total is ``t_end``.  The shaper duration is ``t_f - T_b``.

Everything is evaluated in closed form from the base law (its pieces), the phase splines
and their derivatives: ``s, s', s'', s'''`` at any time, no resampling.  Each edge of the
base law (start, breakpoints, end; ``s''`` may jump there) reappears once per copy, at the times
returned in ``breakpoints``; they are put on sample nodes (``jump_nodes``).
"""

from __future__ import annotations

import itertools
from typing import Callable, Sequence

import numpy as np

from adeptsim.errors import InputError

from .base import Law
from .shapers import Shaper

__all__ = ["Phase", "ShapedLaw", "shape_law", "mode_residuals", "ITERATIONS", "PHASE_KNOTS"]

#: Fixed-point passes of the pose-dependent phase.
ITERATIONS = 4
#: Knots of the frequency spline over the total duration.
PHASE_KNOTS = 161


class Phase:
    """Phase ``phi(t) = int omega(t) dt`` [rad] of a mode whose angular frequency ``omega``
    [rad/s] is sampled at times ``t``: a clamped cubic spline (zero slope at the ends), held
    constant before the first and after the last sample."""

    def __init__(self, t, omega):
        from scipy.interpolate import CubicSpline

        t = np.asarray(t, dtype=float)
        w = np.asarray(omega, dtype=float)
        if np.any(~np.isfinite(w)) or np.any(w <= 0):
            raise InputError("frequencies", "the frequency of a shaped mode must be finite and > 0")
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self.w0, self.w1 = float(w[0]), float(w[-1])
        self.spline = CubicSpline(t, w, bc_type="clamped")
        self.Phi = self.spline.antiderivative()
        self.P1 = float(self.Phi(self.t1))
        self._tab_t = np.linspace(self.t0, self.t1, 8 * t.size + 1)
        self._tab_p = self.Phi(self._tab_t)

    @classmethod
    def constant(cls, omega: float, t1: float) -> "Phase":
        return cls([0.0, t1 / 2, t1], [omega, omega, omega])

    def omega(self, t, d: int = 0) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        inside = (t >= self.t0) & (t <= self.t1)
        out = np.where(t < self.t0, self.w0 if d == 0 else 0.0, self.w1 if d == 0 else 0.0)
        return np.where(inside, self.spline(np.clip(t, self.t0, self.t1), d), out)

    def phi(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        inside = self.Phi(np.clip(t, self.t0, self.t1))
        return np.where(t < self.t0, self.w0 * (t - self.t0),
                        np.where(t > self.t1, self.P1 + self.w1 * (t - self.t1), inside))

    def inverse(self, p) -> np.ndarray:
        """``t`` with ``phi(t) = p`` (interpolated table, then Newton steps)."""
        p = np.asarray(p, dtype=float)
        x = np.interp(p, self._tab_p, self._tab_t)
        x = np.where(p < 0.0, self.t0 + p / self.w0, np.where(p > self.P1, self.t1 + (p - self.P1) / self.w1, x))
        for _ in range(3):
            x = x - (self.phi(x) - p) / self.omega(x)
        return x

    def warp(self, t, theta: float):
        """``u(t)`` with ``phi(u) = phi(t) - theta`` and ``u', u'', u'''``."""
        t = np.asarray(t, dtype=float)
        u = self.inverse(self.phi(t) - theta)
        W0, W1, W2 = self.omega(t), self.omega(t, 1), self.omega(t, 2)
        w0, w1, w2 = self.omega(u), self.omega(u, 1), self.omega(u, 2)
        u1 = W0 / w0
        u2 = (W1 - w1 * u1**2) / w0
        u3 = (W2 - w2 * u1**3 - 3.0 * w1 * u1 * u2) / w0
        return u, u1, u2, u3

    def unwarp(self, u, theta: float) -> np.ndarray:
        """``t`` with ``phi(t) = phi(u) + theta`` (the inverse of :meth:`warp`)."""
        return self.inverse(self.phi(np.asarray(u, dtype=float)) + theta)


def _compose(t, chain):
    """``u(t)`` and its three derivatives for the warps ``chain = [(phase, theta), ...]`` (the
    first applied to ``t`` first)."""
    u = np.asarray(t, dtype=float)
    d1, d2, d3 = np.ones_like(u), np.zeros_like(u), np.zeros_like(u)
    for phase, theta in chain:
        g, g1, g2, g3 = phase.warp(u, theta)
        d1, d2, d3 = g1 * d1, g2 * d1**2 + g1 * d2, g3 * d1**3 + 3.0 * g2 * d1 * d2 + g1 * d3
        u = g
    return u, d1, d2, d3


def _uncompose(u, chain):
    t = np.asarray(u, dtype=float)
    for phase, theta in reversed(chain):
        t = phase.unwarp(t, theta)
    return t


def _copies(shapers: Sequence[Shaper], phases: Sequence[Phase]):
    """All ``(amplitude, chain)`` of the convolution of one shaper per mode."""
    out = [(1.0, [])]
    for sh, ph in zip(shapers, phases):
        out = [(a * ai, chain + [(ph, float(th))]) for a, chain in out for ai, th in zip(sh.amplitudes, sh.phases)]
    return out


class ShapedLaw(Law):
    """A base law convolved with one (time-varying) shaper per mode (module doc).

    ``base`` runs over ``base_duration`` [s]; the shaped law over ``total`` [s]; ``copies`` is
    the list of ``(amplitude, chain)`` of :func:`_copies`.  ``space = "task"`` marks a law whose
    copies are to be combined in task space (:meth:`task_motion`).
    """

    jump_nodes = True

    def __init__(self, base: Law, base_duration: float, total: float, copies, *, space: str = "path",
                 shaper_names: Sequence[str] = (), frequencies_hz=None):
        self.base, self.base_duration, self.total = base, float(base_duration), float(total)
        self.copies, self.space = copies, space
        self.duration = self.total if base.duration is not None else None
        self.shaper_names = tuple(shaper_names)
        self.frequencies_hz = frequencies_hz
        # each copy changes regime at every edge of the base law (start, breakpoints, end),
        # whether s'' jumps there or not: these are the breakpoints of the shaped law
        jumps = np.concatenate([[0.0], np.asarray(base.breakpoints, dtype=float), [1.0]]) * self.base_duration
        times = [_uncompose(jumps, chain) for _, chain in copies]
        bp = np.unique(np.concatenate(times)) / self.total if times else np.empty(0)
        bp = bp[(bp > 1e-12) & (bp < 1.0 - 1e-12)]
        if bp.size:
            bp = bp[np.concatenate([[True], np.diff(bp) > 1e-12])]
        self.breakpoints = bp

    @property
    def shaper_duration(self) -> float:
        return self.total - self.base_duration

    def __repr__(self) -> str:
        return f"ShapedLaw({self.base!r}, shapers={self.shaper_names}, T_b={self.base_duration:.6g}, T={self.total:.6g})"

    def _piece_table(self) -> np.ndarray:
        """``(n_copies, n_pieces)`` base piece of each copy inside each piece of the shaped law
        (``-1`` before, ``n`` after the base motion), from the piece midpoints (computed once)."""
        if getattr(self, "_table", None) is None:
            mids = self.intervals.mean(axis=1) * self.total
            nb = self.base.n_pieces
            rows = []
            for _, chain in self.copies:
                u = _compose(mids, chain)[0] / self.base_duration
                rows.append(np.where(u < 0, -1, np.where(u > 1, nb, self.base.piece_index(np.clip(u, 0, 1)))))
            self._table = np.array(rows, dtype=int).reshape(len(self.copies), len(mids))
        return self._table

    def warped(self, eta, pieces=None):
        """Per copy: amplitude, the warped time u and its three derivatives, and the base piece
        of every eta (None: let the base law choose)."""
        t = np.atleast_1d(np.asarray(eta, dtype=float)) * self.total
        table = self._piece_table() if pieces is not None else None
        for c, (amp, chain) in enumerate(self.copies):
            u, u1, u2, u3 = _compose(t, chain)
            yield amp, u, u1, u2, u3, (None if table is None else table[c][pieces])

    def _base_eval(self, eta_b, bk):
        """The base law at ``eta_b`` with base piece ``bk`` per point (None: its own pieces)."""
        if bk is None:
            return self.base.evaluate(eta_b)
        out = [np.zeros_like(eta_b) for _ in range(4)]
        out[0][bk >= self.base.n_pieces] = 1.0
        for b in np.unique(bk):
            if 0 <= b < self.base.n_pieces:
                m = bk == b
                for o, v in zip(out, self.base.evaluate(eta_b[m], piece=int(b))):
                    o[m] = v
        return tuple(out)

    def _eval_at(self, eta, pieces):
        eta = np.atleast_1d(np.asarray(eta, dtype=float))
        Tb, T = self.base_duration, self.total
        s, s1, s2, s3 = (np.zeros_like(eta) for _ in range(4))
        for amp, u, u1, u2, u3, bk in self.warped(eta, pieces):
            b0, b1, b2, b3 = self._base_eval(u / Tb, bk)
            b1, b2, b3 = b1 / Tb, b2 / Tb**2, b3 / Tb**3
            s += amp * b0
            s1 += amp * b1 * u1
            s2 += amp * (b2 * u1**2 + b1 * u2)
            s3 += amp * (b3 * u1**3 + 3.0 * b2 * u1 * u2 + b1 * u3)
        return s, s1 * T, s2 * T**2, s3 * T**3

    def evaluate(self, eta, piece: int | None = None):
        """``(s, s', s'', s''')`` w.r.t. eta; each eta with the pieces of the copies that hold it
        (a breakpoint with the piece before it); ``piece`` continues one piece."""
        eta = np.atleast_1d(np.asarray(eta, dtype=float))
        if piece is not None:
            return self._eval_at(eta, np.full(eta.shape, int(piece)))
        s, s1, s2, s3 = self._eval_at(eta, np.clip(self.piece_index(eta), 0, self.n_pieces - 1))
        s = np.where(eta > 1.0, 1.0, np.where(eta < 0.0, 0.0, s))  # exact rest outside [0, 1]
        for arr in (s1, s2, s3):
            arr[(eta > 1.0) | (eta < 0.0)] = 0.0
        return s, s1, s2, s3

    def right_limits(self):
        """``(s, s', s'', s''')`` just after each breakpoint (with the piece that starts there)."""
        return self._eval_at(self.breakpoints, np.arange(1, self.breakpoints.size + 1))

    def task_motion(self, path, t):
        """``space: task``: ``X = sum_c A_c X_b(u_c(t))`` with the base trajectory ``X_b`` over
        ``T_b``, and its velocity and acceleration by the chain rule, at times ``t`` [s]."""
        from adeptsim.trajectory import evaluate_trajectory

        t = np.atleast_1d(np.asarray(t, dtype=float))
        X, V, A = (np.zeros((t.size, 2)) for _ in range(3))
        for amp, u, u1, u2, _, _ in self.warped(t / self.total):
            b = evaluate_trajectory(path, self.base, self.base_duration, u)
            X += amp * b.position
            V += amp * b.velocity * u1[:, None]
            A += amp * (b.acceleration * (u1**2)[:, None] + b.velocity * u2[:, None])
        return X, V, A


def shape_law(base: Law, shapers: Sequence[Shaper], *, duration: float, fit: str,
              frequencies: Callable[[np.ndarray], np.ndarray] | Sequence[float],
              position_of_s: Callable[[np.ndarray], np.ndarray] | None = None,
              space: str = "path", names: Sequence[str] = (), order: Sequence[int] | None = None) -> ShapedLaw:
    """Shape ``base`` with ``shapers`` (one per mode), module doc.

    duration : ``t_f`` [s]: the total duration (``fit="total"``) or the base law's (``fit="base"``).
    frequencies : constant natural frequencies [Hz] per mode, or a callable mapping positions
        ``(n, 2)`` [m] to frequencies ``(n, n_modes)`` [Hz] (``frequency: auto``, with
        ``position_of_s`` mapping ``s`` to the end-effector position).
    order : the order of the modes in the chain (indices into ``shapers``); None: the given
        order with constant frequencies, the best order with ``frequency: auto`` (module doc).
    """
    n = len(shapers)
    names = list(names)
    if order is not None:
        candidates = [tuple(int(i) for i in order)]
        if sorted(candidates[0]) != list(range(n)):
            raise ValueError(f"order = {list(order)} is not a permutation of the {n} modes")
    elif not callable(frequencies) or n < 2:
        candidates = [tuple(range(n))]
    elif n <= 3:
        candidates = list(itertools.permutations(range(n)))
    else:
        if position_of_s is None:
            raise ValueError("position_of_s is needed with frequency-dependent shaping")
        f0 = np.asarray(frequencies(position_of_s(np.array([0.0]))), dtype=float).ravel()
        down = tuple(int(i) for i in np.argsort(-f0, kind="stable"))
        candidates = list(dict.fromkeys([tuple(range(n)), down, down[::-1]]))
    best, scores = None, {}
    for cand in candidates:
        if callable(frequencies):
            f_c = (lambda o: lambda X: np.asarray(frequencies(X), dtype=float)[:, list(o)])(cand)
        else:
            f_c = [list(frequencies)[i] for i in cand]
        law = _shape_law(base, [shapers[i] for i in cand], duration=duration, fit=fit, frequencies=f_c,
                         position_of_s=position_of_s, space=space,
                         names=[names[i] for i in cand] if len(names) == n else names)
        law.mode_order = cand
        if len(candidates) > 1:
            res = mode_residuals(law)
            scores[cand] = float(res.max())
            if best is None or scores[cand] < scores[best.mode_order]:
                best = law
        else:
            best = law
    best.order_residuals = scores
    return best


def mode_residuals(law: ShapedLaw, per_cycle: int = 8) -> np.ndarray:
    """Residual vibration of each mode of the chain of ``law`` (in its chain order) relative to
    its quasi-static deflection: for ``q'' + omega_k(t)^2 q = s''(t)`` [1/s^2] (undamped,
    slowly varying ``omega_k``, WKB) the amplitude after the motion is
    ``|int s'' omega_k^(-1/2) exp(-j phi_k) dt| / omega_k(t_f)^(1/2)``, here divided by
    ``max |s''| / omega_k(t_f)^2``; ``phi_k`` and ``omega_k`` are the phases of the law.
    Three-point Gauss-Legendre on ``per_cycle`` intervals per period of the fastest mode, with
    the breakpoints (jumps of ``s''``) as interval ends."""
    phases = [ph for ph, _ in law.copies[0][1]] if law.copies else []
    if not phases:
        return np.zeros(0)
    T = law.total
    w_max = max(float(np.max(ph.omega(np.linspace(0.0, T, 65)))) for ph in phases)
    h = 2 * np.pi / w_max / per_cycle
    edges = np.concatenate([[0.0], np.asarray(law.breakpoints, dtype=float) * T, [T]])
    cuts = [np.linspace(a, b, max(1, int(np.ceil((b - a) / h))) + 1) for a, b in zip(edges[:-1], edges[1:]) if b > a]
    grid = np.unique(np.concatenate(cuts))
    x, w = np.polynomial.legendre.leggauss(3)
    mid, half = 0.5 * (grid[1:] + grid[:-1]), 0.5 * np.diff(grid)
    t = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    wt = (half[:, None] * w[None, :]).ravel()
    f = law.evaluate(t / T)[2] / T**2
    f_max = max(float(np.max(np.abs(f))), 1e-300)
    out = []
    for ph in phases:
        w_end = float(ph.omega(T))
        amp = abs(np.sum(wt * f / np.sqrt(ph.omega(t)) * np.exp(-1j * ph.phi(t)))) / np.sqrt(w_end)
        out.append(amp * w_end**2 / f_max)
    return np.array(out)


def _shape_law(base: Law, shapers: Sequence[Shaper], *, duration: float, fit: str,
               frequencies: Callable[[np.ndarray], np.ndarray] | Sequence[float],
               position_of_s: Callable[[np.ndarray], np.ndarray] | None = None,
               space: str = "path", names: Sequence[str] = ()) -> ShapedLaw:
    """:func:`shape_law` for the modes in the given order."""
    damp = [np.sqrt(1.0 - sh.damping_ratio**2) for sh in shapers]
    span = sum(sh.phase_span for sh in shapers)
    if callable(frequencies):
        if position_of_s is None:
            raise ValueError("position_of_s is needed with frequency-dependent shaping")
        f_fun = frequencies
    else:
        f_const = np.asarray(frequencies, dtype=float)
        f_fun = None

    def phases_for(T, law):
        if f_fun is None:
            return [Phase.constant(2 * np.pi * f * d, T) for f, d in zip(f_const, damp)]
        tk = np.linspace(0.0, T, PHASE_KNOTS)
        s = law.evaluate(tk / T)[0] if law is not None else base.evaluate(tk / T)[0]
        f = np.asarray(f_fun(position_of_s(s)), dtype=float)
        return [Phase(tk, 2 * np.pi * f[:, i] * d) for i, d in enumerate(damp)]

    T = float(duration)
    law = None
    for _ in range(ITERATIONS if f_fun is not None else 1):
        if fit == "total":
            phases = phases_for(T, law)
            copies = _copies(shapers, phases)
            last = copies[-1][1]
            Tb = float(_compose([T], last)[0][0])
            if Tb <= 0.2 * T:
                raise InputError("shapers", f"the shaper lasts {T - max(Tb, 0.0):.4g} s, longer than "
                                 f"the cycle time allows (t_f = {T:g} s); shorten it (fewer modes, a ZV shaper) "
                                 "or lengthen profile.cycle_time")
            law = ShapedLaw(base, Tb, T, copies, space=space, shaper_names=names)
        else:
            Tb = T
            if law is None:
                f_end = f_const if f_fun is None else np.asarray(f_fun(position_of_s(np.array([1.0]))), float).ravel()
                total = Tb + span / min(2 * np.pi * f * d for f, d in zip(f_end, damp))
            else:
                total = law.total
            copies = _copies(shapers, phases_for(total, law))
            total = float(_uncompose([Tb], copies[-1][1])[0])
            law = ShapedLaw(base, Tb, total, copies, space=space, shaper_names=names)
    return law
