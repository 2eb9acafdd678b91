"""The blended Adept cycle (section 3.1, figure 3.1) as an exact arc-length parameterisation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from adeptsim.errors import InputError

from .base import BLENDS, Blend, MirroredBlend, _check_ray

__all__ = ["CyclePath", "build_cycle"]


@dataclass(frozen=True)
class _Line:
    start: np.ndarray
    direction: np.ndarray
    length: float
    kind: str = "line"

    @property
    def breakpoints(self) -> np.ndarray:
        return np.empty(0)

    def evaluate(self, u):
        n = u.shape[0]
        return (self.start + u[:, None] * self.direction, np.tile(self.direction, (n, 1)), np.zeros(n))


@dataclass(frozen=True)
class _Corner:
    blend: Blend
    corner: np.ndarray
    rotation: np.ndarray  # columns: images of the canonical +x (incoming) and +y (outgoing)
    kind: str = "blend"

    @property
    def length(self) -> float:
        return self.blend.length

    @property
    def breakpoints(self) -> np.ndarray:
        return self.blend.breakpoints

    def evaluate(self, u):
        p, t, k = self.blend.evaluate(u)
        return self.corner + p @ self.rotation.T, t @ self.rotation.T, k


class CyclePath:
    """One-way Adept cycle: lift, blended corner, traverse, blended corner, lower.

    Use :func:`build_cycle` to make one.  The path is a chain of segments (straight lines and
    placed corner blends; zero-length segments are left out) parameterised by the arc length
    ``sigma`` in ``[0, length]``; :meth:`evaluate` is exact (closed forms, or quadrature plus
    Newton for the Lamé and polar blends), with no interpolation tables.

    Attributes
    ----------
    length : total arc length [m].
    blend_length : arc length of one corner blend [m] (0 for ``sharp``).
    junctions : arc lengths [m] of every segment junction (line/blend boundaries), with 0 and
        ``length``.
    breakpoints : ``junctions`` plus the interior breakpoints of the blends (the meeting point
        of a clothoid pair), i.e. every arc length across which the curvature may fail to be
        smooth.  Between consecutive breakpoints position, tangent and curvature are smooth.
    start_point, end_point : pick and place points [m].
    segments : the segment objects, in order (``kind`` is ``"line"`` or ``"blend"``).
    """

    def __init__(self, segments, pick, lift, traverse, blend: Blend):
        self.segments = tuple(s for s in segments if s.length > 0.0)
        self.pick = np.asarray(pick, dtype=float)
        self.lift = float(lift)
        self.traverse = float(traverse)
        self.blend = blend
        lengths = np.array([s.length for s in self.segments])
        self.junctions = np.concatenate([[0.0], np.cumsum(lengths)])
        self.length = float(self.junctions[-1])
        self.blend_length = float(blend.length)
        interior = [self.junctions[i] + s.breakpoints for i, s in enumerate(self.segments)]
        self.breakpoints = np.unique(np.concatenate([self.junctions, *interior]))
        self.start_point = self.pick.copy()
        self.end_point = self.pick + np.array([self.traverse, 0.0])

    def __repr__(self) -> str:
        return (f"CyclePath(blend={self.blend.name!r}, d={self.blend.d:g}, e={self.blend.e:g}, "
                f"length={self.length:.6g} m)")

    def segment_index(self, sigma) -> np.ndarray:
        """Index of the segment holding each ``sigma`` (a junction belongs to the segment after it)."""
        sigma = np.asarray(sigma, dtype=float)
        return np.searchsorted(self.junctions[1:-1], sigma, side="right")

    def evaluate(self, sigma, segment: int | None = None):
        """Position ``(n, 2)`` [m], unit tangent ``(n, 2)`` and signed curvature ``(n,)``
        [1/m] (+ = left turn) at arc lengths ``sigma`` [m] (array) along the cycle of
        figure 3.1 (lines, and the blends of eqs. 3.4-3.19 placed at the corners).

        ``segment`` (optional) evaluates every ``sigma`` with the formula of that one segment
        (clamped to its ends), which gives one-sided limits at junctions.  Values of ``sigma``
        outside ``[0, length]`` by more than 1e-9 of the length raise ``ValueError``.
        """
        sigma = np.atleast_1d(np.asarray(sigma, dtype=float))
        if sigma.ndim != 1:
            raise ValueError("sigma must be a scalar or a 1-D array")
        tol = 1e-9 * self.length
        if sigma.size and (np.min(sigma) < -tol or np.max(sigma) > self.length + tol):
            raise ValueError(f"sigma outside the path [0, {self.length:.9g}] m")
        n = sigma.shape[0]
        position = np.empty((n, 2))
        tangent = np.empty((n, 2))
        curvature = np.empty(n)
        index = np.full(n, segment) if segment is not None else self.segment_index(sigma)
        for i in np.unique(index):
            seg = self.segments[i]
            mask = index == i
            u = np.clip(sigma[mask] - self.junctions[i], 0.0, seg.length)
            position[mask], tangent[mask], curvature[mask] = seg.evaluate(u)
        return position, tangent, curvature


def _finite(field: str, value, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(field, f"{what} = {value!r} is not a number") from None
    if not np.isfinite(v):
        raise InputError(field, f"{what} = {v} is not finite")
    return v


def build_cycle(pick=(-0.175, 0.325), lift: float = 0.025, traverse: float = 0.35, blend: str = "lame",
                d: float = 0.025, e: float = 0.025, degree: float = 3.0) -> CyclePath:
    """Build the one-way Adept cycle of section 3.1 (figure 3.1) with blended corners.

    From the pick point ``P0 = pick`` the path lifts *towards the base* (along -y) by ``lift``
    = h, traverses along +x by ``traverse`` = L and lowers along +y by h to the place point
    ``(x0 + L, y0)``.  Both corners turn left by pi/2.  The first corner's blend has ray ``d``
    on the vertical leg (incoming) and ``e`` on the horizontal leg (outgoing); the second
    corner is its mirror image (:class:`~adeptsim.path.base.MirroredBlend`), with ``e``
    incoming and ``d`` outgoing.  Straight pieces: ``h - d``, ``L - 2 e``, ``h - d``.

    Parameters
    ----------
    pick : (x0, y0) [m].
    lift, traverse : h and L [m], > 0.
    blend : name in :data:`~adeptsim.path.BLENDS` (``lame``, ``clothoid``, ``polar``, ``sharp``).
    d, e : ray lengths [m], ``0 < d <= h`` and ``0 < 2 e <= L`` (ignored for ``sharp``).
    degree : Lamé degree m (``lame`` only).

    Raises
    ------
    InputError
        with field ``pick``, ``lift``, ``traverse``, ``blend``, ``d``, ``e`` or ``degree``
        (the parameter at fault).
    """
    try:
        x0, y0 = (_finite("pick", v, "pick coordinate") for v in pick)
    except (TypeError, ValueError):
        raise InputError("pick", f"pick = {pick!r}; a point (x, y) [m] is required") from None
    h = _finite("lift", lift, "lift")
    L = _finite("traverse", traverse, "traverse")
    if h <= 0.0:
        raise InputError("lift", f"lift = {h:g} m; a positive lift height h [m] is required")
    if L <= 0.0:
        raise InputError("traverse", f"traverse = {L:g} m; a positive traverse length L [m] is required")
    if blend not in BLENDS:
        raise InputError("blend", f"unknown blend {blend!r}; allowed: {', '.join(sorted(BLENDS))}")
    cls = BLENDS[blend]
    if blend != "sharp":
        d = _check_ray("d", "d", d)
        e = _check_ray("e", "e", e)
        if d > h:
            raise InputError("d", f"d = {d:g} m exceeds lift = {h:g} m; allowed: 0 < d <= lift")
        if 2.0 * e > L:
            raise InputError("e", f"e = {e:g} m: 2 e exceeds traverse = {L:g} m; allowed: 0 < e <= traverse/2")
    options = {"degree": degree}
    first = cls(d, e, **{k: options[k] for k in cls.parameters})
    second = MirroredBlend(first)
    dv, eh = first.d, first.e  # 0 for sharp
    p0 = np.array([x0, y0])
    c1 = p0 + np.array([0.0, -h])
    c2 = c1 + np.array([L, 0.0])
    down, right, up = np.array([0.0, -1.0]), np.array([1.0, 0.0]), np.array([0.0, 1.0])
    segments = [
        _Line(p0, down, h - dv),
        _Corner(first, c1, np.column_stack([down, right])),
        _Line(c1 + eh * right, right, L - 2.0 * eh),
        _Corner(second, c2, np.column_stack([right, up])),
        _Line(c2 + dv * up, up, h - dv),
    ]
    return CyclePath(segments, p0, h, L, first)
